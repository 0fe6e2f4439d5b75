"""The SPI frame helper against the frame of docs/spi-frame.md, written out
byte by byte here (MOSI: downlink bits 63..0 then zeros; MISO: uplink
bits 63..0, age 31..0, cut_short, slow, link_status 15..0)."""

import pytest

from host.driver import spi


def test_mosi_is_the_downlink_payload_msb_first_then_zeros():
    # amplitude0 = 1, amplitude1 = -1, amplitude2 = 0x1234, enable0, enable2, homing
    frame = spi.mosi_bytes(amplitudes=(1, -1, 0x1234), enables=(1, 0, 1), homing=True)
    assert frame == bytes.fromhex("000d1234ffff0001") + bytes(8)
    assert spi.mosi_bytes(nbytes=12) == bytes(12)
    assert spi.downlink_payload(amplitudes=(0, 0, -32768)) == 0x8000 << 32


def test_miso_fields():
    uplink = 5 | 6 << 20 | 7 << 40 | 1 << 60 | 1 << 63        # positions 5, 6, 7; enabled0; watchdog
    miso = uplink.to_bytes(8, "big") + (24756).to_bytes(4, "big") + bytes([2, 3, 0x00, 0x01])
    assert spi.parse(miso) == {"positions": [5, 6, 7], "enabled": [True, False, False], "watchdog": True,
                               "age_cycles": 24756, "age_us": pytest.approx(1000.0), "uplink_lost": True,
                               "tx_busy": False, "slow": 3, "cut_short": 2}
    short = spi.parse(miso[:12])
    assert "slow" not in short and short["age_cycles"] == 24756


def test_no_uplink_yet_is_an_age_of_none():
    f = spi.parse(bytes(8) + b"\xff" * 4 + bytes(4))
    assert f["age_cycles"] is None and f["age_us"] is None


@pytest.mark.parametrize("call, message", [
    (lambda: spi.mosi_bytes(nbytes=8), "Frame length must be an integer in 12..16 bytes, not 8"),
    (lambda: spi.parse(bytes(17)), "MISO must be 12..16 bytes, not 17"),
    (lambda: spi.mosi_bytes(amplitudes=(40000, 0, 0)), "Field amplitude0 must be an integer in -32768..32767, not 40000"),
])
def test_bad_frames(call, message):
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == message
