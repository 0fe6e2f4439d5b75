"""Figures of the CPT study (``mlcms cpt``): one function per figure.

Each takes the plain data of :mod:`host.cpt.figures` or
:mod:`host.cpt.scenario` and returns a matplotlib ``Figure``; save it with
:func:`mlcms.plots.save`. A quantity has the same colour in every panel and
figure (:data:`COLOURS`).
"""

import numpy as np

from . import figure

__all__ = ["COLOURS", "long_stroke", "transient_250w", "quasi_static", "efficiency_parameters",
           "min_capacitor"]

#: One colour per quantity, across panels and figures.
COLOURS = {
    "bus": "C0",
    "drawn": "C1",
    "received": "C2",
    "load": "C3",
    "position": "C4",
    "accel": "C5",
    "primary": "C7",
    "dead": "0.85",
    "i1": "C1",
    "i2": "C2",
    "u1": "C0",
    "model": "C0",
    "point": "C3",
}

def _shade_dead_windows(ax, t, windows, label=None):
    for n, (i, j) in enumerate(windows):
        ax.axvspan(t[i] - (t[1] - t[0]), t[min(j, len(t) - 1)] - (t[1] - t[0]), color=COLOURS["dead"],
                   lw=0, label=label if n == 0 else None, zorder=0)


def long_stroke(result):
    """Fig. 7.33 (and 3.14-3.17): bus, active primary, powers, load and motion.

    Parameters
    ----------
    result : host.cpt.scenario.ScenarioResult
    """
    s, b = result.scenario, result.bus
    fig, ax = figure(5, 1, figsize=(9, 12), sharex=True)
    windows = result.dead_windows
    _shade_dead_windows(ax[0], b.t, windows, "dead time (no primary)")
    ax[0].plot(b.t, b.v, lw=0.8, color=COLOURS["bus"], label="bus voltage")
    ax[0].axhline(s.v_high, color="k", ls=":", lw=0.7, label=f"thresholds {s.v_low:g} / {s.v_high:g} V")
    ax[0].axhline(s.v_low, color="k", ls=":", lw=0.7)
    ax[0].axhline(s.v_limit, color="k", ls="--", lw=0.7, label=f"amplifier limit {s.v_limit:g} V")
    low = min(s.v_limit, float(b.v.min()))
    ax[0].set_ylim(low - 2.6, s.v_high + 0.8)
    ax[0].set_ylabel("bus voltage [V]")
    ax[0].set_title(f"long-stroke move (ch. 7.5.3): C = {s.capacitance * 1e3:.3g} mF, "
                    f"dead time {s.dead_time * 1e3:.3g} ms")
    ax[0].legend(loc="lower right", fontsize=8, ncol=4)

    _shade_dead_windows(ax[1], b.t, windows)
    ax[1].step(b.t, b.active, where="post", lw=0.8, color=COLOURS["primary"])
    used = sorted(set(int(a) for a in b.active))
    names = {-1: "none", 1: "1 (coil 86)", 4: "4 (its right\nneighbour)"}
    ax[1].set_yticks(used, [names.get(a, str(a)) for a in used])
    ax[1].set_ylim(min(used) - 0.5, max(used) + 0.5)
    ax[1].set_ylabel("active primary")

    _shade_dead_windows(ax[2], b.t, windows)
    ax[2].plot(b.t, b.p_drawn, lw=0.6, color=COLOURS["drawn"], label="drawn from the ground supply")
    ax[2].plot(b.t, b.p_rx, lw=0.6, color=COLOURS["received"], label="received by the bus")
    ax[2].set_ylabel("power [W]")
    ax[2].set_ylim(0, max(b.p_drawn.max(), b.p_rx.max()) * 1.45)
    ax[2].legend(loc="upper right", fontsize=8, ncol=2)

    _shade_dead_windows(ax[3], b.t, windows)
    ax[3].plot(b.t, b.p_load, lw=0.8, color=COLOURS["load"])
    ax[3].set_ylabel("load [W]\n(5 W + drives)")

    _shade_dead_windows(ax[4], b.t, windows)
    lx, = ax[4].plot(result.t, result.x * 1e3, lw=0.9, color=COLOURS["position"], label="platform x")
    ax[4].set_ylabel("platform x [mm]")
    ax[4].set_xlabel("time [s]")
    twin = ax[4].twinx()
    la, = twin.plot(result.t, result.beam_accel, lw=0.6, color=COLOURS["accel"],
                    label="beam acceleration")
    twin.set_ylabel("beam acceleration [m/s²]")
    twin.set_ylim(-1.6 * s.beam_accel, 1.6 * s.beam_accel)
    ax[4].set_ylim(0, 1.6 * s.x_end * 1e3)
    ax[4].legend(handles=[lx, la], loc="upper left", fontsize=8, ncol=2)
    return fig


