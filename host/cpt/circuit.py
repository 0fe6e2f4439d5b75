"""Steady state of the series-series resonant CPT circuit (thesis eqs. 3.1-3.19).

The circuit of thesis fig. 3.1: a primary coil ``L1`` (resistance ``R1``) in
series with ``C1`` driven by a source of RMS voltage ``V1``, coupled by
``M = k sqrt(L1 L2)`` to a secondary coil ``L2`` (``R2``) in series with ``C2``
and a load ``RL``. All quantities are RMS phasors at the drive frequency.

Two levels are offered:

* the thesis' closed forms (eqs. 3.7, 3.10, 3.12-3.19), valid when both
  circuits are tuned to the drive frequency (eqs. 3.6 and 3.9);
* :meth:`SeriesSeries.phasors`, the full complex solution of eqs. 3.2-3.3 at
  any frequency, which the closed forms are checked against and which the
  transient model is compared with when the drive is detuned.
"""

import math
from dataclasses import dataclass, replace

__all__ = [
    "Coil",
    "SeriesSeries",
    "resonant_capacitance",
    "TABLE_3_3_PRIMARIES",
    "TABLE_3_3_SECONDARY",
    "TABLE_3_3_CAPACITANCES",
    "table_3_3",
    "rectifier_load",
]


