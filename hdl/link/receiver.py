"""Link receiver: synchroniser, clock recovery, START detector, a decoder per bit."""

from amaranth import Cat, Const, Module, Mux, Signal
from amaranth.lib import crc, data, stream, wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from contract.checks import check_choice, check_int

from . import dcr
from . import format as fmt
from .line8b10b import Decoder
from .params import OVERSAMPLING, check_bit_rate, check_clk_hz
from .strobe import FractionalStrobe

#: The counters of ``stats``, in layout order. ``false_start``: START
#: candidates given up for a newer one, or decoded and failed while another
#: START was in flight (``docs/link.md``); every other drop is a lost packet.
COUNTERS = ("start_seen", "ok", "corrected", "ecc", "code", "crc", "false_start")
#: Clock cycles from the last CHECK bit's ``bit.valid`` to ``packet.valid``.
LATENCY = 7
#: Decodes in flight at once.
LANES = 2


def stats_layout(width):
    return data.StructLayout({name: width for name in COUNTERS})


#: Received packets: one ``valid`` cycle per accepted packet; ``payload``
#: holds the last valid packet in between. A receiver cannot wait: the
#: stream is ``always_ready``.
PacketSignature = stream.Signature(fmt.PacketLayout, always_ready=True)
#: Recovered bits: one ``valid`` cycle per bit.
BitSignature = stream.Signature(1, always_ready=True)


