"""The rotary axis of the manipulator: motor, arm, current amplifier, encoder.

Numbers from the thesis where it has them (table 5.1, ch. 5.5.1, ch. 7.5.2),
from ``docs/motion.md`` for the encoder and pole pairs, and *assumed* (named
so, with the reason) everywhere else. Between two events the amplifier's
current reference is constant and the plant is integrated in closed form.
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from contract.checks import check_int, check_real

#: Motor constant, N m / A (thesis table 5.1, rotary motor).
MOTOR_CONSTANT = 0.11
#: Peak current, A (table 5.1); full scale of the 16-bit current words.
PEAK_CURRENT = 15.3
#: Rotor plus arm inertia, kg m^2 (thesis ch. 7.5.2: "J = 1e-4 kg m^2").
INERTIA = 1e-4
#: Encoder counts per revolution: 40 urad (ch. 5.1; docs/motion.md: 157 080).
COUNTS_PER_REV = 157_080
#: Pole pairs: assumed in docs/motion.md (9), kept here for the same motor.
POLE_PAIRS = 9
#: ASSUMED Coulomb friction, N m. The thesis gives none; 2 mN m is 0.7 % of
#: the 0.28 N m continuous torque, the order of a small slotless motor in
#: ball bearings.
COULOMB_FRICTION = 2e-3
#: ASSUMED viscous friction, N m s / rad (bearings and eddy currents; small).
VISCOUS_FRICTION = 1e-5
#: ASSUMED velocity below which Coulomb friction is smoothed (tanh), rad/s:
#: keeps the explicit friction term stable over the loop's 5-100 us steps.
FRICTION_SMOOTHING = 0.01
#: ASSUMED current-amplifier bandwidth, Hz (first order). The thesis gives
#: none; 2 kHz is typical of an analogue servo amplifier's current loop and
#: well above the 30 Hz position loop.
AMPLIFIER_BANDWIDTH = 2000.0


@dataclass(frozen=True)
class Plant:
    """Rotary motor with arm, current amplifier and encoder.

    Parameters
    ----------
    motor_constant : float, N m / A
    inertia : float, kg m^2
    coulomb : float, N m
    viscous : float, N m s / rad
    amplifier_hz : float, Hz
        First-order bandwidth of the current amplifier.
    counts_per_rev : int
    pole_pairs : int
    peak_current : float, A
        Full scale of the signed 16-bit current words on the link.
    """

    motor_constant: float = MOTOR_CONSTANT
    inertia: float = INERTIA
    coulomb: float = COULOMB_FRICTION
    viscous: float = VISCOUS_FRICTION
    amplifier_hz: float = AMPLIFIER_BANDWIDTH
    counts_per_rev: int = COUNTS_PER_REV
    pole_pairs: int = POLE_PAIRS
    peak_current: float = PEAK_CURRENT

    def __post_init__(self):
        check_real(self.motor_constant, "Motor constant", minimum=0, above=True)
        check_real(self.inertia, "Inertia", minimum=0, above=True)
        check_real(self.coulomb, "Coulomb friction", minimum=0)
        check_real(self.viscous, "Viscous friction", minimum=0)
        check_real(self.amplifier_hz, "Amplifier bandwidth", minimum=0, above=True)
        check_int(self.counts_per_rev, "Counts per revolution", minimum=1)
        check_int(self.pole_pairs, "Pole pairs", minimum=1)
        check_real(self.peak_current, "Peak current", minimum=0, above=True)

    def with_(self, **kw):
        return replace(self, **kw)

    @property
    def resolution(self):
        """Encoder resolution, rad per count."""
        return 2 * math.pi / self.counts_per_rev

    @property
    def amplifier_tau(self):
        return 1.0 / (2 * math.pi * self.amplifier_hz)

    def count(self, theta):
        """Encoder count of angle ``theta`` (rad): the quantisation of the decoder."""
        return math.floor(theta / self.resolution)

    def current_word(self, current):
        """Signed 16-bit current word (full scale :attr:`peak_current`), saturated."""
        w = round(current / self.peak_current * 32767)
        return max(-32768, min(32767, w))

    def word_current(self, word):
        return word * self.peak_current / 32767

    def response(self, f):
        """Linear FRF current reference -> angle (rad/A): amplifier, inertia, viscous friction."""
        s = 2j * np.pi * np.asarray(f, dtype=float)
        return self.motor_constant / (1 + s * self.amplifier_tau) / (s * (self.inertia * s + self.viscous))


class PlantState:
    """Angle, speed and amplifier current, advanced in closed form.

    Between events the current reference ``i_ref`` is constant; friction and
    the commutation factor (``cos`` of the electrical angle error, when the
    phase currents were commutated at angle ``theta_c``) are taken at the
    middle of each sub-step (sub-steps of at most :data:`MAX_STEP`).
    """

    MAX_STEP = 50e-6
    #: sub-step while the commutation factor follows the rotor
    COMMUTATED_STEP = 50e-6

    def __init__(self, plant, theta=0.0, omega=0.0):
        self.p = plant
        self.theta = theta
        self.omega = omega
        self.current = 0.0
        self.t = 0.0
        # constants of the closed form, once (advance runs millions of times)
        self._tau = plant.amplifier_tau
        self._kt_j = plant.motor_constant / plant.inertia
        self._coulomb_j = plant.coulomb / plant.inertia
        self._viscous_j = plant.viscous / plant.inertia
        self._pp = plant.pole_pairs

    def advance(self, t_end, i_ref, torque_factor=1.0, disturbance=0.0, theta_c=None):
        """Integrate to ``t_end`` with reference ``i_ref`` (A).

        ``theta_c``: the phase currents were commutated for this angle (rad);
        the torque then falls with ``cos(p (theta - theta_c))`` as the rotor
        moves on. ``None``: ``torque_factor`` throughout.
        """
        tau = self._tau
        exp, tanh, cos = math.exp, math.tanh, math.cos
        max_h = self.MAX_STEP if theta_c is None else self.COMMUTATED_STEP
        a_d = disturbance / self.p.inertia
        while self.t < t_end:
            h = t_end - self.t
            if h > max_h:
                h = max_h
            w = self.omega
            if theta_c is not None:
                torque_factor = cos(self._pp * (self.theta + 0.5 * w * h - theta_c))
            kj = self._kt_j * torque_factor
            a_f = a_d - self._coulomb_j * tanh(w / FRICTION_SMOOTHING) - self._viscous_j * w
            d = self.current - i_ref
            e = exp(-h / tau)
            one = tau * (1 - e)                    # int_0^h e^{-t/tau}
            two = tau * (h - one)                  # int_0^h int_0^t e^{-s/tau}
            self.theta += w * h + kj * (i_ref * h * h / 2 + d * two) + a_f * h * h / 2
            self.omega = w + kj * (i_ref * h + d * one) + a_f * h
            self.current = i_ref + d * e
            self.t += h
