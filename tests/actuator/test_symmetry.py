"""The symmetries of thesis eqs. 2.54-2.106, checked on the direct model.

For an in-plane orthogonal map G about the array centre under which the
polarisation pattern becomes s times itself, the tables rely on

    K_F(G c) = s G K_F(c)  and  K_T'(G c) = s det(G) G K_T'(c).

The parametrised test checks all eight maps of the square; the named tests
spell out the thesis equations that are instances of it (in the magnet frame
used here: x right, y up, so the thesis' "top" side is +y).
"""

import numpy as np
import pytest

MAPS = {
    "identity": (np.eye(2), +1),
    "mirror x": (np.diag([-1.0, 1.0]), -1),       # even pole count: polarity flips
    "mirror y": (np.diag([1.0, -1.0]), -1),
    "quarter turn": (np.array([[0.0, -1.0], [1.0, 0.0]]), -1),
    "half turn": (-np.eye(2), +1),
    "three-quarter turn": (np.array([[0.0, 1.0], [-1.0, 0.0]]), -1),
    "diagonal": (np.array([[0.0, 1.0], [1.0, 0.0]]), +1),
    "anti-diagonal": (np.array([[0.0, -1.0], [-1.0, 0.0]]), +1),
}


def _k(model, uv, gap=0.001):
    g = model.geometry
    uv = np.atleast_2d(uv)
    z = -(gap + g.coils.cover + g.coils.bundle_height / 2)
    c = np.column_stack([uv[:, 0] + g.magnets.centre[0], uv[:, 1] + g.magnets.centre[1],
                         np.full(len(uv), z)])
    return model.local(c)


@pytest.fixture(scope="module")
def points():
    rng = np.random.default_rng(11)
    # Interior, side and corner positions relative to the array centre.
    return np.concatenate([rng.uniform(-0.1, 0.1, (6, 2)),
                           np.column_stack([rng.uniform(-0.1, 0.1, 4), rng.uniform(0.15, 0.25, 4)]),
                           rng.uniform(0.15, 0.25, (4, 2))])


@pytest.mark.parametrize("name", list(MAPS))
def test_coupling_transforms_with_the_point_symmetries_of_the_array(model, points, name):
    G2, s = MAPS[name]
    G = np.eye(3)
    G[:2, :2] = G2
    det = np.linalg.det(G)
    kf, kt = _k(model, points)
    kf2, kt2 = _k(model, points @ G2.T)
    scale = np.abs(kf).max()
    assert np.abs(kf2 - s * kf @ G.T).max() < 2e-3 * scale
    assert np.abs(kt2 - s * det * kt @ G.T).max() < 2e-3 * scale * 0.05


def test_interior_coupling_changes_sign_every_pole_pitch_eqs_2_54_to_2_64(model):
    tau = model.geometry.magnets.pole_pitch
    rng = np.random.default_rng(2)
    uv = rng.uniform(-tau / 2, tau / 2, (8, 2))
    kf, kt = _k(model, uv)
    for shift, sign in (((tau, 0), -1), ((0, tau), -1), ((tau, tau), 1)):
        kf2, kt2 = _k(model, uv + shift)
        # finite array: the interior is not infinite, hence the looser bound
        assert np.abs(kf2 - sign * kf).max() < 0.01 * np.abs(kf).max()
        assert np.abs(kt2 - sign * kt).max() < 0.01 * np.abs(kt).max() + 1e-6


def test_y_components_are_the_transposed_x_components_eqs_2_57_and_2_65(model):
    tau = model.geometry.magnets.pole_pitch
    u = np.linspace(-tau / 2, tau / 2, 7)
    U, V = np.meshgrid(u, u, indexing="ij")
    uv = np.column_stack([U.ravel(), V.ravel()])
    kf, kt = _k(model, uv)
    kfT, ktT = _k(model, uv[:, ::-1])
    sc = np.abs(kf).max()
    assert np.abs(kfT[:, 1] - kf[:, 0]).max() < 2e-3 * sc          # 2.57: K_Fy = [K_Fx]^T
    assert np.abs(ktT[:, 1] + kt[:, 0]).max() < 2e-3 * sc * 0.05   # 2.65: K_Ty = [-K_Tx]^T


def test_left_and_bottom_sides_follow_from_the_top_side_eqs_2_69_to_2_80(model):
    rng = np.random.default_rng(4)
    top = np.column_stack([rng.uniform(-0.08, 0.08, 6), rng.uniform(0.15, 0.24, 6)])
    kf, kt = _k(model, top)
    sc = np.abs(kf).max()
    # left side: swap x and y (transpose); 2.69-2.71 without sign, 2.72-2.74 with
    lf, lt = _k(model, top[:, ::-1])  # (v, u): the image under the diagonal mirror
    assert np.abs(lf[:, [1, 0, 2]] - kf).max() < 2e-3 * sc
    assert np.abs(-lt[:, [1, 0, 2]] - kt).max() < 1e-4 * sc
    # bottom side: mirror in y; 2.75-2.77 signs (-, +, -), 2.78-2.80 (+, -, +)
    bf, bt = _k(model, top * [1, -1])
    assert np.abs(bf - kf * [-1, 1, -1]).max() < 2e-3 * sc
    assert np.abs(bt - kt * [1, -1, 1]).max() < 1e-4 * sc


def test_corner_y_components_are_transposed_x_components_eqs_2_87_2_88(model):
    u = np.linspace(0.15, 0.24, 6)
    U, V = np.meshgrid(u, u, indexing="ij")
    uv = np.column_stack([U.ravel(), V.ravel()])
    kf, kt = _k(model, uv)
    kfT, ktT = _k(model, uv[:, ::-1])
    sc = np.abs(kf).max()
    assert np.abs(kfT[:, 1] - kf[:, 0]).max() < 2e-3 * sc          # eq. 2.87
    # eq. 2.88 as printed has no minus sign; the diagonal mirror reverses the
    # coil's sense of rotation, so the torque picks one up, as in eq. 2.65:
    assert np.abs(ktT[:, 1] + kt[:, 0]).max() < 1e-4 * sc
    assert np.abs(ktT[:, 1] - kt[:, 0]).max() > 1e-3 * sc
