"""The register protocol's frames, bit-exact (``docs/regmap.md``).

Command (host -> ground design)::

    SYNC CMD ADDR COUNT [DATA: COUNT x 4 bytes, writes only] CRC_HI CRC_LO

Reply (ground design -> host)::

    SYNC CMD|0x80 ADDR COUNT STATUS [DATA: COUNT x 4 bytes, acked reads only] CRC_HI CRC_LO

Words are big-endian; the CRC is CRC-16/IBM-3740 over every byte after
SYNC, high byte first. The constants come from :mod:`contract.regmap`;
the CRC is computed here from its definition (a table), independently of
the gateware's ``amaranth.lib.crc``.
"""

from contract import regmap as rm
from contract.checks import check_int

__all__ = ["crc16", "ProtocolError", "Reply", "encode_command", "read_command", "write_command",
           "encode_reply", "decode_reply", "ReplyParser"]

_POLY, _INIT = 0x1021, 0xFFFF


def _table():
    out = []
    for n in range(256):
        c = n << 8
        for _ in range(8):
            c = ((c << 1) ^ _POLY) if c & 0x8000 else c << 1
        out.append(c & 0xFFFF)
    return out


_TABLE = _table()


def crc16(data, crc=_INIT):
    """CRC-16/IBM-3740 of ``data`` (check value 0x29B1 over b"123456789")."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"Data must be bytes-like, not {data!r}")
    for b in bytes(data):
        crc = ((crc << 8) & 0xFFFF) ^ _TABLE[((crc >> 8) ^ b) & 0xFF]
    return crc


class ProtocolError(ValueError):
    """A reply that is not a well-formed frame (bad SYNC, CRC, length, echo)."""


class Reply:
    """A decoded reply: the echoed command, its status and the words read."""

    __slots__ = ("cmd", "addr", "count", "status", "words")

    def __init__(self, cmd, addr, count, status, words=()):
        self.cmd, self.addr, self.count, self.status = cmd, addr, count, status
        self.words = tuple(words)

    @property
    def op(self):
        return self.cmd & rm.OP_MASK

    @property
    def tag(self):
        return (self.cmd >> rm.TAG_SHIFT) & rm.TAG_MASK

    @property
    def ok(self):
        return self.status == rm.STATUS["OK"]

    @property
    def error(self):
        """The status name (``"OK"``, ``"BAD_CRC"``, ...; ``"0x.."`` if unknown)."""
        return rm.STATUS_NAMES.get(self.status, f"0x{self.status:02X}")

    def __eq__(self, other):
        return isinstance(other, Reply) and all(getattr(self, k) == getattr(other, k)
                                                for k in self.__slots__)

    def __repr__(self):
        words = ", ".join(f"0x{w:08X}" for w in self.words)
        return (f"Reply(cmd=0x{self.cmd:02X}, addr={self.addr}, count={self.count}, "
                f"status={self.error}, words=[{words}])")


def _frame(body):
    c = crc16(body)
    return bytes([rm.SYNC]) + body + bytes([c >> 8, c & 0xFF])


def _words(words):
    out = bytearray()
    for w in words:
        check_int(w, "Register word", minimum=0, maximum=0xFFFFFFFF)
        out += int(w).to_bytes(4, "big")
    return bytes(out)


def encode_command(cmd, addr, count, words=()):
    """A command frame, any byte values (the benches send bad ones on purpose).

    ``words`` are the write data (32-bit each); their number need not match
    ``count`` (a frame the design will reject).
    """
    for v, what in ((cmd, "Command byte"), (addr, "Address"), (count, "Count")):
        check_int(v, what, minimum=0, maximum=255)
    return _frame(bytes([cmd, addr, count]) + _words(words))


def read_command(addr, count=1, tag=0):
    """Read ``count`` registers from word address ``addr``."""
    check_int(tag, "Tag", minimum=0, maximum=rm.TAG_MASK)
    return encode_command(rm.READ | tag << rm.TAG_SHIFT, addr, count)


def write_command(addr, words, tag=0):
    """Write ``words`` to consecutive registers from word address ``addr``."""
    check_int(tag, "Tag", minimum=0, maximum=rm.TAG_MASK)
    words = list(words)
    return encode_command(rm.WRITE | tag << rm.TAG_SHIFT, addr, len(words), words)


def encode_reply(cmd, addr, count, status, words=()):
    """The reply frame the design sends (``words`` only for an acked read)."""
    return _frame(bytes([cmd | rm.REPLY, addr, count, status]) + _words(words))


def decode_reply(frame):
    """Decode one whole reply frame.

    Raises
    ------
    ProtocolError
        Not a reply frame: no SYNC, not a reply, wrong length or CRC.
    """
    frame = bytes(frame)
    if len(frame) < rm.reply_bytes(0, 0, 1) or frame[0] != rm.SYNC:
        raise ProtocolError(f"not a reply frame: {frame.hex()}")
    cmd, addr, count, status = frame[1:5]
    if not cmd & rm.REPLY:
        raise ProtocolError(f"not a reply (CMD 0x{cmd:02X} has no reply bit): {frame.hex()}")
    cmd &= ~rm.REPLY
    n = rm.reply_bytes(cmd, count, status)
    if len(frame) != n:
        raise ProtocolError(f"reply of {len(frame)} bytes, its header says {n}: {frame.hex()}")
    if crc16(frame[1:]) != 0:
        raise ProtocolError(f"reply with a bad CRC: {frame.hex()}")
    body = frame[5:-rm.CRC_BYTES]
    words = [int.from_bytes(body[k:k + 4], "big") for k in range(0, len(body), 4)]
    return Reply(cmd, addr, count, status, words)


class ReplyParser:
    """Split a byte stream from the design into replies (for a driver).

    :meth:`feed` returns the replies completed by the new bytes; bytes
    before a SYNC are skipped and counted in ``skipped``, a frame with a
    bad CRC is dropped and counted in ``bad``, and the parser then looks
    for the next SYNC after that frame's first byte.
    """

    def __init__(self):
        self.buffer = bytearray()
        self.skipped = 0
        self.bad = 0

    def feed(self, data):
        self.buffer += bytes(data)
        out = []
        while True:
            while self.buffer and self.buffer[0] != rm.SYNC:
                del self.buffer[0]
                self.skipped += 1
            if len(self.buffer) < 5:
                return out
            cmd, count, status = self.buffer[1] & ~rm.REPLY, self.buffer[3], self.buffer[4]
            n = rm.reply_bytes(cmd, count, status)
            if len(self.buffer) < n:
                return out
            try:
                out.append(decode_reply(self.buffer[:n]))
                del self.buffer[:n]
            except ProtocolError:
                self.bad += 1
                del self.buffer[0]
