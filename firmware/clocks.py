"""The ``sync`` clock domain of a board design, from ``constraints/<board>.toml``.

On the iCEBreaker the 12 MHz crystal goes through the UP5K's PLL
(``SB_PLL40_PAD``: pin 35 is the PLL's pad, settings from ``yowasp-icepll``, kept in the constraint
file); on the ULX3S the 25 MHz oscillator is used directly. The reset is
held until the PLL locks and for a few cycles after.
"""

from amaranth import ClockDomain, ClockSignal, Elaboratable, Instance, Module, ResetSignal, Signal
from amaranth.lib import io


class BoardClock(Elaboratable):
    """Drive the ``sync`` domain (defined by the design's top) at the board's
    design clock.

    Parameters
    ----------
    clock : dict
        The ``[clock]`` table of the board's constraint file.
    """

    def __init__(self, clock):
        self.clock = clock
        self.locked = Signal()

    def elaborate(self, platform):
        m = Module()
        # the power-on reset counter cannot be reset by the reset it makes
        m.domains.por = ClockDomain("por", reset_less=True, local=True)
        pll = self.clock.get("pll")
        if pll is None:
            m.submodules.clk_buffer = buf = io.Buffer("i", platform.request(self.clock["resource"], 0,
                                                                           dir="-"))
            clk_in = buf.i
            m.d.comb += [ClockSignal("sync").eq(clk_in), ClockSignal("por").eq(clk_in),
                         self.locked.eq(1)]
        else:
            # the crystal's pin is the PLL's own pad: SB_PLL40_PAD takes it raw
            pad = platform.request(self.clock["resource"], 0, dir="-")
            out = Signal()
            m.submodules.pll = Instance(
                "SB_PLL40_PAD",
                p_FEEDBACK_PATH="SIMPLE",
                p_DIVR=pll["divr"], p_DIVF=pll["divf"], p_DIVQ=pll["divq"],
                p_FILTER_RANGE=pll["filter_range"],
                i_PACKAGEPIN=pad.io, i_RESETB=1, i_BYPASS=0,
                o_PLLOUTGLOBAL=out, o_LOCK=self.locked)
            m.d.comb += [ClockSignal("sync").eq(out), ClockSignal("por").eq(out)]
        # hold reset for 16 cycles after lock
        count = Signal(5)
        with m.If(~self.locked):
            m.d.por += count.eq(0)
        with m.Elif(~count[4]):
            m.d.por += count.eq(count + 1)
        m.d.comb += ResetSignal("sync").eq(~count[4])
        return m