def _flip_table():
    """Hamming index -> (position in BODY is flipped, group, bit in group)."""
    table = {}
    for p, i in enumerate(fmt.wire_indices()):
        if p < fmt.BODY_BITS:
            table[i] = (1, p // 10, p % 10)
    return table


class _Lane:
    """The state of one decode in flight (registers of the receiver)."""

    def __init__(self, n):
        self.busy = Signal(name=f"lane{n}_busy")
        self.group = Signal(range(fmt.GROUPS + 1), name=f"lane{n}_group")   # 10: CHECK
        self.within = Signal(range(10), name=f"lane{n}_within")
        self.index = Signal(7, name=f"lane{n}_index", init=3)   # Hamming index of the next bit
        self.syndrome = Signal(7, name=f"lane{n}_syndrome")
        self.damaged = Signal(name=f"lane{n}_damaged")        # a group valid for neither disparity
        # the decoder's verdict on the group that just ended, registered
        # (``damaged`` follows a cycle later: off the decoder's path)
        self.bad = Signal(name=f"lane{n}_bad")
        self.overlapped = Signal(name=f"lane{n}_overlapped")  # another START was in flight
        self.last = (self.group == fmt.GROUPS) & (self.within == fmt.CHECK_BITS - 1)


class Receiver(wiring.Component):
    """Receive link packets from an asynchronous line (``docs/link.md``).

    Each recovered bit is decoded as it arrives. A START (16 bits, one of
    them may be wrong) opens a decode of the 107 bits after it in one of
    two lanes: the Hamming syndrome is summed bit by bit, each code group
    goes through the one shared 8b10b decoder as its tenth bit arrives (its
    verdict for either running disparity is kept, its byte and code are
    written to block RAM). After the last CHECK bit a single corrected bit
    is fixed up: its group is read back, flipped and decoded again, the
    disparity chain is run over the ten verdicts, and the CRC-16 of the
    corrected bytes is checked.

    Two lanes, so a false START never costs the packet behind it: a START
    found while a lane is busy takes the other one. With both busy it
    takes a lane that already holds a group valid for neither disparity,
    else the younger one (a packet's own START is older than the false
    ones inside it). The dropped decode counts in ``false_start``, and so
    does a decode that fails while another START was in flight.

    The payload is presented :data:`LATENCY` (7) clock cycles after the
    last CHECK bit is recovered (``bit.valid``); between packets
    ``packet.payload`` holds the last valid payload. Bits must be at least
    8 clock cycles apart, which the 16x sample tick ensures (9 samples per
    bit at the least).

    Parameters
    ----------
    clk_hz : int, Hz
    bit_rate : int, bit/s
        The 16x sample tick comes from a fractional rate generator; it is
        exact when ``16 * bit_rate`` divides ``clk_hz``.
    start_tolerance : int
        1 (default): also accept a START with one wrong bit. 0: START must
        match exactly (the thesis).
    counter_width : int, bits
        Width of each wrapping counter in ``stats``.
    recovery : str
        The clock recovery, a name of :data:`hdl.link.dcr.RECOVERIES`
        (``"thesis"``, the default: the thesis' DCR).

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
        START seen, packets ok, corrected, dropped for ecc, code and crc,
        false STARTs.
    """

    def __init__(self, *, clk_hz, bit_rate, start_tolerance=1, counter_width=32,
                 recovery="thesis"):
        check_clk_hz(clk_hz)
        check_bit_rate(bit_rate, clk_hz, OVERSAMPLING)
        check_int(start_tolerance, "START tolerance", minimum=0, maximum=1)
        check_int(counter_width, "Counter width", minimum=1, maximum=64)
        check_choice(recovery, "Clock recovery", tuple(dcr.RECOVERIES))
        self.clk_hz = clk_hz
        self.bit_rate = bit_rate
        self.start_tolerance = start_tolerance
        self.counter_width = counter_width
        self.recovery = recovery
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
        m.submodules.dcr = rec = dcr.RECOVERIES[self.recovery]()
        m.d.comb += [rec.tick.eq(tick.strobe), rec.line.eq(line),
                     self.bit.valid.eq(rec.bit_valid), self.bit.payload.eq(rec.bit)]

        # The last 16 bits in wire order (recent[15] the newest). Cycle T is
        # the bit's bit.valid; in T + 1 ("step") the lanes take it and the
        # START detector looks at the 16 bits it completes.
        recent = Signal(fmt.START_BITS)
        step = Signal()
        m.d.sync += step.eq(rec.bit_valid)
        with m.If(rec.bit_valid):
            m.d.sync += recent.eq(Cat(recent[1:], rec.bit))
        bit = recent[-1]
        head = recent ^ Const(fmt.START_WIRE, fmt.START_BITS)
        match = Signal()
        if self.start_tolerance:
            # At most one bit of the 16 differs: at most one per nibble, and
            # at most one nibble with any (a LUT each, no adder tree).
            def at_most_one(v):
                return (v & (v - 1))[:len(v)] == 0
            nibbles = [head[4 * i:4 * i + 4] for i in range(fmt.START_BITS // 4)]
            m.d.comb += match.eq(Cat(*(at_most_one(n) for n in nibbles)).all()
                                 & at_most_one(Cat(*(n.any() for n in nibbles))))
        else:
            m.d.comb += match.eq(head == 0)

        # One decoder for every code group: in a step, the group that ends
        # with this bit (the last ten bits; a, sent first, is the MSB); in
        # the fix-up, the corrected group.
        m.submodules.dec = dec = Decoder()
        fix_code = Signal(10, name="fix_code")
        fixing = Signal(name="fixing")
        m.d.comb += dec.code.eq(Mux(fixing, fix_code, recent[6:][::-1]))

        # Per (lane, group): the code as received (read back for the fix-up)
        # and the decoded bytes of a lane, 80 bits wide (read whole).
        m.submodules.codes = codes = Memory(shape=10, depth=2 * 16, init=[])
        m.submodules.bytes = byte_mem = Memory(shape=8 * fmt.GROUPS, depth=LANES, init=[],
                                               attrs={"ram_style": "block"})
        code_w = codes.write_port()
        code_r = codes.read_port()
        byte_w = byte_mem.write_port(granularity=8)
        byte_r = byte_mem.read_port()
        # What the decoder said of each group, for either disparity in (valid,
        # disparity after): 4 bits a group, a 40-bit word a lane.
        m.submodules.verdicts = verdict_mem = Memory(shape=4 * fmt.GROUPS, depth=LANES, init=[],
                                                     attrs={"ram_style": "block"})
        verdict_w = verdict_mem.write_port(granularity=4)
        verdict_r = verdict_mem.read_port()
        verdict = Cat(dec.valid_minus, dec.valid_plus, dec.rd_out_minus, dec.rd_out_plus)
        m.d.comb += [code_w.data.eq(recent[6:][::-1]), byte_w.data.eq(dec.data.replicate(fmt.GROUPS)),
                     verdict_w.data.eq(verdict.replicate(fmt.GROUPS))]

        lanes = [_Lane(n) for n in range(LANES)]
        # Lane 1 writes the group it completed one cycle after lane 0 (one
        # write port); the decoder's input is unchanged until the next bit.
        late = Signal()
        late_group = Signal(range(fmt.GROUPS))
        m.d.sync += late.eq(0)
        # The RAM writes of a cycle: a lane's group (code, byte, verdicts) or
        # the fix-up's corrected byte; one group, one lane.
        w_take, w_fix = Signal(), Signal()
        w_group = Signal(4)
        w_lane = Signal(range(LANES))
        onehot = Signal(fmt.GROUPS)
        m.d.comb += [
            onehot.eq(Const(1, fmt.GROUPS) << w_group),
            code_w.en.eq(w_take), code_w.addr.eq(Cat(w_group, w_lane)),
            byte_w.en.eq(Mux(w_take | w_fix, onehot, 0)), byte_w.addr.eq(w_lane),
            verdict_w.en.eq(Mux(w_take, onehot, 0)), verdict_w.addr.eq(w_lane),
        ]

        st = self.stats
        free = [~ln.busy | ln.last for ln in lanes]
        younger = Signal()   # the lane started last
        preempted = Signal()
        ended = Signal()
        ended_lane = Signal(range(LANES))
        m.d.sync += ended.eq(0)

        for ln in lanes:
            with m.If(ln.bad):
                m.d.sync += [ln.damaged.eq(1), ln.bad.eq(0)]
        with m.If(step):
            for n, ln in enumerate(lanes):
                with m.If(ln.busy):
                    m.d.sync += ln.syndrome.eq(ln.syndrome ^ Mux(bit, ln.index, 0))
                    with m.If(ln.group < fmt.GROUPS):
                        after = Signal(7, name=f"lane{n}_after")
                        m.d.comb += after.eq(ln.index + 1)
                        with m.Switch(ln.index):
                            for p in (4, 8, 16, 32, 64):
                                with m.Case(p - 1):
                                    m.d.comb += after.eq(p + 1)
                        m.d.sync += [ln.index.eq(after), ln.within.eq(ln.within + 1)]
                        # (the fix-up never shares a cycle with a step: bits are 8
                        # cycles apart at least, the fix-up ends 3 cycles after one)
                        with m.If((ln.within == 9) & ~fixing):
                            g = ln.group
                            m.d.sync += [ln.within.eq(0), ln.group.eq(g + 1)]
                            with m.If(~dec.valid_minus & ~dec.valid_plus):
                                m.d.sync += ln.bad.eq(1)
                            with m.If(g == fmt.GROUPS - 1):
                                m.d.sync += ln.index.eq(1)   # p0
                            if n == 0:
                                m.d.comb += [w_take.eq(1), w_group.eq(g), w_lane.eq(0)]
                            else:
                                m.d.sync += [late.eq(1), late_group.eq(g)]
                    with m.Else():
                        m.d.sync += [ln.index.eq(ln.index << 1), ln.within.eq(ln.within + 1)]
                        with m.If(ln.within == fmt.CHECK_BITS - 1):
                            m.d.sync += [ln.busy.eq(0), ended.eq(1), ended_lane.eq(n)]

            with m.If(match):
                # Which lane: a free one; else one that cannot succeed
                # without the correction; else the younger.
                take = Signal(range(LANES))
                with m.If(free[0]):
                    m.d.comb += take.eq(0)
                with m.Elif(free[1]):
                    m.d.comb += take.eq(1)
                with m.Elif(lanes[0].damaged):
                    m.d.comb += take.eq(0)
                with m.Elif(lanes[1].damaged):
                    m.d.comb += take.eq(1)
                with m.Else():
                    m.d.comb += take.eq(younger)
                m.d.comb += preempted.eq(~free[0] & ~free[1])
                m.d.sync += younger.eq(take)
                for n, ln in enumerate(lanes):
                    other = lanes[1 - n]
                    with m.If(take == n):
                        m.d.sync += [ln.busy.eq(1), ln.group.eq(0), ln.within.eq(0), ln.index.eq(3),
                                     ln.syndrome.eq(0), ln.damaged.eq(0), ln.bad.eq(0),
                                     ln.overlapped.eq(other.busy & ~other.last)]
                    with m.Elif(ln.busy & ~ln.last):
                        m.d.sync += ln.overlapped.eq(1)

        with m.If(late):
            m.d.comb += [w_take.eq(1), w_group.eq(late_group), w_lane.eq(1)]

        # Fix-up. F0 (T + 2): the ended lane's syndrome names the bit to
        # flip; its group's code is read back.
        e = ended_lane
        syndrome = Mux(e, lanes[1].syndrome, lanes[0].syndrome)
        body_flip = Signal(name="body_flip")
        flip_group = Signal(4, name="flip_group")
        flip_mask = Signal(10, name="flip_mask")   # the bit to flip, as a mask (a, first, the MSB)
        # (the table gives the mask itself, not a bit number and a shifter
        # behind it: a shallower path from the syndrome)
        with m.Switch(syndrome):
            for i, (b, g, k) in _flip_table().items():
                with m.Case(i):
                    m.d.comb += [body_flip.eq(b), flip_group.eq(g), flip_mask.eq((1 << 9) >> k)]
        m.d.comb += code_r.addr.eq(Cat(flip_group, e))
        f1, f1_lane, f1_body, f1_ecc, f1_fixed, f1_overlapped = (Signal(name=f"f1_{s}") for s in (
            "valid", "lane", "body", "ecc", "fixed", "overlapped"))
        f1_group = Signal(4, name="f1_group")
        f1_mask = Signal(10, name="f1_mask")   # the bit to flip, as a mask (a, first, the MSB)
        m.d.sync += [
            f1.eq(ended), f1_lane.eq(e), f1_body.eq(body_flip), f1_group.eq(flip_group),
            f1_mask.eq(flip_mask), f1_ecc.eq(syndrome > fmt.PROTECTED_BITS),
            f1_fixed.eq(syndrome != 0),
            f1_overlapped.eq(Mux(e, lanes[1].overlapped, lanes[0].overlapped)),
        ]

        # F1 (T + 3): decode the corrected group, write its byte.
        m.d.comb += [fixing.eq(f1 & f1_body),
                     fix_code.eq(code_r.data ^ f1_mask)]
        with m.If(f1 & f1_body):
            m.d.comb += [w_fix.eq(1), w_group.eq(f1_group), w_lane.eq(f1_lane)]
        fixed = Signal(4, name="fixed_verdict")   # of the corrected group, held until F3
        with m.If(f1):
            m.d.sync += fixed.eq(verdict)
        # the ended lane's verdicts, read in F1, held in F2 and F3
        m.d.comb += [verdict_r.addr.eq(f1_lane), verdict_r.en.eq(f1)]
        f2, f2_lane, f2_body, f2_ecc, f2_fixed, f2_overlapped = (Signal(name=f"f2_{s}") for s in (
            "valid", "lane", "body", "ecc", "fixed", "overlapped"))
        f2_group = Signal(4, name="f2_group")
        m.d.sync += [f2.eq(f1), f2_lane.eq(f1_lane), f2_body.eq(f1_body), f2_group.eq(f1_group),
                     f2_ecc.eq(f1_ecc), f2_fixed.eq(f1_fixed), f2_overlapped.eq(f1_overlapped)]

        # F2 and F3: the disparity chain from RD- over the ten verdicts, five
        # groups a cycle (ten in one cycle do not meet the clock).
        def chain(rd, groups, body, group):
            ok = []
            for g in groups:
                here = body & (group == g)
                pick = [Mux(here, fixed[k], verdict_r.data[4 * g + k]) for k in range(4)]
                ok.append(Mux(rd, pick[1], pick[0]))
                rd = Mux(rd, pick[3], pick[2])
            return Cat(*ok).all(), rd

        half = fmt.GROUPS // 2
        ok_a, rd_a = chain(Const(0, 1), range(half), f2_body, f2_group)
        f3, f3_lane, f3_body, f3_ecc, f3_fixed, f3_overlapped, f3_code_a, f3_rd = (
            Signal(name=f"f3_{s}") for s in (
                "valid", "lane", "body", "ecc", "fixed", "overlapped", "code_a", "rd"))
        f3_group = Signal(4, name="f3_group")
        m.d.sync += [f3.eq(f2), f3_lane.eq(f2_lane), f3_body.eq(f2_body), f3_group.eq(f2_group),
                     f3_ecc.eq(f2_ecc), f3_fixed.eq(f2_fixed), f3_overlapped.eq(f2_overlapped),
                     f3_code_a.eq(ok_a), f3_rd.eq(rd_a)]
        ok_b, _ = chain(f3_rd, range(half, fmt.GROUPS), f3_body, f3_group)

        # F2 (T + 4): read the lane's bytes, corrected byte included (not
        # while F3 compares the bytes it read: they hold until F4).
        m.d.comb += [byte_r.addr.eq(f2_lane), byte_r.en.eq(f2 & ~f3)]

        # F3 (T + 5): the CRC of the payload bytes; F4 (T + 6): compare and
        # present (the read port holds its data while not enabled).
        received = byte_r.data
        m.submodules.crc = crc_unit = crc.catalog.CRC16_USB(data_width=fmt.PAYLOAD_BITS).create()
        m.d.comb += [crc_unit.start.eq(1), crc_unit.valid.eq(f3),
                     crc_unit.data.eq(received[:fmt.PAYLOAD_BITS])]
        f4, f4_ecc, f4_fixed, f4_overlapped, f4_code = (Signal(name=f"f4_{s}") for s in (
            "valid", "ecc", "fixed", "overlapped", "code"))
        m.d.sync += [f4.eq(f3), f4_ecc.eq(f3_ecc), f4_fixed.eq(f3_fixed),
                     f4_overlapped.eq(f3_overlapped), f4_code.eq(f3_code_a & ok_b)]
        crc_ok = crc_unit.crc == received[fmt.PAYLOAD_BITS:]

        failed = Signal()
        m.d.sync += self.packet.valid.eq(0)
        with m.If(f4):
            with m.If(~f4_ecc & f4_code & crc_ok):
                m.d.sync += [self.packet.valid.eq(1),
                             self.packet.payload.data.eq(received[:fmt.PAYLOAD_BITS]),
                             self.packet.payload.corrected.eq(f4_fixed)]
                with m.If(f4_fixed):
                    m.d.sync += st.corrected.eq(st.corrected + 1)
                with m.Else():
                    m.d.sync += st.ok.eq(st.ok + 1)
            with m.Elif(f4_overlapped):
                m.d.comb += failed.eq(1)
            with m.Elif(f4_ecc):
                m.d.sync += st.ecc.eq(st.ecc + 1)
            with m.Elif(~f4_code):
                m.d.sync += st.code.eq(st.code + 1)
            with m.Else():
                m.d.sync += st.crc.eq(st.crc + 1)
        # The START counts from registered events (the detector's LUTs and
        # a 32-bit carry chain are then not one path).
        seen, pushed_out = Signal(), Signal()
        m.d.sync += [seen.eq(step & match), pushed_out.eq(step & match & preempted)]
        with m.If(seen):
            m.d.sync += st.start_seen.eq(st.start_seen + 1)
        m.d.sync += st.false_start.eq(st.false_start + failed + pushed_out)

        # For the proof (sim/link/formal.py): where the receiver decides.
        self.internals = dict(step=step, recent=recent, code=dec.code, fixing=fixing,
                              fix_code=fix_code, f1_valid=f1, f1_lane=f1_lane, f1_body=f1_body,
                              f1_group=f1_group, bytes=byte_r.data, verdicts=verdict_r.data,
                              verdict_en=verdict_w.en, verdict_data=verdict_w.data)
        return m