def transient_250w(tr):
    """Fig. 3.8: per-period powers and the first 40 us of the waveforms.

    Parameters
    ----------
    tr : dict
        :func:`host.cpt.figures.transient_250w`.
    """
    res = tr["result"]
    fig, ax = figure(2, 1, figsize=(9, 7))
    ax[0].plot(tr["t"] * 1e6, tr["p_in"], color=COLOURS["drawn"], label="from the source (real)")
    ax[0].plot(tr["t"] * 1e6, tr["p_out"], color=COLOURS["received"], label="into 50 Ω")
    ax[0].axvline(tr["settle_us"], color="k", ls=":", lw=0.8,
                  label=f"within 2 % after {tr['settle_us']:.0f} µs")
    ax[0].set_xlabel("time [µs]")
    ax[0].set_ylabel("mean power per period [W]")
    ax[0].set_title(f"table 3.3 primary 1, 191 kHz square wave: {tr['p_out_final']:.1f} W at "
                    f"{tr['efficiency'] * 100:.1f} %")
    ax[0].legend(loc="lower right", fontsize=8)
    w = res.wave_t <= 40e-6
    ax[1].plot(res.wave_t[w] * 1e6, res.wave_u[w] / tr["amplitude"] * np.max(np.abs(res.wave_i2)),
               lw=0.6, color=COLOURS["u1"], label=f"u1 (±{tr['amplitude']:.0f} V, scaled)")
    ax[1].plot(res.wave_t[w] * 1e6, res.wave_i1[w], color=COLOURS["i1"], label="i1 (primary)")
    ax[1].plot(res.wave_t[w] * 1e6, res.wave_i2[w], color=COLOURS["i2"], label="i2 (secondary)")
    ax[1].set_xlabel("time [µs]")
    ax[1].set_ylabel("current [A]")
    lim = np.max(np.abs(res.wave_i2)) * 1.5
    ax[1].set_ylim(-lim, lim)
    ax[1].legend(loc="upper left", fontsize=8, ncol=3)
    return fig


