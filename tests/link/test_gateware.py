# amaranth: UnusedElaboratable=no
"""The link gateware against the host models, through the generated Verilog."""

import pytest

from hdl.link.params import THESIS_BIT_RATES, THESIS_CLK_HZ
from hdl.link.receiver import Receiver
from hdl.link.transmitter import Transmitter
from mlcms.toolchain import ice40_fmax

from host.link.channel import long_run_payloads

from .helpers import run_rx, run_tx

EXACT_CLK_HZ = 16 * 1_280_000  # an exact 16x sample tick at 1.28 Mbit/s


# the slowest and the fastest thesis rate: each is a design of its own to
# compile; the default 1.28 Mbit/s is held to the model in triggered mode
# below and in the loopback (test_loopback.py), and the rates between
# exercise the same fractional strobe
@pytest.mark.parametrize("bit_rate", [THESIS_BIT_RATES[0], THESIS_BIT_RATES[-1]])
def test_transmitter_free_running_matches_model_at_thesis_rates(sim_name, bit_rate):
    run_tx("test_free_running_line_matches_model", clk_hz=THESIS_CLK_HZ, bit_rate=bit_rate,
           mode="free", packets=8)


def test_transmitter_triggered_matches_model_with_overruns(sim_name):
    run_tx("test_triggered_line_matches_model", clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000,
           mode="triggered", packets=10)


RX_CASES = [
    "test_clean_packets_are_received_bit_for_bit",
    "test_single_bit_error_at_every_position",
    "test_double_errors_are_never_presented_wrong",
    "test_impairments_recover_within_one_packet",
]


@pytest.mark.parametrize("case", RX_CASES)
@pytest.mark.long(10)
def test_receiver_matches_model_exact_tick(sim_name, case):
    run_rx(case, clk_hz=EXACT_CLK_HZ, bit_rate=1_280_000)


@pytest.mark.parametrize("worst_case", [1, -1])
@pytest.mark.parametrize("offset,jitter", [(0.02, 1), (-0.02, 1), (0.01, 2), (-0.01, 2)])
def test_receiver_zero_bit_errors_with_offset_and_jitter(sim_name, offset, jitter, worst_case):
    """Worst-case jitter: every bit boundary moved by the full jitter, so that
    every other run is 2 jitter samples shorter, on packets with 11-bit runs."""
    payloads, run = long_run_payloads()
    assert run == 11, f"the longest run the format allows is 11 bits, search found {run}"
    run_rx("test_offset_and_jitter_give_zero_bit_errors", clk_hz=EXACT_CLK_HZ, bit_rate=1_280_000,
           offset=offset, jitter=jitter, packets=24, worst_case=worst_case,
           long_runs=[f"{p:x}" for p in payloads])


# The shipped receiver (thesis clock, fractional 16x tick, START tolerance 1):
# these run on the loopback's build at 1.28 Mbit/s (tests/link/helpers.py).
@pytest.mark.long(11)
def test_receiver_fractional_tick_thesis_clock(sim_name):
    run_rx("test_clean_packets_are_received_bit_for_bit", clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000,
           start_tolerance=1)


@pytest.mark.long(12)
def test_receiver_with_start_tolerance_matches_model(sim_name):
    run_rx("test_single_bit_error_at_every_position", clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000,
           start_tolerance=1)


@pytest.mark.parametrize("kwargs,exc,message", [
    ({"clk_hz": 0, "bit_rate": 1}, ValueError, "Clock frequency must be a positive integer, not 0"),
    ({"clk_hz": True, "bit_rate": 1}, TypeError, "Clock frequency must be a positive integer, not True"),
    ({"clk_hz": 10.0, "bit_rate": 1}, TypeError, "Clock frequency must be a positive integer, not 10.0"),
    ({"clk_hz": 100, "bit_rate": -5}, ValueError, "Bit rate must be a positive integer, not -5"),
    ({"clk_hz": 100, "bit_rate": "5"}, TypeError, "Bit rate must be a positive integer, not '5'"),
    ({"clk_hz": 100, "bit_rate": 200}, ValueError,
     "Bit rate 200 bit/s is higher than the clock frequency 100 Hz"),
    ({"clk_hz": 100, "bit_rate": 10, "mode": "burst"}, ValueError,
     "Mode must be one of 'free', 'triggered', not 'burst'"),
])
def test_transmitter_parameters_are_checked(kwargs, exc, message):
    with pytest.raises(exc) as e:
        Transmitter(**kwargs)
    assert str(e.value) == message


@pytest.mark.parametrize("kwargs,exc,message", [
    ({"clk_hz": 20_000_000, "bit_rate": 1_280_000}, ValueError,
     "Bit rate 1280000 bit/s needs a 16x sample tick of 20480000 Hz, above the clock frequency 20000000 Hz"),
    ({"clk_hz": THESIS_CLK_HZ, "bit_rate": 1_280_000, "start_tolerance": 2}, ValueError,
     "START tolerance must be an integer in 0..1, not 2"),
    ({"clk_hz": THESIS_CLK_HZ, "bit_rate": 1_280_000, "start_tolerance": 1.0}, TypeError,
     "START tolerance must be an integer in 0..1, not 1.0"),
    ({"clk_hz": THESIS_CLK_HZ, "bit_rate": 1_280_000, "start_tolerance": True}, TypeError,
     "START tolerance must be an integer in 0..1, not True"),
    ({"clk_hz": THESIS_CLK_HZ, "bit_rate": 1_280_000, "counter_width": 0}, ValueError,
     "Counter width must be an integer in 1..64, not 0"),
    ({"clk_hz": THESIS_CLK_HZ, "bit_rate": 1_280_000, "counter_width": 16.0}, TypeError,
     "Counter width must be an integer in 1..64, not 16.0"),
])
def test_receiver_parameters_are_checked(kwargs, exc, message):
    with pytest.raises(exc) as e:
        Receiver(**kwargs)
    assert str(e.value) == message


@pytest.mark.parametrize("make", [
    lambda: Transmitter(clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000, mode="free"),
    lambda: Transmitter(clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000, mode="triggered"),
    lambda: Receiver(clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000),
], ids=["tx_free", "tx_triggered", "rx"])
@pytest.mark.long(6)
def test_link_cores_meet_the_thesis_clock_on_an_ice40_up5k(make):
    """Placed and routed by nextpnr-ice40 (fixed seed), each core alone."""
    assert ice40_fmax(make(), THESIS_CLK_HZ) >= THESIS_CLK_HZ
