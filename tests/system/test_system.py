"""The whole system in one simulation: both designs, two crystals, the radio
between them (``sim/system/system_bench.py``; ``docs/system.md``)."""

import pytest

from .helpers import run

BIT_RATE = 1_280_000
BIT_US = 1e6 / BIT_RATE
CYCLE_US = 1e6 / 24_756_000


@pytest.mark.xdist_group("system")
def test_synchronised_loop_delay_is_two_packets_and_its_jitter_a_few_cycles(tmp_path):
    """Synchronised (one packet per SPI frame), +-50 ppm crystals, a clean
    channel: every frame's currents reach the DAC as the host commutator model
    gives them, every uplink carries the encoder counts of its latch, and the
    loop delay is within 2 % of 2 x 107 bit times with a jitter of a few cycles."""
    r = run(tmp_path, mode="sync", frames=30, ppm=[50.0, -50.0])
    loop = r["loop_delay_us"]
    # the last two frames' answers come after the last frame that could read them
    assert r["answered"] == loop["n"] >= 27
    assert abs(loop["mean"] / (2 * 107 * BIT_US) - 1) <= 0.02, loop
    assert loop["max"] - loop["min"] <= 4 * CYCLE_US, loop
    assert r["dac_delay_us"]["n"] == 30
    assert r["undetected"] == 0 and r["garbage_enables"] == 0
