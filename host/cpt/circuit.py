"""Steady state of the series-series resonant CPT circuit (thesis eqs. 3.1-3.19).

The circuit of thesis fig. 3.1: a primary coil ``L1`` (resistance ``R1``) in
series with ``C1`` driven by a source of RMS voltage ``V1``, coupled by
``M = k sqrt(L1 L2)`` to a secondary coil ``L2`` (``R2``) in series with ``C2``
and a load ``RL``. All quantities are RMS phasors at the drive frequency.

Two levels are offered:

* the thesis' closed forms (eqs. 3.7, 3.10, 3.12, 3.15-3.17, 3.19), valid when both
  circuits are tuned to the drive frequency (eqs. 3.6 and 3.9);
* :meth:`SeriesSeries.phasors`, the full complex solution of eqs. 3.2-3.3 at
  any frequency, which the closed forms are checked against and which the
  transient model is compared with when the drive is detuned.
"""

import math
from dataclasses import dataclass, replace

from contract.checks import check_choice, check_int, check_real, is_real

__all__ = [
    "Coil",
    "SeriesSeries",
    "resonant_capacitance",
    "check_coupling",
    "TABLE_3_3_PRIMARIES",
    "TABLE_3_3_SECONDARY",
    "table_3_3",
]


def _positive(name, value):
    return check_real(value, name, minimum=0, above=True)


def _non_negative(name, value):
    return check_real(value, name, minimum=0)


def check_coupling(value, what="Coupling", positive=False):
    """Check a coupling factor ``0 <= k < 1`` (``0 < k < 1`` if ``positive``); return it.

    Raises
    ------
    TypeError
        ``value`` is not a real number.
    ValueError
        ``value`` is NaN or outside ``[0, 1)``.
    """
    rule = f"{what} must be a number in {'(' if positive else '['}0, 1), not {value!r}"
    if not is_real(value):
        raise TypeError(rule)
    if not (0 < value < 1 if positive else 0 <= value < 1):
        raise ValueError(rule)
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

    def reactance(self, frequency):
        """``omega L - 1 / (omega C)`` at ``frequency`` (Hz), ohm."""
        if not (type(frequency) is float and 0 < frequency < math.inf):   # fast path: hot loops
            frequency = _positive("Frequency", frequency)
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
#: Table 3.3: the secondary of the ch. 3.3 test setup (49 uH, 0.3 ohm,
#: 14.1 nF, 191 kHz), with the table 3.2 geometry (130 mm wide). Ch. 4.4
#: replaced that geometry for the final prototype (115 mm, bundle 27.5 mm,
#: r1 2.5 mm, r2 30 mm) and gives no inductance or resistance for it.
TABLE_3_3_SECONDARY = (49e-6, 0.3, 191e3)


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
        for name in ("primary", "secondary"):
            if not isinstance(getattr(self, name), Coil):
                raise TypeError(f"{name.capitalize()} must be a Coil, not {getattr(self, name)!r}")
        check_coupling(self.coupling)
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
        return self._z2(self.load)

    @property
    def reflected_impedance(self):
        """Reflected impedance ``Z_R = omega^2 M^2 / Z2`` (eq. 3.5), complex ohm."""
        return self._reflected(self._z2(self.load))

    @property
    def z1(self):
        """Impedance seen by the source (eq. 3.8), complex ohm."""
        return self._z1(self._z2(self.load))

    @property
    def gain(self):
        """Current gain ``G = I2 / I1`` (eq. 3.12 before tuning), complex."""
        return self._gain(self._z2(self.load))

    # Eqs. 3.4, 3.5, 3.8 and 3.12 for a given Z2, so that :meth:`solve` can
    # try many loads without building a circuit for each.
    def _z2(self, load):
        return complex(self.secondary.resistance + load, self.secondary.reactance(self.frequency))

    def _reflected(self, z2):
        return (self.omega * self.mutual) ** 2 / z2

    def _z1(self, z2):
        return complex(self.primary.resistance, self.primary.reactance(self.frequency)) \
            + self._reflected(z2)

    def _gain(self, z2):
        return 1j * self.omega * self.mutual / z2

    def phasors(self, v1):
        """RMS phasors ``(I1, I2)`` for a source of RMS voltage ``v1`` (V), A."""
        return self.solve(check_real(v1, "Source voltage"), self.load)

    def solve(self, v1, load):
        """``(I1, I2)`` (A) of :meth:`phasors` with the load replaced by ``load`` (ohm).

        Unchecked: for inner loops (a rectifier's load search) that would
        otherwise build a circuit per trial load.
        """
        z2 = self._z2(load)
        i1 = v1 / self._z1(z2)
        return i1, self._gain(z2) * i1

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
        amplitude = check_real(amplitude, "Square-wave amplitude")
        harmonics = check_int(harmonics, "Harmonics", minimum=1)
        p_in = p_out = 0.0
        for n in range(1, harmonics + 1, 2):
            v = 4 * amplitude / (n * math.pi * math.sqrt(2))
            pi, po = self.with_(frequency=n * self.frequency).powers(v)
            p_in += pi
            p_out += po
        return p_in, p_out

    # -- tuned closed forms (eqs. 3.7, 3.10, 3.12, 3.15-3.17, 3.19) -----------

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
        p_out = _non_negative("Output power", p_out)
        if not self.load > 0 or not self.coupling > 0:
            raise ValueError(f"Load and coupling must be positive to deliver power, not "
                             f"{self.load!r} ohm and {self.coupling!r}")
        return math.sqrt(p_out / (self.tuned_gain ** 2 * self.load))

    def supply_voltage(self, p_out):
        """RMS source voltage for ``p_out`` (W) into the load (eq. 3.17), V."""
        return self.supply_current(p_out) * self.tuned_z1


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
    check_choice(primary, "Primary", (1, 2, 3))
    l1, r1, f1 = TABLE_3_3_PRIMARIES[primary - 1]
    l2, r2, f2 = TABLE_3_3_SECONDARY
    return SeriesSeries(Coil.tuned(l1, r1, f1), Coil.tuned(l2, r2, f2), coupling, load,
                        f1 if frequency is None else frequency)

