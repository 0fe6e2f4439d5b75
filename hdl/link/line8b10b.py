"""8b10b encoder and decoder for data code groups (combinational).

Written from the standard's RD- sub-block tables and its complement rule
(IEEE 802.3 clause 36.2.4): a sub-block that is unbalanced, or is one of the
balanced pair ``111000``/``000111`` (``1100``/``0011``), is sent complemented
when the running disparity entering it is positive; every other sub-block is
sent as is. The host model (``host/link/line8b10b.py``) tabulates RD- and RD+
forms explicitly instead; both are checked against the IEEE code groups.

A code group ``abcdei fghj`` is a 10-bit value with ``a`` as the MSB (sent
first).
"""

from amaranth import Cat, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

# RD- form of the 6b sub-block for x = EDCBA, written abcdei.
SIX_RD_MINUS = (
    "100111", "011101", "101101", "110001", "110101", "101001", "011001", "111000",
    "111001", "100101", "010101", "110100", "001101", "101100", "011100", "010111",
    "011011", "100011", "010011", "110010", "001011", "101010", "011010", "111010",
    "110011", "100110", "010110", "110110", "001110", "101110", "011110", "101011",
)
# RD- form of the 4b sub-block for y = HGF, written fghj; y = 7 primary.
FOUR_RD_MINUS = ("1011", "1001", "0101", "1100", "1101", "1010", "0110", "1110")
FOUR_A7_RD_MINUS = "0111"
A7_X_RD_MINUS = (17, 18, 20)
A7_X_RD_PLUS = (11, 13, 14)


def _ones(s):
    return s.count("1")


def _six(x, rd):
    """(code6 int, rd after) by the complement rule."""
    s = SIX_RD_MINUS[x]
    flips_rd = _ones(s) != 3
    if rd and (flips_rd or x == 7):
        s = "".join("1" if c == "0" else "0" for c in s)
    return int(s, 2), rd ^ int(flips_rd)


def _four(y, rd6, a7):
    s = FOUR_A7_RD_MINUS if (y == 7 and a7) else FOUR_RD_MINUS[y]
    flips_rd = _ones(s) != 2
    if rd6 and (flips_rd or y == 3):
        s = "".join("1" if c == "0" else "0" for c in s)
    return int(s, 2), rd6 ^ int(flips_rd)


def _a7_signal(m, x, rd6):
    """High where D.x.7 takes the alternate form A7 after running disparity ``rd6``."""
    a7 = Signal()
    with m.Switch(x):
        for v in A7_X_RD_MINUS:
            with m.Case(v):
                m.d.comb += a7.eq(~rd6)
        for v in A7_X_RD_PLUS:
            with m.Case(v):
                m.d.comb += a7.eq(rd6)
    return a7


class Encoder(wiring.Component):
    """Encode one data byte.

    Attributes
    ----------
    data : In(8)
    rd_in : In(1)
        Running disparity before the code group (1: RD+).
    code : Out(10)
    rd_out : Out(1)
    """

    data: In(8)
    rd_in: In(1)
    code: Out(10)
    rd_out: Out(1)

    def elaborate(self, platform):
        m = Module()
        x, y = self.data[:5], self.data[5:]
        six_minus = Signal(6)
        six_flips = Signal()  # unbalanced: the disparity changes
        six_complement = Signal()
        with m.Switch(x):
            for v in range(32):
                with m.Case(v):
                    s = SIX_RD_MINUS[v]
                    m.d.comb += [six_minus.eq(int(s, 2)), six_flips.eq(_ones(s) != 3),
                                 six_complement.eq((_ones(s) != 3) or v == 7)]
        rd6 = Signal()
        six = Signal(6)
        m.d.comb += [
            six.eq(Mux(self.rd_in & six_complement, ~six_minus, six_minus)),
            rd6.eq(self.rd_in ^ six_flips),
        ]
        a7 = _a7_signal(m, x, rd6)
        four_minus = Signal(4)
        four_flips = Signal()
        four_complement = Signal()
        with m.Switch(y):
            for v in range(8):
                with m.Case(v):
                    s = FOUR_RD_MINUS[v]
                    m.d.comb += [four_minus.eq(int(s, 2)), four_flips.eq(_ones(s) != 2),
                                 four_complement.eq((_ones(s) != 2) or v == 3)]
        with m.If((y == 7) & a7):
            m.d.comb += four_minus.eq(int(FOUR_A7_RD_MINUS, 2))
        four = Signal(4)
        m.d.comb += [
            four.eq(Mux(rd6 & four_complement, ~four_minus, four_minus)),
            self.code.eq(Cat(four, six)),  # abcdei in the high bits: a is the MSB
            self.rd_out.eq(rd6 ^ four_flips),
        ]
        return m


