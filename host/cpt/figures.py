"""The thesis figures as numbers: what ``mlcms cpt`` plots and ``mlcms bench cpt`` reports.

Each function returns plain data (no plotting), so that the command, the
benchmark and the docs quote the same computation.
"""

import math

import numpy as np

from .bus import deadtime_drop
from .circuit import table_3_3
from .transient import settling_time, simulate_square, square_amplitude

__all__ = ["F_SQUARE", "transient_250w", "quasi_static", "ch_7_5_3_drop"]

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


def ch_7_5_3_drop(power=57.0, dead_time=30e-3, capacitance=10e-3, v0=58.0):
    """Bus voltage after the measured 30 ms hand-over at 57 W on 10 mF from 58 V, V."""
    return deadtime_drop(power, dead_time, capacitance, v0)
