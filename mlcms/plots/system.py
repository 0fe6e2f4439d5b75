"""Figures of the system bench (``mlcms system``, ``mlcms bench system``).

Each function takes the figures of :func:`mlcms.bench.system.figures` (keys
of ``build/bench/system.json``) and returns a Figure. Colours: one per
mode (sync blue, free orange), the same in every panel; the thesis grey
and black.
"""

import numpy as np

from . import figure

MODE_COLOURS = {"sync": "C0", "free": "C1"}
#: Small shifts along the rate axis (Mbit/s) so that bars at one rate do not overlap.
SHIFT = {("sync", "loop"): -0.006, ("free", "loop"): 0.006, ("sync", "DAC"): -0.018, ("free", "DAC"): 0.018}


def _series(per_rate, key=None):
    rates, values = [], []
    for rate, v in sorted(per_rate.items(), key=lambda kv: int(kv[0])):
        v = v if key is None else v[key]
        if v is not None:
            rates.append(int(rate) / 1e6)
            values.append(v)
    return np.array(rates), np.array(values, dtype=float)


def delays(fig_data):
    """Loop and DAC delay per bit rate and mode (mean, min-max bars; the modes
    shifted apart along the rate axis) beside the prediction and the thesis
    (table 6.2, 270 us); the loop's jitter beside table 6.3."""
    from firmware.system import CLK_HZ
    from host.control.study import THESIS_DELAY_ESTIMATE_US, THESIS_JITTER_US

    fig, ax = figure(1, 2, figsize=(11, 4.4))
    thesis_rates = np.array(sorted(THESIS_DELAY_ESTIMATE_US)) / 1e6
    ax[0].plot(thesis_rates, [THESIS_DELAY_ESTIMATE_US[r] for r in sorted(THESIS_DELAY_ESTIMATE_US)], "s--",
               color="0.5", label="thesis table 6.2: 2 x 3 n_p / (2 d_r), estimate")
    ax[0].plot([1.536], [270], "*", ms=11, color="k", label="thesis measured: 270 us mean at 1.536 Mbit/s")
    grid = np.linspace(0.72, 1.58, 50)
    ax[0].plot(grid, 2 * 107 / grid, ":", color="k", lw=1, label="2 x 107 bit times")
    for mode, per in fig_data["loop_delay_us"].items():
        c = MODE_COLOURS[mode]
        for what, data, marker, fill in (("loop", per, "o", c), ("DAC", fig_data["dac_delay_us"][mode], "v", "none")):
            r, mean = _series(data, "mean")
            _, lo = _series(data, "min")
            _, hi = _series(data, "max")
            if r.size:
                ax[0].errorbar(r + SHIFT[mode, what], mean, yerr=[mean - lo, hi - mean], fmt=marker + "-", color=c, mfc=fill,
                               capsize=3, label=f"{what} delay, {mode} (mean, min..max)")
        r, jit = _series(fig_data["jitter_us"][mode])
        if r.size:
            ax[1].semilogy(r, np.maximum(jit, 1e-2), "o-", color=c, label=f"loop jitter, {mode}")
    tr = sorted(THESIS_JITTER_US)
    ax[1].semilogy(np.array(tr) / 1e6, [THESIS_JITTER_US[r] for r in tr], "s--", color="0.5",
                   label="thesis table 6.3 (free running)")
    ax[1].axhline(1e6 / CLK_HZ, color="k", lw=0.8, ls=":", label=f"one clock cycle ({1e9 / CLK_HZ:.1f} ns)")
    ax[0].set_xlabel("bit rate [Mbit/s]")
    ax[0].set_ylabel("delay after the frame's last setpoint bit [us]")
    ax[0].set_ylim(0, 560)
    ax[0].set_title("controller frame -> DAC and -> positions at the ground port")
    ax[0].legend(fontsize=7, loc="upper right")
    ax[1].set_xlabel("bit rate [Mbit/s]")
    ax[1].set_ylabel("loop delay max - min [us]")
    ax[1].set_ylim(1e-2, 1e3)
    ax[1].set_title("jitter of the loop delay")
    ax[1].legend(fontsize=7, loc="center right")
    for a in ax:
        a.set_xlim(0.70, 1.60)
        a.grid(True, alpha=0.3)
    return fig
