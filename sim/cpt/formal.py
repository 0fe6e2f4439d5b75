"""Proofs of the CPT cores' safety properties for all time (:mod:`sim.formal`).

Each wrapper instantiates a core, watches its ports with monitor registers of
its own (written here, from the properties' text, independent of the core and
of the host models) and asserts the properties. Strengthening invariants tie
the monitors' counters to the core's timers (``core.state``, ``core.timer``,
``core.hold``), so that k-induction closes in a few steps however long the
dead time is: 742 680 cycles at the shipped 30 ms, which no bounded check
could unroll.

Monitor conventions: a register "since X" counts the cycles from the last X
to the current one; power-up and every reset count as an enable falling
(selector) and as a change of the switch to "shorted" (buffer controller),
since both start a full dead time / minimum-on hold. Reset is a free input.

Selector properties (names for ``properties=``):

``one_enable``, ``one_mode``
    At most one enable, at most one mode in power transfer.
``enable_in_mode``
    An enabled coil is in power-transfer mode.
``dead_time``
    No enable rises within ``dead_time`` cycles of any enable falling, in
    particular not in the cycle one falls (a hot swap, 001 -> 010).
``mode_lead``
    An enable rises only after its coil's mode has been in power transfer,
    unchanged, for ``mode_lead`` cycles (make).
``mode_lag``
    A mode leaves power transfer only after every enable has been off for
    ``mode_lead`` cycles (break), reset included.

Buffer controller properties:

``fault_is_or``
    ``fault`` is the OR of its latched causes.
``fault_shorts``
    While a fault is latched the secondary is shorted (so a trip shorts it
    on the edge that latches it).
``min_on``
    The switch is released only ``min_on`` cycles or more after its last
    change, reset or power-up (the first release after power-up included).
``min_off``
    The switch is shorted only ``min_off`` cycles or more after its last
    change, unless by a fault trip or a reset.
"""

from amaranth.hdl import Assert, Elaboratable, Module, Mux, ResetSignal, Signal

from hdl.cpt.buffer import BufferController
from hdl.cpt.selector import PrimarySelector, State
from sim.formal import component_ports as ports

__all__ = ["SELECTOR_PROPERTIES", "BUFFER_PROPERTIES", "SelectorProof", "BufferProof",
           "SELECTOR_MUTANTS", "BUFFER_MUTANTS", "ports"]

SELECTOR_PROPERTIES = ("one_enable", "one_mode", "enable_in_mode", "dead_time", "mode_lead",
                       "mode_lag")
BUFFER_PROPERTIES = ("fault_is_or", "fault_shorts", "min_on", "min_off")


def _saturating_inc(counter, top):
    return Mux(counter >= top, top, counter + 1)


def _one_hot_or_zero(v):
    return (v & (v - 1))[:len(v)] == 0


