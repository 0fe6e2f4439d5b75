"""Six phase setpoints to two AD5754R quad 16-bit bipolar DACs over SPI."""

from amaranth import Cat, Const, Module, Mux, Signal, signed
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from contract.checks import check_int

#: AD5754R input shift register fields (datasheet Rev. E, "Input Shift Register"):
#: DB23 R/W (0: write), DB22 zero, DB21..DB19 REG2..REG0, DB18..DB16 A2..A0, DB15..DB0 data.
REG_DAC, REG_RANGE, REG_POWER = 0, 1, 2
ADDR_ALL = 4
RANGE_PM10V = 4                 # output range select: +-10 V
POWER_ON = 0x1F                 # PU_A..PU_D (DB0..DB3) and PU_REF (DB4)


def frame_word(reg, addr, value):
    """24-bit AD5754R write frame: ``0, 0, REG[2:0], A[2:0], D[15:0]``, MSB first."""
    return (reg << 19) | (addr << 16) | (value & 0xFFFF)


class AD5754RInterface(wiring.Component):
    """Drive six signed 16-bit setpoints into two AD5754R DACs, continuously.

    Frame format (AD5754R datasheet, serial interface): ``SYNC`` low frames a
    24-bit word, clocked in MSB first on the falling edges of ``SCLK``;
    ``DB23 = R/W = 0`` (write), ``DB22 = 0``, ``DB21..19`` register, ``DB18..16``
    channel address, ``DB15..0`` data, two's complement in the bipolar ranges
    (``BIN/2sCOMP`` tied low). A falling edge of ``LDAC`` moves every input
    register to its DAC register at once.

    Both DACs share ``SCLK``, ``SYNC`` and ``LDAC`` and each has its own data
    line (``sdin[0]``: DAC 0, channels A..C = setpoints 0..2; ``sdin[1]``: DAC 1,
    channels A..C = setpoints 3..5), so one 24-bit frame writes one channel of
    each. After reset the core writes the output range (+-10 V, all channels)
    and the power control register (all channels and the internal reference
    up), then loops: latch all six setpoints (``setpoint.ready`` high in that
    cycle), three data frames, one ``LDAC`` pulse (``update`` strobes with it). All six outputs therefore change
    together and come from the same instant.

    Timing is in half periods of ``SCLK`` of ``sclk_half_period`` clock cycles:
    ``SCLK`` idles high; ``SYNC`` falls one half period before the first
    falling ``SCLK`` edge; ``SYNC`` rises one half period after the 24th and
    stays high two half periods; ``LDAC`` is low for one half period. A loop
    is :attr:`cycles_per_update` cycles.

    Parameters
    ----------
    sclk_half_period : int, clock cycles
        ``SCLK`` is ``f_clk / (2 sclk_half_period)``; keep it at most 30 MHz.

    Attributes
    ----------
    setpoint : In(stream.Signature(ArrayLayout(signed(16), 6), always_valid=True))
        Motor ``m`` phase U is ``setpoint.payload[2 m]``, phase V
        ``setpoint.payload[2 m + 1]``; sampled whenever the core starts a
        loop, with ``setpoint.ready`` high in that cycle.
    sclk, sync_n, ldac_n : Out(1)
        DAC pins (shared).
    sdin : Out(2)
        Data to DAC 0 and DAC 1.
    update : Out(1)
        High in the cycle in which ``LDAC`` falls.
    started : Out(1)
        High once the start-up frames are written.
    """

    FRAME_TICKS = 2 + 48 + 2            # load + SYNC setup, 24 SCLK periods, SYNC rise + high
    LDAC_TICKS = 2                      # LDAC low, LDAC high

    def __init__(self, *, sclk_half_period=1):
        self.sclk_half_period = check_int(sclk_half_period, "SCLK half period", minimum=1)
        self.cycles_per_update = sclk_half_period * (3 * self.FRAME_TICKS + self.LDAC_TICKS)
        super().__init__({
            "setpoint": In(stream.Signature(data.ArrayLayout(signed(16), 6), always_valid=True)),
            "sclk": Out(1, init=1),
            "sync_n": Out(1, init=1),
            "ldac_n": Out(1, init=1),
            "sdin": Out(2),
            "update": Out(1),
            "started": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        H = self.sclk_half_period
        tick = Signal()
        if H == 1:
            m.d.comb += tick.eq(1)
        else:
            div = Signal(range(H))
            m.d.sync += div.eq(Mux(div == H - 1, 0, div + 1))
            m.d.comb += tick.eq(div == H - 1)

        latched = Signal(data.ArrayLayout(signed(16), 6))
        words = [Signal(24, name=f"word{c}") for c in range(2)]
        frame = Signal(range(3))                 # data frame within the loop
        init = Signal()                          # start-up frame being written: 0 range, 1 power
        bit = Signal(range(24))

        def dac_word(sp, channel):
            return Cat(sp, Const(channel, 3), Const(REG_DAC, 3), Const(0, 2))

        with m.FSM():
            with m.State("START"):
                with m.If(tick):
                    word = Mux(init, frame_word(REG_POWER, 0, POWER_ON),
                               frame_word(REG_RANGE, ADDR_ALL, RANGE_PM10V))
                    m.d.sync += [w.eq(word) for w in words]
                    m.next = "SETUP"
            with m.State("LATCH"):
                with m.If(tick):
                    m.d.comb += self.setpoint.ready.eq(1)
                    m.d.sync += [latched.eq(self.setpoint.payload), frame.eq(0)]
                    m.d.sync += [words[c].eq(dac_word(self.setpoint.payload[3 * c], 0))
                                 for c in range(2)]
                    m.next = "SETUP"
            with m.State("NEXT"):
                with m.If(tick):
                    for c in range(2):
                        with m.If(frame == 0):
                            m.d.sync += words[c].eq(dac_word(latched[3 * c + 1], 1))
                        with m.Else():
                            m.d.sync += words[c].eq(dac_word(latched[3 * c + 2], 2))
                    m.d.sync += frame.eq(frame + 1)
                    m.next = "SETUP"
            with m.State("SETUP"):
                with m.If(tick):
                    m.d.sync += [self.sync_n.eq(0), bit.eq(23),
                                 self.sdin.eq(Cat(words[0][23], words[1][23]))]
                    m.next = "LOW"
            with m.State("LOW"):
                with m.If(tick):
                    m.d.sync += self.sclk.eq(0)           # the DAC takes SDIN on this falling edge
                    m.next = "HIGH"
            with m.State("HIGH"):
                with m.If(tick):
                    m.d.sync += self.sclk.eq(1)
                    with m.If(bit == 0):
                        m.next = "END"
                    with m.Else():
                        m.d.sync += [bit.eq(bit - 1),
                                     self.sdin.eq(Cat(words[0].bit_select((bit - 1)[:5], 1),
                                                      words[1].bit_select((bit - 1)[:5], 1)))]
                        m.next = "LOW"
            with m.State("END"):
                with m.If(tick):
                    m.d.sync += [self.sync_n.eq(1), self.sdin.eq(0)]
                    m.next = "GAP"
            with m.State("GAP"):
                with m.If(tick):
                    with m.If(~self.started):
                        with m.If(init):
                            m.d.sync += self.started.eq(1)
                            m.next = "LATCH"
                        with m.Else():
                            m.d.sync += init.eq(1)
                            m.next = "START"
                    with m.Elif(frame == 2):
                        m.next = "LDAC"
                    with m.Else():
                        m.next = "NEXT"
            with m.State("LDAC"):
                with m.If(tick):
                    m.d.sync += self.ldac_n.eq(0)
                    m.d.comb += self.update.eq(1)
                    m.next = "LDAC_HIGH"
            with m.State("LDAC_HIGH"):
                with m.If(tick):
                    m.d.sync += self.ldac_n.eq(1)
                    m.next = "LATCH"
        return m
