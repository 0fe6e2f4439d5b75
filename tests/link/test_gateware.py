# amaranth: UnusedElaboratable=no
"""The link gateware against the host models, through the generated Verilog."""

import pytest

from hdl.link.params import THESIS_BIT_RATES, THESIS_CLK_HZ
from hdl.link.receiver import Receiver
from hdl.link.transmitter import Transmitter
from mlcms import ROOT
from mlcms.hdltools import emit, verilator_lint
from sim import runner

from host.link.channel import long_run_payloads

from .helpers import build_rx, build_tx

EXACT_CLK_HZ = 16 * 1_280_000  # an exact 16x sample tick at 1.28 Mbit/s


@pytest.mark.parametrize("bit_rate", THESIS_BIT_RATES)
def test_transmitter_free_running_matches_model_at_thesis_rates(sim_name, bit_rate):
    d = build_tx(THESIS_CLK_HZ, bit_rate, "free")
    runner.run(d, "link_tx", "sim.link.tx_bench", testcase="test_free_running_line_matches_model",
               env={"CLK_HZ": THESIS_CLK_HZ, "BIT_RATE": bit_rate, "PACKETS": 8})


def test_transmitter_triggered_matches_model_with_overruns(sim_name):
    d = build_tx(THESIS_CLK_HZ, 1_280_000, "triggered")
    runner.run(d, "link_tx", "sim.link.tx_bench", testcase="test_triggered_line_matches_model",
               env={"CLK_HZ": THESIS_CLK_HZ, "BIT_RATE": 1_280_000, "PACKETS": 10})


RX_CASES = [
    "test_clean_packets_are_received_bit_for_bit",
    "test_single_bit_error_at_every_position",
    "test_double_errors_are_never_presented_wrong",
    "test_impairments_recover_within_one_packet",
]


@pytest.mark.parametrize("case", RX_CASES)
def test_receiver_matches_model_exact_tick(sim_name, case):
    d = build_rx(EXACT_CLK_HZ, 1_280_000)
    runner.run(d, "link_rx", "sim.link.rx_bench", testcase=case,
               env={"CLK_HZ": EXACT_CLK_HZ, "BIT_RATE": 1_280_000})


@pytest.mark.parametrize("worst_case", [1, -1])
@pytest.mark.parametrize("offset,jitter", [(0.02, 1), (-0.02, 1), (0.01, 2), (-0.01, 2)])
def test_receiver_zero_bit_errors_with_offset_and_jitter(sim_name, offset, jitter, worst_case):
    """Worst-case jitter: every bit boundary moved by the full jitter, so that
    every other run is 2 jitter samples shorter, on packets with 11-bit runs."""
    payloads, run = long_run_payloads()
    assert run == 11, f"the longest run the format allows is 11 bits, search found {run}"
    d = build_rx(EXACT_CLK_HZ, 1_280_000)
    runner.run(d, "link_rx", "sim.link.rx_bench", testcase="test_offset_and_jitter_give_zero_bit_errors",
               env={"CLK_HZ": EXACT_CLK_HZ, "BIT_RATE": 1_280_000, "OFFSET": offset, "JITTER": jitter,
                    "PACKETS": 24, "WORST_CASE": worst_case,
                    "LONG_RUNS": ",".join(f"{p:x}" for p in payloads)})


def test_receiver_fractional_tick_thesis_clock(sim_name):
    d = build_rx(THESIS_CLK_HZ, 1_280_000)
    runner.run(d, "link_rx", "sim.link.rx_bench", testcase="test_clean_packets_are_received_bit_for_bit",
               env={"CLK_HZ": THESIS_CLK_HZ, "BIT_RATE": 1_280_000})


def test_receiver_with_start_tolerance_matches_model(sim_name):
    d = build_rx(EXACT_CLK_HZ, 1_280_000, start_tolerance=1)
    runner.run(d, "link_rx", "sim.link.rx_bench", testcase="test_single_bit_error_at_every_position",
               env={"CLK_HZ": EXACT_CLK_HZ, "BIT_RATE": 1_280_000, "START_TOLERANCE": 1})


def test_verilog_is_deterministic_and_lint_clean():
    for make, top in ((lambda: Transmitter(clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000), "link_tx"),
                      (lambda: Receiver(clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000), "link_rx")):
        a, b = emit(make(), top), emit(make(), top)
        assert a == b
        assert str(ROOT) not in a and "src =" not in a
        ok, out = verilator_lint(a, top)
        assert ok, out[-3000:]


@pytest.mark.parametrize("kwargs,exc,message", [
    ({"clk_hz": 0, "bit_rate": 1}, TypeError, "Clock frequency must be a positive integer, not 0"),
    ({"clk_hz": 10.0, "bit_rate": 1}, TypeError, "Clock frequency must be a positive integer, not 10.0"),
    ({"clk_hz": 100, "bit_rate": -5}, TypeError, "Bit rate must be a positive integer, not -5"),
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
     "START tolerance must be 0 or 1, not 2"),
    ({"clk_hz": THESIS_CLK_HZ, "bit_rate": 1_280_000, "counter_width": 0}, ValueError,
     "Counter width must be an integer in 1..64, not 0"),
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
def test_link_cores_meet_the_thesis_clock_on_an_ice40_up5k(make):
    """Placed and routed by nextpnr-ice40 (fixed seed), each core alone."""
    from mlcms.hdltools import ice40_fmax

    assert ice40_fmax(make(), THESIS_CLK_HZ) >= THESIS_CLK_HZ
