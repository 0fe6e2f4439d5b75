"""``mlcms cpt``: the contactless power transfer study.

Runs the long-stroke scenario of thesis ch. 7.5.3 (by default) on the host
models, reproduces the ch. 3.2 simulations, writes PNG plots under
``build/cpt/`` and prints a summary: energy drawn, efficiency, minimum bus
voltage and the smallest buffer capacitor that keeps the bus above the motor
amplifiers' limit for the given dead time and load.
"""

import math

from .. import BUILD



def _save(fig, path):
    """Lay out, write (PNG, 110 dpi) and close a figure; return its path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

def add_arguments(p):
    p.add_argument("--dead-time", type=float, default=30e-3, metavar="S",
                   help="hand-over dead time, s (thesis: 30 ms with relays)")
    p.add_argument("--dead-zone", type=float, default=1e-3, metavar="M",
                   help="selector dead zone, m (thesis: 1 mm)")
    p.add_argument("--capacitance", type=float, default=10e-3, metavar="F",
                   help="buffer capacitor, F (thesis: 10 mF)")
    p.add_argument("--v-limit", type=float, default=53.1, metavar="V",
                   help="lowest bus voltage the motor amplifiers accept, V (assumed 59 V - 10 %%)")
    p.add_argument("--phase-resistance", type=float, default=12.0, metavar="OHM",
                   help="linear motor phase resistance (assumed), sets the motor load")
    p.add_argument("--buffer-model", action="store_true",
                   help="switch the secondary with the buffer controller's bit-exact model "
                        "(12-bit ADC words) instead of an ideal comparator")
    p.add_argument("--dt", type=float, default=50e-6, metavar="S", help="bus sample time, s")
    p.add_argument("--quick", action="store_true", help="coarser runs (a few seconds)")
    p.add_argument("--out", default=str(BUILD / "cpt"), help="folder for the PNG plots")


def _plots(out, scen, tr, qs, eff_curves, cap_curve):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    r, s, b = scen, scen.scenario, scen.bus

    # Fig. 7.33 (and 3.14-3.17): bus, primaries, powers during the long stroke.
    fig, ax = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(b.t, b.v, lw=0.8)
    for v, style in ((s.v_low, ":"), (s.v_high, ":"), (s.v_limit, "--")):
        ax[0].axhline(v, color="k", ls=style, lw=0.6)
    ax[0].set_ylabel("bus voltage [V]")
    ax[0].set_title(f"long-stroke move (ch. 7.5.3): C = {s.capacitance * 1e3:.3g} mF, "
                    f"dead time {s.dead_time * 1e3:.3g} ms")
    ax[1].step(b.t, b.active, where="post", lw=0.8)
    ax[1].set_ylabel("active primary\n(-1: none)")
    ax[2].plot(b.t, b.p_drawn, lw=0.6, label="drawn from ground supply")
    ax[2].plot(b.t, b.p_rx, lw=0.6, label="received by bus")
    ax[2].set_ylabel("power [W]")
    ax[2].legend(loc="upper right", fontsize=8)
    ax[3].plot(b.t, b.p_load, lw=0.8, color="C3")
    ax[3].set_ylabel("load [W]\n(5 W + drives)")
    ax[4].plot(r.t, r.x * 1e3, lw=0.8, label="platform x [mm]")
    ax4b = ax[4].twinx()
    ax4b.plot(r.t, r.beam_accel, lw=0.6, color="C2")
    ax4b.set_ylabel("beam accel. [m/s²]", color="C2")
    ax[4].set_ylabel("platform x [mm]")
    ax[4].set_xlabel("time [s]")
    paths.append(_save(fig, out / "long_stroke.png"))

    # Fig. 3.8: transient at 250 W.
    res = tr["result"]
    fig, ax = plt.subplots(2, 1, figsize=(9, 7))
    ax[0].plot(tr["t"] * 1e6, tr["p_in"], label="from source (real)")
    ax[0].plot(tr["t"] * 1e6, tr["p_out"], label="into 50 Ω")
    ax[0].axvline(tr["settle_us"], color="k", ls=":", lw=0.8)
    ax[0].set_ylabel("power per period [W]")
    ax[0].set_title(f"table 3.3 primary 1, 191 kHz square wave: {tr['p_out_final']:.1f} W at "
                    f"{tr['efficiency'] * 100:.1f} %, 2 % band after {tr['settle_us']:.0f} µs")
    ax[0].legend()
    w = res.wave_t <= 40e-6
    ax[1].plot(res.wave_t[w] * 1e6, res.wave_i1[w], label="i1 [A]")
    ax[1].plot(res.wave_t[w] * 1e6, res.wave_i2[w], label="i2 [A]")
    ax[1].plot(res.wave_t[w] * 1e6, res.wave_u[w] / tr["amplitude"], lw=0.6, label="u1 / U")
    ax[1].set_xlabel("time [µs]")
    ax[1].legend()
    paths.append(_save(fig, out / "transient_250w.png"))

    # Fig. 3.9: ripple with a varying k.
    fig, ax = plt.subplots(2, 1, figsize=(9, 7))
    for q in qs:
        keep = q["t"] > 0.2e-3
        ax[0].plot((q["t"][keep] - 0.2e-3) * q["f_hz"], q["p_out"][keep], lw=0.7,
                   label=f"{q['f_hz']:g} Hz")
    ax[0].set_xlabel("periods of the k variation (after 0.2 ms of start-up)")
    ax[0].set_ylabel("output power [W]")
    ax[0].set_title("k = 0.28 ± 0.04 sinusoidal, supply by eq. 3.17")
    ax[0].legend(fontsize=7, ncol=3)
    f = [q["f_hz"] for q in qs]
    ax[1].loglog(f, [q["ripple"] * 100 for q in qs], "o-", label="peak-to-peak ripple")
    ax[1].loglog(f, [q["deviation"] * 100 for q in qs], "s-", label="deviation from quasi-static")
    ax[1].set_xlabel("frequency of the k variation [Hz]")
    ax[1].set_ylabel("% of mean power")
    ax[1].legend()
    paths.append(_save(fig, out / "quasi_static.png"))

    # Fig. 3.3: efficiency against each parameter.
    fig, ax = plt.subplots(2, 4, figsize=(12, 6))
    for a, (name, xs, ys, log) in zip(ax.flat, eff_curves):
        a.plot(xs, ys)
        if log:
            a.set_xscale("log")
        a.set_xlabel(name)
        a.set_ylabel("η")
        a.set_ylim(0, 1)
    ax.flat[-1].axis("off")
    fig.suptitle("eq. 3.15 around table 3.1's nominal values")
    paths.append(_save(fig, out / "efficiency_parameters.png"))

    # Buffer capacitor needed against dead time.
    td, c_bound, points = cap_curve
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(td * 1e3, c_bound * 1e3, label="peak load held, from 57.5 V (closed form)")
    ax.plot([p[0] * 1e3 for p in points], [p[1] * 1e3 for p in points], "o",
            label="scenario's hand-over energy, from 57.5 V")
    ax.set_xlabel("dead time [ms]")
    ax.set_ylabel("smallest capacitor [mF]")
    ax.set_title(f"bus kept above {s.v_limit} V")
    ax.legend()
    paths.append(_save(fig, out / "min_capacitor.png"))
    return paths


def _efficiency_curves():
    import numpy as np

    from host.cpt.circuit import Coil, SeriesSeries

    nominal = dict(f0=100e3, l1=50e-6, l2=50e-6, k=0.5, rl=100.0, r1=0.5, r2=0.5)
    # label: (parameter, values, display scale, log axis)
    ranges = {
        "f0 [kHz]": ("f0", np.linspace(10e3, 300e3, 100), 1e-3, False),
        "L1 [µH]": ("l1", np.linspace(5e-6, 200e-6, 100), 1e6, False),
        "L2 [µH]": ("l2", np.linspace(5e-6, 200e-6, 100), 1e6, False),
        "k": ("k", np.linspace(0.02, 0.95, 100), 1.0, False),
        "RL [Ω]": ("rl", np.geomspace(0.5, 5000, 100), 1.0, True),
        "R1 [Ω]": ("r1", np.linspace(0.01, 5, 100), 1.0, False),
        "R2 [Ω]": ("r2", np.linspace(0.01, 5, 100), 1.0, False),
    }
    curves = []
    for label, (key, xs, scale, log) in ranges.items():
        ys = []
        for x in xs:
            p = dict(nominal, **{key: float(x)})
            c = SeriesSeries(Coil.tuned(p["l1"], p["r1"], p["f0"]), Coil.tuned(p["l2"], p["r2"], p["f0"]),
                             p["k"], p["rl"], p["f0"])
            ys.append(c.efficiency)
        curves.append((label, xs * scale, ys, log))
    return curves


def run(args):
    from pathlib import Path

    import numpy as np

    from host.cpt import figures
    from host.cpt import scenario as sc
    from host.cpt.bus import min_capacitance_constant_load
    from mlcms.progress import bar

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    dt = max(args.dt, 200e-6) if args.quick else args.dt
    s = sc.Scenario(capacitance=args.capacitance, dead_time=args.dead_time, dead_zone=args.dead_zone,
                    v_limit=args.v_limit, phase_resistance=args.phase_resistance, dt=dt,
                    buffer_model=args.buffer_model)
    rx = sc.default_receiver(s)
    freqs = [300, 1e3, 5e3, 20e3] if args.quick else [50, 100, 300, 1e3, 3e3, 1e4, 2e4]
    dts = [10e-3, 30e-3] if args.quick else [5e-3, 10e-3, 20e-3, 30e-3, 50e-3]
    with bar(len(freqs) + len(dts) + 4, "cpt study") as progress:
        scen = sc.run(s, rx)
        progress.update(1)
        other = sc.run(s.with_(buffer_model=not s.buffer_model), rx)
        progress.update(1)
        tr = figures.transient_250w()
        progress.update(1)
        qs = figures.quasi_static(freqs, periods=1 if args.quick else 2, progress=progress)
        c_sim = sc.min_capacitance(s, rx, rel_tol=0.02 if args.quick else 0.005)
        c_min = scen.min_capacitance()
        progress.update(1)
        points = []
        for td in dts:
            r_td = sc.run(s.with_(dead_time=td), rx)
            points.append((td, r_td.min_capacitance()))
            progress.update(1)
    peak = s.electronics + sc.motor_power(s, s.beam_speed, s.beam_accel)
    td_axis = np.linspace(1e-3, 60e-3, 60)
    bound = np.array([min_capacitance_constant_load(peak, t, s.v_low, s.v_limit) for t in td_axis])
    paths = _plots(out, scen, tr, qs, _efficiency_curves(), (td_axis, bound, points))

    summ = scen.summary()
    print("== mlcms cpt: long-stroke move of ch. 7.5.3 on the models ==")
    print(f"  switch logic               "
          f"{'buffer controller model (12-bit ADC words)' if s.buffer_model else 'ideal comparator'}")
    print(f"  scenario duration          {summ['duration_s']:.3f} s, bus sample {s.dt * 1e6:.0f} us")
    print(f"  energy drawn (ground)      {summ['energy_drawn_j']:.2f} J "
          f"(mean {summ['mean_drawn_w']:.1f} W, peak {summ['peak_drawn_w']:.1f} W)")
    print(f"  energy used on platform    {summ['energy_used_j']:.2f} J "
          f"(mean {summ['mean_load_w']:.1f} W, peak {summ['peak_load_w']:.1f} W)")
    print(f"  efficiency (used + stored) / drawn  {summ['efficiency'] * 100:.1f} %")
    print(f"  minimum bus voltage        {summ['min_bus_v']:.3f} V (limit {s.v_limit} V)")
    for i, (v0, v1) in enumerate(summ["handover_drops_v"], 1):
        print(f"  hand-over {i}: bus {v0:.2f} V -> {v1:.2f} V")
    o = other.summary()
    print(f"  with the {'ideal comparator' if s.buffer_model else 'buffer controller model'} instead: "
          f"minimum {o['min_bus_v']:.3f} V, drawn {o['energy_drawn_j']:.2f} J, hand-overs "
          + ", ".join(f"{a:.2f} -> {b:.2f} V" for a, b in o["handover_drops_v"]))
    print("  hand-over energy drawn     " + ", ".join(f"{e:.3f} J" for e in scen.deadtime_energy()))
    print(f"  smallest buffer capacitor  {c_min * 1e3:.3f} mF for {s.dead_time * 1e3:.3g} ms dead time "
          f"(any hysteresis phase: hand-over from {s.v_low} V)")
    print(f"    as simulated (bisection) {c_sim * 1e3:.3f} mF; peak load held {peak:.1f} W: "
          f"{min_capacitance_constant_load(peak, s.dead_time, s.v_low, s.v_limit) * 1e3:.3f} mF")
    print("== thesis ch. 3.2 reproductions ==")
    print(f"  250 W setup: {tr['p_out_final']:.1f} W at {tr['efficiency'] * 100:.2f} %, "
          f"settled (2 %) after {tr['settle_us']:.1f} us, max |i1 i2| = {tr['peak_i1i2']:.3f} A^2")
    for q in qs:
        print(f"  k varying at {q['f_hz']:>7g} Hz: ripple {q['ripple'] * 100:6.2f} %, "
              f"deviation from quasi-static {q['deviation'] * 100:6.2f} %")
    print(f"  30 ms at 57 W on 10 mF from 58 V: {figures.ch_7_5_3_drop():.3f} V")
    for p in paths:
        try:
            shown = p.relative_to(Path.cwd())
        except ValueError:
            shown = p
        print(f"  -> {shown}")
    return 0 if math.isfinite(c_min) else 1
