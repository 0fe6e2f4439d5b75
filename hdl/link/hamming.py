"""Hamming index arithmetic shared by the link transmitter and receiver.

Numbering of ``docs/link.md``: BODY bit ``j`` carries the ``j``-th index in
1..107 that is not a power of two; check bit ``p_k`` carries ``2**k``.
"""

BODY_BITS = 100
CHECK_BITS = 7
PROTECTED_BITS = 107


def body_indices():
    return [i for i in range(1, PROTECTED_BITS + 1) if i & (i - 1)][:BODY_BITS]


def wire_indices():
    """Hamming index of each protected bit in wire order (BODY, then p0..p6)."""
    return body_indices() + [1 << k for k in range(CHECK_BITS)]
