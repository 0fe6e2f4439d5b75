"""The rotary arm's position loop closed through the simulated gateware
(``sim/system/control_bench.py``) against the host model of the same loop
(``host/control/spiloop.py``): issue 8's last item (``docs/control.md``,
"The loop on the simulated gateware")."""

import json

import pytest

from mlcms.toolchain import run_bench

BIT_RATE = 1_280_000
#: 20 ms of loop time: the move (18 ms from the first frame) and 2 ms of settling.
FRAMES = 160


def run(tmp_path, **params):
    """One control-loop run on the system bench's build; returns its figures."""
    from firmware.system import NAME, simulation_key, simulation_top

    result = (tmp_path / "control.json").resolve()
    run_bench(NAME, lambda: simulation_top(BIT_RATE), "sim.system.control_bench",
              params={**params, "bit_rate": BIT_RATE, "result": str(result)},
              key=simulation_key(BIT_RATE))
    return json.loads(result.read_text())


@pytest.mark.long(12)
def test_host_model_and_gateware_agree_on_delays_and_error_trace(tmp_path):
    """Sync mode, one SPI frame per 8 kHz sample, +-10 ppm crystals, a clean
    channel. Per sample after the first dwell: the delay from the sample to the
    DAC update with its current is the host model's to the cycle (1 allowed);
    the delay from the uplink latch to the read within 5 cycles (the host's
    link latency is a fixed 106.5 bit times + 8 cycles, where each receiver
    decides on its own 16x sample grid); the error trace within 2 encoder
    counts of the host's (RMS 0.5 counts) while the error itself peaks at tens
    of counts. A host model with a lead of 16 bits (the platform has 15)
    misses the read delay by 15-18 cycles, one that sends each output in the
    frame that read its position misses the applied delay by a frame and the
    trace by 8 counts (RMS 4): the test holds both to fail."""
    r = run(tmp_path, frames=FRAMES, ppm=[10.0, -10.0])
    compared = FRAMES - r["delays_from_frame"]
    down, up = r["delay_sample_to_applied_diff_cycles"], r["delay_latched_to_read_diff_cycles"]
    # most samples' currents are identified in the DAC words (a repeated word is not)
    assert down["n"] >= 0.8 * compared, down
    assert worst(down) <= 1, down
    assert up["n"] >= compared - 1, up
    assert worst(up) <= 5, up
    assert r["peak_error_counts"] >= 20, r["peak_error_counts"]
    assert agrees(r["error_diff_counts"]), r["error_diff_counts"]
    assert r["encoder_skips"] == 0 and r["watchdog_frames"] <= 8
    # the tolerances tell a wrong host model from the gateware
    lead, early = r["mutants"]["lead_16"], r["mutants"]["output_in_reading_frame"]
    assert worst(lead["delay_latched_to_read_diff_cycles"]) > 5, lead
    assert worst(early["delay_sample_to_applied_diff_cycles"]) > 1, early
    assert not agrees(early["error_diff_counts"]), early


def worst(diff):
    return max(abs(diff["min"]), abs(diff["max"]))


def agrees(error_diff):
    """The error trace's tolerance: 2 counts at any sample, 0.5 counts RMS."""
    return error_diff["max"] <= 2 and error_diff["rms"] <= 0.5
