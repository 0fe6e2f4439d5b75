"""CRC, 8b10b and Hamming against independent data."""

import numpy as np
import pytest
from amaranth.lib.crc import catalog

from host.link import crc, hamming, line8b10b

# IEEE 802.3 clause 36, table 36-1a: data code groups, written abcdei fghj.
IEEE_CODE_GROUPS = {
    # name: (octet, RD-, RD+)
    "D0.0": (0x00, "100111 0100", "011000 1011"),
    "D1.0": (0x01, "011101 0100", "100010 1011"),
    "D3.0": (0x03, "110001 1011", "110001 0100"),
    "D7.0": (0x07, "111000 1011", "000111 0100"),
    "D10.2": (0x4A, "010101 0101", "010101 0101"),
    "D16.2": (0x50, "011011 0101", "100100 0101"),
    "D5.6": (0xC5, "101001 0110", "101001 0110"),
    "D21.5": (0xB5, "101010 1010", "101010 1010"),
    "D11.7": (0xEB, "110100 1110", "110100 1000"),
    "D17.7": (0xF1, "100011 0111", "100011 0001"),
    "D20.7": (0xF4, "001011 0111", "001011 0001"),
    "D23.7": (0xF7, "111010 0001", "000101 1110"),
    "D28.5": (0xBC, "001110 1010", "001110 1010"),
    "D31.7": (0xFF, "101011 0001", "010100 1110"),
}
# K code groups (never valid in a packet), RD- forms.
IEEE_K_GROUPS = ["001111 0100", "001111 1010", "001111 1000", "111010 1000"]


def test_crc16_usb_check_value_is_0xb4c8():
    assert crc.crc16_usb(b"123456789") == 0xB4C8


def test_crc16_usb_matches_amaranth_catalog():
    rng = np.random.default_rng(0)
    ref = catalog.CRC16_USB()
    rows = rng.integers(0, 256, size=(200, 8), dtype=np.uint8)
    got = crc.crc16_usb_rows(rows)
    for row, value in zip(rows, got):
        assert int(value) == ref.compute(bytes(row))


@pytest.mark.parametrize("name", sorted(IEEE_CODE_GROUPS))
def test_8b10b_matches_ieee_table(name):
    octet, minus, plus = IEEE_CODE_GROUPS[name]
    for rd, text in ((0, minus), (1, plus)):
        code, _ = line8b10b.encode_symbol(octet, rd)
        assert f"{code:010b}" == text.replace(" ", ""), f"{name} RD{'-+'[rd]}"
        assert line8b10b.decode_symbol(code, rd)[0] == octet


def test_8b10b_every_code_group_is_balanced_and_runs_are_short():
    seen = {0: set(), 1: set()}
    for rd in (0, 1):
        for b in range(256):
            code, rd_after = line8b10b.encode_symbol(b, rd)
            ones = bin(code).count("1")
            assert ones in (4, 5, 6)
            # disparity drives RD: +2 only from RD-, -2 only from RD+
            if ones == 6:
                assert rd == 0 and rd_after == 1
            if ones == 4:
                assert rd == 1 and rd_after == 0
            assert code not in seen[rd]
            seen[rd].add(code)
    # a long random stream holds no run longer than 5
    rng = np.random.default_rng(1)
    codes = line8b10b.encode_rows(rng.integers(0, 256, size=(1, 5000), dtype=np.uint8))[0]
    s = "".join(f"{int(c):010b}" for c in codes)
    assert "000000" not in s and "111111" not in s


def test_8b10b_rejects_k_groups_and_wrong_disparity():
    for text in IEEE_K_GROUPS:
        assert line8b10b.decode_symbol(int(text.replace(" ", ""), 2), 0) is None
    code, _ = line8b10b.encode_symbol(0x00, 0)  # D0.0 RD- has disparity +2
    assert line8b10b.decode_symbol(code, 1) is None


def test_hamming_indices_follow_the_spec():
    assert hamming.BODY_INDEX[:6].tolist() == [3, 5, 6, 7, 9, 10]
    assert hamming.BODY_INDEX[-1] == 107
    assert sorted(hamming.WIRE_INDEX.tolist()) == list(range(1, 108))


def test_8b10b_rejects_bad_byte():
    with pytest.raises(ValueError, match=r"^Byte must be an integer in 0\.\.255, not 256$"):
        line8b10b.encode_symbol(256, 0)
