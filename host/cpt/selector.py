"""Primary-coil selector: which primary feeds the secondary, with hand-over.

Bit-exact, cycle-exact model of ``hdl/cpt/selector.py``.

Position word
    The platform position arrives as two signed integers ``x`` and ``y`` of
    ``position_bits`` bits (two's complement), one LSB = ``lsb`` metres
    (default 20 bits at 1 um: +-524 mm, the 20-bit position words of the link).
    :func:`position_code` converts metres to the word (round half away from
    zero, saturating).

Coil layout
    One half-open rectangle ``(x_lo, x_hi, y_lo, y_hi)`` per primary, in
    position LSB: the platform positions for which that primary is the one to
    use (``x_lo <= x < x_hi`` and ``y_lo <= y < y_hi``). Rectangles must not
    overlap; positions outside all of them use no primary.

Dead zone
    A primary that is on stays on while the position is inside its rectangle
    grown by ``dead_zone / 2`` on every side. With the thesis' boundary at
    x = 12.5 mm and a 1 mm dead zone, the hand-over happens at 13 mm going
    right and 12 mm going left (ch. 7.5.3).

Hand-over sequence (one clock cycle per step; every duration in cycles)
    ``ON(i)`` -> position leaves the grown rectangle of ``i`` ->
    ``BREAK(i)``: enable ``i`` off, mode ``i`` still "power transfer", for
    ``mode_lead`` cycles -> ``GAP``: every mode "actuator", for
    ``dead_time - 2 mode_lead`` cycles -> the rectangle that holds the position
    *now* picks ``j`` (none: ``IDLE`` until one does) -> ``MAKE(j)``: mode ``j``
    "power transfer", enable still off, for ``mode_lead`` cycles -> ``ON(j)``.

    The enables decode one index register, so at most one is ever high; an
    enable only rises at the end of ``MAKE``, which is entered only after
    ``GAP``/``IDLE``; so between one enable falling and any enable rising there
    are at least ``dead_time`` cycles, and a coil's mode is "power transfer"
    from ``mode_lead`` cycles before its enable rises to ``mode_lead`` cycles
    after it falls (the relay settles with no current). This is break before
    make by construction; the benches check it on random trajectories anyway.

Reset starts a hand-over at ``BREAK`` (timer ``mode_lead - 1``): the enables
drop on the reset edge, but the mode relays are not reset; they keep their
position for ``mode_lead`` cycles, as after any enable falling, and ``BREAK``
then releases them. So the relay never moves with current in it, reset
included (a reset that also cleared the modes would open a relay on the same
edge as the source stops). No enable rises before a whole dead time after a
reset (``BREAK`` + ``GAP`` + ``MAKE``), whatever the switches did before. At
power-up the modes are all "actuator" (the register's initial value).

Timing of the model: :meth:`PrimarySelector.step` takes the inputs seen at a
rising clock edge and returns the outputs registered by that edge, exactly as
the gateware's ``enable``/``mode`` ports read after the edge. The position is
registered on ``valid``; the rectangle tests use the registered position, so a
new position acts one cycle after it is accepted.
"""

from contract.cpt import check_selector_parameters

__all__ = ["PrimarySelector", "position_code", "thesis_layout", "check_selector_parameters",
           "IDLE", "MAKE", "ON", "BREAK", "GAP"]

IDLE, MAKE, ON, BREAK, GAP = range(5)


def position_code(metres, lsb=1e-6, position_bits=20):
    """Metres -> position word (signed integer of ``position_bits``), saturating."""
    q = metres / lsb
    code = int(q + 0.5) if q >= 0 else -int(-q + 0.5)
    lo, hi = -(1 << (position_bits - 1)), (1 << (position_bits - 1)) - 1
    return max(lo, min(hi, code))


