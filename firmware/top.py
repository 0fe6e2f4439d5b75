"""A design on a board: the design's ports joined to the board's pins, by name.

A design is a board-independent component (``mlcms verilog`` emits it for
any FPGA). Its pin-facing ports are grouped as the constraint file groups
pins: a member ``radio`` with members ``tx``, ``rx``, ... for the resource
``radio`` with those subsignals. :class:`BoardTop` requests each resource the
board's constraint file lists for the design and connects subsignal to port;
the board's own LEDs and USB serial port (from amaranth-boards) go to the
design's ``leds`` and ``uart`` members when it has them. A port with no pin
on the board, or a pin with no port, is an error at elaboration, never
silently dropped.
"""

from amaranth import ClockDomain, Elaboratable, Module
from amaranth.lib import io, wiring

from .boards import PREFIX
from .clocks import BoardClock

__all__ = ["BoardTop", "pin_ports"]

#: Members a design may have that the board itself provides.
BOARD_MEMBERS = ("leds", "uart")


def pin_ports(design):
    """``{resource: {subsignal: (flow, value)}}`` of a design's pin-facing members."""
    out = {}
    for name, member in design.signature.members.items():
        if name in BOARD_MEMBERS or not member.is_signature:
            continue
        sub = getattr(design, name)
        out[name] = {s: (m.flow, getattr(sub, s)) for s, m in member.signature.members.items()}
    return out


class BoardTop(Elaboratable):
    """``design`` on ``board`` (a :class:`firmware.boards.Board`).

    Attributes
    ----------
    design_name : str
        Which of the board's pin maps to use (``"platform"``, ``"ground"``,
        ``"selftest"``).
    """

    def __init__(self, design, board, design_name):
        self.design = design
        self.board = board
        self.design_name = design_name

    def elaborate(self, platform):
        m = Module()
        m.domains.sync = ClockDomain("sync")
        m.submodules.clock = BoardClock(self.board.clock())
        m.submodules.design = d = self.design
        ports = pin_ports(d)
        pins = self.board.pins(self.design_name)
        missing = sorted(set(ports) - set(pins))
        extra = sorted(set(pins) - set(ports))
        if missing or extra:
            raise ValueError(f"{self.design_name} on {self.board.name}: ports without pins "
                             f"{missing}, pins without ports {extra}")
        for res, subs in ports.items():
            if set(subs) != set(pins[res]):
                raise ValueError(f"{self.design_name} on {self.board.name}: resource {res} has "
                                 f"subsignals {sorted(pins[res])}, the design {sorted(subs)}")
            r = platform.request(PREFIX + res, 0, dir="-")
            for sub, (flow, value) in subs.items():
                _pin(m, f"{res}_{sub}", getattr(r, sub), flow, value)
        members = d.signature.members
        if "leds" in members:
            for i in range(len(d.leds)):
                _pin(m, f"led{i}", platform.request("led", i, dir="-"), wiring.Out, d.leds[i])
        if "uart" in members:
            u = platform.request("uart", 0, dir="-")
            _pin(m, "uart_tx", u.tx, wiring.Out, d.uart.tx)
            _pin(m, "uart_rx", u.rx, wiring.In, d.uart.rx)
        return m


def _pin(m, name, port, flow, value):
    """An I/O buffer joining ``value`` to the pin ``port`` (an output or an input)."""
    if flow == wiring.Out:
        m.submodules[name] = buf = io.Buffer("o", port)
        m.d.comb += buf.o.eq(value)
    else:
        m.submodules[name] = buf = io.Buffer("i", port)
        m.d.comb += value.eq(buf.i)
