"""Driver and monitor helpers shared by the link benches.

Cycle numbering: cycle 0 is the first clock cycle out of reset; a register
written at the end of cycle ``c`` shows its new value during cycle ``c + 1``.
"""

import os

from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge, Timer
from cocotb.utils import get_sim_time

PERIOD_NS = 10


def env_int(name, default):
    return int(os.environ.get(name, default))


class Bench:
    """Clock, reset and cycle arithmetic for one DUT."""

    def __init__(self, dut, clk="clk", rst="rst"):
        self.dut = dut
        self.clk = getattr(dut, clk)
        self.rst = getattr(dut, rst)
        self.t0 = None

    async def start(self):
        Clock(self.clk, PERIOD_NS, unit="ns").start()
        self.rst.value = 1
        for _ in range(3):
            await RisingEdge(self.clk)
        await Timer(1, unit="ns")
        self.rst.value = 0
        self.t0 = get_sim_time("ns") - 1  # the edge that begins cycle 0

    def now_cycle(self):
        """Cycle in progress (the cycle that began at the last rising edge)."""
        return int((get_sim_time("ns") - self.t0) // PERIOD_NS)

    async def at_cycle(self, c, offset_ns=2):
        """Wait until ``offset_ns`` into cycle ``c``."""
        t = self.t0 + c * PERIOD_NS + offset_ns - get_sim_time("ns")
        if t > 0:
            await Timer(t, unit="ns")


async def record_edges(bench, signal, out):
    """Append ``(cycle, new value)`` for every change of ``signal``."""
    while True:
        await signal.value_change
        await ReadOnly()
        out.append((bench.now_cycle(), int(signal.value)))


async def record_rising(bench, signal, out):
    """Append the cycle of each rising edge of ``signal`` that is still high
    once the time step settles (event-driven simulators show combinational
    glitches as edges)."""
    while True:
        await RisingEdge(signal)
        await ReadOnly()
        if int(signal.value):
            out.append(bench.now_cycle())


def line_edges(line, upto=None):
    """``(cycle, value)`` of each change of a per-cycle line array (from 0)."""
    import numpy as np

    line = np.asarray(line[:upto])
    prev = np.concatenate([[0], line[:-1]])
    idx = np.nonzero(line != prev)[0]
    return [(int(c), int(line[c])) for c in idx]
