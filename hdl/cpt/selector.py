"""Primary-coil selector on the ground (thesis ch. 3.3.1, 7.5.3).

From the platform position it picks the one primary that feeds the secondary
and hands over to the next with a dead zone in position and a dead time
between one enable falling and the next rising. The position word, the layout,
the hand-over sequence and the reset behaviour are specified in
``host/cpt/selector.py``, whose model this core matches cycle for cycle
(``sim/cpt/selector_bench.py``).

Break before make holds by construction: the enables decode a single index
register gated by one state (``ON``), and ``ON`` is only entered from
``MAKE``, which is only entered after a full ``BREAK`` + ``GAP`` (or from
``IDLE``, itself only reached through ``GAP``). Reset enters ``BREAK``.
These properties, and the mode relays' lead and lag, are proven for all time
at the shipped configuration in ``sim/cpt/formal.py``.
"""

from amaranth.hdl import Module, Signal, signed
from amaranth.lib import data, enum, stream, wiring
from amaranth.lib.wiring import In, Out

from contract.cpt import check_selector_parameters

__all__ = ["PrimarySelector", "position_layout", "State"]


def position_layout(position_bits):
    """Payload of the position stream: ``x`` and ``y``, signed, in position LSB."""
    return data.StructLayout({"x": signed(position_bits), "y": signed(position_bits)})




class State(enum.Enum, shape=3):
    IDLE = 0
    MAKE = 1
    ON = 2
    BREAK = 3
    GAP = 4


class PrimarySelector(wiring.Component):
    """One enable and one mode per primary, break before make.

    Parameters
    ----------
    layout : sequence of (x_lo, x_hi, y_lo, y_hi), position LSB
        Half-open rectangle of platform positions served by each primary.
    dead_zone : int, position LSB
        Hysteresis band width around each rectangle's edge (even).
    dead_time : int, cycles
        Minimum time from one enable falling to the next rising
        (at least ``2 * mode_lead + 1``).
    mode_lead : int, cycles
        Time by which a coil's mode leads its enable and lags it.
    position_bits : int
        Width of each position coordinate.

    Attributes
    ----------
    position : In(stream.Signature(position_layout(position_bits)))
        Platform position words from the controller; ``ready`` is always high
        (a word is taken on every ``valid``).
    enable : Out(len(layout))
        Square-wave source enable per primary (one-hot or zero).
    mode : Out(len(layout))
        Per coil: 1 = power transfer (connected to the square-wave source),
        0 = actuator (connected to its current amplifier).
    busy : Out(1)
        A hand-over (``BREAK``, ``GAP`` or ``MAKE``) is in progress.
    state, timer, coil, relays : Signal
        Internal state (not ports), read by the proofs' invariants
        (``sim/cpt/formal.py``): the hand-over step, its countdown
        (cycles), the coil index, and the mode register behind ``mode``
        (not reset, see ``Reset`` in ``host/cpt/selector.py``).

    Raises
    ------
    TypeError, ValueError
        On a bad parameter (messages as in ``host.cpt.selector``).
    """

    def __init__(self, layout, dead_zone, dead_time, mode_lead=1, position_bits=20):
        rects = check_selector_parameters(layout, dead_zone, dead_time, mode_lead, position_bits)
        self.layout = rects
        self.dead_zone = dead_zone
        self.dead_time = dead_time
        self.mode_lead = mode_lead
        self.position_bits = position_bits
        n = len(rects)
        # Reset starts a hand-over at its BREAK: enables off at once, the
        # modes kept for mode_lead cycles (see elaborate).
        self.state = Signal(State, init=State.BREAK)
        self.timer = Signal(range(dead_time), init=mode_lead - 1)
        self.coil = Signal(range(n))
        self.relays = Signal(n, reset_less=True)
        super().__init__({
            "position": In(stream.Signature(position_layout(position_bits), always_ready=True)),
            "enable": Out(n),
            "mode": Out(n),
            "busy": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        n = len(self.layout)
        h = self.dead_zone // 2
        gap = self.dead_time - 2 * self.mode_lead

        x = Signal(signed(self.position_bits))
        y = Signal(signed(self.position_bits))
        with m.If(self.position.valid):
            m.d.sync += [x.eq(self.position.payload.x), y.eq(self.position.payload.y)]

        inside = Signal(n)
        grown = Signal(n)
        for i, (x0, x1, y0, y1) in enumerate(self.layout):
            m.d.comb += [
                inside[i].eq((x >= x0) & (x < x1) & (y >= y0) & (y < y1)),
                grown[i].eq((x >= x0 - h) & (x < x1 + h) & (y >= y0 - h) & (y < y1 + h)),
            ]

        # Lowest-index rectangle holding the position (rectangles do not
        # overlap, so at most one bit of ``inside`` is set anyway).
        hit = Signal()
        pick = Signal(range(n))
        for i in reversed(range(n)):
            with m.If(inside[i]):
                m.d.comb += [hit.eq(1), pick.eq(i)]

        coil = self.coil
        coil_grown = Signal()
        m.d.comb += coil_grown.eq(grown.bit_select(coil, 1))
        onehot = Signal(n)
        for i in range(n):
            m.d.comb += onehot[i].eq(coil == i)

        state, timer = self.state, self.timer
        # The relays are not reset: a reset in ON drops the enable on its
        # edge and leaves the mode for BREAK to release mode_lead cycles
        # later, so that no relay moves with current in it, reset or not.
        mode = self.relays
        m.d.comb += self.mode.eq(mode)

        def make(m):
            with m.If(hit):
                m.d.sync += [state.eq(State.MAKE), timer.eq(self.mode_lead - 1), coil.eq(pick)]
                for i in range(n):
                    m.d.sync += mode[i].eq(pick == i)
            with m.Else():
                m.d.sync += state.eq(State.IDLE)

        with m.Switch(state):
            with m.Case(State.ON):
                with m.If(~coil_grown):
                    m.d.sync += [state.eq(State.BREAK), timer.eq(self.mode_lead - 1),
                                 self.enable.eq(0)]
            with m.Case(State.BREAK):
                with m.If(timer == 0):
                    m.d.sync += [state.eq(State.GAP), timer.eq(gap - 1), mode.eq(0)]
                with m.Else():
                    m.d.sync += timer.eq(timer - 1)
            with m.Case(State.GAP):
                with m.If(timer == 0):
                    make(m)
                with m.Else():
                    m.d.sync += timer.eq(timer - 1)
            with m.Case(State.IDLE):
                make(m)
            with m.Case(State.MAKE):
                with m.If(timer == 0):
                    m.d.sync += [state.eq(State.ON), self.enable.eq(onehot)]
                with m.Else():
                    m.d.sync += timer.eq(timer - 1)

        m.d.comb += self.busy.eq((state == State.BREAK) | (state == State.GAP)
                                 | (state == State.MAKE))
        return m
