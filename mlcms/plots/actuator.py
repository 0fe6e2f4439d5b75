"""Figures of the planar actuator study (``mlcms actuator``): one function per
figure, each taking the study's results and returning a Figure.

Colours: force x, y, z (and torque x, y, z) always C0, C1, C2; z-gain tables
dashed, 3D tables solid.
"""

import numpy as np

from . import figure

__all__ = ["accuracy_forces", "accuracy_airgap", "coil_table_error", "condition", "allocation",
           "step", "long_stroke"]

AXES = ("x", "y", "z")
COLOURS = ("C0", "C1", "C2")


def _centred(values):
    """Symmetric colour limits around zero (a diverging map centred on zero)."""
    v = float(np.abs(values).max()) or 1.0
    return dict(vmin=-v, vmax=v, cmap="RdBu_r")


def accuracy_forces(acc, reference, airgap):
    """Force error over the workspace, per axis (like fig. 7.6): the table
    currents for 50 N in x, y, z applied to the direct model (top) and to the
    independent reference (bottom).

    Parameters
    ----------
    acc, reference : dict
        :meth:`Study.accuracy` at one airgap, plant the direct model and the
        reference.
    airgap : float, m
    """
    fig, ax = figure(2, 3, figsize=(13, 6.2), squeeze=False)
    for row, (res, name) in enumerate(((acc, "direct model"), (reference, "reference"))):
        err = (res["realised"][0, :, :, :3] - 50.0) / 50.0 * 100
        for a in range(3):
            m = ax[row, a].pcolormesh(res["xs"] * 1e3, res["ys"] * 1e3, err[:, :, a].T,
                                      shading="auto", **_centred(err[:, :, a]))
            fig.colorbar(m, ax=ax[row, a], label=f"F{AXES[a]} error [% of 50 N]")
            ax[row, a].set_xlabel("x [mm]")
            ax[row, a].set_ylabel("y [mm]")
            ax[row, a].set_aspect("equal")
            ax[row, a].set_title(f"F{AXES[a]} on the {name}: peak "
                                 f"{np.abs(err[:, :, a]).max():.2f} %", fontsize=9)
    fig.suptitle(f"3D tables, airgap {airgap * 1e3:.1f} mm, 50 N commanded in x, y and z")
    return fig


def accuracy_airgap(rows, airgaps):
    """Peak and RMS force error and peak torque error against the airgap.

    Parameters
    ----------
    rows : dict
        ``{label: [Study.accuracy result per airgap]}``; a label containing
        "z-gain" is drawn dashed.
    airgaps : sequence of float, m
    """
    fig, ax = figure(1, 2, figsize=(13, 4.4))
    gaps = np.asarray(airgaps) * 1e3
    for k, (name, rs) in enumerate(rows.items()):
        ls = "--" if "z-gain" in name else "-"
        colour = f"C{k}"
        ax[0].plot(gaps, [r["peak_force_error_pct"] for r in rs], "o" + ls, color=colour,
                   label=f"{name}, peak")
        ax[0].plot(gaps, [r["rms_force_error_pct"] for r in rs], "s" + ls, color=colour,
                   alpha=0.5, label=f"{name}, RMS")
        ax[1].plot(gaps, [r["peak_torque_error_nm"] for r in rs], "o" + ls, color=colour,
                   label=name)
    ax[0].axhline(1.0, color="k", lw=0.8, ls=":", label="1 % target")
    ax[0].set_xlabel("airgap [mm]")
    ax[0].set_ylabel("force error [% of 50 N]")
    ax[1].set_xlabel("airgap [mm]")
    ax[1].set_ylabel("peak torque error [N m]")
    ax[0].set_yscale("log")
    ax[1].set_yscale("log")
    for a in ax:  # beside the panel: the lines cross the whole plot
        a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.suptitle("realised wrench error over the 200 x 80 mm workspace")
    return fig


def coil_table_error(ce):
    """One coil from inside the array to beyond its top-right corner (like
    fig. 2.7): direct ``K_F`` (top), direct minus table (bottom).

    Parameters
    ----------
    ce : dict
        :meth:`Study.coil_error`.
    """
    U = (ce["u"] - ce["u"][0]) * 1e3
    fig, ax = figure(2, 3, figsize=(13, 7))
    peak = np.abs(ce["direct"]).max()
    for a in range(3):
        d = ce["direct"][:, :, a].T * 1e3
        m = ax[0, a].pcolormesh(U, U, d, shading="auto", **_centred(d))
        fig.colorbar(m, ax=ax[0, a], label="mN/At")
        ax[0, a].set_title(f"K_F{AXES[a]}, direct model", fontsize=9)
        e = (ce["direct"] - ce["table"])[:, :, a].T * 1e6
        m = ax[1, a].pcolormesh(U, U, e, shading="auto", **_centred(e))
        fig.colorbar(m, ax=ax[1, a], label="uN/At")
        ax[1, a].set_title(f"K_F{AXES[a]}, direct - table: max "
                           f"{np.abs(e).max() * 1e-6 / peak * 100:.2f} % of the peak", fontsize=9)
        for r in (0, 1):
            ax[r, a].set_xlabel("coil u [mm]")
            ax[r, a].set_ylabel("coil v [mm]")
            ax[r, a].set_aspect("equal")
    fig.suptitle("one coil from 3 pitches inside the array to beyond its top-right corner "
                 "(z-gain tables, 1 mm)")
    return fig


