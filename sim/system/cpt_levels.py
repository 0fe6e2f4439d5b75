"""One run of the CPT levels bench (``sim/system/cpt_bench.py``): the build and its params.

The compressed build both the CI test (``tests/system/test_cpt_levels.py``)
and the 6-DOF command (``python -m sim.system.cpt_trajectory --bench``) run;
``docs/system.md (CPT: the levels together)`` gives the numbers.
"""

import json
from pathlib import Path

__all__ = ["CLK_HZ", "COMPRESSION", "ADC_SAMPLE_PERIOD", "SELECTOR_TIMES", "BAUD", "run_levels"]

CLK_HZ = 24_756_000
#: Real time runs this many times faster in the bench.
COMPRESSION = 100.0
#: One bus conversion every 50 cycles: 2.02 us, 202 us of real time (the host steps 50 us).
ADC_SAMPLE_PERIOD = 50
#: The thesis' dead time and the scenario's relay time, compressed.
SELECTOR_TIMES = (30e-3 / COMPRESSION, 5e-3 / COMPRESSION)
#: The UART near its fastest (4.1 cycles per bit; the core's minimum is 4): a position
#: every 35 us, 3.5 ms of real time (3 Mbaud: 7 ms).
BAUD = 6_000_000


def run_levels(out_dir, selector_times=SELECTOR_TIMES, **params):
    """One compressed run of the scenario through both designs; its figures.

    Parameters
    ----------
    out_dir : path
        Where ``cpt-levels.json`` goes (made if missing).
    selector_times : (float, float), s
        The build's dead and relay time, for a mutant (the host scenario
        keeps 30 ms / 5 ms).
    **params
        Further bench params (``sim/system/cpt_bench.py``): ``trajectory``,
        ``manipulator``, ``until_s``, ``progress``.

    Raises AssertionError when a check of the bench fails (the figures are
    written first).
    """
    from firmware.system import SystemTop
    from mlcms.toolchain import run_bench

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = (out_dir / "cpt-levels.json").resolve()     # the simulator runs elsewhere

    def design():
        return SystemTop(clk_hz=CLK_HZ, ground={"selector": True, "selector_times": selector_times,
                                                    "baud": BAUD},
                         platform={"adc_sample_period": ADC_SAMPLE_PERIOD})

    run_bench("system_cpt", design, "sim.system.cpt_bench",
              params={"clk_hz": CLK_HZ, "compression": COMPRESSION, "selector_times": selector_times,
                      "adc_sample_period": ADC_SAMPLE_PERIOD, "baud": BAUD,
                      "result": str(result), **params},
              key=("system_cpt", CLK_HZ, COMPRESSION, ADC_SAMPLE_PERIOD, BAUD, tuple(selector_times)))
    return json.loads(result.read_text())
