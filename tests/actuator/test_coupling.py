"""The direct model against magpylib's own force and torque, and against the
flux linkage (virtual work, eq. 2.45) and the thesis' back-EMF.

(These compare on the model's own filaments: they check the Lorentz sum, the
grid and the frames. Whether those filaments represent the continuous
winding is ``test_reference.py``.)"""

import magpylib
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from host.actuator import back_emf, condition_number, rotation


def _array_at(model, pose):
    """The magnet array as magpylib cuboids placed at ``pose`` in the world."""
    R = rotation(*pose[3:])
    com_w = np.array(pose[:3]) + model.com_m
    col = model.geometry.magnets.magpylib_collection()
    col.move(-model.com_m)
    col.rotate(Rotation.from_matrix(R), anchor=0)
    col.move(com_w)
    return col, com_w


def _coil_loops(model, k):
    r, z, w = model.filaments.nodes(model.geometry.coils)
    c = model.centres[k]
    return magpylib.Collection(*[
        magpylib.current.Circle(current=w[i, j], diameter=2 * r[i], position=c + [0, 0, z[j]])
        for i in range(len(r)) for j in range(len(z))])


def flux_linkage(geometry, coil_centre_m, n_r=40, n_phi=40):
    """Flux of the array through one coil per turn, averaged over its filaments
    with their weights, Wb (magpylib's field, no grid)."""
    radii, zs, weight = geometry.filaments.nodes(geometry.coils)
    col = geometry.magnets.magpylib_collection()
    # Midpoint rule in r on [0, rmax], the enclosed flux interpolated at each loop.
    edges = np.linspace(0, radii.max(), n_r + 1)
    rm = 0.5 * (edges[1:] + edges[:-1])
    ph = 2 * np.pi * (np.arange(n_phi) + 0.5) / n_phi
    Rm, Ph = np.meshgrid(rm, ph, indexing="ij")
    c = np.asarray(coil_centre_m, float)
    total = 0.0
    for j, z in enumerate(zs):
        pts = np.stack([c[0] + Rm * np.cos(Ph), c[1] + Rm * np.sin(Ph),
                        np.full(Rm.shape, c[2] + z)], axis=-1).reshape(-1, 3)
        Bz = col.getB(pts)[:, 2].reshape(Rm.shape)
        cum = np.concatenate([[0.0], np.cumsum(Bz.mean(axis=1) * 2 * np.pi * rm * np.diff(edges))])
        total += sum(weight[i, j] * np.interp(r, edges, cum) for i, r in enumerate(radii))
    return total


@pytest.mark.parametrize("pose, coils", [
    ((0.10, 0.03, 0.001, 0, 0, 0), (40, 49, 60)),                      # interior
    ((-0.013, -0.006, 0.0015, 0.002, -0.003, 0.05), (0, 12, 24, 2)),    # corner, tilted
    ((0.186, 0.073, 0.002, -0.001, 0.001, -0.1), (54, 98, 65)),          # perimeter
])
def test_K_matches_magpylib_getFT_on_the_coil_filaments(model, pose, coils):
    K = model.K(pose)
    col, com_w = _array_at(model, pose)
    scale = np.abs(K[:3]).max()
    for k in coils:
        F, T = magpylib.getFT(col, _coil_loops(model, k), pivot=com_w, meshing=64)
        ref = -np.concatenate([F, T])  # Newton's third law: the array feels the opposite
        assert np.abs(K[:3, k] - ref[:3]).max() < 0.01 * scale
        assert np.abs(K[3:, k] - ref[3:]).max() < 0.01 * scale * 0.2


def test_force_on_the_magnets_from_the_coil_field_agrees(model):
    """Magnets as targets of the coil's field: an independent path (dipole mesh
    of the magnets, finite-difference gradients)."""
    pose = (0.09, 0.035, 0.002, 0, 0, 0)
    k = 49
    K = model.K(pose)
    col, com_w = _array_at(model, pose)
    near = [m for m in col.children
            if np.linalg.norm(m.position[:2] - model.centres[k][:2]) < 0.09]
    F = sum(magpylib.getFT(_coil_loops(model, k), m, meshing=(8, 8, 6))[0] for m in near)
    assert np.abs(F - K[:3, k]).max() < 0.03 * np.abs(K[:3, k]).max()


def test_force_is_the_gradient_of_the_flux_linkage(model):
    """Virtual work (eqs. 2.6, 2.45): the force on the array per ampere-turn
    equals -dLambda/dc of the coil moved in the magnet frame."""
    g = model.geometry
    c = np.array([g.magnets.centre[0] + 0.011, g.magnets.centre[1] + 0.006,
                  -(0.001 + g.coils.cover + g.coils.bundle_height / 2)])
    kf, _ = model.local(c)
    h = 0.0005
    for axis in (0, 1):
        e = np.zeros(3)
        e[axis] = h
        d = (flux_linkage(g, c + e) - flux_linkage(g, c - e)) / (2 * h)
        assert -d == pytest.approx(kf[0, axis], rel=0.02, abs=0.02 * np.abs(kf).max())


def test_round_coils_have_no_arm_free_torque_about_their_axis(model):
    g = model.geometry
    rng = np.random.default_rng(0)
    c = np.stack([g.magnets.centre[0] + rng.uniform(-0.2, 0.2, 20),
                  g.magnets.centre[1] + rng.uniform(-0.2, 0.2, 20),
                  np.full(20, -0.0079)], axis=1)
    kf, kt = model.local(c)
    assert np.abs(kt[:, 2]).max() < 1e-12 * np.abs(kf).max()


def test_back_emf_matches_the_thesis_coils_at_1_m_per_s(model):
    """ch. 7.1.4: 10.3 V for the 684-turn coil and 3.6 V for the 240-turn coil
    at 1 m/s; the peak over one pole pitch at 1-2 mm airgap brackets both."""
    g = model.geometry
    tau = g.magnets.pole_pitch
    u = np.linspace(-tau / 2, tau / 2, 21)
    U, V = np.meshgrid(u, u, indexing="ij")
    peaks = []
    for gap in (0.001, 0.002):
        c = np.stack([U.ravel() + g.magnets.centre[0], V.ravel() + g.magnets.centre[1],
                      np.full(U.size, -(gap + g.coils.cover + g.coils.bundle_height / 2))], axis=1)
        kf, _ = model.local(c)
        K = np.zeros((6, len(c)))
        K[:3] = kf.T
        peaks.append(np.abs(back_emf(K, [1, 0, 0, 0, 0, 0], 684)).max())
    assert peaks[1] < 10.3 < peaks[0] * 1.02
    assert peaks[1] * 240 / 684 < 3.6 < peaks[0] * 240 / 684 * 1.02


def test_back_emf_times_current_is_the_mechanical_power(model):
    pose = (0.05, 0.02, 0.0012, 0.001, 0, 0.02)
    K = model.K(pose)
    rng = np.random.default_rng(5)
    i_at = rng.normal(0, 300, K.shape[1])
    v = np.array([0.3, -0.2, 0.01, 0.02, -0.01, 0.5])
    turns = 684
    e = back_emf(K, v, turns)
    assert (i_at / turns) @ e == pytest.approx((K @ i_at) @ v)


def test_condition_number_stays_below_100_over_the_workspace(model):
    """ch. 2.2.2: c < 10**p with p = 2 digits of model accuracy."""
    from host.actuator.study import workspace

    xs, ys = workspace(model.geometry, 0.04)
    worst = max(condition_number(model.K((x, y, 0.001, 0, 0, 0))) for x in xs for y in ys)
    assert 1 < worst < 100
