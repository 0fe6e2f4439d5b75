"""Figures of the closed-loop wireless motion-control study (``mlcms control``).

One function per figure, each named after the thesis figure it stands beside;
each takes the dict of :func:`host.control.study.full` and returns a Figure.
Colours: one per bit rate, the same in every figure; wired is black.
"""

import numpy as np

from . import figure

RATE_COLOURS = {0: "k", 768_000: "C0", 1_024_000: "C1", 1_280_000: "C2", 1_536_000: "C3"}
CONFIG_COLOURS = {"wired": "k", "thesis": "C3", "local_commutation": "C1", "synchronised": "C0",
                  "both": "C2", "packet_rate": "C4", "synchronised_spi": "C9", "both_spi": "C8",
                  "packet_rate_spi": "C6"}
#: The configurations of the side-by-side figures: the ideal controller port,
#: then the SPI port as built (dashed).
CURE_NAMES = ("thesis", "local_commutation", "synchronised", "both", "packet_rate",
              "synchronised_spi", "both_spi", "packet_rate_spi")


def rate_label(rate):
    return "wired" if not rate else f"{rate / 1e6:.3f} Mbit/s"


def fig_6_6_frf(out):
    """FRF current amplitude -> position at four rates (thesis config) and the delay from its phase."""
    fig, ax = figure(3, 1, figsize=(8, 9), sharex=True)
    w = out["frf"]["wired"][0]
    ax[0].semilogx(w["f"], 20 * np.log10(np.abs(w["H"])), "k", label="wired")
    pw = np.degrees(np.unwrap(np.angle(w["H"])))
    pw -= 360 * np.round(pw[0] / 360)
    ax[1].semilogx(w["f"], pw, "k", label="wired")
    for rate, d in out["frf"]["thesis"].items():
        c = RATE_COLOURS[rate]
        ax[0].semilogx(d["f"], 20 * np.log10(np.abs(d["H"])), color=c, lw=0.9, label=rate_label(rate))
        ph = np.degrees(np.unwrap(np.angle(d["H"])))
        ph -= 360 * np.round((ph[0] - pw[0]) / 360)     # same branch as the wired phase
        ax[1].semilogx(d["f"], ph, color=c, lw=0.9, label=rate_label(rate))
        n = d["delay_per_f_us"].size
        ax[2].semilogx(d["f"][:n], d["delay_per_f_us"], "o-", ms=3, color=c,
                       label=f"{rate_label(rate)}: fit {d['delay_us']:.0f} us, "
                             f"per sample {d['sample_delay_us']:.0f} us")
    ax[0].set_ylabel("|Y/U| [dB rad/A]")
    ax[1].set_ylabel("phase [deg]")
    ax[2].set_ylabel("added delay from phase [us]\n(up to 500 Hz, fitted there)")
    ax[2].set_xlabel("frequency [Hz]")
    ax[2].set_ylim(0, 700)
    ax[0].set_title("like thesis fig. 6.6: current amplitude to position, commutation at the controller")
    ax[0].legend(fontsize=8, loc="lower left")
    ax[2].legend(fontsize=7, loc="upper right")
    return fig


def fig_6_7_delay(out):
    """Distribution of the added closed-loop delay per sample (loss-free), thesis config and both cures
    (ideal port and SPI port)."""
    fig, ax = figure(1, 3, figsize=(15, 4.2), sharey=True)
    for a, name, title in ((ax[0], "thesis", "free-running (thesis)"),
                           (ax[1], "both", "synchronised + local commutation, ideal port"),
                           (ax[2], "both_spi", "synchronised + local commutation, SPI port as built")):
        for rate, r in out["results"][name].items():
            d = r.trace.delays * 1e6
            a.hist(d, bins=np.arange(100, 720, 4), density=True, histtype="step", color=RATE_COLOURS[rate],
                   label=f"{rate_label(rate)}: jitter {r.jitter_us:.0f} us")
        a.set_xlabel("added closed-loop delay [us]")
        a.set_title(title)
        a.legend(fontsize=8, loc="upper right")
    ax[0].set_ylabel("probability density [1/us]")
    fig.suptitle("like thesis fig. 6.7 / table 6.3 (thesis jitter 175, 157, 133, 154 us)")
    return fig


