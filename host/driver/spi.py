"""The real-time port's SPI frame, for a controller (``docs/spi-frame.md``).

One SPI transaction per control sample (mode 0, MSB first, at most
f_clk / 4) sends one downlink packet and reads back the newest uplink::

    from host.driver import spi
    miso = spidev.xfer2(list(spi.mosi_bytes(amplitudes=(100, 0, -100), enables=(1, 0, 1))))
    frame = spi.parse(bytes(miso))   # positions, enabled, watchdog, age, uplink_lost, ...

The bit layout is ``host.ground.spi_frame`` (``mosi_word``, ``parse_miso``);
the payload fields ``contract.payload``; the link status bits the register
map's ``link_status`` fields (the design puts the same bits in both).
"""

from contract import regmap as rm
from contract.payload import DOWNLINK, MOTORS, UPLINK, pack, unpack
from host.ground.spi_frame import AGE_NONE, DOWNLINK_BITS, FRAME_BITS, mosi_word, parse_miso

from .client import CLK_HZ, _downlink_values

__all__ = ["FRAME_BYTES", "MIN_BYTES", "downlink_payload", "mosi_bytes", "parse"]

#: A whole frame (128 bits).
FRAME_BYTES = FRAME_BITS // 8
#: The shortest frame that carries the downlink payload and the uplink age (96 bits).
MIN_BYTES = (DOWNLINK_BITS + 32) // 8


def downlink_payload(amplitudes=(0, 0, 0), enables=(0, 0, 0), homing=False):
    """The 64-bit downlink payload (``contract.payload.DOWNLINK``), checked."""
    return pack(DOWNLINK, **_downlink_values(amplitudes, enables, homing))


def mosi_bytes(amplitudes=(0, 0, 0), enables=(0, 0, 0), homing=False, nbytes=FRAME_BYTES):
    """The MOSI bytes of one frame, first byte first (each MSB first)."""
    if not isinstance(nbytes, int) or isinstance(nbytes, bool) or not MIN_BYTES <= nbytes <= FRAME_BYTES:
        raise ValueError(f"Frame length must be an integer in {MIN_BYTES}..{FRAME_BYTES} bytes, not {nbytes!r}")
    word = mosi_word(downlink_payload(amplitudes, enables, homing))
    return word.to_bytes(FRAME_BYTES, "big")[:nbytes]


def parse(miso, clk_hz=CLK_HZ):
    """The fields of a frame's MISO bytes (12 to 16 of them).

    Returns
    -------
    dict
        ``positions``, ``enabled``, ``watchdog`` (the uplink payload),
        ``age_cycles`` (``None``: no uplink yet), ``age_us``, ``uplink_lost``,
        ``tx_busy``, ``slow``, ``cut_short`` (counters' low 8 bits; only
        in a 16-byte frame), as of the frame's start.
    """
    miso = bytes(miso)
    if not MIN_BYTES <= len(miso) <= FRAME_BYTES:
        raise ValueError(f"MISO must be {MIN_BYTES}..{FRAME_BYTES} bytes, not {len(miso)}")
    f = parse_miso(int.from_bytes(miso, "big"), 8 * len(miso))
    up = unpack(UPLINK, f["uplink"])
    age = None if f["age"] == AGE_NONE else f["age"]
    out = {"positions": [up[f"position{i}"] for i in range(MOTORS)],
           "enabled": [bool(up[f"enabled{i}"]) for i in range(MOTORS)], "watchdog": bool(up["watchdog"]),
           "age_cycles": age, "age_us": None if age is None else age * 1e6 / clk_hz}
    if len(miso) == FRAME_BYTES:
        status = rm.regmap()["link_status"]
        out.update({fl.name: bool(fl.decode(f["link_status"])) for fl in status.fields})
        out.update(slow=f["slow"], cut_short=f["cut_short"])
    return out
