"""Link receiver: synchroniser, DCR, START detector, Hamming, 8b10b, CRC."""

from amaranth import Cat, Const, Module, Mux, Signal
from amaranth.lib import crc, data, stream, wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.wiring import In, Out

from contract.checks import check_int

from . import format as fmt
from .dcr import ClockRecovery
from .line8b10b import Decoder
from .params import OVERSAMPLING, check_bit_rate, check_clk_hz
from .strobe import FractionalStrobe

COUNTERS = ("start_seen", "ok", "corrected", "ecc", "code", "crc")


def stats_layout(width):
    return data.StructLayout({name: width for name in COUNTERS})


#: Received packets: one ``valid`` cycle per accepted packet; ``payload``
#: holds the last valid packet in between. A receiver cannot wait: the
#: stream is ``always_ready``.
PacketSignature = stream.Signature(fmt.PacketLayout, always_ready=True)
#: Recovered bits: one ``valid`` cycle per bit.
BitSignature = stream.Signature(1, always_ready=True)


class Receiver(wiring.Component):
    """Receive link packets from an asynchronous line (``docs/link.md``).

    Recovered bits shift through a 123-bit window; whenever its first 16
    bits are START, the 107 after it are decoded. So the receiver finds the
    next START by itself after anything: noise, a lost START, a truncated
    packet or a dead line never hold it in a capture state. A false START
    costs one counted drop, never a missed packet.

    The payload is presented 4 clock cycles after the last CHECK bit is
    recovered (``bit.valid``); between packets ``packet.payload`` holds the
    last valid payload.

    Parameters
    ----------
    clk_hz : int, Hz
    bit_rate : int, bit/s
        The 16x sample tick comes from a fractional rate generator; it is
        exact when ``16 * bit_rate`` divides ``clk_hz``.
    start_tolerance : int
        1 (default): also accept a START with one wrong bit. 0: START must
        match exactly (the thesis). ``mlcms bench link`` measured the
        tolerance to cut packet loss at BER 1e-3 from 2.1 % to 0.54 % with
        no measurable rise in undetected errors; its false STARTs cost
        only a counted drop in this receiver (``docs/link.md``).
    counter_width : int, bits
        Width of each wrapping counter in ``stats``.

    Attributes
    ----------
    rx : In(1)
        The line, asynchronous (synchronised inside).
    packet : Out(stream.Signature(PacketLayout, always_ready=True))
        One ``valid`` cycle per accepted packet; ``payload.data`` (64 bits)
        and ``payload.corrected`` (a bit was corrected).
    bit : Out(stream.Signature(1, always_ready=True))
        The recovered bit stream (for monitoring and the benches).
    stats : Out(stats_layout(counter_width))
        START seen, packets ok, corrected, dropped for ecc, code and crc.
    """

    def __init__(self, *, clk_hz, bit_rate, start_tolerance=1, counter_width=32):
        check_clk_hz(clk_hz)
        check_bit_rate(bit_rate, clk_hz, OVERSAMPLING)
        check_int(start_tolerance, "START tolerance", minimum=0, maximum=1)
        check_int(counter_width, "Counter width", minimum=1, maximum=64)
        self.clk_hz = clk_hz
        self.bit_rate = bit_rate
        self.start_tolerance = start_tolerance
        self.counter_width = counter_width
        super().__init__({
            "rx": In(1),
            "packet": Out(PacketSignature),
            "bit": Out(BitSignature),
            "stats": Out(stats_layout(counter_width)),
        })

    def elaborate(self, platform):
        m = Module()
        line = Signal()
        m.submodules.sync = FFSynchronizer(self.rx, line, stages=2)
        m.submodules.tick = tick = FractionalStrobe(self.clk_hz, OVERSAMPLING * self.bit_rate)
        m.submodules.dcr = dcr = ClockRecovery()
        m.d.comb += [dcr.tick.eq(tick.strobe), dcr.line.eq(line),
                     self.bit.valid.eq(dcr.bit_valid), self.bit.payload.eq(dcr.bit)]

        # window[k] is the k-th bit in wire order of a would-be packet. The
        # stages below work on the window as it is after this cycle's bit,
        # so the four registered stages end 4 cycles after bit.valid:
        #   A (this cycle): START match, syndrome, correction;
        #   B: ten 8b10b decoders, each for both running disparities;
        #   C: the disparity chain (a 2:1 mux per group) and the CRC;
        #   D: CRC compare, output and counters.
        window = Signal(fmt.PACKET_BITS)
        upcoming = Signal(fmt.PACKET_BITS)
        m.d.comb += upcoming.eq(Cat(window[1:], dcr.bit))
        with m.If(dcr.bit_valid):
            m.d.sync += window.eq(upcoming)

        # Stage A
        head = upcoming[:fmt.START_BITS] ^ Const(fmt.START_WIRE, fmt.START_BITS)
        if self.start_tolerance:
            ones = Signal(range(17))
            m.d.comb += ones.eq(sum(head[i] for i in range(fmt.START_BITS)))
            match = ones <= self.start_tolerance
        else:
            match = head == 0
        protected = upcoming[fmt.START_BITS:]
        indices = fmt.wire_indices()
        syndrome = Signal(7)
        for k in range(7):
            m.d.comb += syndrome[k].eq(
                Cat(*(protected[p] for p, i in enumerate(indices) if i >> k & 1)).xor())
        flip = Signal(fmt.PROTECTED_BITS)
        with m.Switch(syndrome):
            for p, i in enumerate(indices):
                with m.Case(i):
                    m.d.comb += flip.eq(1 << p)
        s1_valid, s1_ecc, s1_fixed = Signal(), Signal(), Signal()
        s1_bits = Signal(fmt.PROTECTED_BITS)
        m.d.sync += [
            s1_valid.eq(dcr.bit_valid & match),
            s1_ecc.eq(syndrome > fmt.PROTECTED_BITS),
            s1_fixed.eq(syndrome != 0),
            s1_bits.eq(protected ^ flip),
        ]

        # Stage B
        s2_valid, s2_ecc, s2_fixed = Signal(), Signal(), Signal()
        s2_data = Signal(80)
        s2_vm, s2_vp, s2_om, s2_op = Signal(10), Signal(10), Signal(10), Signal(10)
        for g in range(10):
            dec = Decoder()
            m.submodules[f"dec{g}"] = dec
            group = s1_bits[10 * g:10 * g + 10]
            m.d.comb += [dec.code.eq(group[::-1]), dec.rd_in.eq(0)]  # a (sent first) is the MSB
            m.d.sync += [
                s2_data[8 * g:8 * g + 8].eq(dec.data),
                s2_vm[g].eq(dec.valid_minus), s2_vp[g].eq(dec.valid_plus),
                s2_om[g].eq(dec.rd_out_minus), s2_op[g].eq(dec.rd_out_plus),
            ]
        m.d.sync += [s2_valid.eq(s1_valid), s2_ecc.eq(s1_ecc), s2_fixed.eq(s1_fixed)]

        # Stage C: each packet starts from RD-.
        rd = Const(0, 1)
        ok = []
        for g in range(10):
            ok.append(Mux(rd, s2_vp[g], s2_vm[g]))
            rd = Mux(rd, s2_op[g], s2_om[g])
        m.submodules.crc = crc_unit = crc.catalog.CRC16_USB(data_width=64).create()
        m.d.comb += [crc_unit.start.eq(1), crc_unit.valid.eq(s2_valid),
                     crc_unit.data.eq(s2_data[:64])]
        s3_valid, s3_ecc, s3_fixed, s3_code = Signal(), Signal(), Signal(), Signal()
        s3_payload, s3_crc = Signal(64), Signal(16)
        m.d.sync += [
            s3_valid.eq(s2_valid), s3_ecc.eq(s2_ecc), s3_fixed.eq(s2_fixed),
            s3_code.eq(Cat(*ok).all()),
            s3_payload.eq(s2_data[:64]), s3_crc.eq(s2_data[64:]),
        ]

        # Stage D
        crc_ok = crc_unit.crc == s3_crc
        st = self.stats
        m.d.sync += self.packet.valid.eq(0)
        with m.If(s1_valid):
            m.d.sync += st.start_seen.eq(st.start_seen + 1)
        with m.If(s3_valid):
            with m.If(s3_ecc):
                m.d.sync += st.ecc.eq(st.ecc + 1)
            with m.Elif(~s3_code):
                m.d.sync += st.code.eq(st.code + 1)
            with m.Elif(~crc_ok):
                m.d.sync += st.crc.eq(st.crc + 1)
            with m.Else():
                m.d.sync += [self.packet.valid.eq(1), self.packet.payload.data.eq(s3_payload),
                             self.packet.payload.corrected.eq(s3_fixed)]
                with m.If(s3_fixed):
                    m.d.sync += st.corrected.eq(st.corrected + 1)
                with m.Else():
                    m.d.sync += st.ok.eq(st.ok + 1)
        return m
