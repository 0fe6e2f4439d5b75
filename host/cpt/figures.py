"""The thesis figures as numbers: what ``mlcms cpt`` plots and ``mlcms bench cpt`` reports.

Each function returns plain data (no plotting), so that the command, the
benchmark and the docs quote the same computation.
"""

import math

import numpy as np

from contract.checks import check_int, check_real

from .bus import bus_after_dead_time, min_capacitance_constant_load
from .circuit import Coil, SeriesSeries, check_coupling, table_3_3
from .scenario import Scenario, motor_power, run, worst_case_capacitance
from .transient import settling_time, simulate_square, square_amplitude

__all__ = ["F_SQUARE", "transient_250w", "quasi_static", "efficiency_curves", "capacitor_curve",
           "handover_check"]

#: ch. 3.2.1: the square wave runs 1 kHz above the 190 kHz resonance.
F_SQUARE = 191e3


def transient_250w(duration=0.35e-3, coupling=0.28, substeps=32):
    """Ch. 3.2.1 / fig. 3.8: table 3.3 primary 1, 250 W into 50 ohm.

    Returns
    -------
    dict with ``result`` (:class:`Transient`), per-period ``t``, ``p_in``,
    ``p_out`` (W), ``efficiency``, ``p_out_final`` (W), ``settle_us`` (2 %
    band) and ``peak_i1i2`` (A^2, ch. 3.2.3's 3.44).
    """
    duration = check_real(duration, "Duration", minimum=4 / F_SQUARE)
    substeps = check_int(substeps, "Substeps", minimum=1)
    c = table_3_3(coupling=coupling)
    amp = square_amplitude(c.supply_voltage(250.0))
    r = simulate_square(c, amp, duration, frequency=F_SQUARE, substeps=substeps)
    t, p_in, p_out = r.period_power()
    n = len(r.wave_i1) // 2
    return {
        "result": r,
        "amplitude": amp,
        "t": t,
        "p_in": p_in,
        "p_out": p_out,
        "p_out_final": float(p_out[-1]),
        "efficiency": float(p_out[-1] / p_in[-1]),
        "settle_us": settling_time(t, p_out, band=0.02) * 1e6,
        "peak_i1i2": float(np.max(np.abs(r.wave_i1[n:] * r.wave_i2[n:]))),
    }


def quasi_static(frequencies, k_mean=0.28, k_amp=0.04, p_out=250.0, warm=0.2e-3, periods=2,
                 progress=None):
    """Fig. 3.9: ripple of the transferred power with ``k`` varying sinusoidally.

    The supply follows eq. 3.17 for the instantaneous ``k``. For each frequency
    of the variation, returns the relative peak-to-peak ripple of the
    per-period output power and its largest deviation from the quasi-static
    prediction (the steady state at each period's ``k``).

    Returns
    -------
    list of dict (``f_hz``, ``ripple``, ``deviation``, ``t``, ``p_out``, ``k``)
    """
    frequencies = [check_real(f, "Frequency of the k variation", minimum=0, above=True)
                   for f in frequencies]
    k_mean = check_coupling(k_mean, "Mean coupling")
    k_amp = check_real(k_amp, "Coupling amplitude", minimum=0)
    if not (0 < k_mean - k_amp * 1.05 and k_mean + k_amp * 1.05 < 1):
        raise ValueError(f"Coupling amplitude must keep k in (0, 1) with 5 % margin around "
                         f"{k_mean:g}, not {k_amp!r}")
    p_out = check_real(p_out, "Output power", minimum=0, above=True)
    warm = check_real(warm, "Warm-up time", minimum=0)
    periods = check_int(periods, "Periods", minimum=1)
    c = table_3_3(coupling=k_mean)
    grid = np.linspace(k_mean - k_amp * 1.05, k_mean + k_amp * 1.05, 41)
    steady = np.array([c.with_(frequency=F_SQUARE, coupling=float(g)).square_wave_powers(
        square_amplitude(c.with_(coupling=float(g)).supply_voltage(p_out)), harmonics=31)[1]
        for g in grid])
    out = []
    for f in frequencies:
        def k(t, f=f):
            return k_mean + k_amp * math.sin(2 * math.pi * f * t)

        def amp(t, kk):
            return square_amplitude(c.with_(coupling=kk).supply_voltage(p_out))

        r = simulate_square(c, amp, warm + periods / f, frequency=F_SQUARE, coupling=k,
                            method="modal")
        t, _, po = r.period_power()
        keep = t > warm
        ks = r.coupling[1::2][:len(t)]
        qs = np.interp(ks[keep], grid, steady)
        out.append({
            "f_hz": float(f),
            "ripple": float(np.ptp(po[keep]) / np.mean(po[keep])),
            "deviation": float(np.max(np.abs(po[keep] - qs)) / np.mean(qs)),
            "t": t, "p_out": po, "k": ks,
        })
        if progress is not None:
            progress.update(1)
    return out


