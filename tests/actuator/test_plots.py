"""The study's figures from synthetic data: one Figure per function, every
panel labelled, diverging maps centred on zero, written by the save helper."""

import numpy as np
import pytest

from mlcms.plots import actuator as plots, save


def _acc(n_gap=1, value=50.2):
    xs, ys = np.linspace(-0.01, 0.19, 6), np.linspace(-0.006, 0.073, 4)
    realised = np.full((n_gap, 6, 4, 6), value)
    realised[..., 3:] = 0.001
    realised[0, 0, 0, 0] = 49.5
    return dict(xs=xs, ys=ys, realised=realised, peak_force_error_pct=1.0,
                rms_force_error_pct=0.5, peak_torque_error_nm=0.001)


def _sim(n=50):
    t = np.arange(n) * 330e-6
    pose = np.zeros((n, 6))
    pose[:, 0] = np.linspace(0, 1e-4, n)
    return dict(t=t, pose=pose, reference=pose + 1e-6, command=np.ones((n, 6)),
                currents=np.linspace(500, 700, n), t_step=t[n // 3],
                metrics=dict(cross_coupling_pct=0.01))


def _allocation():
    i = np.random.default_rng(0).normal(0, 300, 99)
    one = dict(currents_at=i, peak_at=float(np.abs(i).max()), dissipation_solid_w=80.0)
    return dict(pose=(0.1, 0.03, 0.001, 0, 0, 0), lift_n=210.0, pinv=one, minmax=one)


FIGURES = {
    "accuracy_forces": lambda: plots.accuracy_forces(_acc(), _acc(value=50.1), 0.001),
    "accuracy_airgap": lambda: plots.accuracy_airgap(
        {"z-gain tables, model": [_acc(), _acc()], "3D tables, reference": [_acc(), _acc()]},
        (0.001, 0.002)),
    "coil_table_error": lambda: plots.coil_table_error(dict(
        u=np.linspace(0, 0.2, 8), direct=np.random.default_rng(1).normal(0, 1e-2, (8, 8, 3)),
        table=np.random.default_rng(2).normal(0, 1e-2, (8, 8, 3)))),
    "condition": lambda: plots.condition(dict(xs=np.arange(5.0), ys=np.arange(3.0),
                                              cond=np.full((5, 3), 10.0), max=10.0), 0.001),
    "allocation": lambda: plots.allocation(_allocation()),
    "step": lambda: plots.step(_sim()),
    "long_stroke": lambda: plots.long_stroke(_sim(), 0.16, 2.0),
}


def test_every_figure_function_is_tested():
    assert sorted(FIGURES) == sorted(plots.__all__)


@pytest.mark.parametrize("name", sorted(FIGURES))
def test_figure_has_labelled_panels_and_is_saved(name, tmp_path):
    fig = FIGURES[name]()
    panels = [a for a in fig.axes if not hasattr(a, "_colorbar")]
    assert panels
    for a in panels:
        assert a.get_xlabel() and a.get_ylabel(), a.get_title()
        for m in a.collections:  # diverging maps are centred on zero
            if getattr(m, "cmap", None) is not None and m.cmap.name == "RdBu_r":
                lo, hi = m.get_clim()
                assert lo == pytest.approx(-hi)
    path = save(fig, tmp_path / f"{name}.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
