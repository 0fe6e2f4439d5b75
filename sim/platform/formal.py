"""Proofs of the watchdog's safety properties for all time (:mod:`sim.formal`).

The wrapper watches the watchdog's ports with monitors of its own, written
from the properties' text (independent of the core and of the host model),
and asserts the properties. Strengthening invariants tie the monitors to the
core's counter (``core.since``), so that k-induction closes at length 1
whatever the timeout (19 032 cycles at the shipped 8 packet periods; no
bounded check could unroll that). Reset is a free input.

Monitor conventions: ``age`` counts the cycles since the last cycle in
which ``packet.valid`` was high (1 in the cycle after it), saturating at
``timeout + 1`` ("none within the timeout"); ``bits`` holds that packet's
enable bits. The monitors see every valid packet, also those in a reset
or ``safe`` cycle, which the core ignores: the claims are then weaker
than the core's behaviour, never stronger.

Properties (names for ``properties=``):

``fresh_enable``
    An enable is high only if the last valid packet had that enable bit
    set and arrived within the last ``timeout`` cycles (issue 11 (a)).
``tripped_zero``
    While tripped, every amplitude and every enable is zero (issue 11 (b)).
``disabled_zero``
    A motor that is not enabled has a zero amplitude.
``rise_on_packet``
    An enable rises only in the cycle after a valid packet with its bit
    set, with ``safe`` and reset low in that cycle (no re-enable but on a
    fresh packet asking for it).
``safe_trips``
    The cycle after ``safe`` or reset is high, the watchdog is tripped.
"""

from amaranth.hdl import Assert, Elaboratable, Module, Mux, ResetSignal, Signal

from contract.payload import DOWNLINK, MOTORS
from hdl.platform.watchdog import Watchdog

__all__ = ["PROPERTIES", "WatchdogProof", "MUTANTS"]

PROPERTIES = ("fresh_enable", "tripped_zero", "disabled_zero", "rise_on_packet", "safe_trips")


class WatchdogProof(Elaboratable):
    """Formal wrapper of a :class:`~hdl.platform.watchdog.Watchdog`.

    Parameters
    ----------
    core : Watchdog
        The design under proof (or a mutant of it).
    properties : iterable of str
        Which of :data:`PROPERTIES` to assert.
    invariants : bool
        Also assert the strengthening invariants (needed for induction; off,
        the run is a plain search for a counterexample from reset).
    timeout : int, cycles
        The claim of ``fresh_enable``; default the core's parameter.
    """

    def __init__(self, core, properties=PROPERTIES, invariants=True, timeout=None):
        unknown = set(properties) - set(PROPERTIES)
        if unknown:
            raise ValueError(f"Unknown watchdog properties {sorted(unknown)}")
        self.core = core
        self.properties = tuple(properties)
        self.invariants = invariants
        self.timeout = core.timeout if timeout is None else timeout

    def elaborate(self, platform):
        m = Module()
        m.submodules.dut = dut = self.core
        T = self.timeout
        top = max(T, dut.timeout) + 1
        valid = dut.packet.valid
        word = dut.packet.payload.data
        packet_bits = Signal(MOTORS)
        for i in range(MOTORS):
            m.d.comb += packet_bits[i].eq(word[DOWNLINK[f"enable{i}"].offset])

        # Monitors (reset_less: they watch through reset).
        age = Signal(range(top + 1), init=top, reset_less=True)
        bits = Signal(MOTORS, reset_less=True)
        last_enable = Signal(MOTORS, reset_less=True)
        last_accept = Signal(MOTORS, reset_less=True)   # bits of an accepted packet, last cycle
        last_block = Signal(init=1, reset_less=True)     # safe or reset last cycle
        m.d.sync += [
            age.eq(Mux(valid, 1, Mux(age >= top, top, age + 1))),
            last_enable.eq(dut.enable),
            last_block.eq(dut.safe | ResetSignal()),
            last_accept.eq(Mux(valid & ~dut.safe & ~ResetSignal(), packet_bits, 0)),
        ]
        with m.If(valid):
            m.d.sync += bits.eq(packet_bits)

        amp_nonzero = Signal(MOTORS)
        for i in range(MOTORS):
            m.d.comb += amp_nonzero[i].eq(dut.amplitude[i] != 0)
        rose = dut.enable & ~last_enable
        claims = {
            "fresh_enable": ((dut.enable & ~bits) == 0) & ((dut.enable == 0) | (age <= T)),
            "tripped_zero": ~dut.tripped | ((dut.enable == 0) & (amp_nonzero == 0)),
            "disabled_zero": (amp_nonzero & ~dut.enable) == 0,
            "rise_on_packet": (rose & ~last_accept) == 0,
            "safe_trips": ~last_block | dut.tripped,
        }
        for name in self.properties:
            m.d.comb += Assert(claims[name], name)

        if self.invariants:
            since = dut.since
            inv = [
                age >= 1, age <= top, since <= dut.timeout,
                dut.tripped | ((since >= 1) & (since == age) & (dut.enable == bits)),
                (amp_nonzero & ~dut.enable) == 0,
                ~dut.tripped | ((dut.enable == 0) & (amp_nonzero == 0)),
            ]
            for i, cond in enumerate(inv):
                m.d.comb += Assert(cond, f"invariant {i}")
        return m


