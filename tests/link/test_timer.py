# amaranth: UnusedElaboratable=no
"""The packet timer (``hdl/link/timer.py``) against its model, in Amaranth's simulator.

A small core: the cycle-level check runs in Amaranth's own simulator (no
compile); the platform design's cocotb bench covers it on the Verilog.
"""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.link.timer import PacketTimer
from host.link import channel
from host.link.timer import packet_timer_strobes


def run(bits, lead, tol):
    dut = PacketTimer(lead=lead, start_tolerance=tol)
    got = []

    async def bench(ctx):
        for k, b in enumerate(bits):
            ctx.set(dut.bit.valid, 1)
            ctx.set(dut.bit.payload, int(b))
            await ctx.tick()
            ctx.set(dut.bit.valid, 0)
            if ctx.get(dut.strobe):     # registered: high in the cycle after the bit's valid
                got.append(k)
            await ctx.tick()
            assert not ctx.get(dut.strobe), "the strobe lasts one cycle"

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    return got


@pytest.mark.parametrize("lead, tol", [(16, 1), (16, 0), (0, 1), (107, 0)])
def test_strobes_fall_where_the_model_says(lead, tol):
    rng = np.random.default_rng(lead + tol)
    s = channel.packet_stream(rng.integers(0, 2**63, 6, dtype=np.uint64), idle_bits=40)
    bits = s.bits.copy()
    bits[[200, 340, 555]] ^= 1             # errors, one of them in a START
    got = run(bits, lead, tol)
    want = packet_timer_strobes(bits, lead, tol)
    assert got == want
    assert len(want) >= 5


def test_strobe_is_lead_bits_before_each_packet_end():
    rng = np.random.default_rng(3)
    s = channel.packet_stream(rng.integers(0, 2**63, 4, dtype=np.uint64), idle_bits=30)
    got = run(s.bits, 16, 1)
    ends = [int(np.nonzero(s.packet == i)[0][-1]) for i in range(4)]
    assert got == [e - 16 for e in ends]


@pytest.mark.parametrize("kwargs, exc, message", [
    ({"lead": 108}, ValueError, "Lead must be an integer in 0..107, not 108"),
    ({"lead": 1.0}, TypeError, "Lead must be an integer in 0..107, not 1.0"),
    ({"start_tolerance": 2}, ValueError, "START tolerance must be an integer in 0..1, not 2"),
])
def test_parameters_are_checked(kwargs, exc, message):
    for make in (PacketTimer, lambda **k: packet_timer_strobes([], **k)):
        with pytest.raises(exc) as e:
            make(**kwargs)
        assert str(e.value) == message
