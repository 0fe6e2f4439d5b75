"""The one cocotb bench harness: clock, reset, cycle arithmetic and parameters.

Every bench (``sim/<subsystem>/<core>_bench.py``) starts its DUT with
:class:`Bench` and reads its parameters with :func:`params`; the pytest side
runs it with :func:`mlcms.toolchain.run_bench`.

Cycle discipline, the same everywhere:

- reset is held for ``reset_cycles`` rising edges and released 1 ps after
  the last of them; that edge begins cycle 0, so the first rising edge that
  samples the reset released ends cycle 0;
- inputs are driven ``DRIVE_NS`` (2 ns) into a cycle and sampled by the
  edge that ends it;
- times are kept in picoseconds, so a clock need not be a whole number of
  nanoseconds (the thesis' 24.756 MHz is 40 394 ps);
- registered outputs are read after :func:`settle` (``ReadOnly``), so an
  event-driven simulator's combinational glitches are never seen as edges.
"""

import json
import os

from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge, Timer
from cocotb.utils import get_sim_time

__all__ = ["PARAMS_ENV", "DRIVE_NS", "params", "Bench", "settle"]

#: Set by :func:`mlcms.toolchain.simulate`: the bench's parameters as one JSON object.
PARAMS_ENV = "MLCMS_BENCH_PARAMS"
#: Inputs are driven this far into a cycle.
DRIVE_NS = 2


def params():
    """The bench's parameters (a dict), passed by the pytest side as one JSON value."""
    return json.loads(os.environ.get(PARAMS_ENV) or "{}")


async def settle():
    """Wait until every register of this time step has settled."""
    await ReadOnly()


class Bench:
    """Clock, reset and cycle arithmetic for one clock domain of a DUT.

    Parameters
    ----------
    dut : cocotb handle
    period_ns : int, ns
        Clock period (or ``period_ps`` in picoseconds).
    clk, rst : str
        Names of the clock and (synchronous, active-high) reset ports.

    Attributes
    ----------
    t0 : int, ps
        Time of the rising edge that begins cycle 0.
    """

    def __init__(self, dut, period_ns=10, clk="clk", rst="rst", period_ps=None):
        self.dut = dut
        self.period_ps = int(period_ps if period_ps is not None else round(period_ns * 1000))
        self.clk = getattr(dut, clk)
        self.rst = getattr(dut, rst)
        self.t0 = None

    async def start(self, reset_cycles=3):
        """Start the clock, hold reset for ``reset_cycles`` edges, release it.

        Returns 1 ps into cycle 0 (before the :data:`DRIVE_NS` point).
        """
        Clock(self.clk, self.period_ps, unit="ps").start()
        return await self.reset(reset_cycles)

    async def reset(self, reset_cycles=3):
        """Hold reset for ``reset_cycles`` rising edges and release it 1 ps
        after the last; that edge begins cycle 0 again."""
        self.rst.value = 1
        for _ in range(reset_cycles):
            await RisingEdge(self.clk)
        await Timer(1, unit="ps")
        self.rst.value = 0
        self.t0 = get_sim_time("ps") - 1  # the edge that begins cycle 0
        return self.t0

    def now_cycle(self):
        """Cycle in progress (the cycle that began at the last rising edge)."""
        return int((get_sim_time("ps") - self.t0) // self.period_ps)

    async def at_cycle(self, c, offset_ns=DRIVE_NS):
        """Wait until ``offset_ns`` into cycle ``c`` (no wait if that is past)."""
        t = self.t0 + c * self.period_ps + round(offset_ns * 1000) - get_sim_time("ps")
        if t > 0:
            await Timer(t, unit="ps")

    async def next_cycle(self, offset_ns=DRIVE_NS):
        """Wait until ``offset_ns`` into the next cycle."""
        await self.at_cycle(self.now_cycle() + 1, offset_ns)

    async def edge(self):
        """Wait for the next rising edge and until its outputs have settled."""
        await RisingEdge(self.clk)
        await ReadOnly()
