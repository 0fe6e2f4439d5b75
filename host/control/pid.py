"""The thesis' position controller: a PID with lead and low-pass, tuned like ch. 6.3.3.

Structure (continuous, then Tustin at the controller's sample rate)::

    C(s) = K (1 + w_i / s) (1 + s / w_d) / (1 + s / w_p) / (1 + 2 zeta s / w_lp + s^2 / w_lp^2)

with ``w_d = w_c / beta``, ``w_p = w_c beta`` (lead centred on the
crossover ``w_c``) and ``w_i = w_c / 5`` (ASSUMED: the integrator a fifth of
the bandwidth, the usual rule of thumb; the thesis gives only bandwidth and
margins) and a second-order low-pass with ``zeta = 0.7`` (ASSUMED: with a
first-order one, as in ch. 5.5.1, 46 deg and 15 dB cannot both be met on
this plant, whose only lags are the 8 kHz hold, the computation time and
the 2 kHz amplifier: 46 deg forces at least 17 dB). ``K``, ``beta`` and ``w_lp`` are solved so that the *wired* loop
(:func:`open_loop` with no link) has the thesis' 30 Hz crossover, 46 deg
phase margin and 15 dB gain margin. The wired margins are therefore the
tuning's targets, not an independent check; the check is that a time-domain
FRF of the simulated loop gives the same margins (``tests/control``).
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from contract.checks import check_real

#: Thesis ch. 6.3.3.
BANDWIDTH_HZ = 30.0
PHASE_MARGIN_DEG = 46.0
GAIN_MARGIN_DB = 15.0
#: ASSUMED integrator corner as a fraction of the crossover.
INTEGRATOR_RATIO = 0.2
#: ASSUMED damping of the second-order low-pass.
LOWPASS_DAMPING = 0.7


@dataclass(frozen=True)
class PIDDesign:
    """Continuous parameters of the controller (rad/s, A/rad)."""

    gain: float
    w_i: float
    w_d: float
    w_p: float
    w_lp: float

    def continuous(self):
        """``(num, den)`` polynomials of ``C(s)`` in descending powers."""
        num = self.gain * np.convolve([1.0, self.w_i], [1.0 / self.w_d, 1.0])
        lp = [1.0 / self.w_lp ** 2, 2 * LOWPASS_DAMPING / self.w_lp, 1.0]
        den = np.convolve([1.0, 0.0], np.convolve([1.0 / self.w_p, 1.0], lp))
        return num, den

    def discrete(self, fs):
        """Tustin discretisation at ``fs`` (Hz): ``(b, a)`` in powers of ``z^-1``."""
        key = (self, fs)
        if key not in _DISCRETE:
            if len(_DISCRETE) > 20_000:   # the tuner makes many designs; keep the cache bounded
                _DISCRETE.clear()
            num, den = self.continuous()
            b, a = tustin(num, den, fs)
            _DISCRETE[key] = (b / a[0], a / a[0])
        return _DISCRETE[key]

    def response(self, f, fs):
        """``C(e^{j w T})`` of the discretised controller at frequencies ``f`` (Hz)."""
        b, a = self.discrete(fs)
        zi = np.exp(-2j * np.pi * np.asarray(f, dtype=float) / fs)
        return np.polyval(b[::-1], zi) / np.polyval(a[::-1], zi)


_DISCRETE = {}


def _tustin_basis(n):
    """Rows ``(1 - z^-1)^i (1 + z^-1)^(n - i)``, ascending powers, ``i = 0..n``."""
    rows = []
    for i in range(n + 1):
        t = np.array([1.0])
        for _ in range(i):
            t = np.convolve(t, [1.0, -1.0])
        for _ in range(n - i):
            t = np.convolve(t, [1.0, 1.0])
        rows.append(t)
    return np.array(rows)


_BASIS = {}


def tustin(num, den, fs):
    """``s = 2 fs (1 - z^-1) / (1 + z^-1)`` substituted into ``num / den`` (descending
    powers of ``s``); returns ``(b, a)`` in ascending powers of ``z^-1``
    (what ``scipy.signal.bilinear`` gives, a hundred times faster; a test holds
    the two together)."""
    n = max(len(num), len(den)) - 1
    if n not in _BASIS:
        _BASIS[n] = _tustin_basis(n)
    basis = _BASIS[n]
    scale = (2.0 * fs) ** np.arange(n + 1)

    def sub(p):
        c = np.zeros(n + 1)
        c[:len(p)] = np.asarray(p, float)[::-1]   # c[i]: coefficient of s^i
        return (c * scale) @ basis
    return sub(num), sub(den)


class DiscretePID:
    """The controller as the loop runs it: direct form II transposed, output in A,
    saturated at ``limit`` (anti-windup by clamping the state update)."""

    def __init__(self, design, fs, limit):
        self.b, self.a = design.discrete(fs)
        self.z = np.zeros(len(self.a) - 1)
        self.limit = limit
        self._b = [float(x) for x in self.b]
        self._a = [float(x) for x in self.a]
        self._z = [0.0] * (len(self.a) - 1)

    def step(self, e):
        b, a, z = self._b, self._a, self._z
        y = b[0] * e + z[0]
        z[0] = b[1] * e - a[1] * y + z[1]
        z[1] = b[2] * e - a[2] * y + z[2]
        z[2] = b[3] * e - a[3] * y + z[3]
        z[3] = b[4] * e - a[4] * y
        if y > self.limit:
            return self.limit
        if y < -self.limit:
            return -self.limit
        return y


def design(bandwidth_hz, beta, w_lp, gain=1.0):
    wc = 2 * math.pi * bandwidth_hz
    return PIDDesign(gain, INTEGRATOR_RATIO * wc, wc / beta, wc * beta, w_lp)


def tune(loop_without_controller, fs, bandwidth_hz=BANDWIDTH_HZ, phase_margin=PHASE_MARGIN_DEG,
         gain_margin_db=GAIN_MARGIN_DB):
    """Solve ``K, beta, w_lp`` for crossover, phase margin and gain margin.

    Parameters
    ----------
    loop_without_controller : callable(f) -> complex array
        Everything in the loop but ``C``: hold, delays, amplifier, plant.
    fs : float, Hz
        Controller sample rate.

    Raises
    ------
    ValueError
        The targets cannot be met with this structure.
    """
    from .analysis import TUNE_GRID, margins

    check_real(bandwidth_hz, "Bandwidth", minimum=0, above=True)
    wc = 2 * math.pi * bandwidth_hz

    def build(x):
        # bounded, so that the solver never asks for a meaningless filter
        beta = math.exp(min(max(x[0], math.log(1.01)), math.log(40.0)))
        w_lp = math.exp(min(max(x[1], math.log(0.5 * wc)), math.log(2 * math.pi * 0.4 * fs)))
        d = design(bandwidth_hz, beta, w_lp)
        g = abs(d.response(bandwidth_hz, fs) * loop_without_controller(bandwidth_hz))
        return design(bandwidth_hz, beta, w_lp, 1.0 / g)

    def residual(x):
        d = build(x)
        m = margins(lambda f: d.response(f, fs) * loop_without_controller(f), TUNE_GRID)
        return [m["phase_margin_deg"] - phase_margin, m["gain_margin_db"] - gain_margin_db]

    best = None
    for beta0, lp0 in ((5.0, 9.0), (3.0, 5.0), (8.0, 20.0), (3.0, 20.0)):
            x0 = [math.log(beta0), math.log(lp0 * wc)]
            with np.errstate(all="ignore"):
                x, info, ok, _ = optimize.fsolve(residual, x0, full_output=True)
            r = np.abs(residual(x))
            if ok == 1 and r.max() < 1e-3:
                return build(x)
            if best is None or r.max() < best[0]:
                best = (r.max(), x)
    raise ValueError(f"PID targets {bandwidth_hz} Hz, {phase_margin} deg, {gain_margin_db} dB "
                     f"cannot be met (best residual {best[0] if best else float('nan'):.3g})")