def thesis_layout(lsb=1e-6, pitch=160e-3 / 3, boundary=12.5e-3, rows=3):
    """The six dual-use litz primaries of the prototype (fig. 7.3, 7.22, 7.28).

    Two columns of ``rows`` coils on the 53.33 mm coil grid; the hand-over
    between the columns is at platform x = 12.5 mm (ch. 7.5.3). Coils are
    numbered column by column, bottom to top: 0-2 the left column (coil 86 is
    index 1, the middle one), 3-5 the right one (coil 95/96 is index 4).

    Returns
    -------
    tuple of (x_lo, x_hi, y_lo, y_hi) in position LSB.
    """
    def c(m):
        return position_code(m, lsb)

    cols = [(boundary - pitch, boundary), (boundary, boundary + pitch)]
    rows_ = [((r - rows / 2) * pitch, (r + 1 - rows / 2) * pitch) for r in range(rows)]
    return tuple((c(x0), c(x1), c(y0), c(y1)) for x0, x1 in cols for y0, y1 in rows_)




class PrimarySelector:
    """Cycle-exact model of the primary selector.

    Parameters
    ----------
    layout : sequence of (x_lo, x_hi, y_lo, y_hi), position LSB
    dead_zone : int, position LSB
        Total width of the hysteresis band around each rectangle's edge (even).
    dead_time : int, cycles
        Minimum time from one enable falling to the next rising.
    mode_lead : int, cycles
        How long a coil's mode leads its enable rising and lags it falling.
    position_bits : int
    """

    def __init__(self, layout, dead_zone, dead_time, mode_lead=1, position_bits=20):
        self.layout = check_selector_parameters(layout, dead_zone, dead_time, mode_lead, position_bits)
        self.dead_zone = int(dead_zone)
        self.dead_time = int(dead_time)
        self.mode_lead = int(mode_lead)
        self.position_bits = int(position_bits)
        h = self.dead_zone // 2
        self._grown = tuple((x0 - h, x1 + h, y0 - h, y1 + h) for x0, x1, y0, y1 in self.layout)
        self.mode = 0                     # power-up: every relay "actuator"
        self.reset()

    @property
    def coils(self):
        """Number of primaries."""
        return len(self.layout)

    @property
    def gap(self):
        """Cycles with every mode "actuator" inside a hand-over."""
        return self.dead_time - 2 * self.mode_lead

    def reset(self):
        """State after the synchronous reset: ``BREAK``, enables off, modes kept."""
        self.state = BREAK
        self.timer = self.mode_lead - 1
        self.coil = 0
        self.x = 0
        self.y = 0
        self.enable = 0
        self.handovers = 0

    @property
    def busy(self):
        """A hand-over (``BREAK``, ``GAP`` or ``MAKE``) is in progress."""
        return int(self.state in (BREAK, GAP, MAKE))

    @staticmethod
    def _inside(rect, x, y):
        return rect[0] <= x < rect[1] and rect[2] <= y < rect[3]

    def region(self, x, y):
        """Index of the rectangle that holds ``(x, y)``, or ``None``."""
        for i, rect in enumerate(self.layout):
            if self._inside(rect, x, y):
                return i
        return None

    def step(self, valid=False, x=0, y=0):
        """One clock edge; returns ``(enable, mode)`` bit masks after it.

        Parameters
        ----------
        valid : bool
            A new position word is offered (and always accepted).
        x, y : int
            The position word (signed, in LSB).
        """
        px, py = self.x, self.y           # registered position used this cycle
        state, timer, coil = self.state, self.timer, self.coil
        if state == ON:
            if not self._inside(self._grown[coil], px, py):
                state, timer = BREAK, self.mode_lead - 1
                self.enable = 0
                self.handovers += 1
        elif state == BREAK:
            if timer == 0:
                state, timer = GAP, self.gap - 1
                self.mode = 0
            else:
                timer -= 1
        elif state == GAP:
            if timer == 0:
                state = IDLE
            else:
                timer -= 1
        elif state == MAKE:
            if timer == 0:
                state = ON
                self.enable = 1 << coil
            else:
                timer -= 1
        if state == IDLE:
            # IDLE acts in the cycle it is entered, so that a GAP that ends with
            # a primary in range goes straight on to MAKE.
            j = self.region(px, py)
            if j is not None:
                state, timer, coil = MAKE, self.mode_lead - 1, j
                self.mode = 1 << j
        self.state, self.timer, self.coil = state, timer, coil
        if valid:
            self.x, self.y = x, y
        return self.enable, self.mode
