"""DC-bus voltage ADC interface: an AD7476A (or AD7477A / AD7478A) on SPI."""

from amaranth import Cat, Module, Mux, Signal, unsigned
from amaranth.lib import stream, wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.wiring import In, Out

from contract.checks import check_choice, check_int

#: Resolution of the parts of the family, bits; every frame is 16 SCLK cycles.
PARTS = {12: "AD7476A", 10: "AD7477A", 8: "AD7478A"}


class AD7476AInterface(wiring.Component):
    """Convert every ``sample_period`` cycles and stream the raw codes.

    Frame format (AD7476A/AD7477A/AD7478A datasheet, Rev. F, "Serial
    Interface"): the falling edge of ``CS`` starts the conversion and puts
    the first of four leading zeros on ``SDATA``; each falling edge of
    ``SCLK`` clocks out the next bit: the other three leading zeros, then
    the data MSB first (12 bits; 10 or 8 followed by 2 or 4 trailing zeros for
    the AD7477A / AD7478A), the last bit valid on the 16th falling edge,
    after which ``SDATA`` is three-state. The core reads ``SDATA`` at each
    falling edge of ``SCLK`` (bit ``k`` at edge ``k + 1``; the value before the
    edge, held for the part's output hold time), through a synchroniser whose
    delay it compensates.

    A frame whose leading (or trailing) zeros are not zero is a frame error:
    it is counted in ``frame_errors`` and its code is not streamed. A
    conversion cannot wait, so the stream is ``always_ready``: each code is
    one ``sample.valid`` cycle, and ``sample.payload`` holds it until the next.

    Timing: ``SCLK`` is ``f_clk / (2 sclk_half_period)``, idling high (keep it
    at most 20 MHz); ``CS`` falls one half period before the first falling
    ``SCLK`` edge and rises one half period after the 16th; a conversion
    starts every ``sample_period`` cycles; ``CS`` high in between gives the
    part's quiet time (50 ns min).

    Parameters
    ----------
    sample_period : int, clock cycles
        Cycles from one conversion start to the next; at least :attr:`frame_cycles` + 2.
    sclk_half_period : int, clock cycles
    adc_bits : int
        12 (AD7476A, default), 10 (AD7477A) or 8 (AD7478A).
    sync_stages : int

    Attributes
    ----------
    cs_n, sclk : Out(1)
        To the ADC.
    sdata : In(1)
        From the ADC, asynchronous.
    sample : Out(stream.Signature(unsigned(adc_bits), always_ready=True))
        Raw ADC codes (straight binary, LSB = VDD / 2**adc_bits).
    frame_errors : Out(16)
        Frames with a non-zero leading or trailing zero, saturating.
    """

    def __init__(self, *, sample_period, sclk_half_period=1, adc_bits=12, sync_stages=2):
        self.sclk_half_period = check_int(sclk_half_period, "SCLK half period", minimum=1)
        check_int(adc_bits, "ADC resolution")
        self.adc_bits = check_choice(adc_bits, "ADC resolution", tuple(PARTS))
        self.sync_stages = check_int(sync_stages, "Synchroniser stages", minimum=2)
        self.frame_cycles = sclk_half_period * 33 + 1
        self.sample_period = check_int(sample_period, "Sample period", minimum=self.frame_cycles + 2)
        super().__init__({
            "cs_n": Out(1, init=1),
            "sclk": Out(1, init=1),
            "sdata": In(1),
            "sample": Out(stream.Signature(unsigned(adc_bits), always_ready=True)),
            "frame_errors": Out(16),
        })

    def elaborate(self, platform):
        m = Module()
        H = self.sclk_half_period
        synced = Signal()
        m.submodules.sdata_sync = FFSynchronizer(self.sdata, synced, stages=self.sync_stages)

        timer = Signal(range(self.sample_period))
        m.d.sync += timer.eq(Mux(timer == self.sample_period - 1, 0, timer + 1))

        # each event happens on the edge that closes the cycle with that timer value:
        # CS falls after cycle 0, SCLK falls after cycle H (1 + 2 k), rises after H (2 + 2 k)
        take = Signal()              # this cycle's closing edge is an SCLK falling edge
        last = Signal()              # ... and it is the 16th
        with m.If(timer == 0):
            m.d.sync += self.cs_n.eq(0)
        for k in range(16):
            fall, rise = H * (1 + 2 * k), H * (2 + 2 * k)
            with m.If(timer == fall):
                m.d.sync += self.sclk.eq(0)
                m.d.comb += take.eq(1)
                if k == 15:
                    m.d.comb += last.eq(1)
            with m.If(timer == rise):
                m.d.sync += self.sclk.eq(1)
        with m.If(timer == H * 33):
            m.d.sync += self.cs_n.eq(1)

        # the synchroniser shows the pin at an edge `sync_stages` cycles later
        takes = Signal(self.sync_stages)
        lasts = Signal(self.sync_stages)
        m.d.sync += [takes.eq(Cat(take, takes)), lasts.eq(Cat(last, lasts))]
        shift = Signal(16)
        with m.If(takes[-1]):
            m.d.sync += shift.eq(Cat(synced, shift))
        word = Signal(16)
        done = Signal()
        m.d.comb += word.eq(Cat(synced, shift))
        m.d.sync += done.eq(0)

        zeros = 12 - self.adc_bits
        code = word[zeros:12]
        bad = (word[12:] != 0) | ((word[:zeros] != 0) if zeros else 0)
        m.d.sync += self.sample.valid.eq(0)
        with m.If(takes[-1] & lasts[-1]):
            with m.If(bad):
                with m.If(self.frame_errors != 0xFFFF):
                    m.d.sync += self.frame_errors.eq(self.frame_errors + 1)
            with m.Else():
                m.d.sync += [self.sample.payload.eq(code), self.sample.valid.eq(1)]
        return m
