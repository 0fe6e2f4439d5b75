"""The packet model's contract (``docs/link.md``)."""

import numpy as np
import pytest

from host.link import STATUSES, decode_packet, decode_packets, encode_packet, encode_packets
from host.link.packet import PACKET_BITS

CORNERS = [0, (1 << 64) - 1, 0xAAAAAAAAAAAAAAAA, 0x5555555555555555]


def test_packet_is_123_bits_and_starts_with_0xaafe():
    bits = encode_packet(0x0123456789ABCDEF)
    assert bits.shape == (123,) and bits.dtype == np.uint8
    assert "".join(map(str, bits[:16])) == "1010101011111110"


def test_body_is_8b10b_of_payload_then_crc_little_endian():
    bits = encode_packet(0)
    # b0 = 0x00 from RD- is D0.0 = 100111 0100
    assert "".join(map(str, bits[16:26])) == "1001110100"


@pytest.mark.parametrize("payload", CORNERS + [0x0123456789ABCDEF])
def test_clean_packet_decodes_ok(payload):
    assert decode_packet(encode_packet(payload)) == (payload, "ok")
    assert decode_packet(encode_packet(payload)[16:]) == (payload, "ok")


def test_single_bit_error_at_every_protected_position_is_corrected():
    p = 0x0123456789ABCDEF
    bits = encode_packet(p)
    for i in range(16, 123):
        b = bits.copy()
        b[i] ^= 1
        assert decode_packet(b) == (p, "corrected"), i


def test_double_errors_are_mostly_caught_and_counted():
    rng = np.random.default_rng(3)
    p = rng.integers(0, 2**63, size=20000, dtype=np.uint64)
    bits = encode_packets(p)
    rows = np.arange(p.size)
    first = rng.integers(16, 123, size=p.size)
    second = 16 + (first - 16 + rng.integers(1, 107, size=p.size)) % 107  # never the same bit
    bits[rows, first] ^= 1
    bits[rows, second] ^= 1
    got, status = decode_packets(bits)
    accepted = status <= 1
    # a double error is never "ok", and nearly never passes all three checks
    assert not np.any(status == 0)
    assert np.count_nonzero(accepted & (got != p)) <= 2
    assert set(np.unique(status)) <= {1, 2, 3, 4}


def test_vectorised_and_scalar_agree():
    rng = np.random.default_rng(4)
    p = rng.integers(0, 2**63, size=50, dtype=np.uint64)
    bits = encode_packets(p)
    bits[rng.random(bits.shape) < 0.01] ^= 1
    got, status = decode_packets(bits)
    for row, g, s in zip(bits, got, status):
        payload, name = decode_packet(row)
        assert name == STATUSES[s]
        assert payload == (int(g) if s <= 1 else None)


def test_bad_inputs_give_clear_errors():
    with pytest.raises(ValueError, match=r"^Payload must be an integer in 0\.\.2\*\*64-1, not -1$"):
        encode_packet(-1)
    with pytest.raises(ValueError, match=r"^Packets must be an \(n, 123\) or \(n, 107\) array"):
        decode_packets(np.zeros((2, 100), np.uint8))
    with pytest.raises(ValueError, match=r"^Packet bits must be 0 or 1$"):
        decode_packet(np.full(PACKET_BITS, 2, np.uint8))
