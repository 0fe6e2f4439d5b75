"""cocotb bench: the primary selector's Verilog against ``host.cpt.selector``.

Outputs are compared with the model on every cycle, and break before make is
checked on the DUT's outputs alone (:func:`sim.cpt.properties.check_break_before_make`),
so a model and core that were wrong together would still be caught.
"""

import random

import cocotb

from host.cpt.selector import PrimarySelector
from sim.cpt.common import P, after_drive, core_params, edge, start
from sim.cpt.properties import check_break_before_make


class Driver:
    def __init__(self, dut):
        self.dut = dut
        self.model = PrimarySelector(**{k: (tuple(tuple(r) for r in v) if k == "layout" else v)
                                        for k, v in core_params().items()})
        self.cycle = 0
        self.trace = []

    def read(self):
        d = self.dut
        return int(d.enable.value), int(d.mode.value), int(d.busy.value)

    async def begin(self):
        d = self.dut
        d.position__valid.value = 0
        d.position__payload.value = 0
        await start(d)
        got = self.read()
        m = self.model
        assert got == (m.enable, m.mode, m.busy), f"after reset: {got}"
        self.trace.append(got[:2])

    async def cycle_with(self, valid, x, y):
        d = self.dut
        bits = self.model.position_bits
        mask = (1 << bits) - 1
        d.position__valid.value = int(valid)
        d.position__payload.value = ((y & mask) << bits) | (x & mask)
        await edge(d)
        en, mode = self.model.step(valid, x, y)
        want = (en, mode, self.model.busy)
        got = self.read()
        assert got == want, (f"cycle {self.cycle}: position ({x}, {y}) valid={valid}: "
                             f"enable/mode/busy {got} != model {want}")
        self.trace.append(got[:2])
        self.cycle += 1
        await after_drive(d)
        return got


def _bounds(layout):
    xs = [v for r in layout for v in r[:2]]
    ys = [v for r in layout for v in r[2:]]
    return min(xs), max(xs), min(ys), max(ys)


@cocotb.test()
async def random_trajectories_match_model_and_break_before_make(dut):
    drv = Driver(dut)
    await drv.begin()
    m = drv.model
    rnd = random.Random(P.get("seed", 1))
    x0, x1, y0, y1 = _bounds(m.layout)
    margin = max(4, m.dead_zone)
    x, y = (x0 + x1) // 2, (y0 + y1) // 2
    vx = vy = 0
    edges_x = sorted({v for r in m.layout for v in r[:2]})
    for _ in range(P.get("cycles", 20000)):
        r = rnd.random()
        if r < 0.002:                      # jump anywhere, also off the layout
            x = rnd.randint(x0 - margin, x1 + margin)
            y = rnd.randint(y0 - margin, y1 + margin)
        elif r < 0.01:                     # new velocity
            vx = rnd.randint(-max(1, m.dead_zone), max(1, m.dead_zone))
            vy = rnd.randint(-2, 2)
        elif r < 0.015:                    # dither around a boundary
            e = rnd.choice(edges_x)
            x = e + rnd.randint(-m.dead_zone - 2, m.dead_zone + 2)
        x = min(max(x + vx, x0 - margin), x1 + margin)
        y = min(max(y + vy, y0 - margin), y1 + margin)
        await drv.cycle_with(rnd.random() < 0.7, x, y)
    handovers = check_break_before_make(drv.trace, m.dead_time, m.mode_lead)
    assert handovers >= 10, f"only {handovers} hand-overs: the trajectory did not exercise the selector"


@cocotb.test()
async def handover_happens_at_the_dead_zone_edges(dut):
    """A slow sweep right then left over the first column boundary: the
    hand-over starts when x reaches boundary + dead_zone / 2 going right and
    boundary - dead_zone / 2 - 1 going left (one LSB below, half-open)."""
    drv = Driver(dut)
    await drv.begin()
    m = drv.model
    a = m.layout[0]
    assert any(r[0] == a[1] and r[2] == a[2] for r in m.layout), "no right-hand neighbour"
    boundary, h = a[1], m.dead_zone // 2
    y = (a[2] + a[3]) // 2
    x = boundary - 4 * h - 10
    for _ in range(m.dead_time + 5):
        await drv.cycle_with(True, x, y)
    assert drv.read()[0] == 1 << m.layout.index(a)
    starts = []
    for step in list(range(x, boundary + 4 * h + 10)) + list(range(boundary + 4 * h + 10, x, -1)):
        before = drv.read()[0]
        await drv.cycle_with(True, step, y)        # the position is registered
        out = await drv.cycle_with(True, step, y)  # the decision on it shows
        if before and not out[0]:
            starts.append(step)
        while drv.read()[2]:                       # let a hand-over finish here
            await drv.cycle_with(True, step, y)
    assert starts == [boundary + h, boundary - h - 1], f"hand-overs at {starts}"
    check_break_before_make(drv.trace, m.dead_time, m.mode_lead)


@cocotb.test()
async def reset_while_on_drops_the_enable_and_holds_the_relay(dut):
    """A reset in ON: the enable drops on the reset edge, the mode relay
    keeps its position for mode_lead cycles (no relay moves with current in
    it), and no enable rises within a dead time; the model follows."""
    drv = Driver(dut)
    await drv.begin()
    m = drv.model
    a = m.layout[0]
    x, y = (a[0] + a[1]) // 2, (a[2] + a[3]) // 2
    for _ in range(m.dead_time + 5):
        await drv.cycle_with(True, x, y)
    coil = 1 << m.layout.index(a)
    assert drv.read()[:2] == (coil, coil)
    d = dut
    d.rst.value = 1
    await edge(d)
    m.reset()
    assert drv.read()[:2] == (0, coil), f"after the reset edge: {drv.read()}"
    await after_drive(d)
    d.rst.value = 0
    drv.trace.append(drv.read()[:2])
    for _ in range(m.dead_time + 5):
        await drv.cycle_with(True, x, y)
    modes = [mode for _, mode in drv.trace[-(m.dead_time + 6):]]
    assert modes[:m.mode_lead] == [coil] * m.mode_lead and modes[m.mode_lead] == 0, modes
    check_break_before_make(drv.trace, m.dead_time, m.mode_lead)
