"""The reference move of the arm (the thesis does not state the move of fig. 6.10).

ASSUMED move: a swing of 1 rad (57 deg) and back, each stroke a
trapezoidal velocity profile with 5 rad/s peak and 50 rad/s^2 (0.3 s per
stroke), with dwells before, between and after. Chosen before any
comparison with table 6.4: an arm swing of a few tens of degrees in a few
tenths of a second, slow enough that the 0.11 N m / A motor needs only
0.05 A for the acceleration of J = 1e-4 kg m^2 (friction dominates), and it
has zero-velocity stretches, where the thesis saw the chattering vanish.
No feedforward: the thesis mentions none for this test.
"""

from dataclasses import dataclass

import numpy as np

from contract.checks import check_real


@dataclass(frozen=True)
class Move:
    """Out-and-back trapezoidal move.

    Parameters
    ----------
    stroke : float, rad
    speed : float, rad/s
    accel : float, rad/s^2
    dwell : float, s
        Before the first stroke, between the strokes (twice this) and after.
    """

    stroke: float = 1.0
    speed: float = 5.0
    accel: float = 50.0
    dwell: float = 0.05

    def __post_init__(self):
        for name, v in (("Stroke", self.stroke), ("Speed", self.speed), ("Acceleration", self.accel)):
            check_real(v, name, minimum=0, above=True)
        check_real(self.dwell, "Dwell", minimum=0)
        if self.speed ** 2 / self.accel > self.stroke:
            raise ValueError(f"Speed must allow a cruise within the stroke, not {self.speed!r}")

    @property
    def stroke_time(self):
        return self.stroke / self.speed + self.speed / self.accel

    @property
    def duration(self):
        return 4 * self.dwell + 2 * self.stroke_time

    def _stroke(self, t):
        """Position along one stroke at times ``t`` (0..stroke_time)."""
        ta = self.speed / self.accel
        T = self.stroke_time
        t = np.clip(t, 0.0, T)
        up = 0.5 * self.accel * t ** 2
        cruise = 0.5 * self.accel * ta ** 2 + self.speed * (t - ta)
        down = self.stroke - 0.5 * self.accel * (T - t) ** 2
        return np.where(t < ta, up, np.where(t < T - ta, cruise, down))

    def position(self, t):
        """Reference angle, rad, at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        t1 = self.dwell
        t2 = t1 + self.stroke_time + 2 * self.dwell
        return self._stroke(t - t1) - self._stroke(t - t2)

    def velocity(self, t, h=1e-6):
        return (self.position(np.asarray(t) + h) - self.position(np.asarray(t) - h)) / (2 * h)


@dataclass(frozen=True)
class Ramp:
    """Constant speed from angle 0 (for the FRF, measured around a constant velocity
    as the thesis' ch. 5.5.1 does)."""

    speed: float = 5.0

    def position(self, t):
        return self.speed * np.asarray(t, dtype=float)
