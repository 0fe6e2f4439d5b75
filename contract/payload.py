"""The 64-bit link payloads of thesis table 6.5, written once.

Both ends are derived from these tables: the platform and ground designs
(``firmware/``) build their ``data.StructLayout`` from :data:`DOWNLINK` and
:data:`UPLINK` (:func:`fields`), and the host driver packs and unpacks with
:func:`pack` / :func:`unpack`. A test holds the two together.

Downlink (controller to platform): three signed 16-bit current amplitudes,
an enable bit per motor, the homing bit; 12 bits reserved. Uplink (platform
to controller): three 20-bit encoder positions, the enable state each motor
actually has (after the watchdog), and one bit that says the watchdog holds
the motors off (bit 63, reserved in the thesis).
"""

from .checks import check_int, is_int

__all__ = ["Field", "DOWNLINK", "UPLINK", "MOTORS", "fields", "pack", "unpack"]

MOTORS = 3


class Field:
    """One field of a payload: ``offset`` and ``width`` in bits, signed or not."""

    __slots__ = ("name", "offset", "width", "signed")

    def __init__(self, name, offset, width, signed=False):
        self.name, self.offset, self.width, self.signed = name, offset, width, signed

    def __repr__(self):
        return f"Field({self.name!r}, {self.offset}, {self.width}{', signed' if self.signed else ''})"

    @property
    def minimum(self):
        return -(1 << (self.width - 1)) if self.signed else 0

    @property
    def maximum(self):
        return (1 << (self.width - 1)) - 1 if self.signed else (1 << self.width) - 1


def _table(rows):
    out, at = {}, 0
    for name, width, signed in rows:
        out[name] = Field(name, at, width, signed)
        at += width
    assert at == 64, at
    return out


#: Controller -> platform (thesis table 6.5, right column).
DOWNLINK = _table(
    [(f"amplitude{m}", 16, True) for m in range(MOTORS)]
    + [(f"enable{m}", 1, False) for m in range(MOTORS)]
    + [("homing", 1, False), ("reserved", 12, False)])

#: Platform -> controller (thesis table 6.5, left column; bit 63 is this project's).
UPLINK = _table(
    [(f"position{m}", 20, False) for m in range(MOTORS)]
    + [(f"enabled{m}", 1, False) for m in range(MOTORS)]
    + [("watchdog", 1, False)])


def fields(table):
    """``[(name, offset, width, signed)]`` in bit order, for a gateware layout."""
    return [(f.name, f.offset, f.width, f.signed) for f in table.values()]


def pack(table, **values):
    """The 64-bit payload with ``values`` in their fields (the rest zero).

    Raises
    ------
    ValueError
        An unknown field, or a value outside its field.
    TypeError
        A value that is not an integer.
    """
    word = 0
    for name, value in values.items():
        if name not in table:
            raise ValueError(f"Field must be one of {', '.join(table)}, not {name!r}")
        f = table[name]
        check_int(value, f"Field {name}", minimum=f.minimum, maximum=f.maximum)
        word |= (int(value) & ((1 << f.width) - 1)) << f.offset
    return word


def unpack(table, word):
    """``{name: value}`` of a 64-bit payload (signed fields sign-extended)."""
    if not is_int(word) or not 0 <= word < 1 << 64:
        raise ValueError(f"Payload must be an integer in 0..2**64 - 1, not {word!r}")
    out = {}
    for f in table.values():
        v = (int(word) >> f.offset) & ((1 << f.width) - 1)
        if f.signed and v >> (f.width - 1):
            v -= 1 << f.width
        out[f.name] = v
    return out
