"""The whole system in one simulation: both designs, two crystals, the radio
between them (``sim/system/system_bench.py``; ``docs/system.md``)."""

from .helpers import run

BIT_RATE = 1_280_000
BIT_US = 1e6 / BIT_RATE
CYCLE_US = 1e6 / 24_756_000


def test_synchronised_loop_delay_is_two_packets_and_its_jitter_a_few_cycles(tmp_path):
    """Synchronised (one packet per SPI frame), +-50 ppm crystals, a clean
    channel: every frame's currents reach the DAC as the host commutator model
    gives them, every uplink carries the encoder counts of its latch, and the
    loop delay is within 2 % of 2 x 107 bit times with a jitter of a few cycles."""
    r = run(tmp_path, mode="sync", frames=30, ppm=[50.0, -50.0])
    loop = r["loop_delay_us"]
    # every frame after the start-up answered (docs/system.md: the first
    # uplink after the motors were off may wait for the line)
    assert loop["n"] == r["steady_frames"] == 30 - r["settle_frames"]
    # and read at the ground port, as the pins show it, wherever a later frame came in time
    assert r["loop_delay_read_us"]["n"] >= loop["n"] - 2
    assert abs(loop["mean"] / (2 * 107 * BIT_US) - 1) <= 0.02, loop
    assert loop["max"] - loop["min"] <= 4 * CYCLE_US, loop
    assert r["dac_delay_us"]["n"] == loop["n"]
    assert r["undetected"] == 0 and r["garbage_enables"] == 0
