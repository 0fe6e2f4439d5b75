"""The CPT benches' cycle discipline, on the shared harness (:mod:`sim.harness`).

Inputs are driven 2 ns after a rising edge (:data:`sim.harness.DRIVE_NS`),
outputs are read once the next edge has settled, and the host model is
stepped once per edge with the inputs that edge sampled, so the comparison is
cycle for cycle. Parameters (:func:`sim.harness.params`): ``core`` (the
core's keyword parameters), ``seed``, ``cycles``, ``valid_rate``.
"""

from cocotb.triggers import Timer

from sim.harness import DRIVE_NS, Bench, params

__all__ = ["P", "core_params", "start", "edge", "after_drive"]

P = params()


def core_params():
    """The core's keyword parameters, as the pytest side built it."""
    return dict(P["core"])


async def start(dut):
    """Start the bench; return with inputs sampled by the next edge (the
    first edge after reset, which the model's first ``step`` stands for)."""
    bench = Bench(dut)
    await bench.start()
    dut._bench = bench
    return bench


async def edge(dut):
    """Wait for the next rising edge and until its outputs have settled."""
    await dut._bench.edge()


async def after_drive(dut):
    """From the settled edge to the point where inputs are driven."""
    await Timer(DRIVE_NS, unit="ns")