def _positive(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
            or not math.isfinite(value):
        raise ValueError(f"{name} must be a positive number, not {value!r}")
    return float(value)


def _non_negative(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0 \
            or not math.isfinite(value):
        raise ValueError(f"{name} must be a non-negative number, not {value!r}")
    return float(value)


def resonant_capacitance(inductance, frequency):
    """Series capacitance that resonates with ``inductance`` (eqs. 3.6, 3.9).

    Parameters
    ----------
    inductance : float, H
    frequency : float, Hz

    Returns
    -------
    float, F
    """
    inductance = _positive("Inductance", inductance)
    frequency = _positive("Frequency", frequency)
    return 1.0 / ((2 * math.pi * frequency) ** 2 * inductance)


@dataclass(frozen=True)
class Coil:
    """One resonant circuit: a coil with its series capacitor.

    Parameters
    ----------
    inductance : float, H
    resistance : float, ohm
        Series resistance of coil, capacitor and wiring at the drive frequency.
    capacitance : float, F
        Series resonant capacitor.
    """

    inductance: float
    resistance: float
    capacitance: float

    def __post_init__(self):
        _positive("Inductance", self.inductance)
        _non_negative("Resistance", self.resistance)
        _positive("Capacitance", self.capacitance)

    @classmethod
    def tuned(cls, inductance, resistance, frequency):
        """A coil whose capacitor resonates at ``frequency`` (Hz)."""
        return cls(inductance, resistance, resonant_capacitance(inductance, frequency))

    @property
    def resonance(self):
        """Resonant frequency, Hz."""
        return 1.0 / (2 * math.pi * math.sqrt(self.inductance * self.capacitance))

    def reactance(self, frequency):
        """``omega L - 1 / (omega C)`` at ``frequency`` (Hz), ohm."""
        w = 2 * math.pi * frequency
        return w * self.inductance - 1.0 / (w * self.capacitance)


#: Table 3.3: the three primaries of the test setup (inductance, resistance,
#: resonance as measured). The table's capacitances (0.73/0.76/0.82 nF) are
#: rounded to two digits; the capacitors here follow eq. 3.9 from the listed
#: resonance, which the listed values match within 2.2 %.
TABLE_3_3_PRIMARIES = (
    (980e-6, 5.6, 190e3),
    (944e-6, 5.7, 190e3),
    (878e-6, 5.1, 189e3),
)
#: Table 3.3: the secondary (49 uH, 0.3 ohm, 14.1 nF, 191 kHz).
TABLE_3_3_SECONDARY = (49e-6, 0.3, 191e3)
#: Table 3.3's listed capacitances, F (for the consistency check in the tests).
TABLE_3_3_CAPACITANCES = (0.73e-9, 0.76e-9, 0.82e-9, 14.1e-9)


@dataclass(frozen=True)
class SeriesSeries:
    """Series-series compensated air-core CPT (thesis fig. 3.1).

    Parameters
    ----------
    primary, secondary : Coil
    coupling : float
        Coupling factor ``k`` (0 < k < 1).
    load : float, ohm
        Load resistance ``RL``.
    frequency : float, Hz
        Drive frequency ``f0``.
    """

    primary: Coil
    secondary: Coil
    coupling: float
    load: float
    frequency: float

    def __post_init__(self):
        if isinstance(self.coupling, bool) or not isinstance(self.coupling, (int, float)) \
                or not 0 <= self.coupling < 1:
            raise ValueError(f"Coupling must be a number in [0, 1), not {self.coupling!r}")
        _non_negative("Load", self.load)
        _positive("Frequency", self.frequency)

    def with_(self, **changes):
        """A copy with some fields changed (``coupling=0.3``, ``load=10``...)."""
        return replace(self, **changes)

    @property
    def omega(self):
        """Angular drive frequency, rad/s."""
        return 2 * math.pi * self.frequency

    @property
    def mutual(self):
        """Mutual inductance ``M = k sqrt(L1 L2)`` (eq. 3.1), H."""
        return self.coupling * math.sqrt(self.primary.inductance * self.secondary.inductance)

    # -- full phasor solution (eqs. 3.2-3.5, 3.8) ---------------------------

    @property
    def z2(self):
        """Secondary impedance (eq. 3.4), complex ohm."""
        return complex(self.secondary.resistance + self.load, self.secondary.reactance(self.frequency))

    @property
    def reflected_impedance(self):
        """Reflected impedance ``Z_R = omega^2 M^2 / Z2`` (eq. 3.5), complex ohm."""
        return (self.omega * self.mutual) ** 2 / self.z2

    @property
    def z1(self):
        """Impedance seen by the source (eq. 3.8), complex ohm."""
        return complex(self.primary.resistance, self.primary.reactance(self.frequency)) \
            + self.reflected_impedance

    @property
    def gain(self):
        """Current gain ``G = I2 / I1`` (eq. 3.12 before tuning), complex."""
        return 1j * self.omega * self.mutual / self.z2

    def phasors(self, v1):
        """RMS phasors ``(I1, I2)`` for a source of RMS voltage ``v1`` (V), A."""
        i1 = v1 / self.z1
        return i1, self.gain * i1

    def powers(self, v1):
        """``(P_in, P_out)`` for RMS source voltage ``v1``, W (eqs. 3.13-3.14).

        ``P_in`` is the real power from the source, ``P_out`` the power in ``RL``.
        """
        i1, i2 = self.phasors(v1)
        return (v1 * i1.conjugate()).real, abs(i2) ** 2 * self.load

    def square_wave_powers(self, amplitude, harmonics=201):
        """Steady ``(P_in, P_out)`` for a 50 % square wave of ``amplitude`` (V), W.

        Superposes the phasor solution at each odd harmonic ``n`` of the drive
        (peak ``4 amplitude / (n pi)``) up to ``harmonics``: the steady state the
        transient model must settle to, computed without integrating anything.
        """
        p_in = p_out = 0.0
        for n in range(1, harmonics + 1, 2):
            v = 4 * amplitude / (n * math.pi * math.sqrt(2))
            pi, po = self.with_(frequency=n * self.frequency).powers(v)
            p_in += pi
            p_out += po
        return p_in, p_out

    # -- tuned closed forms (eqs. 3.7, 3.10, 3.12, 3.15-3.19) ----------------

    @property
    def tuned_reflected_resistance(self):
        """``Z_R`` of eq. 3.7 (secondary tuned), ohm."""
        return (self.omega * self.mutual) ** 2 / (self.secondary.resistance + self.load)

    @property
    def tuned_z1(self):
        """``Z1`` of eq. 3.10 (both circuits tuned), ohm."""
        return self.primary.resistance + self.tuned_reflected_resistance

    @property
    def tuned_gain(self):
        """``|G| = omega M / (R2 + RL)`` (eq. 3.12)."""
        return self.omega * self.mutual / (self.secondary.resistance + self.load)

    @property
    def efficiency(self):
        """``eta = P_out / P_in`` of eq. 3.15 (both circuits tuned)."""
        r1, r2, rl = self.primary.resistance, self.secondary.resistance, self.load
        wm2 = (self.omega * self.mutual) ** 2
        den = (r1 * r2 + r1 * rl + wm2) * (r2 + rl)
        return rl * wm2 / den if den else 0.0

    def efficiency_slope(self):
        """``d eta / d RL`` (eq. 3.18), 1/ohm.

        Eq. 3.18 as printed reads ``+ R1 RL^2`` in the numerator; the
        derivative of eq. 3.15 has ``- R1 RL^2`` (with ``+`` it could never
        vanish, and eq. 3.19 follows only from ``-``). The tests check this
        against a numerical derivative of eq. 3.15.
        """
        r1, r2, rl = self.primary.resistance, self.secondary.resistance, self.load
        wm2 = (self.omega * self.mutual) ** 2
        num = wm2 * (r1 * r2 ** 2 + r2 * wm2 - r1 * rl ** 2)
        den = (r2 + rl) ** 2 * (r1 * r2 + r1 * rl + wm2) ** 2
        return num / den

    @property
    def optimal_load(self):
        """Load that maximises eq. 3.15 (eq. 3.19), ohm."""
        r1, r2 = self.primary.resistance, self.secondary.resistance
        wm2 = (self.omega * self.mutual) ** 2
        if r1 == 0:
            return math.inf
        return math.sqrt(r1 * r2 * (r1 * r2 + wm2)) / r1

    def supply_current(self, p_out):
        """RMS source current for ``p_out`` (W) into the load (eq. 3.16), A."""
        return math.sqrt(_non_negative("Output power", p_out) / (self.tuned_gain ** 2 * self.load))

    def supply_voltage(self, p_out):
        """RMS source voltage for ``p_out`` (W) into the load (eq. 3.17), V."""
        return self.supply_current(p_out) * self.tuned_z1

    def input_power(self, p_out):
        """Power from the source for ``p_out`` (W) into the load (eq. 3.13), W."""
        return self.supply_current(p_out) ** 2 * self.tuned_z1


def table_3_3(primary=1, coupling=0.28, load=50.0, frequency=None):
    """The test setup of table 3.3: primary ``primary`` (1-3) with the secondary.

    Parameters
    ----------
    primary : int
        1, 2 or 3.
    coupling : float
        ``k``; the thesis does not state the value used in ch. 3.2.1. 0.28 is
        the middle of fig. 3.6's 0.24-0.32, and it is the value that reproduces
        ch. 3.2.3's peak ``|i1 i2| = 3.44 A^2`` of that simulation (see
        docs/cpt.md).
    load : float, ohm
    frequency : float, Hz or None
        Drive frequency; ``None`` uses the primary's resonance.
    """
    if primary not in (1, 2, 3):
        raise ValueError(f"Primary must be 1, 2 or 3, not {primary!r}")
    l1, r1, f1 = TABLE_3_3_PRIMARIES[primary - 1]
    l2, r2, f2 = TABLE_3_3_SECONDARY
    return SeriesSeries(Coil.tuned(l1, r1, f1), Coil.tuned(l2, r2, f2), coupling, load,
                        f1 if frequency is None else frequency)


def rectifier_load(bus_voltage, dc_current):
    """Equivalent AC load of a diode bridge into a stiff DC bus, ohm.

    A full bridge fed by the (sinusoidal) secondary current into a capacitor
    bus at ``bus_voltage`` sees a square voltage of amplitude ``bus_voltage``
    in phase with the current; its fundamental over the fundamental current is
    ``8 / pi^2 * V_dc / I_dc``.

    Parameters
    ----------
    bus_voltage : float, V
    dc_current : float, A
    """
    return 8.0 / math.pi ** 2 * bus_voltage / dc_current
