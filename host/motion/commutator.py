"""Bit-exact model of :class:`hdl.motion.commutator.Commutator`, vectorised over angles."""

import math
from fractions import Fraction
from numbers import Rational

import numpy as np

from contract.checks import check_int


def check_counts_per_period(value):
    """``counts_per_period`` as a positive :class:`~fractions.Fraction`."""
    if isinstance(value, bool) or not isinstance(value, Rational):
        raise TypeError(f"Counts per electrical period must be a positive integer or Fraction, "
                        f"not {value!r}")
    if value <= 0:
        raise ValueError(f"Counts per electrical period must be a positive integer or Fraction, "
                         f"not {value!r}")
    return Fraction(value)


class CommutatorModel:
    """The commutator's arithmetic, exactly.

    :meth:`update` does what one loop of the core does with the inputs it
    samples (wrap tracking included) and returns ``(angle, u, v)``.
    :meth:`sine` and :meth:`setpoint` work on numpy arrays of angles for
    analysis over all angles.

    Parameters
    ----------
    counts_per_period : int or Fraction, counts
    counter_bits, angle_bits, table_bits : int
        As for the core.
    """

    def __init__(self, counts_per_period, *, counter_bits=20, angle_bits=20, table_bits=8):
        cpp = check_counts_per_period(counts_per_period)
        self.counter_bits = check_int(counter_bits, "Counter width", minimum=1)
        self.angle_bits = check_int(angle_bits, "Angle width", minimum=1)
        self.table_bits = check_int(table_bits, "Table address width", minimum=1)
        if angle_bits - 2 <= table_bits:
            raise ValueError(f"Angle width must exceed the table address width by more than 2, "
                             f"not {angle_bits} with {table_bits}")
        self.counts_per_period = cpp
        self.p, self.q = cpp.numerator, cpp.denominator
        self.modulus = 3 * self.p
        self.wrap_step = (3 * self.q << counter_bits) % self.modulus
        self.frac_bits = angle_bits - 2 - table_bits
        n = 1 << table_bits
        table = [min(65535, math.floor(65536 * math.sin(math.pi / 2 * i / n) + 0.5)) for i in range(n)]
        self.table = np.array(table + [65536, 65536], dtype=np.int64)
        self.reset()

    def reset(self):
        self.c_prev = 0
        self.wraps = 0

    def angles(self, count, rezero=False):
        """Track wraps for a sampled ``count``; return the raw angles ``(theta_u, theta_v)``."""
        cb = self.counter_bits
        top_prev, top_now = self.c_prev >> (cb - 2), count >> (cb - 2)
        if rezero:
            self.wraps = 0
        elif top_prev == 3 and top_now == 0:
            self.wraps = (self.wraps + self.wrap_step) % self.modulus
        elif top_prev == 0 and top_now == 3:
            self.wraps = (self.wraps - self.wrap_step) % self.modulus
        self.c_prev = count
        r = (3 * self.q * count + self.wraps) % self.modulus
        rv = (r - self.p) % self.modulus
        n = self.angle_bits
        return (r << n) // self.modulus, (rv << n) // self.modulus

    def sine(self, theta):
        """Interpolated sine of angles ``theta`` (units ``2**-angle_bits`` turn), scale ``2**(16 + F)``, signed."""
        theta = np.asarray(theta, dtype=np.int64)
        n, f = self.angle_bits, self.frac_bits
        quadrant = theta >> (n - 2)
        phi = theta & ((1 << (n - 2)) - 1)
        folded = np.where(quadrant & 1, (1 << (n - 2)) - phi, phi)
        idx, frac = folded >> f, folded & ((1 << f) - 1)
        t0 = self.table[idx]
        t1 = self.table[idx + 1]
        s = (t0 << f) + (t1 - t0) * frac
        return np.where(quadrant >> 1, -s, s)

    def setpoint(self, theta, amplitude):
        """``round(A sin(theta))`` as the core computes it, saturated to 16 bits."""
        s = self.sine(theta)
        a = np.asarray(amplitude, dtype=np.int64)
        shift = 16 + self.frac_bits
        mag = (np.abs(a) * np.abs(s) + (1 << (shift - 1))) >> shift
        value = np.where((a < 0) ^ (s < 0), -mag, mag)
        return np.clip(value, -32768, 32767)

    def update(self, count, amplitude, offset, enable=True, rezero=False):
        """One loop of the core: ``(angle, u, v)``, ``angle`` being that of ``u``."""
        tu, tv = self.angles(count, rezero)
        mask = (1 << self.angle_bits) - 1
        tu, tv = (tu + offset) & mask, (tv + offset) & mask
        if not enable:
            return tu, 0, 0
        return tu, int(self.setpoint(tu, amplitude)), int(self.setpoint(tv, amplitude))

    def exact(self, n, amplitude, offset):
        """Float reference: ``A sin(2 pi (n / cpp + offset / 2**angle_bits))`` and the 120 deg lag."""
        turns = np.asarray(n, dtype=np.float64) / float(self.counts_per_period) + offset / (1 << self.angle_bits)
        a = np.asarray(amplitude, dtype=np.float64)
        return a * np.sin(2 * np.pi * turns), a * np.sin(2 * np.pi * (turns - 1 / 3))
