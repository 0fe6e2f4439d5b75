"""The packet model's contract (``docs/link.md``)."""

import re

import numpy as np
import pytest
from amaranth.lib.crc import catalog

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
    with pytest.raises(ValueError, match=r"^Packet bits must be 0 or 1, not 2$"):
        decode_packet(np.full(PACKET_BITS, 2, np.uint8))


@pytest.mark.parametrize("value, error, shown", [
    (256, ValueError, "256"), (257, ValueError, "257"), (-1, ValueError, "-1"),
    (0.5, ValueError, "0.5"), (1.7, ValueError, "1.7"), (float("nan"), ValueError, "nan"),
    (2.0, ValueError, "2.0"), ("1", TypeError, "'1'"), (None, TypeError, "None"),
])
def test_a_bit_that_is_not_exactly_0_or_1_is_refused(value, error, shown):
    # A uint8 cast would have made 256 a 0, 257 and 1.7 a 1: the check comes first.
    bits = encode_packet(0x0123456789ABCDEF).astype(object)
    bits[40] = value
    for row in (bits, bits.tolist()):
        with pytest.raises(error, match=rf"^Packet bits must be 0 or 1, not {re.escape(shown)}$"):
            decode_packet(row)
    if not isinstance(value, (str, type(None))):
        with pytest.raises(error, match=rf"^Packet bits must be 0 or 1, not {re.escape(shown)}$"):
            decode_packets(np.array([bits.tolist()], dtype=np.float64 if isinstance(value, float)
                                    else np.int64))


def test_bits_as_ints_bools_or_exact_floats_decode_alike():
    p = 0x0123456789ABCDEF
    bits = encode_packet(p)
    for row in (bits.astype(np.int64), bits.astype(bool), bits.astype(np.float64), bits.tolist(),
                [bool(b) for b in bits], [float(b) for b in bits]):
        assert decode_packet(row) == (p, "ok")


def test_decode_packet_of_a_string_or_a_matrix_is_an_error():
    with pytest.raises(TypeError, match=r"^Packet bits must be 0 or 1, not '0101'$"):
        decode_packet("0101")
    with pytest.raises(ValueError, match=r"^A packet must be a 1-D array of bits, not shape \(2, 123\)$"):
        decode_packet(encode_packets([1, 2]))


@pytest.mark.parametrize("payloads, error, message", [
    (5, TypeError, "Payloads must be a 1-D sequence of integers, not 5"),
    ("abc", TypeError, "Payloads must be a 1-D sequence of integers, not 'abc'"),
    (b"ab", TypeError, "Payloads must be a 1-D sequence of integers, not b'ab'"),
    (np.uint64(3), TypeError, "Payloads must be a 1-D sequence of integers, not np.uint64(3)"),
    (np.zeros((2, 3), np.uint64), ValueError,
     "Payloads must be a 1-D sequence of integers, not an array of shape (2, 3)"),
    ([[1, 2], [3, 4]], ValueError, "Payloads must be a 1-D sequence of integers, not [[1, 2], [3, 4]]"),
    ([1, True], TypeError, "Payload must be an integer in 0..2**64-1, not True"),
    ([1.0], TypeError, "Payload must be an integer in 0..2**64-1, not 1.0"),
    (["1"], TypeError, "Payload must be an integer in 0..2**64-1, not '1'"),
    ([1 << 64], ValueError, "Payload must be an integer in 0..2**64-1, not 18446744073709551616"),
    (np.array([-3, 4]), ValueError, "Payload must be an integer in 0..2**64-1, not -3"),
])
def test_encode_packets_refuses_what_is_not_a_1d_sequence_of_payloads(payloads, error, message):
    with pytest.raises(error, match=f"^{re.escape(message)}$"):
        encode_packets(payloads)


def test_encode_packet_of_a_string_or_a_float_is_an_error():
    with pytest.raises(TypeError, match=r"^Payload must be an integer in 0\.\.2\*\*64-1, not 'abc'$"):
        encode_packet("abc")
    with pytest.raises(TypeError, match=r"^Payload must be an integer in 0\.\.2\*\*64-1, not 2\.0$"):
        encode_packet(2.0)


def test_format_version_2_carries_a_crc12_of_the_data_in_the_reserved_bits():
    # Bits 52..63 are CRC-12/CDMA2000 of bits 51..0 (MSB first), from amaranth's catalogue.
    ref = catalog.CRC12_CDMA2000(data_width=1)
    data = [0, 1, 0x0123456789ABC, (1 << 52) - 1]
    bits = encode_packets(data, version=2)
    got, status = decode_packets(bits, version=2)
    assert got.tolist() == data and not status.any()
    thesis_view, _ = decode_packets(bits)  # the thesis decoder sees the 64-bit payload
    for d, full in zip(data, thesis_view.tolist()):
        assert full == d | ref.compute([(d >> (51 - i)) & 1 for i in range(52)]) << 52


def test_format_version_2_drops_a_payload_whose_reserved_check_fails():
    d = 0x0123456789ABC
    good = encode_packet(d, version=2)
    payload, _ = decode_packet(good)  # the thesis decoder sees the 64-bit payload
    wrong = encode_packet(payload ^ (1 << 60))  # passes the link's checks, not the extra one
    assert decode_packet(wrong)[1] == "ok"
    assert decode_packet(wrong, version=2) == (None, "check")


def test_format_version_is_1_or_2():
    with pytest.raises(ValueError, match=r"^Format version must be one of 1, 2, not 3$"):
        encode_packets([1], version=3)
    with pytest.raises(ValueError, match=r"^Format version must be one of 1, 2, not True$"):
        decode_packets(encode_packets([1]), version=True)
    with pytest.raises(ValueError, match=r"^Payload must be an integer in 0\.\.2\*\*52-1, not 4503599627370496$"):
        encode_packets([1 << 52], version=2)