class SelectorProof(Elaboratable):
    """Formal wrapper of a :class:`~hdl.cpt.selector.PrimarySelector`.

    Parameters
    ----------
    core : PrimarySelector
        The design under proof (or a mutant of it).
    properties : iterable of str
        Which of :data:`SELECTOR_PROPERTIES` to assert.
    invariants : bool
        Also assert the strengthening invariants (needed for induction;
        off, the run is a plain search for a counterexample).
    dead_time, mode_lead : int, cycles
        The claim; default the core's parameters.
    """

    def __init__(self, core, properties=SELECTOR_PROPERTIES, invariants=True,
                 dead_time=None, mode_lead=None):
        unknown = set(properties) - set(SELECTOR_PROPERTIES)
        if unknown:
            raise ValueError(f"Unknown selector properties {sorted(unknown)}")
        self.core = core
        self.properties = tuple(properties)
        self.invariants = invariants
        self.dead_time = core.dead_time if dead_time is None else dead_time
        self.mode_lead = core.mode_lead if mode_lead is None else mode_lead

    def elaborate(self, platform):
        m = Module()
        m.submodules.dut = dut = self.core
        n = len(dut.layout)
        D, L = self.dead_time, self.mode_lead
        en, mode = dut.enable, dut.mode

        # Monitors: what the outputs did, not reset (they watch through it).
        last_en = Signal(n, reset_less=True)
        last_mode = Signal(n, reset_less=True)
        m.d.sync += [last_en.eq(en), last_mode.eq(mode)]
        fell = (last_en & ~en).any()
        rose = (en & ~last_en).any()
        mode_fell = (last_mode & ~mode).any()
        # Cycles since an enable fell, this cycle counting 0 if one falls now;
        # reset and power-up count as a fall.
        since = Signal(range(D + 1))
        since_now = Signal(range(D + 1))
        m.d.comb += since_now.eq(Mux(fell, 0, since))
        m.d.sync += since.eq(_saturating_inc(since_now, D))
        # Cycles (up to the previous one) that the mode has held its value, nonzero.
        held = Signal(range(L + 1), reset_less=True)
        m.d.sync += held.eq(Mux(mode == 0, 0, Mux(mode == last_mode, _saturating_inc(held, L), 1)))
        # Cycles (up to the previous one) with every enable off.
        off = Signal(range(L + 1), reset_less=True)
        m.d.sync += off.eq(Mux(en == 0, _saturating_inc(off, L), 0))

        claims = {
            "one_enable": _one_hot_or_zero(en),
            "one_mode": _one_hot_or_zero(mode),
            "enable_in_mode": (en & ~mode) == 0,
            "dead_time": ~rose | (since_now >= D),
            "mode_lead": ~rose | ((held >= L) & (mode == last_mode)),
            "mode_lag": ~mode_fell | (off >= L),
        }
        for name in self.properties:
            m.d.comb += Assert(claims[name], name)

        if self.invariants:
            self._invariants(m, dut, n, since, since_now, held, off, last_en, last_mode)
        return m

    def _invariants(self, m, dut, n, since, since_now, held, off, last_en, last_mode):
        D, L = dut.dead_time, dut.mode_lead
        G = D - 2 * L
        state, timer, coil = dut.state, dut.timer, dut.coil
        en, mode = dut.enable, dut.mode
        onehot = Signal(n)
        for i in range(n):
            m.d.comb += onehot[i].eq(coil == i)
        inv = [
            state.as_value() <= max(s.value for s in State),
            coil < n,
            since <= D, held <= L, off <= L,
            _one_hot_or_zero(en), _one_hot_or_zero(mode),
        ]
        per_state = {
            State.ON: (en == onehot) & (mode == onehot),
            State.BREAK: (en == 0) & (timer < L) & (since_now == L - 1 - timer)
            & (off >= L - 1 - timer),
            State.GAP: (en == 0) & (mode == 0) & (last_en == 0) & (timer < G)
            & (since == D - L - 1 - timer) & (off == L),
            State.IDLE: (en == 0) & (mode == 0) & (last_en == 0) & (since >= D - L) & (off == L),
            State.MAKE: (en == 0) & (last_en == 0) & (mode == onehot) & (timer < L)
            & (since + timer >= D - 1) & (held == L - 1 - timer) & (off == L)
            & ((timer == L - 1) | (mode == last_mode)),
        }
        for s, cond in per_state.items():
            inv.append((state != s) | cond)
        for i, cond in enumerate(inv):
            m.d.comb += Assert(cond, f"invariant {i}")


class BufferProof(Elaboratable):
    """Formal wrapper of a :class:`~hdl.cpt.buffer.BufferController`.

    Parameters
    ----------
    core : BufferController
    properties : iterable of str
        Which of :data:`BUFFER_PROPERTIES` to assert.
    invariants : bool
        Also assert the strengthening invariants.
    min_on, min_off : int, cycles
        The claim; default the core's parameters.
    """

    def __init__(self, core, properties=BUFFER_PROPERTIES, invariants=True, min_on=None,
                 min_off=None):
        unknown = set(properties) - set(BUFFER_PROPERTIES)
        if unknown:
            raise ValueError(f"Unknown buffer properties {sorted(unknown)}")
        self.core = core
        self.properties = tuple(properties)
        self.invariants = invariants
        self.min_on = core.min_on if min_on is None else min_on
        self.min_off = core.min_off if min_off is None else min_off

    def elaborate(self, platform):
        m = Module()
        m.submodules.dut = dut = self.core
        top = max(self.min_on, self.min_off, dut.min_on, dut.min_off)
        shorted, fault = dut.shorted, dut.fault
        causes = dut.fault_over | dut.fault_range | dut.fault_timeout

        last_shorted = Signal(init=1, reset_less=True)
        was_reset = Signal(reset_less=True)
        m.d.sync += [last_shorted.eq(shorted), was_reset.eq(ResetSignal())]
        changed = shorted != last_shorted
        released = last_shorted & ~shorted
        closed = ~last_shorted & shorted
        # Cycles since the switch last changed, this cycle counting 0 if it
        # changes now; reset and power-up count as a change to "shorted".
        since = Signal(range(top + 1))
        since_now = Signal(range(top + 1))
        m.d.comb += since_now.eq(Mux(changed, 0, since))
        m.d.sync += since.eq(_saturating_inc(since_now, top))

        claims = {
            "fault_is_or": fault == causes,
            "fault_shorts": ~fault | shorted,
            "min_on": ~released | (since >= self.min_on),
            "min_off": ~closed | fault | was_reset | (since >= self.min_off),
        }
        for name in self.properties:
            m.d.comb += Assert(claims[name], name)

        if self.invariants:
            hold = dut.hold
            need = Mux(shorted, dut.min_on - 1, dut.min_off - 1)
            for i, cond in enumerate([since <= top, hold <= need, since_now + hold >= need,
                                      ~causes | shorted]):
                m.d.comb += Assert(cond, f"invariant {i}")
        return m