def quasi_static(qs):
    """Fig. 3.9: output power with ``k`` varying, ripple and deviation against frequency.

    Parameters
    ----------
    qs : list of dict
        :func:`host.cpt.figures.quasi_static`.
    """
    import matplotlib

    fig, ax = figure(2, 1, figsize=(9, 7.5))
    # One colour per frequency, the same in both panels.
    cmap = matplotlib.colormaps["viridis"]
    colours = [cmap(i / max(len(qs) - 1, 1) * 0.9) for i in range(len(qs))]
    for q, colour in zip(qs, colours):
        keep = q["t"] > 0.2e-3
        ax[0].plot((q["t"][keep] - 0.2e-3) * q["f_hz"], q["p_out"][keep], lw=0.9, color=colour,
                   label=f"{q['f_hz']:g} Hz")
    ax[0].set_xlabel("periods of the k variation (after 0.2 ms of start-up)")
    ax[0].set_ylabel("output power [W]")
    ax[0].set_title("k = 0.28 ± 0.04 sinusoidal, supply by eq. 3.17")
    ax[0].legend(title="k varies at", fontsize=7, title_fontsize=8, loc="center left",
                 bbox_to_anchor=(1.01, 0.5))
    f = [q["f_hz"] for q in qs]
    ripple = [q["ripple"] * 100 for q in qs]
    deviation = [q["deviation"] * 100 for q in qs]
    ax[1].loglog(f, ripple, "-", color="k", lw=1, label="peak-to-peak ripple (circles)")
    ax[1].loglog(f, deviation, "--", color="0.4", lw=1,
                 label="largest deviation from quasi-static (squares)")
    ax[1].scatter(f, ripple, c=colours, marker="o", s=36, zorder=3, edgecolors="k")
    ax[1].scatter(f, deviation, c=colours, marker="s", s=36, zorder=3, edgecolors="k")
    ax[1].set_xlabel("frequency of the k variation [Hz]")
    ax[1].set_ylabel("% of the mean power")
    ax[1].legend(loc="upper left", fontsize=8)
    return fig


def efficiency_parameters(curves):
    """Fig. 3.3: eq. 3.15 against each parameter of table 3.1.

    Parameters
    ----------
    curves : list of dict
        :func:`host.cpt.figures.efficiency_curves`.
    """
    fig, ax = figure(2, 4, figsize=(12, 6.5))
    handles = []
    for a, c in zip(ax.flat, curves):
        line, = a.plot(c["x"], c["eta"], color=COLOURS["model"], label="eq. 3.15")
        nominal = np.interp(c["nominal"], c["x"], c["eta"])
        dot, = a.plot([c["nominal"]], [nominal], "o", color="k", ms=4, label="table 3.1 nominal")
        if "optimum" in c:
            opt, = a.plot([c["optimum"]], [c["eta_optimum"]], "v", color=COLOURS["point"], ms=6,
                          label=f"optimal load, eq. 3.19 ({c['optimum']:.1f} Ω)")
            handles = [line, dot, opt]
        if c["log"]:
            a.set_xscale("log")
        a.set_xlabel(c["label"])
        a.set_ylabel("efficiency η")
        a.set_ylim(0, 1)
    ax.flat[-1].axis("off")
    ax.flat[-1].legend(handles=handles, loc="center", fontsize=9)
    fig.suptitle("eq. 3.15 around table 3.1's nominal values (one parameter varied at a time)")
    return fig


def min_capacitor(curve, capacitance=None, dead_time=None):
    """Smallest buffer capacitor against the dead time.

    Parameters
    ----------
    curve : dict
        :func:`host.cpt.figures.capacitor_curve`.
    capacitance, dead_time : float or None
        The design point to mark (F, s), for instance the thesis' 10 mF, 30 ms.
    """
    fig, ax = figure(figsize=(7.5, 4.8))
    ax.plot(curve["axis"] * 1e3, curve["bound"] * 1e3, color=COLOURS["model"],
            label=f"peak load {curve['peak_w']:.1f} W held, from the lower threshold (closed form)")
    ax.plot([p[0] * 1e3 for p in curve["points"]], [p[1] * 1e3 for p in curve["points"]], "o",
            color=COLOURS["point"], label="scenario's hand-over energy, from the lower threshold")
    if capacitance is not None and dead_time is not None:
        ax.plot([dead_time * 1e3], [capacitance * 1e3], "*", color="k", ms=10,
                label=f"this run's capacitor and dead time "
                      f"({capacitance * 1e3:.3g} mF, {dead_time * 1e3:.3g} ms)")
    ax.set_xlabel("dead time [ms]")
    ax.set_ylabel("smallest capacitor [mF]")
    ax.set_ylim(0, None)
    ax.set_title(f"bus kept above {curve['v_limit']:g} V through a hand-over")
    ax.legend(loc="upper left", fontsize=8)
    return fig