#: Fig. 3.3: table 3.1's nominal circuit (100 kHz, 50 uH, k 0.5, 100 ohm, 0.5 ohm).
TABLE_3_1 = dict(f0=100e3, l1=50e-6, l2=50e-6, k=0.5, rl=100.0, r1=0.5, r2=0.5)

#: Fig. 3.3's axes: label -> (parameter, values, display scale, log axis).
_FIG_3_3 = {
    "f0 [kHz]": ("f0", np.linspace(10e3, 300e3, 100), 1e-3, False),
    "L1 [µH]": ("l1", np.linspace(5e-6, 200e-6, 100), 1e6, False),
    "L2 [µH]": ("l2", np.linspace(5e-6, 200e-6, 100), 1e6, False),
    "k": ("k", np.linspace(0.02, 0.95, 100), 1.0, False),
    "RL [Ω]": ("rl", np.geomspace(0.5, 5000, 100), 1.0, True),
    "R1 [Ω]": ("r1", np.linspace(0.01, 5, 100), 1.0, False),
    "R2 [Ω]": ("r2", np.linspace(0.01, 5, 100), 1.0, False),
}


def _table_3_1(**changes):
    p = dict(TABLE_3_1, **changes)
    return SeriesSeries(Coil.tuned(p["l1"], p["r1"], p["f0"]), Coil.tuned(p["l2"], p["r2"], p["f0"]),
                        p["k"], p["rl"], p["f0"])


def efficiency_curves():
    """Fig. 3.3: eq. 3.15 against each parameter around table 3.1's nominal values.

    Returns
    -------
    list of dict (``label``, ``x`` in display units, ``eta``, ``log``,
    ``nominal`` in display units); the ``RL`` entry also has ``optimum``
    (eq. 3.19, ohm) and ``eta_optimum``.
    """
    curves = []
    for label, (key, xs, scale, log) in _FIG_3_3.items():
        eta = np.array([_table_3_1(**{key: float(x)}).efficiency for x in xs])
        curve = {"label": label, "x": xs * scale, "eta": eta, "log": log,
                 "nominal": TABLE_3_1[key] * scale}
        if key == "rl":
            best = _table_3_1().optimal_load
            curve["optimum"] = best
            curve["eta_optimum"] = _table_3_1(rl=best).efficiency
        curves.append(curve)
    return curves


def capacitor_curve(scenario, receiver, dead_times, axis=None, progress=None):
    """Smallest buffer capacitor against the dead time.

    Parameters
    ----------
    scenario : Scenario
    receiver : callable
        As for :func:`host.cpt.scenario.run`.
    dead_times : sequence of float, s
        Dead times to run the whole scenario at (each its worst-phase
        :meth:`~host.cpt.scenario.ScenarioResult.min_capacitance`).
    axis : array-like or None, s
        Dead times for the closed-form bound (the scenario's peak load held
        through the whole dead time from ``v_low``); default 1-60 ms.
    progress : tqdm-like or None
        ``update(1)`` after each run.

    Returns
    -------
    dict with ``axis`` (s), ``bound`` (F), ``peak_w`` (W), ``points``
    (list of ``(dead_time s, capacitor F)``) and ``v_limit`` (V).
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"Scenario must be a Scenario, not {scenario!r}")
    axis = np.linspace(1e-3, 60e-3, 60) if axis is None else np.asarray(axis, dtype=float)
    s = scenario
    peak = s.electronics + motor_power(s, s.beam_speed, s.beam_accel)
    bound = np.array([min_capacitance_constant_load(peak, float(t), s.v_low, s.v_limit) for t in axis])
    points = []
    for td in dead_times:
        points.append((float(td), run(s.with_(dead_time=td), receiver).min_capacitance()))
        if progress is not None:
            progress.update(1)
    return {"axis": axis, "bound": bound, "peak_w": peak, "points": points,
            "bound_at_dead_time": worst_case_capacitance(s), "v_limit": s.v_limit}


def handover_check(power=57.0, dead_time=30e-3, capacitance=10e-3, v0=58.0):
    """The ch. 7.5.3 hand-over as bookkeeping: 30 ms at 57 W on 10 mF from 58 V.

    Circular: 57 W is the draw the measured drop implies
    (``C (58^2 - 55^2) / 2 / 30 ms = 56.5 W``), so this checks the bus
    model's energy balance, not the thesis' number.

    Returns
    -------
    dict with ``bus_v`` (V after the dead time) and ``drop_v`` (V).
    """
    v0 = check_real(v0, "Start voltage", minimum=0)
    bus = bus_after_dead_time(power, dead_time, capacitance, v0)
    return {"bus_v": bus, "drop_v": v0 - bus}
