"""The link's wire format (``docs/link.md``), shared by transmitter and receiver.

A packet is 123 bits: 16 START, 100 BODY (the 8b10b code groups of 8
payload bytes and 2 CRC-16/USB bytes, least significant byte first) and 7
CHECK bits (Hamming). Numbering of ``docs/link.md``: BODY bit ``j`` carries
the ``j``-th Hamming index in 1..107 that is not a power of two; check bit
``p_k`` carries ``2**k``.
"""

from amaranth.lib import data

#: START pattern, sent most significant bit first.
START = 0xAAFE
START_BITS = 16
#: START in wire order: bit i is the i-th bit sent.
START_WIRE = int(f"{START:016b}"[::-1], 2)
PAYLOAD_BITS = 64
CRC_BITS = 16
#: Code groups in BODY: 8 payload bytes, then 2 CRC bytes.
GROUPS = (PAYLOAD_BITS + CRC_BITS) // 8
BODY_BITS = 10 * GROUPS
CHECK_BITS = 7
PROTECTED_BITS = BODY_BITS + CHECK_BITS
PACKET_BITS = START_BITS + PROTECTED_BITS

assert (BODY_BITS, PROTECTED_BITS, PACKET_BITS) == (100, 107, 123)

#: A received packet: the 64-bit payload and whether a bit of it was corrected.
PacketLayout = data.StructLayout({"data": PAYLOAD_BITS, "corrected": 1})


def body_indices():
    """Hamming index of each BODY bit, in wire order."""
    return [i for i in range(1, PROTECTED_BITS + 1) if i & (i - 1)][:BODY_BITS]


def wire_indices():
    """Hamming index of each protected bit in wire order (BODY, then p0..p6)."""
    return body_indices() + [1 << k for k in range(CHECK_BITS)]
