"""``mlcms actuator [--quick]``: the planar actuator commutation study.

Builds (or reuses from ``build/actuator/cache``) the field grid and the table
sets, then writes PNG plots and ``summary.json`` under ``build/actuator/``:

* ``accuracy_forces.png``  realised force over the workspace for a 50 N
  command in x, y, z (like thesis fig. 7.6), 3D tables, 1 mm airgap
* ``accuracy_airgap.png``  peak/RMS force error against the airgap, z-gain
  tables (ch. 2.4.4) against 3D tables
* ``coil_table_error.png`` one coil's K_F, direct model minus tables, from
  the array centre to beyond a corner (like fig. 2.7)
* ``condition.png``        condition number of K over the workspace
* ``allocation.png``       levitation currents at the worst-case position,
  pseudo-inverse against min-max
* ``step.png``             0.1 mm step in x: response and controller forces of
  all DOF (like figs. 7.16, 7.17)
* ``long_stroke.png``      a move over several coil pitches
"""

import json
import time

import numpy as np

from .. import BUILD
from ..progress import bar


def add_arguments(p):
    p.add_argument("--quick", action="store_true", help="coarse grids and short runs (about a minute)")
    p.add_argument("--out", default=str(BUILD / "actuator"), help="output folder")


def _save(fig, out, name, written):
    path = out / name
    fig.savefig(path, dpi=110)
    written.append(str(path))


