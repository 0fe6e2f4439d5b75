"""Bit-exact model of the real-time link (wire format: ``docs/link.md``)."""

from .packet import (
    BODY_BITS, CHECK_BITS, LINK_VERSION, PACKET_BITS, PROTECTED_BITS, START, START_BITS,
    STATUSES, decode_packet, decode_packets, encode_packet, encode_packets,
)

__all__ = [
    "BODY_BITS", "CHECK_BITS", "LINK_VERSION", "PACKET_BITS", "PROTECTED_BITS", "START",
    "START_BITS", "STATUSES", "decode_packet", "decode_packets", "encode_packet", "encode_packets",
]
