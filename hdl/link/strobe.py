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
        # The strobe is a register, computed one cycle ahead, so that the
        # logic it drives starts at a flip-flop rather than after an adder
        # and a comparator; the cycles it is high in are unchanged.
        acc = Signal(range(self.modulus))
        nxt = Signal(range(self.modulus + self.increment))
        acc_next = Signal(range(self.modulus))
        ahead = Signal(range(self.modulus + self.increment))
        strobe = Signal(init=int(self.increment >= self.modulus))
        m.d.comb += [
            nxt.eq(acc + self.increment),
            acc_next.eq(Mux(self.restart, 0, Mux(strobe, nxt - self.modulus, nxt))),
            ahead.eq(acc_next + self.increment),
            self.strobe.eq(strobe),
        ]
        m.d.sync += [acc.eq(acc_next), strobe.eq(ahead >= self.modulus)]
        return m
