"""Driver checks that hold on any transport: the host model (``FakeTransport``),
the simulated design (``CocotbTransport``) and a board on its serial port.

Each takes a connected :class:`host.driver.Driver` and raises
``AssertionError`` on a failure. They assume nothing about the design's
state beyond what they set, and put back what they change, so they can
run on a board in use (with the motors unpowered: they write the
downlink registers, never ``send``).
"""

from contract import regmap as rm
from host.driver import NackError

__all__ = ["identity", "round_trip", "refusals", "garbage_before_a_command", "ALL"]

#: ASCII "MLCG": the constant of docs/regmap.md, typed here as the reference.
GROUND_ID = 0x4D4C4347


def identity(d):
    """``id`` reads "MLCG", ``version`` is the map's major version, and each
    acknowledged command counts once in ``proto_ok`` (a read counts its own ack)."""
    assert d.read("id") == GROUND_ID, hex(d.read("id"))
    assert d.version[0] == 1, d.version
    a = d.read("proto_ok")
    b = d.read("proto_ok")
    assert (b - a) % (1 << 16) == 1, (a, b)


def round_trip(d):
    """Registers written by name read back by name; a field write keeps the
    other fields of its register; a burst write is one command."""
    saved = d.read_registers("downlink_amplitude0", "downlink_flags")
    saved_timeout = d.read("uplink_timeout")
    saved_config = d.read("link_config")
    try:
        d.set_downlink(amplitudes=(-32768, 32767, -2), enables=(1, 0, 1), homing=True)
        assert d.downlink() == {"amplitudes": [-32768, 32767, -2], "enables": [True, False, True],
                                "homing": True}, d.downlink()
        assert d.read("downlink_amplitude0") == 0x8000 and d.read("downlink_amplitude2") == 0xFFFE
        assert d.read("downlink_flags") == 0b1101
        d.configure(uplink_timeout=12345)
        assert d.read_fields("uplink_timeout") == {"cycles": 12345}
        d.write_fields("link_config", tx_free=0, source=1)
        d.write_fields("link_config", tx_free=0)          # source kept
        assert d.read_fields("link_config") == {"tx_free": 0, "source": 1}
        assert d.config()["source"] == "registers" and d.config()["uplink_timeout"] == 12345
    finally:
        d.write_block("downlink_amplitude0", list(saved.values()))
        d.write("uplink_timeout", saved_timeout)
        d.write("link_config", saved_config)
    assert d.read("link_config") == saved_config


def refusals(d):
    """What the design refuses is an error naming the register and the nack,
    and is not retried."""
    retries = d.stats["retries"]
    for op, index, count, words, status in (
            (rm.WRITE, d.map["uplink_age"].index, 1, [0], "READ_ONLY"),
            (rm.READ, len(d.map) - 1, 2, (), "BAD_ADDRESS")):
        try:
            d.transact(op, index, count, words)
        except NackError as e:
            assert e.status == status, (e.status, status)
        else:
            raise AssertionError(f"no nack {status}")
    assert d.stats["retries"] == retries


def garbage_before_a_command(d):
    """A SYNC in garbage starts a false frame that eats the next command: the
    design nacks it (SHORT, after its frame timeout), the driver retries on
    a quiet line and gets its reply."""
    retries, short = d.stats["retries"], d.read("proto_short")
    d.transport.write(bytes([rm.SYNC, rm.WRITE, 0x00]))    # COUNT will be the command's SYNC
    assert d.read("id") == GROUND_ID
    assert d.stats["retries"] == retries + 1, d.stats
    assert (d.read("proto_short") - short) % (1 << 16) == 1


ALL = (identity, round_trip, refusals, garbage_before_a_command)
