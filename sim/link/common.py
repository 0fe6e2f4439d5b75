"""Monitor helpers shared by the link benches (clock and reset: :mod:`sim.harness`).

Cycle numbering: cycle 0 is the first clock cycle out of reset; a register
written at the end of cycle ``c`` shows its new value during cycle ``c + 1``.
"""

from cocotb.triggers import ReadOnly, RisingEdge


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
