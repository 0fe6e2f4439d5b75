"""IBM 8b10b (Widmer and Franaszek), data code groups only, as tables.

A byte ``HGFEDCBA`` (A the least significant bit) is split into ``x = EDCBA``
(5b/6b) and ``y = HGF`` (3b/4b). A code group is written ``abcdei fghj`` and
sent ``a`` first; as an integer it is ``0b abcdei fghj`` (``a`` the MSB).

Running disparity (RD) follows IEEE 802.3 clause 36.2.4.4: after a sub-block
it is positive if the sub-block holds more ones than zeros or is ``000111`` /
``0011``, negative if it holds more zeros or is ``111000`` / ``1100``, and
otherwise unchanged. RD- is 0, RD+ is 1.
"""

import numpy as np

from contract.checks import check_choice, check_int

RD_MINUS, RD_PLUS = 0, 1

# 5b/6b: x -> (abcdei for RD-, abcdei for RD+), IEEE 802.3 table 36-1.
_6B = [
    ("100111", "011000"), ("011101", "100010"), ("101101", "010010"), ("110001", "110001"),
    ("110101", "001010"), ("101001", "101001"), ("011001", "011001"), ("111000", "000111"),
    ("111001", "000110"), ("100101", "100101"), ("010101", "010101"), ("110100", "110100"),
    ("001101", "001101"), ("101100", "101100"), ("011100", "011100"), ("010111", "101000"),
    ("011011", "100100"), ("100011", "100011"), ("010011", "010011"), ("110010", "110010"),
    ("001011", "001011"), ("101010", "101010"), ("011010", "011010"), ("111010", "000101"),
    ("110011", "001100"), ("100110", "100110"), ("010110", "010110"), ("110110", "001001"),
    ("001110", "001110"), ("101110", "010001"), ("011110", "100001"), ("101011", "010100"),
]
# 3b/4b: y -> (fghj for RD-, fghj for RD+); y = 7 is the primary D.x.P7.
_4B = [
    ("1011", "0100"), ("1001", "1001"), ("0101", "0101"), ("1100", "0011"),
    ("1101", "0010"), ("1010", "1010"), ("0110", "0110"), ("1110", "0001"),
]
# D.x.A7 replaces D.x.P7 where P7 would make a run of five equal bits
# across the sub-block boundary.
_A7 = ("0111", "1000")
_A7_AFTER_RD_MINUS = (17, 18, 20)
_A7_AFTER_RD_PLUS = (11, 13, 14)


def _rd_after(bits, rd):
    ones = bits.count("1")
    zeros = len(bits) - ones
    if ones > zeros or bits in ("000111", "0011"):
        return RD_PLUS
    if zeros > ones or bits in ("111000", "1100"):
        return RD_MINUS
    return rd


def encode_symbol(byte, rd):
    """Encode one data byte. Returns ``(code, rd_after)``; ``code`` as above."""
    byte = check_int(byte, "Byte", minimum=0, maximum=255)
    rd = check_choice(rd, "Running disparity", (RD_MINUS, RD_PLUS))
    x, y = byte & 0x1F, byte >> 5
    six = _6B[x][rd]
    rd6 = _rd_after(six, rd)
    if y == 7 and ((rd6 == RD_MINUS and x in _A7_AFTER_RD_MINUS)
                   or (rd6 == RD_PLUS and x in _A7_AFTER_RD_PLUS)):
        four = _A7[rd6]
    else:
        four = _4B[y][rd6]
    return int(six + four, 2), _rd_after(four, rd6)


def _tables():
    # ENCODE[rd * 256 + byte] = code | rd_after << 10
    encode = np.zeros(512, dtype=np.uint16)
    # DECODE[rd * 1024 + code] = byte | rd_after << 8, or -1: not a valid
    # data code group for that running disparity (K groups included).
    decode = np.full(2048, -1, dtype=np.int16)
    for rd in (RD_MINUS, RD_PLUS):
        for byte in range(256):
            code, rd_after = encode_symbol(byte, rd)
            encode[rd * 256 + byte] = code | rd_after << 10
            decode[rd * 1024 + code] = byte | rd_after << 8
    return encode, decode


ENCODE, DECODE = _tables()


def decode_symbol(code, rd):
    """Decode one code group. Returns ``(byte, rd_after)`` or ``None`` if invalid."""
    code = check_int(code, "Code group", minimum=0, maximum=1023)
    rd = check_choice(rd, "Running disparity", (RD_MINUS, RD_PLUS))
    v = int(DECODE[rd * 1024 + code])
    if v < 0:
        return None
    return v & 0xFF, v >> 8


def _rows(rows, what, top):
    """A 2-D integer array with values in 0..top (no silent wrap-around by a cast)."""
    a = np.asarray(rows)
    if a.ndim != 2:
        raise ValueError(f"{what} must be a 2-D array, not shape {a.shape!r}")
    if a.dtype.kind not in "iu":
        raise TypeError(f"{what} must hold integers in 0..{top}, not {a.dtype} values")
    if a.size and (a.min() < 0 or a.max() > top):
        bad = a.min() if a.min() < 0 else a.max()
        raise ValueError(f"{what} must hold integers in 0..{top}, not {bad.item()!r}")
    return a.astype(np.uint8 if top == 255 else np.uint16, copy=False)


def encode_rows(byte_rows, rd=RD_MINUS):
    """Encode every row of a ``(n, k)`` uint8 array from RD ``rd``: ``(n, k)`` uint16 codes."""
    check_choice(rd, "Running disparity", (RD_MINUS, RD_PLUS))
    byte_rows = _rows(byte_rows, "Byte rows", 255)
    n, k = byte_rows.shape
    codes = np.empty((n, k), dtype=np.uint16)
    state = np.full(n, rd, dtype=np.uint16)
    for i in range(k):
        v = ENCODE[state * 256 + byte_rows[:, i]]
        codes[:, i] = v & 0x3FF
        state = v >> 10
    return codes


def decode_rows(code_rows, rd=RD_MINUS):
    """Decode every row of ``(n, k)`` codes from RD ``rd``.

    Returns ``(bytes (n, k) uint8, valid (n,) bool)``; a row is valid when
    every code group is a valid data code group for the running disparity
    at its place.
    """
    check_choice(rd, "Running disparity", (RD_MINUS, RD_PLUS))
    code_rows = _rows(code_rows, "Code rows", 1023).astype(np.int64)
    n, k = code_rows.shape
    out = np.empty((n, k), dtype=np.uint8)
    valid = np.ones(n, dtype=bool)
    state = np.full(n, rd, dtype=np.int64)
    for i in range(k):
        v = DECODE[state * 1024 + code_rows[:, i]]
        bad = v < 0
        valid &= ~bad
        out[:, i] = v & 0xFF
        state = (v >> 8) & 1
    return out, valid
