"""Fractional rate generator: a one-cycle strobe at ``rate_hz`` on ``clk_hz``."""

from math import gcd

from amaranth import Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from contract.checks import check_int

from .params import check_clk_hz


class FractionalStrobe(wiring.Component):
    """Strobe ``rate_hz`` times per second of a ``clk_hz`` clock, on average.

    A phase accumulator adds ``rate / g`` each cycle modulo ``clk / g``
    (``g`` their gcd) and strobes when it wraps, so the long-run rate is
    exact and each period is ``floor`` or ``ceil`` of ``clk / rate`` cycles.
    When ``rate`` divides ``clk`` the strobe is exactly periodic.

    Parameters
    ----------
    clk_hz : int, Hz
    rate_hz : int, Hz (at most ``clk_hz``)

    Attributes
    ----------
    restart : In(1)
        Zero the phase: the next strobe comes a full period after this cycle.
    strobe : Out(1)
    """

    restart: In(1)
    strobe: Out(1)

    def __init__(self, clk_hz, rate_hz):
        check_clk_hz(clk_hz)
        check_int(rate_hz, "Rate", minimum=1)
        if rate_hz > clk_hz:
            raise ValueError(f"Rate {rate_hz} Hz is higher than the clock frequency {clk_hz} Hz")
        g = gcd(clk_hz, rate_hz)
        self.increment = rate_hz // g
        self.modulus = clk_hz // g
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        inc, mod = self.increment, self.modulus
        # The accumulator ``acc`` (0 <= acc < mod) is kept as ``ahead`` =
        # acc + inc - mod: the strobe is high in a cycle exactly when acc +
        # inc wraps, that is when ``ahead`` is not negative, so the strobe
        # is ``ahead``'s inverted sign bit (a flip-flop, no comparator), and
        # the next value is one adder of a constant chosen by the strobe:
        # acc' = acc + inc - (mod if strobe) gives ahead' = ahead + inc -
        # (mod if strobe).
        ahead = Signal(range(inc - mod - 1, inc), init=inc - mod)   # (signed even when inc = mod)
        strobe = Signal()
        m.d.comb += [strobe.eq(~ahead[-1]), self.strobe.eq(strobe)]
        with m.If(self.restart):
            m.d.sync += ahead.eq(inc - mod)
        with m.Else():
            m.d.sync += ahead.eq(ahead + Mux(strobe, inc - mod, inc))
        return m
