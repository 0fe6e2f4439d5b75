"""Helpers shared by the ground benches: off-grid UART timing and a per-cycle monitor.

cocotbext-uart changes its line at whole nanoseconds counted from the call
that queued the bytes. The harness' clock edges fall on even picoseconds,
so queuing at an odd picosecond keeps every line change off every clock
edge: the value each edge samples is never a race.
"""

from cocotb.triggers import ReadOnly, RisingEdge, Timer
from cocotb.utils import get_sim_time


async def off_grid():
    """Wait 1 ps if now is an even picosecond (see the module docstring)."""
    if get_sim_time("ps") % 2 == 0:
        await Timer(1, unit="ps")


async def sample_each_cycle(dut, pin, outputs, out, stop):
    """For each rising edge: ``(pin at the edge, {name: output after the edge})``
    appended to ``out`` until ``stop()``; the outputs are those of the cycle the
    edge begins."""
    while not stop():
        await RisingEdge(dut.clk)
        value = int(getattr(dut, pin).value)
        await ReadOnly()
        out.append((value, {name: int(getattr(dut, name).value) for name in outputs}))