def _nyquist(out, key, title):
    from host.control import study
    from host.control.plant import Plant

    fig, ax = figure(1, 2, figsize=(11, 5))
    plant = Plant()
    f = np.geomspace(10, 3000, 1500)
    th = np.linspace(0, 2 * np.pi, 200)
    for a, lim in ((ax[0], 3.0), (ax[1], 1.3)):
        a.plot(np.cos(th), np.sin(th), color="0.7", lw=0.6, label="unit circle")
        a.plot([-1], [0], "k+", ms=12, label="-1")
        for rate, r in [(0, out["results"]["wired"][0])] + list(out["results"]["thesis"].items()):
            cfg = study.config("wired" if not rate else "thesis", rate or None)
            d = np.zeros(1) if not rate else r.trace.delays
            extra = 2 * study.lt.packet_period(rate) if rate and key == "two_losses" else 0.0
            L = study.open_loop(cfg, plant, study.controller_for(cfg, plant), d, extra)(f)
            m = r.two_losses if key == "two_losses" else r.margins
            a.plot(L.real, L.imag, color=RATE_COLOURS[rate], lw=0.9,
                   label=f"{rate_label(rate)}: PM {m['phase_margin_deg']:.1f} deg, GM {m['gain_margin_db']:.1f} dB")
        a.set_xlim(-lim, lim * 0.6)
        a.set_ylim(-lim, lim * 0.6)
        a.set_aspect("equal")
        a.set_xlabel("Re L")
        a.set_ylabel("Im L")
    ax[1].legend(fontsize=7, loc="lower right")
    ax[0].set_title(title)
    ax[1].set_title("around -1")
    return fig


def fig_6_8_nyquist(out):
    """Nyquist of the open loop PC, wired and wireless (thesis config)."""
    return _nyquist(out, "plain", "like thesis fig. 6.8")


def fig_6_9_nyquist_two_losses(out):
    """Nyquist with two consecutive packets lost (two packet periods more delay)."""
    return _nyquist(out, "two_losses", "like thesis fig. 6.9: two packets lost in a row")


def fig_6_10_error(out):
    """Position error of the move: wired, four rates (thesis config) and both cures at 1.28 Mbit/s."""
    fig, ax = figure(3, 1, figsize=(9, 9), sharex=True)
    w = out["results"]["wired"][0].trace
    for rate, r in [(0, out["results"]["wired"][0])] + list(out["results"]["thesis"].items()):
        ax[0].plot(r.trace.t, r.trace.error * 1e3, color=RATE_COLOURS[rate], lw=0.5,
                   label=f"{rate_label(rate)}: max {r.max_error_mrad:.2f} mrad")
    for name, what in (("thesis", "thesis"), ("both", "both cures, ideal port"),
                       ("both_spi", "both cures, SPI port as built")):
        r = out["results"][name][1_280_000]
        ax[1].plot(r.trace.t, r.trace.error * 1e3, color=CONFIG_COLOURS[name], lw=0.5,
                   label=f"1.280 Mbit/s, {what}: max {r.max_error_mrad:.2f} mrad")
    ax[1].plot(w.t, w.error * 1e3, "k", lw=0.5, label="wired")
    ax[2].plot(w.t, np.gradient(w.reference, w.t), "k", lw=0.8, label="reference speed")
    ax[0].set_ylabel("error [mrad]")
    ax[1].set_ylabel("error [mrad]")
    for a in ax[:2]:
        a.set_ylim(-5.5, 9.0)       # head room: the legends above the traces
    ax[2].set_ylabel("speed [rad/s]")
    ax[2].set_xlabel("time [s]")
    ax[0].legend(fontsize=7, loc="upper right", ncol=2)
    ax[1].legend(fontsize=7, loc="upper right")
    ax[2].legend(fontsize=7, loc="upper right")
    ax[0].set_title("like thesis fig. 6.10 / table 6.4 (assumed move: 1 rad out and back, 5 rad/s, 50 rad/s^2)")
    return fig


def fig_6_11_fft(out):
    """Spectrum of the position error at 1.28 Mbit/s: thesis config against both cures."""
    from host.control import analysis

    fig, ax = figure(3, 1, figsize=(9, 10), sharex=True, sharey=True)
    for a, name in ((ax[0], "thesis"), (ax[1], "both"), (ax[2], "both_spi")):
        d = out["lines"][name][1_280_000]
        a.semilogy(d["f"], d["a"] * 1e3, color=CONFIG_COLOURS[name], lw=0.5, label=f"{name} config")
        for ln in d["lines"]:
            a.axvline(ln["expected_hz"], color="0.5", ls=":", lw=0.8)
        a.plot([], [], color="0.5", ls=":", label="thesis lines: 10.4 - 8.0 kHz and its alias")
        s = d["strongest"]
        verdict = "line" if s["above_floor_db"] >= analysis.LINE_THRESHOLD_DB else "no line"
        a.set_title(f"{name}: strongest bin above 500 Hz at {s['f_hz']:.0f} Hz, "
                    f"{s['above_floor_db']:.1f} dB over the local floor ({verdict}; threshold "
                    f"{analysis.LINE_THRESHOLD_DB:.0f} dB)", fontsize=9)
        a.set_ylabel("amplitude [mrad]")
        a.legend(fontsize=8, loc="lower left")
    ax[2].set_xlabel("frequency [Hz]")
    ax[2].set_xlim(0, 4000)
    fig.suptitle("like thesis fig. 6.11: FFT of the 1.280 Mbit/s position error")
    return fig


