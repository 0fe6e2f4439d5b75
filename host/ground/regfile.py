"""Model of :class:`hdl.ground.regfile.RegisterFile`: what each byte from the host does.

Byte for byte, not cycle for cycle: :meth:`RegisterFileModel.feed` takes
the bytes the UART delivers and returns the reply frames the design sends,
and keeps the register values, the design-facing outputs and the counters
as the gateware does (``docs/regmap.md``). :meth:`RegisterFileModel.timeout`
is a quiet line for the frame timeout. The map is :func:`contract.regmap.regmap`.
"""

from contract import regmap as rm

from .protocol import crc16, encode_reply

__all__ = ["COUNTERS", "RegisterFileModel"]

#: The register file's own counters: :data:`contract.regmap.COUNTERS`.
COUNTERS = rm.COUNTERS


class RegisterFileModel:
    """The register file's behaviour at the byte level.

    Attributes
    ----------
    map : contract.regmap.RegisterMap
    values : dict, register name -> word
        Committed value of each writable register (what its output port shows;
        singlepulse fields 0).
    inputs : dict, register name -> word
        The design's inputs (read-only registers with ``hw=w`` fields), set by the caller.
    counters : dict, register name -> int
        The register file's own counters (16-bit, wrapping).
    commits : list of dict
        One per executed write: ``{"registers": [...], "pulses": [...]}``
        (registers written, ``"register.field"`` singlepulse fields pulsed).
    """

    def __init__(self, regmap=None):
        self.map = regmap or rm.regmap()
        self.values = {r.name: r.reset & r.read_mask for r in self.map if r.writable}
        self.inputs = {r.name: 0 for r in self.map
                       if not r.writable and any(f.hw == "w" for f in r.fields)}
        self.counters = {r.name: 0 for r in self.map if r.name in COUNTERS}
        self.commits = []
        self._frame = None          # bytes after SYNC, while inside a frame

    # ---- registers

    def read_word(self, name):
        """The word a read of register ``name`` returns now."""
        r = self.map[name]
        if r.writable:
            return self.values[name] & r.read_mask
        if name in self.inputs:
            mask = sum(f.mask for f in r.fields if f.hw == "w")
            return (self.inputs[name] & mask) | (r.reset & ~mask)
        if name in self.counters:
            return self.counters[name]
        return r.reset

    def output(self, name):
        """``{field: value}`` of a writable register's port (signed fields signed)."""
        r = self.map[name]
        return {f.name: f.decode(self.values[name]) for f in r.fields}

    def set_input(self, name, **fields):
        """Set fields of an input register (values as the fields hold them)."""
        r = self.map[name]
        word = self.inputs[name]
        for k, v in fields.items():
            f = r.field(k)
            word = (word & ~f.mask) | f.encode(v)
        self.inputs[name] = word

    def _count(self, event):
        for name, e in COUNTERS.items():
            if e == event and name in self.counters:
                self.counters[name] = (self.counters[name] + 1) & 0xFFFF

    # ---- bytes

    def feed(self, data, overrun=False):
        """The UART delivers ``data``; returns the reply frames, in order.

        ``overrun``: the frames completed in ``data`` find two replies
        pending (the host did not wait): each is counted, not executed, not answered.
        """
        out = []
        for b in bytes(data):
            if self._frame is None:
                if b == rm.SYNC:
                    self._frame = bytearray()
                else:
                    self._count("garbage")
                continue
            self._frame.append(b)
            f = self._frame
            if len(f) >= 3 and len(f) == rm.command_bytes(f[0], f[2]) - 1:
                if overrun:
                    self._count("overrun")
                else:
                    out.append(self._execute(bytes(f)))
                self._frame = None
        return out

    def framing_error(self):
        """The UART dropped a byte for a low stop bit."""
        self._count("framing")

    def timeout(self):
        """No byte for the frame timeout: a frame under way is cut short (nack SHORT)."""
        if self._frame is None:
            return []
        f = bytes(self._frame) + bytes(3)
        self._frame = None
        self._count("SHORT")
        return [encode_reply(f[0], f[1], f[2], rm.STATUS["SHORT"])]

    def _status(self, frame):
        cmd, addr, count = frame[:3]
        op = cmd & rm.OP_MASK
        if crc16(frame) != 0:
            return "BAD_CRC"
        if cmd & rm.REPLY or op not in (rm.READ, rm.WRITE):
            return "BAD_COMMAND"
        if not 1 <= count <= rm.MAX_BURST:
            return "BAD_LENGTH"
        if addr + count > len(self.map):
            return "BAD_ADDRESS"
        if op == rm.WRITE and not all(self.map.at(i).writable for i in range(addr, addr + count)):
            return "READ_ONLY"
        return "OK"

    def _execute(self, frame):
        cmd, addr, count = frame[:3]
        status = self._status(frame)
        self._count(status)
        words = []
        if status == "OK":
            regs = [self.map.at(i) for i in range(addr, addr + count)]
            if cmd & rm.OP_MASK == rm.READ:
                words = [self.read_word(r.name) for r in regs]
            else:
                body = frame[3:-rm.CRC_BYTES]
                pulses = []
                for k, r in enumerate(regs):
                    w = int.from_bytes(body[4 * k:4 * k + 4], "big")
                    pulses += [f"{r.name}.{f.name}" for f in r.fields
                               if f.singlepulse and f.decode(w) & 1]
                    self.values[r.name] = w & r.read_mask
                self.commits.append({"registers": [r.name for r in regs], "pulses": pulses})
        return encode_reply(cmd, addr, count, rm.STATUS[status], words)
