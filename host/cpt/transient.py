"""Transient of the series-series CPT driven by a square wave (eqs. 3.20-3.30).

State ``x = [q1, i1, q2, i2]`` (eq. 3.23: charges of ``C1`` and ``C2`` and the
two loop currents), input ``u1`` (the square-wave source), outputs ``i1, i2``.

Eq. 3.26's ``A`` is used as printed. Eq. 3.27's ``B`` is printed with the
opposite sign: solving eqs. 3.20-3.21 for the derivatives gives
``di1/dt = ... - L2 u1 / alpha`` with ``alpha = M^2 - L1 L2 < 0`` (eq. 3.30),
so a positive ``u1`` must raise ``i1``; ``B = -[0, L2, 0, M]^T / alpha`` here
(the printed sign only flips every current, not the powers' magnitudes).

Three solvers, which the tests hold against each other:

``expm`` (default)
    The square wave is piecewise constant, so each half period has the exact
    solution ``x(t + h) = expm(A h) x(t) + ...`` (scipy.linalg.expm on the
    state augmented with the input). Energies over a half period are exact too:
    the source's from the charge ``q1`` (``int i1 dt``), the load's from Van
    Loan's block-matrix integral of ``RL i2^2``. The coupling ``k`` may change
    from one half period to the next (it is evaluated at the middle of each).
``modal``
    The same exact solution through the eigen-decomposition of ``A``
    (numpy.linalg.eig): ``x(t + h) = x_p + V exp(L h) V^-1 (x(t) - x_p)`` with
    the equilibrium ``x_p = -A^-1 B u``, and the load energy in closed form
    from the modal exponentials. A few tens of times cheaper than ``expm``
    when ``k`` changes every half period (the quasi-static study).
``ivp``
    scipy.integrate.solve_ivp (DOP853), restarted at every switching edge with
    ``max_step`` a fraction of the half period, integrating the load energy as
    an extra state. Slower; kept as the independent check.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from contract.checks import check_choice, check_int, check_real

from .circuit import SeriesSeries, check_coupling

__all__ = ["state_space", "square_amplitude", "Transient", "simulate_square", "settling_time"]


def state_space(circuit, coupling=None):
    """``(A, B, C, D)`` of eqs. 3.26-3.30 for ``circuit``.

    Parameters
    ----------
    circuit : SeriesSeries
    coupling : float or None
        Overrides ``circuit.coupling``.

    Returns
    -------
    A : ndarray (4, 4), B : ndarray (4,), C : ndarray (2, 4), D : ndarray (2,)
    """
    if not isinstance(circuit, SeriesSeries):
        raise TypeError(f"Circuit must be a SeriesSeries, not {circuit!r}")
    k = circuit.coupling if coupling is None else check_coupling(coupling)
    l1, l2 = circuit.primary.inductance, circuit.secondary.inductance
    c1, c2 = circuit.primary.capacitance, circuit.secondary.capacitance
    r1 = circuit.primary.resistance
    r2 = circuit.secondary.resistance + circuit.load
    m = k * math.sqrt(l1 * l2)
    alpha = m * m - l1 * l2
    a = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [l2 / (c1 * alpha), l2 * r1 / alpha, m / (c2 * alpha), m * r2 / alpha],
        [0.0, 0.0, 0.0, 1.0],
        [m / (c1 * alpha), m * r1 / alpha, l1 / (c2 * alpha), l1 * r2 / alpha],
    ])
    b = -np.array([0.0, l2 / alpha, 0.0, m / alpha])
    c = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    d = np.zeros(2)
    return a, b, c, d


def square_amplitude(rms_sine):
    """Square-wave amplitude with the fundamental of RMS ``rms_sine`` (V).

    The thesis (ch. 3.2.1) multiplies the RMS sine voltage by ``sqrt(2) pi / 4``.
    """
    rms_sine = check_real(rms_sine, "RMS voltage", minimum=0)
    return rms_sine * math.sqrt(2) * math.pi / 4


@dataclass
class Transient:
    """Result of :func:`simulate_square`.

    Attributes
    ----------
    t : ndarray, s
        End time of each half period (``t[0]`` is the end of the first).
    p_in, p_out : ndarray, W
        Mean source power and mean load power over each half period.
    coupling, amplitude : ndarray
        ``k`` and the square-wave amplitude (V) used in each half period.
    state : ndarray (n, 4)
        ``[q1, i1, q2, i2]`` at the end of each half period (C, A).
    wave_t, wave_u, wave_i1, wave_i2 : ndarray or None
        Waveforms at ``substeps`` points per half period, if asked for.
    """

    t: np.ndarray
    p_in: np.ndarray
    p_out: np.ndarray
    coupling: np.ndarray
    amplitude: np.ndarray
    state: np.ndarray
    wave_t: np.ndarray = None
    wave_u: np.ndarray = None
    wave_i1: np.ndarray = None
    wave_i2: np.ndarray = None

    def period_power(self):
        """``(t, p_in, p_out)`` averaged over whole periods (pairs of halves)."""
        n = len(self.t) // 2 * 2
        t = self.t[1:n:2]
        p_in = 0.5 * (self.p_in[0:n:2] + self.p_in[1:n:2])
        p_out = 0.5 * (self.p_out[0:n:2] + self.p_out[1:n:2])
        return t, p_in, p_out


def _augmented(a, b):
    # z = [x, u]: the input is a fifth state that stays constant over a half
    # period, so one propagator serves both polarities and any amplitude.
    abar = np.zeros((5, 5))
    abar[:4, :4] = a
    abar[:4, 4] = b
    return abar


def _propagators(abar, h, load, substeps, omega):
    # Charges are scaled by omega (to amperes) before expm: the unscaled matrix
    # mixes 1e-6 C with 1 A and costs expm many more squarings.
    s = np.array([omega, 1.0, omega, 1.0, 1.0])
    abar_s = abar * s[:, None] / s[None, :]
    q = np.zeros((5, 5))
    q[3, 3] = load
    vl = np.zeros((10, 10))
    vl[:5, :5] = -abar_s.T
    vl[:5, 5:] = q
    vl[5:, 5:] = abar_s
    e = expm(vl * h)
    phi_s = e[5:, 5:]
    gram_s = phi_s.T @ e[:5, 5:]   # int_0^h expm(Abar s)^T Q expm(Abar s) ds (Van Loan)
    phi = phi_s / s[:, None] * s[None, :]
    gram = gram_s * s[:, None] * s[None, :]
    sub = None
    if substeps:
        sub = expm(abar_s * (h / substeps)) / s[:, None] * s[None, :]
    return phi, gram, sub


def _modal(a, b, h, omega):
    # Eigen-decomposition of the (charge-scaled) state matrix: x(s) = x_p +
    # V exp(L s) V^-1 (x0 - x_p) with x_p = -A^-1 B u, and the load energy
    # int i2^2 in closed form from the modal exponentials. Exact like expm,
    # and a few tens of times cheaper when k changes every half period.
    s = np.array([omega, 1.0, omega, 1.0])
    a_s = a * s[:, None] / s[None, :]
    lam, v = np.linalg.eig(a_s)
    vi = np.linalg.inv(v)
    xp_unit = -np.linalg.solve(a_s, b * s)      # equilibrium for u = 1
    z = lam * h
    e1 = np.expm1(z) / lam                      # int_0^h exp(lam s) ds
    lsum = lam[:, None] + lam[None, :]
    e2 = np.expm1(lsum * h) / lsum              # int_0^h exp((lam_j + lam_k) s) ds
    return s, lam, v, vi, xp_unit, np.exp(z), e1, e2


def simulate_square(circuit, amplitude, duration, frequency=None, coupling=None,
                    method="expm", substeps=0, max_step_fraction=1 / 64, x0=None):
    """Drive ``circuit`` with a 50 % square wave of ``amplitude`` for ``duration``.

    Parameters
    ----------
    circuit : SeriesSeries
    amplitude : float or callable, V
        Square-wave amplitude (``+amplitude`` / ``-amplitude``); a callable is
        called as ``amplitude(t, k)`` once per half period (``t`` its middle, s),
        which is how the supply follows eq. 3.17 with a varying coupling.
    duration : float, s
        Rounded down to whole half periods.
    frequency : float or None, Hz
        Square-wave frequency; ``None`` uses ``circuit.frequency``.
    coupling : None, float or callable
        ``k``, constant, or ``coupling(t)`` evaluated at the middle of each
        half period.
    method : "expm", "modal" or "ivp"
        ``modal`` is the same exact solution through an eigen-decomposition
        of ``A`` (no ``expm``): much faster when ``k`` changes every half
        period; the tests hold the three against each other.
    substeps : int
        Waveform points per half period to return (0: none). ``expm`` only.
    max_step_fraction : float
        ``solve_ivp``'s ``max_step`` as a fraction of the half period.
    x0 : array-like or None
        Initial ``[q1, i1, q2, i2]``; zero by default.

    Returns
    -------
    Transient
    """
    if not isinstance(circuit, SeriesSeries):
        raise TypeError(f"Circuit must be a SeriesSeries, not {circuit!r}")
    check_choice(method, "Method", ("expm", "modal", "ivp"))
    substeps = check_int(substeps, "Substeps", minimum=0)
    max_step_fraction = check_real(max_step_fraction, "Maximum step fraction", minimum=0, maximum=1,
                                   above=True)
    f = circuit.frequency if frequency is None else check_real(frequency, "Frequency", minimum=0,
                                                                  above=True)
    h = 0.5 / f
    duration = check_real(duration, "Duration", minimum=0, above=True)
    n = int(math.floor(duration / h + 1e-9))
    if n < 1:
        raise ValueError(f"Duration must cover at least half a period ({h:g} s), not {duration!r}")
    if not callable(amplitude):
        amplitude = check_real(amplitude, "Square-wave amplitude")
    if not (coupling is None or callable(coupling)):
        coupling = check_coupling(coupling)
    if x0 is not None:
        rule = f"Initial state must be four finite numbers [q1, i1, q2, i2], not {x0!r}"
        try:
            x0 = np.asarray(x0, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(rule) from None
        if x0.shape != (4,) or not np.isfinite(x0).all():
            raise ValueError(rule)
    k_of = coupling if callable(coupling) else (
        lambda t, _k=(circuit.coupling if coupling is None else coupling): _k)
    a_of = amplitude if callable(amplitude) else (lambda t, k, _a=float(amplitude): _a)
    load = circuit.load

    x = np.zeros(4) if x0 is None else np.array(x0, dtype=float)
    ts = np.arange(1, n + 1) * h
    p_in = np.empty(n)
    p_out = np.empty(n)
    ks = np.empty(n)
    amps = np.empty(n)
    states = np.empty((n, 4))
    waves = [] if substeps and method == "expm" else None
    cache = {}
    for j in range(n):
        tm = (j + 0.5) * h
        k = check_coupling(k_of(tm), "Coupling (from the callable)")
        amp = check_real(a_of(tm, k), "Square-wave amplitude (from the callable)")
        u = amp if j % 2 == 0 else -amp
        ks[j], amps[j] = k, amp
        if method == "expm":
            if k not in cache:
                if len(cache) > 4:
                    cache.clear()
                a, b, _, _ = state_space(circuit, k)
                cache[k] = _propagators(_augmented(a, b), h, load, substeps, 2 * math.pi * f)
            phi, gram, sub = cache[k]
            z = np.append(x, u)
            if waves is not None:
                zz = z.copy()
                for _ in range(substeps):
                    waves.append((u, zz[1], zz[3]))
                    zz = sub @ zz
            z1 = phi @ z
            e_out = z @ gram @ z
            q1_gain = z1[0] - x[0]
            x = z1[:4]
        elif method == "modal":
            if k not in cache:
                if len(cache) > 4:
                    cache.clear()
                a, b, _, _ = state_space(circuit, k)
                cache[k] = _modal(a, b, h, 2 * math.pi * f)
            sc, _, v, vi, xp_unit, el, e1, e2 = cache[k]
            xs = x * sc
            xp = xp_unit * u
            w = vi @ (xs - xp)
            x1 = xp + (v @ (el * w)).real
            alpha = v[3, :] * w
            p2 = xp[3]
            e_out = load * (p2 * p2 * h + 2 * p2 * (alpha @ e1).real + (alpha @ e2 @ alpha).real)
            x1 = x1 / sc
            q1_gain = x1[0] - x[0]
            x = x1
        else:
            a, b, _, _ = state_space(circuit, k)

            def rhs(t, y, a=a, b=b, u=u):
                dx = a @ y[:4] + b * u
                return np.append(dx, load * y[3] * y[3])

            sol = solve_ivp(rhs, (0.0, h), np.append(x, 0.0), method="DOP853",
                            rtol=1e-10, atol=1e-13, max_step=h * max_step_fraction)
            if not sol.success:  # pragma: no cover - solver failure is a bug
                raise RuntimeError(sol.message)
            y = sol.y[:, -1]
            q1_gain = y[0] - x[0]
            e_out = y[4]
            x = y[:4]
        p_in[j] = u * q1_gain / h
        p_out[j] = e_out / h
        states[j] = x
    result = Transient(ts, p_in, p_out, ks, amps, states)
    if waves is not None:
        w = np.array(waves)
        result.wave_t = np.arange(len(w)) * (h / substeps)
        result.wave_u, result.wave_i1, result.wave_i2 = w[:, 0], w[:, 1], w[:, 2]
    return result


def settling_time(t, p, band=0.02, final=None):
    """First time after which ``p`` stays within ``band`` of its final value.

    Parameters
    ----------
    t : array-like, s
    p : array-like, W
        Per-period mean powers.
    band : float
        Relative tolerance (0.02: 2 %).
    final : float or None, W
        Final value; the last sample by default.

    Returns
    -------
    float, s
        The end of the last period outside the band (every later period is
        inside it); 0 if none is outside, ``inf`` if the last one is.
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    if t.ndim != 1 or t.shape != p.shape or len(t) == 0:
        raise ValueError(f"Times and powers must be 1-D arrays of the same non-zero length, not "
                         f"shapes {t.shape} and {p.shape}")
    band = check_real(band, "Band", minimum=0)
    final = p[-1] if final is None else check_real(final, "Final value")
    outside = np.nonzero(np.abs(p - final) > band * abs(final))[0]
    if len(outside) == 0:
        return 0.0
    last = outside[-1]
    if last == len(p) - 1:
        return math.inf
    return float(t[last])
