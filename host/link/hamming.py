"""Hamming check bits over BODY + CHECK (107 bits), as fixed by ``docs/link.md``.

The 107 protected bits carry indices 1..107. Check bit ``p_k`` has index
``2**k``; BODY bit ``j`` (transmission order) has the ``j``-th index that is
not a power of two (3, 5, 6, 7, 9, ...). CHECK is sent ``p0`` first, after
BODY.
"""

import numpy as np

BODY_BITS = 100
CHECK_BITS = 7
PROTECTED_BITS = BODY_BITS + CHECK_BITS

#: Hamming index of BODY bit j.
BODY_INDEX = np.array([i for i in range(1, PROTECTED_BITS + 1) if i & (i - 1)][:BODY_BITS],
                      dtype=np.uint8)
#: Hamming index of each of the 107 protected bits in wire order.
WIRE_INDEX = np.concatenate([BODY_INDEX, 1 << np.arange(CHECK_BITS, dtype=np.uint8)])
#: Wire position of each Hamming index (index 0 unused: -1).
POSITION_OF_INDEX = np.full(128, -1, dtype=np.int16)
POSITION_OF_INDEX[WIRE_INDEX] = np.arange(PROTECTED_BITS)


def _byte_tables(index):
    """XOR-of-indices of the set bits of each packed byte, per byte position."""
    nbytes = (len(index) + 7) // 8
    padded = np.zeros(nbytes * 8, dtype=np.uint8)
    padded[:len(index)] = index
    tables = np.zeros((nbytes, 256), dtype=np.uint8)
    for pos in range(nbytes):
        for value in range(256):
            acc = 0
            for bit in range(8):  # np.packbits is big-endian within a byte
                if value & (0x80 >> bit):
                    acc ^= int(padded[pos * 8 + bit])
            tables[pos, value] = acc
    return tables


_BODY_TABLES = _byte_tables(BODY_INDEX)
_WIRE_TABLES = _byte_tables(WIRE_INDEX)


def _xor_index(bit_rows, tables, width, what):
    from .packet import as_bits  # packet imports this module

    bits = as_bits(bit_rows, what)
    if bits.ndim != 2 or bits.shape[1] != width:
        raise ValueError(f"{what} must be an (n, {width}) array of bits, not shape {bits.shape!r}")
    packed = np.packbits(bits, axis=1)
    acc = np.zeros(packed.shape[0], dtype=np.uint8)
    for pos in range(packed.shape[1]):
        acc ^= tables[pos][packed[:, pos]]
    return acc


def check_bits(body_rows):
    """The 7 check bits (as an int ``p0 + 2 p1 + ...``) of each ``(n, 100)`` BODY row."""
    return _xor_index(body_rows, _BODY_TABLES, BODY_BITS, "BODY rows")


def syndrome(protected_rows):
    """Syndrome of each ``(n, 107)`` BODY + CHECK row (0: no error seen)."""
    return _xor_index(protected_rows, _WIRE_TABLES, PROTECTED_BITS, "Protected rows")
