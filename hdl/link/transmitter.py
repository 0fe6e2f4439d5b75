"""Link transmitter: START, then BODY and CHECK from a payload latched late."""

from amaranth import Const, Module, Mux, Signal
from amaranth.lib import crc, stream, wiring
from amaranth.lib.wiring import In, Out

from contract.checks import check_choice

from .format import BODY_BITS, PACKET_BITS, PAYLOAD_BITS, START, START_BITS, START_WIRE
from .line8b10b import Encoder
from .params import check_bit_rate, check_clk_hz
from .strobe import FractionalStrobe

MODES = ("free", "triggered")
#: The payload the transmitter samples whenever it likes: ``ready`` is the latch.
PayloadSignature = stream.Signature(PAYLOAD_BITS, always_valid=True)


class Transmitter(wiring.Component):
    """Serialise 64-bit payloads into link packets (``docs/link.md``).

    The payload is sampled in the cycle before the first BODY bit goes on the
    line (``data.ready`` is high in that cycle: the late latch), so it is as
    fresh as it can be; nothing is added in front of the air time.

    Parameters
    ----------
    clk_hz : int, Hz
        Clock frequency of the ``sync`` domain.
    bit_rate : int, bit/s
        Line bit rate; need not divide ``clk_hz`` (a fractional rate
        generator keeps the long-run rate exact).
    mode : ``"free"`` or ``"triggered"``
        ``"free"``: packets back to back. ``"triggered"``: a packet starts in
        the cycle after ``trigger``; between packets the line alternates at
        the bit rate.

    Attributes
    ----------
    data : In(stream.Signature(64, always_valid=True))
        The payload; ``data.ready`` (the latch) is high in the cycle it is
        sampled.
    trigger : In(1)
        Start a packet (``"triggered"`` mode). A trigger while a packet is
        on the line is ignored and counted in ``overruns``.
    tx : Out(1)
        Line output (registered).
    busy : Out(1)
        A packet is on the line.
    overruns : Out(16)
        Triggers ignored because a packet was on the line (wraps).
    """

    data: In(PayloadSignature)
    trigger: In(1)
    tx: Out(1)
    busy: Out(1)
    overruns: Out(16)

    def __init__(self, *, clk_hz, bit_rate, mode="free"):
        check_clk_hz(clk_hz)
        check_bit_rate(bit_rate, clk_hz)
        check_choice(mode, "Mode", MODES)
        self.clk_hz = clk_hz
        self.bit_rate = bit_rate
        self.mode = mode
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        latch = self.data.ready
        payload = self.data.payload
        m.submodules.rate = rate = FractionalStrobe(self.clk_hz, self.bit_rate)
        m.submodules.enc = enc = Encoder()
        m.submodules.crc = crc_unit = crc.catalog.CRC16_USB(data_width=8).create()

        triggered = self.mode == "triggered"
        # The bit on the line is index 0..122 (PACKET_BITS - 1 + idle in
        # triggered mode). What is kept is ``nxt`` = index + 1, the bit that
        # goes out at the next step, with the comparisons of it registered
        # beside it (computed as it is loaded): no adder or comparator
        # stands in front of the latch, the line and the encoder, the
        # ground design's critical path.
        nxt = Signal(range(PACKET_BITS + 1), init=PACKET_BITS)
        in_start, in_body, in_check = Signal(), Signal(), Signal()
        at_latch, at_end = Signal(), Signal(init=1)

        def load(value):
            m.d.sync += [nxt.eq(value), in_start.eq(value < START_BITS),
                         in_body.eq((value >= START_BITS) & (value < START_BITS + BODY_BITS)),
                         in_check.eq((value >= START_BITS + BODY_BITS) & (value < PACKET_BITS)),
                         at_latch.eq(value == START_BITS), at_end.eq(value == PACKET_BITS)]

        idle = Signal(init=int(triggered))
        # The bytes still to go, the next one in ``queue[:8]``: payload
        # bytes 1..7 from the latch, shifted down a byte as each group
        # begins, and the CRC loaded behind them (no byte multiplexer).
        queue = Signal(7 * 8)
        rd = Signal()
        group = Signal(range(10))
        within = Signal(range(10))
        shift = Signal(9)
        ham = Signal(7)
        ham_index = Signal(7)

        # CRC of the payload, fed the byte the encoder takes as each of
        # groups 0..7 begins; done a cycle after group 7 begins (``load_crc``
        # then puts it in the queue), ten bit times before group 8 needs it.
        feed = Signal()
        load_crc = Signal()
        m.d.comb += [
            crc_unit.start.eq(latch),
            crc_unit.data.eq(enc.data),
            crc_unit.valid.eq(latch | feed),
        ]
        with m.If(load_crc):
            m.d.sync += [queue[:16].eq(crc_unit.crc), load_crc.eq(0)]

        start = Signal()  # begin START bit 0 at the end of this cycle
        if triggered:
            m.d.comb += start.eq(self.trigger & idle)
            with m.If(self.trigger & ~idle):
                m.d.sync += self.overruns.eq(self.overruns + 1)
            m.d.comb += rate.restart.eq(start)
        step = Signal()
        m.d.comb += step.eq(rate.strobe & ~start & ~idle)

        m.d.comb += [
            enc.data.eq(Mux(latch, payload[:8], queue[:8])),
            enc.rd_in.eq(Mux(latch, 0, rd)),
            latch.eq(step & at_latch),
            self.busy.eq(~idle),
        ]

        # Next Hamming index of a BODY bit: skip the powers of two.
        after = Signal(7)
        m.d.comb += after.eq(ham_index + 1)
        with m.Switch(ham_index):
            for p in (4, 8, 16, 32, 64):
                with m.Case(p - 1):
                    m.d.comb += after.eq(p + 1)

        line = Signal()  # the bit that goes on the line at this step
        body_bit = Signal()
        # CHECK bit k is at nxt = START_BITS + BODY_BITS + k: k from nxt's low bits
        check_k = (nxt[:3] + (-(START_BITS + BODY_BITS)) % 8)[:3]
        with m.If(start):
            load(1)
            m.d.sync += [idle.eq(0), self.tx.eq(START >> 15 & 1)]
        with m.Elif(triggered and idle & rate.strobe):
            m.d.sync += self.tx.eq(~self.tx)
        with m.Elif(step):
            with m.If(in_start):
                m.d.comb += line.eq(Const(START_WIRE, START_BITS).bit_select(nxt[:4], 1))
            with m.Elif(in_body):
                m.d.comb += body_bit.eq(1)
                with m.If(latch | (within == 9)):
                    m.d.comb += [line.eq(enc.code[9]), feed.eq(~latch & (group < 7))]
                    m.d.sync += [shift.eq(enc.code[:9]), rd.eq(enc.rd_out), within.eq(0)]
                    with m.If(~latch):
                        m.d.sync += [group.eq(group + 1), queue.eq(queue >> 8),
                                     load_crc.eq(group == 6)]
                with m.Else():
                    m.d.comb += line.eq(shift[8])
                    m.d.sync += [shift.eq(shift << 1), within.eq(within + 1)]
            with m.Elif(in_check):
                m.d.comb += line.eq(ham.bit_select(check_k, 1))
            with m.If(at_end):
                if triggered:
                    m.d.sync += [idle.eq(1), self.tx.eq(~self.tx)]
                else:
                    load(1)
                    m.d.sync += self.tx.eq(START >> 15 & 1)
            with m.Else():
                load(nxt + 1)
                m.d.sync += self.tx.eq(line)
            with m.If(latch):
                m.d.sync += [queue.eq(payload[8:]), group.eq(0), ham_index.eq(3),
                             ham.eq(Mux(line, 3, 0))]
            with m.Elif(body_bit):
                m.d.sync += [ham_index.eq(after), ham.eq(ham ^ Mux(line, after, 0))]
        return m
