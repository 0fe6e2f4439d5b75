"""Clock recovery and timing models against the spec's arithmetic."""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.link.dcr import ClockRecovery
from hdl.link.strobe import FractionalStrobe
from host.link import channel, dcr
from host.link.channel import long_run_payloads
from host.link.timing import nth_strobe, strobe_cycles


@pytest.mark.parametrize("n", [1, 8, 9, 10, 24, 25, 26, 40, 41, 57, 160, 176])
def test_a_run_of_n_samples_gives_the_spec_bit_count(n):
    s = np.concatenate([np.zeros(20, np.uint8), np.ones(n, np.uint8), np.zeros(20, np.uint8)])
    bits, at = dcr.recover(s)
    ones = at[bits == 1]
    assert ones.size == (0 if n < 9 else 1 + (n - 9) // 16)
    assert ones.tolist() == [20 + 8 + 16 * m for m in range(ones.size)]


def test_gateware_dcr_matches_model_on_random_samples():
    rng = np.random.default_rng(1)
    runs = rng.integers(1, 60, size=300)
    samples = np.repeat(rng.integers(0, 2, size=runs.size), runs).astype(np.uint8)
    want_bits, want_at = dcr.recover(samples)
    dut = ClockRecovery()
    sim = Simulator(dut)
    sim.add_clock(1e-6)
    got = []

    async def bench(ctx):
        for i, v in enumerate(samples):
            ctx.set(dut.tick, 1)
            ctx.set(dut.line, int(v))
            await ctx.tick()
            if ctx.get(dut.bit_valid):
                got.append((i, ctx.get(dut.bit)))
    sim.add_testbench(bench)
    sim.run()
    assert got == list(zip(want_at.tolist(), want_bits.tolist()))


@pytest.mark.parametrize("clk,rate", [(24_756_000, 16 * 1_280_000), (24_756_000, 1_536_000), (100, 100), (97, 13)])
def test_gateware_strobe_matches_model(clk, rate):
    n = 3000
    want = strobe_cycles(clk, rate, n).tolist()
    assert nth_strobe(clk, rate, np.arange(len(want))).tolist() == want
    dut = FractionalStrobe(clk, rate)
    sim = Simulator(dut)
    sim.add_clock(1e-6)
    got = []

    async def bench(ctx):
        for c in range(n):
            if ctx.get(dut.strobe):
                got.append(c)
            await ctx.tick()
    sim.add_testbench(bench)
    sim.run()
    assert got == want


def _bit_errors(offset, jitter, worst_case):
    p, _ = long_run_payloads()
    s = channel.packet_stream(np.array(p + [1, 2, 3], np.uint64))
    n = int(40 + (s.bits.size + 2) * 16 / (1 + offset)) + 64
    line = channel.line_from_bits(s.bits, 16, n, offset=offset, jitter=jitter, t0=40.0,
                                  worst_case=worst_case)
    bits, _ = dcr.recover(line)
    win = np.lib.stride_tricks.sliding_window_view(bits, 16)
    first = np.nonzero((win == s.bits[:16]).all(axis=1))[0][0]
    return int(np.count_nonzero(bits[first:first + s.bits.size] != s.bits))


@pytest.mark.parametrize("offset,jitter", [(0.02, 1), (-0.02, 1), (0.01, 2), (-0.01, 2)])
def test_spec_margins_hold_with_worst_case_jitter(offset, jitter):
    assert _bit_errors(offset, jitter, 1) == 0
    assert _bit_errors(offset, jitter, -1) == 0


@pytest.mark.parametrize("offset,jitter", [(0.05, 0), (-0.05, 0), (0.03, 1), (-0.035, 1), (0.025, 2)])
def test_beyond_the_margins_the_11_bit_runs_break(offset, jitter):
    """The bench would see it: past the spec's bounds for L = 11, bits are lost
    or gained (the sign of ``offset`` here is the transmitter being fast)."""
    assert _bit_errors(offset, jitter, 1) + _bit_errors(offset, jitter, -1) > 0


def test_a_search_finds_packets_with_11_bit_runs():
    _, run = long_run_payloads()
    assert run == 11