# -- mutants: each breaks one property; the tests require the proof to fail ----


class _HotSwap(PrimarySelector):
    """Swaps the enable to the next coil in one cycle (001 -> 010), mode with it,
    whenever a position word with x = 0 arrives while on."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        rotated = self.enable.rotate_left(1)
        with m.If((self.state == State.ON) & self.position.valid & (self.position.payload.x == 0)):
            m.d.sync += [self.enable.eq(rotated), self.relays.eq(rotated)]
        return m


class _ShortGap(PrimarySelector):
    """The GAP one cycle short: dead time ``dead_time - 1``."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If((self.state == State.BREAK) & (self.timer == 0)):
            m.d.sync += self.timer.eq(self.dead_time - 2 * self.mode_lead - 2)
        return m


class _ShortMake(PrimarySelector):
    """MAKE one cycle short: the enable rises ``mode_lead - 1`` after its mode."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If((self.state == State.MAKE) & (self.timer == self.mode_lead - 1)):
            m.d.sync += self.timer.eq(self.mode_lead - 3)
        return m


class _EarlyRelease(PrimarySelector):
    """The mode drops one cycle before BREAK ends: lag ``mode_lead - 1``."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If((self.state == State.BREAK) & (self.timer == 1)):
            m.d.sync += self.relays.eq(0)
        return m


class _ResetDropsModes(PrimarySelector):
    """The earlier reset: modes cleared on the same edge as the enables."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If(ResetSignal()):
            m.d.sync += self.relays.eq(0)
        return m


class _TwoEnables(PrimarySelector):
    """Coil 0 is enabled too while another coil is on."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If((self.state == State.ON) & (self.coil != 0)):
            m.d.sync += self.enable.eq(self.enable | 1)
        return m


class _TwoModes(PrimarySelector):
    """Coil 0's relay is switched to power transfer too during MAKE of another coil."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If((self.state == State.MAKE) & (self.coil != 0)):
            m.d.sync += self.relays.eq(self.relays | 1)
        return m


class _EnableWithoutMode(PrimarySelector):
    """The mode is dropped as MAKE ends: enable with the coil in actuator mode."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If((self.state == State.MAKE) & (self.timer == 0)):
            m.d.sync += self.relays.eq(0)
        return m


class _FaultUnshorted(BufferController):
    """Releases the switch while a fault is latched."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If(self.fault & ~self.clear):
            m.d.sync += self.shorted.eq(0)
        return m


class _FaultMissesTimeout(BufferController):
    """``fault`` forgets the watchdog cause."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        m.d.comb += self.fault.eq(self.fault_over | self.fault_range)
        return m


class _ShortMinOn(BufferController):
    """Reloads the hold one cycle short after shorting (``min_on - 1``)."""

    def elaborate(self, platform):
        self.min_on -= 1
        try:
            return super().elaborate(platform)
        finally:
            self.min_on += 1


class _ShortMinOff(BufferController):
    """Reloads the hold one cycle short after releasing (``min_off - 1``)."""

    def elaborate(self, platform):
        self.min_off -= 1
        try:
            return super().elaborate(platform)
        finally:
            self.min_off += 1


class _ResetWithoutHold(BufferController):
    """The earlier reset: hold at zero, so it may release on the first edge."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.hold = Signal(range(max(self.min_on, self.min_off)), init=0)


#: name -> (mutant class, the property it breaks)
SELECTOR_MUTANTS = {
    "hot_swap": (_HotSwap, "dead_time"),
    "short_gap": (_ShortGap, "dead_time"),
    "short_make": (_ShortMake, "mode_lead"),
    "early_release": (_EarlyRelease, "mode_lag"),
    "reset_drops_modes": (_ResetDropsModes, "mode_lag"),
    "two_enables": (_TwoEnables, "one_enable"),
    "two_modes": (_TwoModes, "one_mode"),
    "enable_without_mode": (_EnableWithoutMode, "enable_in_mode"),
}
BUFFER_MUTANTS = {
    "fault_misses_timeout": (_FaultMissesTimeout, "fault_is_or"),
    "fault_unshorted": (_FaultUnshorted, "fault_shorts"),
    "short_min_on": (_ShortMinOn, "min_on"),
    "short_min_off": (_ShortMinOff, "min_off"),
    "reset_without_hold": (_ResetWithoutHold, "min_on"),
}