def _six_decode_table():
    """code6 -> (x, valid for RD-, valid for RD+, rd after for RD-, for RD+)."""
    table = {}
    for rd in (0, 1):
        for x in range(32):
            code, rd_after = _six(x, rd)
            entry = table.setdefault(code, {"x": x})
            assert entry["x"] == x
            entry[rd] = rd_after
    return table


def _four_decode_table():
    """(code4, rd6, a7) -> (y, rd after) for every valid combination."""
    table = {}
    for rd6 in (0, 1):
        for a7 in (0, 1):
            for y in range(8):
                code, rd_after = _four(y, rd6, a7)
                table[(code, rd6, a7)] = (y, rd_after)
    return table


class Decoder(wiring.Component):
    """Decode one code group and check it against the running disparity.

    Everything but the final choice by ``rd_in`` is computed from the code
    alone, for both disparities (``valid_minus`` / ``valid_plus``,
    ``rd_out_minus`` / ``rd_out_plus``), so that a chain of decoders only
    chains a 2:1 multiplexer per group (the receiver relies on this for
    speed). The decoded byte does not depend on the disparity.

    Attributes
    ----------
    code : In(10)
    rd_in : In(1)
    data : Out(8)
    rd_out : Out(1)
    valid : Out(1)
        The code group is a data code group that the encoder would send
        from ``rd_in`` (K code groups and wrong-disparity forms are not).
    valid_minus, valid_plus, rd_out_minus, rd_out_plus : Out(1)
        ``valid`` and ``rd_out`` for ``rd_in`` = 0 and 1.
    """

    code: In(10)
    rd_in: In(1)
    data: Out(8)
    rd_out: Out(1)
    valid: Out(1)
    valid_minus: Out(1)
    valid_plus: Out(1)
    rd_out_minus: Out(1)
    rd_out_plus: Out(1)

    def elaborate(self, platform):
        m = Module()
        six, four = self.code[4:], self.code[:4]
        x = Signal(5)
        six_ok = [Signal(name="six_ok_minus"), Signal(name="six_ok_plus")]
        rd6 = [Signal(name="rd6_minus"), Signal(name="rd6_plus")]
        with m.Switch(six):
            for code, e in _six_decode_table().items():
                with m.Case(code):
                    m.d.comb += x.eq(e["x"])
                    for r in (0, 1):
                        if r in e:
                            m.d.comb += [six_ok[r].eq(1), rd6[r].eq(e[r])]
        y = Signal(3)
        ys = {}
        for (code, _, _), (yv, _) in _four_decode_table().items():
            assert ys.setdefault(code, yv) == yv  # y does not depend on the disparity
        with m.Switch(four):
            for code, yv in ys.items():
                with m.Case(code):
                    m.d.comb += y.eq(yv)
        valid = (self.valid_minus, self.valid_plus)
        rd_out = (self.rd_out_minus, self.rd_out_plus)
        for r in (0, 1):
            a7 = _a7_signal(m, x, rd6[r])
            four_ok = Signal(name=f"four_ok_{'minus' if r == 0 else 'plus'}")
            with m.Switch(Cat(a7, rd6[r], four)):
                for (code, r6, a), (_, rd_after) in _four_decode_table().items():
                    with m.Case(a | r6 << 1 | code << 2):
                        m.d.comb += [four_ok.eq(1), rd_out[r].eq(rd_after)]
            m.d.comb += valid[r].eq(six_ok[r] & four_ok)
        m.d.comb += [
            self.data.eq(Cat(x, y)),
            self.valid.eq(Mux(self.rd_in, self.valid_plus, self.valid_minus)),
            self.rd_out.eq(Mux(self.rd_in, self.rd_out_plus, self.rd_out_minus)),
        ]
        return m
