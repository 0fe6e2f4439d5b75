"""Packet encoder and decoder of the real-time link, scalar and vectorised.

A packet is 123 bits in wire order: START (16), BODY (ten 8b10b code groups
of payload bytes b0..b7 and CRC bytes c0, c1) and CHECK (7 Hamming bits).
See ``docs/link.md`` for the full wire format.
"""

import numpy as np

from . import hamming, line8b10b
from .crc import crc16_usb_rows

#: Bumped on any change of the wire format (``docs/link.md``).
LINK_VERSION = 1

START_BITS = 16
BODY_BITS = hamming.BODY_BITS
CHECK_BITS = hamming.CHECK_BITS
PROTECTED_BITS = hamming.PROTECTED_BITS
PACKET_BITS = START_BITS + PROTECTED_BITS  # 123
#: START, 0xAAFE, sent MSB first.
START = 0xAAFE
START_ARRAY = np.array([(START >> (15 - i)) & 1 for i in range(16)], dtype=np.uint8)

#: Decoder statuses, in the order the receiver checks them.
STATUSES = ("ok", "corrected", "ecc", "code", "crc")
OK, CORRECTED, ECC, CODE, CRC = range(5)

_PAYLOAD_MAX = (1 << 64) - 1
_SHIFTS10 = np.arange(9, -1, -1, dtype=np.uint16)
_BYTE_SHIFTS = np.arange(0, 64, 8, dtype=np.uint64)


def _payload_array(payloads):
    if isinstance(payloads, np.ndarray) and payloads.dtype == np.uint64:
        return payloads.ravel()
    values = list(payloads) if not isinstance(payloads, np.ndarray) else payloads.ravel().tolist()
    for p in values:
        if not isinstance(p, (int, np.integer)) or isinstance(p, bool) or not 0 <= int(p) <= _PAYLOAD_MAX:
            raise ValueError(f"Payload must be an integer in 0..2**64-1, not {p!r}")
    return np.array([int(p) for p in values], dtype=np.uint64)


def encode_packets(payloads):
    """Encode many payloads: ``(n,)`` uint64 (or ints) -> ``(n, 123)`` uint8 bits."""
    p = _payload_array(payloads)
    n = p.shape[0]
    data = ((p[:, None] >> _BYTE_SHIFTS[None, :]) & np.uint64(0xFF)).astype(np.uint8)
    crc = crc16_usb_rows(data)
    body_bytes = np.empty((n, 10), dtype=np.uint8)
    body_bytes[:, :8] = data
    body_bytes[:, 8] = crc & 0xFF
    body_bytes[:, 9] = crc >> 8
    codes = line8b10b.encode_rows(body_bytes, line8b10b.RD_MINUS)
    body = ((codes[:, :, None] >> _SHIFTS10[None, None, :]) & 1).astype(np.uint8).reshape(n, BODY_BITS)
    checks = hamming.check_bits(body)
    out = np.empty((n, PACKET_BITS), dtype=np.uint8)
    out[:, :START_BITS] = START_ARRAY
    out[:, START_BITS:START_BITS + BODY_BITS] = body
    out[:, START_BITS + BODY_BITS:] = (checks[:, None] >> np.arange(CHECK_BITS, dtype=np.uint8)) & 1
    return out


def encode_packet(payload):
    """Encode one 64-bit payload: ``numpy.ndarray`` of 123 uint8 bits in wire order."""
    return encode_packets([payload])[0]


def _codes_from_bits(protected):
    """Ten 10-bit code groups per row from ``(n, 107)`` bits (``a`` as MSB)."""
    n = protected.shape[0]
    packed = np.zeros((n, 16), dtype=np.uint8)
    packed[:, :13] = np.packbits(protected[:, :BODY_BITS], axis=1)
    words = packed.view(">u8").astype(np.uint64)  # bits 0..63 and 64..127, first bit as MSB
    hi, lo = words[:, 0], words[:, 1]
    codes = np.empty((n, 10), dtype=np.int64)
    mask = np.uint64(0x3FF)
    for g in range(6):  # bits 10 g .. 10 g + 9 lie in hi
        codes[:, g] = ((hi >> np.uint64(54 - 10 * g)) & mask).astype(np.int64)
    codes[:, 6] = (((hi & np.uint64(0xF)) << np.uint64(6)) | (lo >> np.uint64(58))).astype(np.int64)
    for g in range(7, 10):
        codes[:, g] = ((lo >> np.uint64(118 - 10 * g)) & mask).astype(np.int64)
    return codes


def decode_packets(bits):
    """Decode many packets.

    Parameters
    ----------
    bits : array_like, shape (n, 123) or (n, 107)
        Received bits in wire order, with or without START. START is framing:
        the receiver's START detector decides where a packet begins, so the
        decoder does not look at those 16 bits.

    Returns
    -------
    payloads : numpy.ndarray of uint64, shape (n,)
        Decoded payload where the status is ``ok`` or ``corrected``, else 0.
    status : numpy.ndarray of uint8, shape (n,)
        Index into :data:`STATUSES`.
    """
    bits = np.asarray(bits)
    if bits.ndim != 2 or bits.shape[1] not in (PACKET_BITS, PROTECTED_BITS):
        raise ValueError(f"Packets must be an (n, {PACKET_BITS}) or (n, {PROTECTED_BITS}) "
                         f"array of bits, not shape {bits.shape!r}")
    protected = bits[:, -PROTECTED_BITS:]
    if protected.dtype != np.uint8:
        protected = protected.astype(np.uint8)
    if protected.size and protected.max() > 1:
        raise ValueError("Packet bits must be 0 or 1")
    n = protected.shape[0]
    status = np.full(n, OK, dtype=np.uint8)

    s = hamming.syndrome(protected)
    flip = hamming.POSITION_OF_INDEX[s]
    bad_ecc = s > PROTECTED_BITS
    fix = np.nonzero((s != 0) & ~bad_ecc)[0]
    if fix.size:
        protected = protected.copy()
        protected[fix, flip[fix]] ^= 1
        status[fix] = CORRECTED

    data, code_ok = line8b10b.decode_rows(_codes_from_bits(protected), line8b10b.RD_MINUS)
    crc = crc16_usb_rows(data[:, :8])
    crc_ok = crc == (data[:, 8].astype(np.uint16) | (data[:, 9].astype(np.uint16) << 8))

    status[~crc_ok] = CRC
    status[~code_ok] = CODE
    status[bad_ecc] = ECC
    payloads = (data[:, :8].astype(np.uint64) << _BYTE_SHIFTS[None, :]).sum(axis=1, dtype=np.uint64)
    payloads[status > CORRECTED] = 0
    return payloads, status


def decode_packet(bits):
    """Decode one packet of 123 bits (or the 107 after START).

    Returns ``(payload, status)``: ``payload`` an int, or ``None`` when the
    packet is dropped; ``status`` one of ``"ok" | "corrected" | "ecc" |
    "code" | "crc"``.
    """
    bits = np.asarray(bits)
    if bits.ndim != 1:
        raise ValueError(f"A packet must be a 1-D array of bits, not shape {bits.shape!r}")
    payloads, status = decode_packets(bits[None, :])
    st = STATUSES[int(status[0])]
    return (int(payloads[0]) if st in ("ok", "corrected") else None), st