def condition(cond, airgap):
    """Condition number of ``K`` over the workspace."""
    fig, ax = figure(figsize=(8, 3.8))
    m = ax.pcolormesh(cond["xs"] * 1e3, cond["ys"] * 1e3, cond["cond"].T, shading="auto",
                      cmap="viridis")
    fig.colorbar(m, ax=ax, label="condition number")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_aspect("equal")
    ax.set_title(f"condition number of K at {airgap * 1e3:.0f} mm airgap "
                 f"(max {cond['max']:.1f}; limit 100)")
    return fig


def allocation(al):
    """Levitation currents at the worst-case position: pseudo-inverse and
    min-max side by side per coil."""
    fig, ax = figure(figsize=(11, 4))
    n = len(al["pinv"]["currents_at"])
    idx = np.arange(n)
    for k, off, lab, colour in (("pinv", -0.2, "pseudo-inverse (2-norm)", "C0"),
                                ("minmax", 0.2, "min-max (LP)", "C3")):
        ax.bar(idx + off, al[k]["currents_at"], width=0.4, color=colour,
               label=f"{lab}: peak {al[k]['peak_at']:.0f} At, "
                     f"{al[k]['dissipation_solid_w']:.0f} W (solid coils)")
    ax.set_xlabel("coil index (iy * 11 + ix)")
    ax.set_ylabel("ampere-turns")
    lim = 1.35 * max(np.abs(al[k]["currents_at"]).max() for k in ("pinv", "minmax"))
    ax.set_ylim(-lim, lim)
    ax.set_title(f"{al['lift_n']:.0f} N lift at the worst-case position "
                 f"x = {al['pose'][0] * 1e3:.1f} mm, y = {al['pose'][1] * 1e3:.1f} mm")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def step(stp):
    """0.1 mm step in x (like figs. 7.16, 7.17): position, other DOF, and the
    controller's force and torque changes."""
    fig, ax = figure(2, 2, figsize=(11, 6.5))
    t = stp["t"]
    x0 = stp["reference"][0]
    ax[0, 0].plot(t, (stp["pose"][:, 0] - x0[0]) * 1e6, color=COLOURS[0], label="x")
    ax[0, 0].plot(t, (stp["reference"][:, 0] - x0[0]) * 1e6, "k--", lw=0.8, label="reference")
    ax[0, 0].set_ylabel("x - x0 [um]")
    for a in (1, 2):
        ax[0, 1].plot(t, (stp["pose"][:, a] - x0[a]) * 1e6, color=COLOURS[a],
                      label=f"{AXES[a]} [um]")
    for a, name in ((3, "theta"), (4, "psi"), (5, "phi")):
        ax[0, 1].plot(t, (stp["pose"][:, a] - x0[a]) * 1e6, ":", color=COLOURS[a - 3],
                      label=f"{name} [urad]")
    ax[0, 1].set_ylabel("other DOF: position [um], angle [urad]")
    k0 = max(0, int(np.searchsorted(t, stp["t_step"])) - 1)
    for a, name in ((0, "Fx"), (1, "Fy"), (2, "Fz - mg")):
        ax[1, 0].plot(t, stp["command"][:, a] - stp["command"][k0, a], color=COLOURS[a],
                      label=name)
    ax[1, 0].set_ylabel("controller force change [N]")
    for a, name in ((3, "Tx"), (4, "Ty"), (5, "Tz")):
        ax[1, 1].plot(t, stp["command"][:, a] - stp["command"][k0, a], color=COLOURS[a - 3],
                      label=name)
    ax[1, 1].set_ylabel("controller torque change [N m]")
    for a in ax.flat:
        a.set_xlabel("t [s]")
        a.legend(fontsize=7, loc="best")
    fig.suptitle(f"0.1 mm step in x, 13.7 kg platform, 10 Hz PD, 25 N limit: cross-coupling "
                 f"{stp['metrics']['cross_coupling_pct']:.2f} % (thesis: about 1 %)")
    return fig


def long_stroke(ls, distance, move_time):
    """A long move in x: position, tracking error, peak coil current."""
    fig, ax = figure(1, 3, figsize=(13, 3.8))
    t = ls["t"]
    ax[0].plot(t, ls["pose"][:, 0] * 1e3, color=COLOURS[0], label="x")
    ax[0].plot(t, ls["reference"][:, 0] * 1e3, "k--", lw=0.8, label="reference")
    ax[0].set_ylabel("x [mm]")
    err = ls["reference"] - ls["pose"]
    for a in range(3):
        ax[1].plot(t, err[:, a] * 1e6, color=COLOURS[a], label=AXES[a])
    ax[1].set_ylabel("tracking error [um]")
    ax[2].plot(t, ls["currents"], color="C3", label="largest |ampere-turns| of any coil")
    ax[2].set_ylabel("peak coil ampere-turns")
    lo, hi = float(ls["currents"].min()), float(ls["currents"].max())
    ax[2].set_ylim(lo - 0.05 * (hi - lo), hi + 0.3 * (hi - lo))  # room for the legend
    for a in ax:
        a.set_xlabel("t [s]")
    ax[0].legend(fontsize=7, loc="upper left")
    ax[1].legend(fontsize=7, loc="upper right")
    ax[2].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"long stroke, 20.5 kg: {distance * 1e3:.0f} mm in x in {move_time:.1f} s")
    return fig