def table_6_4_max_error(out):
    """Maximum error per rate and configuration against table 6.4."""
    from host.control import study

    fig, ax = figure(figsize=(10, 4.8))
    rates = [768_000, 1_024_000, 1_280_000, 1_536_000]
    x = np.arange(len(rates))
    names = CURE_NAMES
    wdt = 0.8 / (len(names) + 1)
    for i, name in enumerate(names):
        ax.bar(x + i * wdt, [out["results"][name][r].max_error_mrad for r in rates], wdt,
               color=CONFIG_COLOURS[name], hatch=".." if name.endswith("_spi") else None,
               label=f"model: {name}")
    ax.bar(x + len(names) * wdt, [study.THESIS_MAX_ERROR_MRAD[r] for r in rates], wdt, color="0.6",
           hatch="//", label="thesis table 6.4")
    ax.axhline(out["results"]["wired"][0].max_error_mrad, color="k", lw=1, label="model: wired")
    ax.axhline(study.THESIS_MAX_ERROR_MRAD[0], color="k", ls="--", lw=1, label="thesis: wired")
    ax.set_xticks(x + 0.4 - wdt / 2, [rate_label(r) for r in rates])
    ax.set_ylabel("maximum position error [mrad]")
    ax.set_title("like thesis table 6.4: maximum error of the move per rate and configuration")
    ax.set_ylim(0, 8)
    ax.legend(fontsize=7, ncol=3, loc="upper left")
    return fig


def cures(out):
    """The cures side by side: max error, jitter, mean delay, margins, reachable bandwidth."""
    fig, ax = figure(2, 3, figsize=(15, 7))
    rates = [768_000, 1_024_000, 1_280_000, 1_536_000]
    keys = (("max_error_mrad", "max error [mrad]"), ("jitter_us", "jitter [us]"),
            ("delay_us_mean", "mean added delay [us]"), ("phase_margin_deg", "phase margin [deg]"),
            ("gain_margin_db", "gain margin [dB]"), ("bandwidth_hz", "reachable bandwidth [Hz]"))
    for a, (k, label) in zip(ax.flat, keys):
        for name in CURE_NAMES:
            a.plot([r / 1e6 for r in rates], [out["results"][name][r].figures()[k] for r in rates],
                   "s--" if name.endswith("_spi") else "o-", color=CONFIG_COLOURS[name], label=name)
        a.axhline(out["results"]["wired"][0].figures()[k], color="k", lw=0.8, ls="--", label="wired")
        a.set_xlabel("bit rate [Mbit/s]")
        a.set_ylabel(label)
    # beside the panels: within them it would cover points
    ax[0, 2].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.03, 1.0))
    fig.suptitle("the thesis' loop and its cures (bandwidth: highest crossover with 46 deg and 15 dB held;\n"
                 "dashed: synchronised on the ground design's SPI port as built, each output one sample later)")
    return fig


def ber_best_rate(out):
    """Max error against BER per rate, thesis config and both cures: the best rate per BER."""
    fig, ax = figure(1, 2, figsize=(11, 4.5), sharey=True)
    for a, name in zip(ax, ("thesis", "both")):
        per = out["ber"][name]
        bers = sorted(per)
        for rate in per[bers[0]]["rates"]:
            a.semilogx(bers, [per[b]["rates"][rate]["max_error_mrad"] for b in bers], "o-",
                       color=RATE_COLOURS[rate], label=rate_label(rate))
        best = [f"{b:g}: {per[b]['best_rate'] / 1e6:.3f}" for b in bers]
        half = (len(best) + 1) // 2
        a.set_title(f"{name} config; best rate (Mbit/s) at BER\n" + ", ".join(best[:half])
                    + ("\n" + ", ".join(best[half:]) if best[half:] else ""), fontsize=8)
        a.set_xlabel("bit error rate (both links, every rate)")
        a.legend(fontsize=8, loc="upper left")
    ax[0].set_ylabel("max error [mrad]")
    return fig


FIGURES = {
    "fig6_6_frf.png": fig_6_6_frf,
    "fig6_7_delay.png": fig_6_7_delay,
    "fig6_8_nyquist.png": fig_6_8_nyquist,
    "fig6_9_nyquist_two_losses.png": fig_6_9_nyquist_two_losses,
    "fig6_10_error.png": fig_6_10_error,
    "fig6_11_fft.png": fig_6_11_fft,
    "table6_4_max_error.png": table_6_4_max_error,
    "cures.png": cures,
    "ber_best_rate.png": ber_best_rate,
}