def run(args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pathlib import Path

    from host.actuator.study import Study

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    s = Study(quick=args.quick, cache_dir=BUILD / "actuator" / "cache",
              progress=lambda total, desc: bar(total, desc))
    st = s.settings
    g = s.geometry
    tab = s.tables("production")
    gain = s.tables("gain")
    written = []
    summary = {"quick": bool(args.quick)}

    # 1. realised force over the workspace at the nominal airgap (fig. 7.6)
    acc = s.accuracy(tab, st.map_step, (st.nominal,))
    summary["accuracy_nominal"] = {k: v for k, v in acc.items() if k.endswith(("pct", "nm"))}
    X, Y = np.meshgrid(acc["xs"] * 1e3, acc["ys"] * 1e3, indexing="ij")
    fig = plt.figure(figsize=(13, 4))
    for a, name in enumerate(("F_x", "F_y", "F_z")):
        ax = fig.add_subplot(1, 3, a + 1, projection="3d")
        ax.plot_surface(X, Y, acc["realised"][0, :, :, a], cmap="viridis")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel(f"{name} [N]")
        ax.set_title(f"realised ${name}$, 50 N commanded")
    fig.suptitle(f"3D tables, airgap {st.nominal * 1e3:.1f} mm: peak error "
                 f"{acc['peak_force_error_pct']:.2f} %, RMS {acc['rms_force_error_pct']:.2f} %, "
                 f"torque {acc['peak_torque_error_nm']:.3f} N m")
    fig.tight_layout()
    _save(fig, out, "accuracy_forces.png", written)
    plt.close(fig)

    # 2. error against the airgap, z-gain against 3D tables
    rows = {}
    for name, t in (("z-gain (2D + gain)", gain), ("3D tables", tab)):
        rows[name] = [s.accuracy(t, st.sweep_step, (gap,)) for gap in st.airgaps]
    summary["accuracy_airgap"] = {
        name: [{"airgap_mm": gap * 1e3, "peak_force_error_pct": r["peak_force_error_pct"],
                "rms_force_error_pct": r["rms_force_error_pct"],
                "peak_torque_error_nm": r["peak_torque_error_nm"]}
               for gap, r in zip(st.airgaps, rs)] for name, rs in rows.items()}
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    gaps = np.array(st.airgaps) * 1e3
    for name, rs in rows.items():
        ax[0].plot(gaps, [r["peak_force_error_pct"] for r in rs], "o-", label=f"{name} peak")
        ax[0].plot(gaps, [r["rms_force_error_pct"] for r in rs], "s--", label=f"{name} RMS")
        ax[1].plot(gaps, [r["peak_torque_error_nm"] for r in rs], "o-", label=name)
    ax[0].axhline(1.0, color="k", lw=0.8, ls=":", label="1 % target")
    ax[0].set_xlabel("airgap [mm]")
    ax[0].set_ylabel("force error [% of 50 N]")
    ax[1].set_xlabel("airgap [mm]")
    ax[1].set_ylabel("peak torque error [N m]")
    ax[0].legend(fontsize=7)
    ax[1].legend(fontsize=7)
    fig.suptitle("realised wrench error over the 200 x 80 mm workspace")
    fig.tight_layout()
    _save(fig, out, "accuracy_airgap.png", written)
    plt.close(fig)

    # 3. one coil, direct minus table (fig. 2.7)
    ce = s.coil_error(gain, st.nominal)
    U = (ce["u"] - ce["u"][0]) * 1e3
    fig, ax = plt.subplots(2, 3, figsize=(13, 7))
    for a, name in enumerate(("K_{F_x}", "K_{F_y}", "K_{F_z}")):
        m = ax[0, a].pcolormesh(U, U, ce["direct"][:, :, a].T, shading="auto", cmap="RdBu_r")
        fig.colorbar(m, ax=ax[0, a], label="N/At")
        ax[0, a].set_title(f"${name}$ direct model")
        d = (ce["direct"] - ce["table"])[:, :, a].T
        m = ax[1, a].pcolormesh(U, U, d, shading="auto", cmap="RdBu_r")
        fig.colorbar(m, ax=ax[1, a], label="N/At")
        ax[1, a].set_title(f"direct - table, max {np.abs(d).max() / np.abs(ce['direct']).max() * 100:.2f} %")
        for r in (0, 1):
            ax[r, a].set_xlabel("coil u [mm]")
            ax[r, a].set_ylabel("coil v [mm]")
            ax[r, a].set_aspect("equal")
    fig.suptitle("one coil from 3 pitches inside the array to beyond its top-right corner")
    fig.tight_layout()
    _save(fig, out, "coil_table_error.png", written)
    plt.close(fig)

    # 4. condition number
    cond = s.condition(st.sweep_step, st.nominal)
    summary["max_condition_number"] = cond["max"]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    m = ax.pcolormesh(cond["xs"] * 1e3, cond["ys"] * 1e3, cond["cond"].T, shading="auto")
    fig.colorbar(m, ax=ax, label="condition number")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(f"condition number of K at 1 mm airgap (max {cond['max']:.1f}; limit 100)")
    fig.tight_layout()
    _save(fig, out, "condition.png", written)
    plt.close(fig)

    # 5. allocation at the worst-case position
    al = s.allocation(st.sweep_step, st.nominal)
    summary["allocation"] = {"pose": list(al["pose"]), "lift_n": al["lift_n"], **{
        k: {kk: vv for kk, vv in al[k].items() if kk != "currents_at"} for k in ("pinv", "minmax")}}
    fig, ax = plt.subplots(figsize=(11, 3.6))
    idx = np.arange(g.coils.n)
    for k, off, lab in (("pinv", -0.2, "pseudo-inverse (2-norm)"), ("minmax", 0.2, "min-max (LP)")):
        ax.bar(idx + off, al[k]["currents_at"], width=0.4,
               label=f"{lab}: peak {al[k]['peak_at']:.0f} At, {al[k]['dissipation_solid_w']:.0f} W")
    ax.set_xlabel("coil index (iy * 11 + ix)")
    ax.set_ylabel("ampere-turns")
    ax.set_title(f"{al['lift_n']:.0f} N lift at the worst-case position x={al['pose'][0] * 1e3:.1f} mm, "
                 f"y={al['pose'][1] * 1e3:.1f} mm")
    ax.legend()
    fig.tight_layout()
    _save(fig, out, "allocation.png", written)
    plt.close(fig)

    # 6. step response (figs. 7.16, 7.17) and static levitation
    lev = s.levitation(tab)
    summary["levitation_final_error"] = lev["final_error"].tolist()
    stp = s.step_response(tab)
    summary["step"] = stp["metrics"]
    summary["step_with_coil_tolerances"] = s.step_response(tab, plant=s.toleranced_plant())["metrics"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 6))
    t = stp["t"]
    x0 = stp["reference"][0]
    ax[0, 0].plot(t, (stp["pose"][:, 0] - x0[0]) * 1e6, label="x")
    ax[0, 0].plot(t, (stp["reference"][:, 0] - x0[0]) * 1e6, "k--", lw=0.8, label="reference")
    ax[0, 0].set_ylabel("x [um]")
    ax[0, 0].legend()
    for a, name in ((1, "y"), (2, "z")):
        ax[0, 1].plot(t, (stp["pose"][:, a] - x0[a]) * 1e6, label=name)
    for a, name in ((3, "theta"), (4, "psi"), (5, "phi")):
        ax[0, 1].plot(t, (stp["pose"][:, a] - x0[a]) * 1e6, ":", label=f"{name} [urad]")
    ax[0, 1].set_ylabel("position error [um], angle [urad]")
    ax[0, 1].legend()
    k0 = max(0, int(np.searchsorted(t, stp["t_step"])) - 1)
    for a, name in ((0, "F_x"), (1, "F_y"), (2, "F_z - mg")):
        base = stp["command"][k0, a]
        ax[1, 0].plot(t, stp["command"][:, a] - base, label=f"${name}$")
    ax[1, 0].set_ylabel("controller force change [N]")
    ax[1, 0].legend()
    for a, name in ((3, "T_x"), (4, "T_y"), (5, "T_z")):
        ax[1, 1].plot(t, stp["command"][:, a] - stp["command"][k0, a], label=f"${name}$")
    ax[1, 1].set_ylabel("controller torque change [N m]")
    ax[1, 1].legend()
    for a in ax.flat:
        a.set_xlabel("t [s]")
    fig.suptitle(f"0.1 mm step in x, 10 Hz PD, 25 N limit: cross-coupling "
                 f"{stp['metrics']['cross_coupling_pct']:.2f} % (thesis: about 1 %)")
    fig.tight_layout()
    _save(fig, out, "step.png", written)
    plt.close(fig)

    # 7. long stroke
    ls = s.long_stroke(tab)
    summary["long_stroke"] = {"distance_m": st.long_stroke, "move_time_s": st.long_stroke_time,
                              "peak_error": ls["peak_error"].tolist(),
                              "peak_current_at": float(ls["currents"].max())}
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    t = ls["t"]
    ax[0].plot(t, ls["pose"][:, 0] * 1e3, label="x")
    ax[0].plot(t, ls["reference"][:, 0] * 1e3, "k--", lw=0.8, label="reference")
    ax[0].set_ylabel("x [mm]")
    ax[0].legend()
    err = ls["reference"] - ls["pose"]
    for a, name in enumerate(("x", "y", "z")):
        ax[1].plot(t, err[:, a] * 1e6, label=name)
    ax[1].set_ylabel("error [um]")
    ax[1].legend()
    ax[2].plot(t, ls["currents"])
    ax[2].set_ylabel("peak coil ampere-turns")
    for a in ax:
        a.set_xlabel("t [s]")
    fig.suptitle(f"long stroke: {st.long_stroke * 1e3:.0f} mm in x in {st.long_stroke_time:.1f} s")
    fig.tight_layout()
    _save(fig, out, "long_stroke.png", written)
    plt.close(fig)

    cpu, wall = s.timing(tab, st.timing_calls)
    summary["commutation_us_median"] = {"cpu": cpu, "wall": wall}
    cpu, wall = s.timing(gain, st.timing_calls)
    summary["commutation_us_median_gain_tables"] = {"cpu": cpu, "wall": wall}
    summary["batch_poses_per_s"] = s.batch_rate(tab, st.batch_poses)
    summary["wall_s"] = time.perf_counter() - t0
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    for w in written:
        print(w)
    print(out / "summary.json")
    return 0
