"""The whole system in one simulation: both designs, two crystals, the radio
between them (``sim/system/system_bench.py``; ``docs/system.md``)."""

import pytest

from .helpers import run

BIT_RATE = 1_280_000
BIT_US = 1e6 / BIT_RATE
CYCLE_US = 1e6 / 24_756_000


@pytest.mark.long(8)
def test_synchronised_loop_delay_is_two_packets_and_its_jitter_a_few_cycles(tmp_path):
    """Synchronised (one packet per SPI frame), +-50 ppm crystals, a clean
    channel: every frame's currents reach the DAC as the host commutator model
    gives them, every uplink carries the encoder counts of its latch, and the
    loop delay is within 2 % of 2 x 107 bit times with a jitter of a few cycles.
    Then the driver commands packets over the UART (``Driver.send``, as a PC
    without a real-time controller would): each one's currents reach the DACs."""
    r = run(tmp_path, mode="sync", frames=30, ppm=[50.0, -50.0], uart_sends=4)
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
    assert r["uart_sends_applied"] == r["uart_sends"] == 4


#: The CI sample: a few hundred control periods (200 at 10 kHz, 20 ms) at
#: BER 1e-3 both ways with error bursts (a bad state of BER 2e-2 for 100 us on
#: average every 5 ms), 51 ns of radio latency with edges jittered by +-10 ns,
#: crystals 200 ppm apart, and every fault of issue 12.
FAULTS = [
    {"kind": "stuck", "direction": "down", "frame": 40, "frames": 12},     # link lost mid-move
    {"kind": "garbage", "direction": "down", "frame": 70, "frames": 3},
    {"kind": "garbage", "direction": "up", "frame": 90, "frames": 3},
    {"kind": "stuck", "direction": "up", "frame": 110, "frames": 12, "level": 1},   # a stuck radio
    {"kind": "restart", "frame": 150, "at_us": 40},                        # the transmitter, mid-packet
]


@pytest.mark.long(24)
def test_a_noisy_link_with_faults_never_enables_a_motor_it_should_not(tmp_path):
    """Every DAC word is one the host models give for a packet the platform
    took (none from garbage), every packet taken is one the controller sent,
    the motors are off within the watchdog time of each outage, the ground
    side shows each fault (the watchdog bit, the uplink's age) and the link
    comes back by itself; the delays of the frames away from the faults stay
    those of the clean channel."""
    r = run(tmp_path, mode="sync", frames=200, control_hz=10_000.0, ber=1e-3, ppm=[100.0, -100.0],
            burst=[5e-3, 100e-6, 2e-2], delay_ps=51_001, jitter_ps=10_000, faults=FAULTS)
    assert r["undetected"] == 0 and r["garbage_enables"] == 0
    assert sum(r["errors_injected"]) >= 10                  # the channel did corrupt the lines
    stats = r["platform_counters"]
    assert stats["corrected"] + stats["code"] + stats["crc"] + stats["ecc"] > 0
    # watchdog: 8 packet periods, plus the commutator's round and two DAC loops (docs/watchdog.md)
    assert 8 * 123 * BIT_US <= r["watchdog_us_max"] <= 8 * 123 * BIT_US + (1 + 330 + 2 * 158 + 8) * CYCLE_US
    assert len(r["recovered"]) == len(FAULTS)
    loop = r["loop_delay_us"]
    assert loop["n"] >= 0.8 * r["steady_frames"]
    assert abs(loop["mean"] / (2 * 107 * BIT_US) - 1) <= 0.02, loop
    # A bit error the receiver survives (corrected, or in an idle stretch) can
    # move its recovered bit clock, and so a packet's valid cycle or the
    # uplink's start, by up to half a bit: the noisy jitter is within a bit
    # time, and nearly every frame within the clean channel's 4 cycles.
    assert loop["max"] - loop["min"] <= BIT_US, loop
    delays = sorted(r["loop_delay_by_frame_us"].values())
    median = delays[len(delays) // 2]
    near = [d for d in delays if abs(d - median) <= 4 * CYCLE_US]
    assert len(near) >= 0.95 * loop["n"], (median, delays[:3], delays[-3:])


@pytest.mark.long(7)
def test_free_running_every_packet_carries_the_newest_frame_and_the_uplink_keeps_up(tmp_path):
    """Free-running (the thesis' mode): the ground sends back to back with the
    newest SPI frame (found by this bench: it sent the enables only once per
    frame), the platform's uplink follows every downlink packet even from the
    slower crystal (found by this bench: a quarter of them were lost), and the
    delays spread over about one packet, as the thesis measured without
    synchronisation."""
    r = run(tmp_path, mode="free", frames=20, ppm=[50.0, -50.0])
    assert r["undetected"] == 0 and r["garbage_enables"] == 0
    assert r["up_taken"] >= r["down_taken"] - 1
    assert r["loop_delay_us"]["n"] == r["dac_delay_us"]["n"] == r["steady_frames"]
    packet_us = 123 * BIT_US
    for d in (r["loop_delay_us"], r["dac_delay_us"]):
        assert packet_us / 2 < d["max"] - d["min"] <= packet_us + 330 * CYCLE_US + 2 * 158 * CYCLE_US, d
