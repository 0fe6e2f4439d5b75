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

from amaranth import Elaboratable, Module
from amaranth.lib import wiring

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
            r = platform.request(res, 0)
            for sub, (flow, value) in subs.items():
                pin = getattr(r, sub)
                if flow == wiring.Out:
                    m.d.comb += pin.o.eq(value)
                else:
                    m.d.comb += value.eq(pin.i)
        members = d.signature.members
        if "leds" in members:
            leds = d.leds
            for i in range(len(leds)):
                m.d.comb += platform.request("led", i).o.eq(leds[i])
        if "uart" in members:
            u = platform.request("uart", 0)
            m.d.comb += [u.tx.o.eq(d.uart.tx), d.uart.rx.eq(u.rx.i)]
        return m