# -- mutants: each breaks one property; the tests require the proof to fail ----


class _ForgetsTimeout(Watchdog):
    """Never trips on a timeout: the counter stops, the enables stay."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If(~self.safe & ~self.packet.valid & ~self.tripped & (self.since == self.timeout)):
            m.d.sync += [self.tripped.eq(0), self.enable.eq(self.enable), self.since.eq(self.since)]
        return m


class _LateTimeout(Watchdog):
    """Trips one cycle late (after ``timeout + 1`` cycles)."""

    def __init__(self, *, timeout, **kwargs):
        super().__init__(timeout=timeout + 1, **kwargs)
        self.timeout = timeout

    def elaborate(self, platform):
        self.timeout += 1
        try:
            return super().elaborate(platform)
        finally:
            self.timeout -= 1


class _UngatedAmplitudes(Watchdog):
    """The amplitude outputs are the setpoints, not gated by the enables."""

    def applied(self, i, setpoint):
        return setpoint


class _GarbageEnables(Watchdog):
    """Takes the enable bits from the payload also without ``valid``."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        word = self.packet.payload.data
        with m.If(~self.safe & ~self.packet.valid & ~self.tripped):
            for i in range(MOTORS):
                m.d.sync += self.enable[i].eq(self.enable[i] | word[DOWNLINK[f"enable{i}"].offset])
        return m


class _IgnoresSafe(Watchdog):
    """``safe`` does nothing: packets keep applying."""

    def elaborate(self, platform):
        safe, self.safe = self.safe, Signal()
        try:
            m = super().elaborate(platform)
        finally:
            self.safe = safe
        return m


class _EnableAll(Watchdog):
    """Any valid packet enables every motor, whatever its enable bits."""

    def elaborate(self, platform):
        m = super().elaborate(platform)
        with m.If(~self.safe & self.packet.valid):
            m.d.sync += self.enable.eq(-1)
        return m


#: name -> (mutant class, the property it breaks)
MUTANTS = {
    "forgets_timeout": (_ForgetsTimeout, "fresh_enable"),
    "late_timeout": (_LateTimeout, "fresh_enable"),
    "ungated_amplitudes": (_UngatedAmplitudes, "tripped_zero"),
    "garbage_enables": (_GarbageEnables, "rise_on_packet"),
    "ignores_safe": (_IgnoresSafe, "safe_trips"),
    "enable_all": (_EnableAll, "fresh_enable"),
}
