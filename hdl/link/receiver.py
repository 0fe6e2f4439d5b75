"""Link receiver: synchroniser, DCR, START detector, Hamming, 8b10b, CRC."""

from amaranth import Cat, Const, Module, Signal
from amaranth.lib import crc, data, wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.wiring import In, Out

from . import hamming
from .dcr import ClockRecovery
from .line8b10b import Decoder
from .params import OVERSAMPLING, check_bit_rate, check_clk_hz
from .strobe import FractionalStrobe
from .transmitter import PACKET_BITS, START_WIRE

COUNTERS = ("start_seen", "ok", "corrected", "ecc", "code", "crc")


def stats_layout(width):
    return data.StructLayout({name: width for name in COUNTERS})


#: Received packets: one ``valid`` cycle per accepted packet; ``payload``
#: holds the last valid payload in between. A receiver cannot wait, so this
#: is not a stream with ``ready``.
PacketSignature = wiring.Signature({"valid": Out(1), "payload": Out(64), "corrected": Out(1)})
#: Recovered bits: one ``valid`` cycle per bit.
BitSignature = wiring.Signature({"valid": Out(1), "data": Out(1)})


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
    packet : Out(PacketSignature)
        One ``valid`` cycle per accepted packet.
    bit : Out(BitSignature)
        The recovered bit stream (for monitoring and the benches).
    stats : Out(stats_layout(counter_width))
        START seen, packets ok, corrected, dropped for ecc, code and crc.
    """

    def __init__(self, *, clk_hz, bit_rate, start_tolerance=1, counter_width=32):
        check_clk_hz(clk_hz)
        check_bit_rate(bit_rate, clk_hz, OVERSAMPLING)
        if start_tolerance not in (0, 1) or isinstance(start_tolerance, bool):
            raise ValueError(f"START tolerance must be 0 or 1, not {start_tolerance!r}")
        if not isinstance(counter_width, int) or isinstance(counter_width, bool) \
                or not 1 <= counter_width <= 64:
            raise ValueError(f"Counter width must be an integer in 1..64, not {counter_width!r}")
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
                     self.bit.valid.eq(dcr.bit_valid), self.bit.data.eq(dcr.bit)]

        # window[k] is the k-th bit in wire order of a would-be packet.
        window = Signal(PACKET_BITS)
        fresh = Signal()
        m.d.sync += fresh.eq(dcr.bit_valid)
        with m.If(dcr.bit_valid):
            m.d.sync += window.eq(Cat(window[1:], dcr.bit))

        # Stage 1: START match, syndrome and correction.
        head = window[:16] ^ Const(START_WIRE, 16)
        if self.start_tolerance:
            ones = Signal(range(17))
            m.d.comb += ones.eq(sum(head[i] for i in range(16)))
            match = ones <= self.start_tolerance
        else:
            match = head == 0
        protected = window[16:]
        indices = hamming.wire_indices()
        syndrome = Signal(7)
        for k in range(7):
            m.d.comb += syndrome[k].eq(
                Cat(*(protected[p] for p, i in enumerate(indices) if i >> k & 1)).xor())
        flip = Signal(hamming.PROTECTED_BITS)
        with m.Switch(syndrome):
            for p, i in enumerate(indices):
                with m.Case(i):
                    m.d.comb += flip.eq(1 << p)
        s1_valid, s1_ecc, s1_fixed = Signal(), Signal(), Signal()
        s1_bits = Signal(hamming.PROTECTED_BITS)
        m.d.sync += [
            s1_valid.eq(fresh & match),
            s1_ecc.eq(syndrome > hamming.PROTECTED_BITS),
            s1_fixed.eq(syndrome != 0),
            s1_bits.eq(protected ^ flip),
        ]

        # Stage 2: ten 8b10b decoders chained by running disparity, from RD-;
        # the CRC of the decoded payload bytes is computed alongside.
        rd = Const(0, 1)
        code_ok = []
        decoded = []
        for g in range(10):
            dec = Decoder()
            m.submodules[f"dec{g}"] = dec
            group = s1_bits[10 * g:10 * g + 10]
            m.d.comb += [dec.code.eq(group[::-1]), dec.rd_in.eq(rd)]  # a (sent first) is the MSB
            rd = dec.rd_out
            code_ok.append(dec.valid)
            decoded.append(dec.data)
        m.submodules.crc = crc_unit = crc.catalog.CRC16_USB(data_width=64).create()
        m.d.comb += [crc_unit.start.eq(1), crc_unit.valid.eq(s1_valid),
                     crc_unit.data.eq(Cat(*decoded[:8]))]
        s2_valid, s2_ecc, s2_fixed, s2_code = Signal(), Signal(), Signal(), Signal()
        s2_payload, s2_crc = Signal(64), Signal(16)
        m.d.sync += [
            s2_valid.eq(s1_valid), s2_ecc.eq(s1_ecc), s2_fixed.eq(s1_fixed),
            s2_code.eq(Cat(*code_ok).all()),
            s2_payload.eq(Cat(*decoded[:8])), s2_crc.eq(Cat(decoded[8], decoded[9])),
        ]

        # Stage 3: CRC compare, output and counters.
        crc_ok = crc_unit.crc == s2_crc
        st = self.stats
        m.d.sync += self.packet.valid.eq(0)
        with m.If(s1_valid):
            m.d.sync += st.start_seen.eq(st.start_seen + 1)
        with m.If(s2_valid):
            with m.If(s2_ecc):
                m.d.sync += st.ecc.eq(st.ecc + 1)
            with m.Elif(~s2_code):
                m.d.sync += st.code.eq(st.code + 1)
            with m.Elif(~crc_ok):
                m.d.sync += st.crc.eq(st.crc + 1)
            with m.Else():
                m.d.sync += [self.packet.valid.eq(1), self.packet.payload.eq(s2_payload),
                             self.packet.corrected.eq(s2_fixed)]
                with m.If(s2_fixed):
                    m.d.sync += st.corrected.eq(st.corrected + 1)
                with m.Else():
                    m.d.sync += st.ok.eq(st.ok + 1)
        return m
