"""Run the system bench (``sim/system/system_bench.py``) on both designs in one top."""

import json

from mlcms.toolchain import run_bench

CLK_HZ = 24_756_000


def run(tmp_path, bit_rate=1_280_000, **params):
    """One system run; returns its figures (the bench's ``result`` JSON)."""
    from firmware.system import SystemTop

    result = tmp_path / f"system-{bit_rate}-{params.get('mode', 'sync')}.json"
    run_bench("system", lambda: SystemTop(clk_hz=CLK_HZ, bit_rate=bit_rate, ground={"selector": True}),
              "sim.system.system_bench", params={**params, "bit_rate": bit_rate, "result": str(result)},
              key=("system", CLK_HZ, bit_rate))
    return json.loads(result.read_text())
