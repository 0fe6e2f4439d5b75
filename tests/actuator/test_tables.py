import numpy as np
import pytest

from host.actuator import LookupTables, MagnetArray, TableSpec
from host.actuator.geometry import Geometry
from host.actuator.study import workspace

# The table fixtures are expensive: build them once, on one worker.
pytestmark = pytest.mark.xdist_group("actuator-tables")


def _poses(geometry, n, gaps=(0.001,), tilt=0.0, seed=0):
    rng = np.random.default_rng(seed)
    xs, ys = workspace(geometry, 0.01)
    return [(rng.uniform(xs[0], xs[-1]), rng.uniform(ys[0], ys[-1]), rng.choice(gaps),
             *rng.uniform(-tilt, tilt, 3)) for _ in range(n)]


def test_table_coupling_matches_the_direct_model_at_the_nominal_airgap(model, gain_tables):
    for pose in _poses(model.geometry, 12):
        Kd, Kt = model.K(pose), gain_tables.K(pose)
        # 2 mm tables: bilinear interpolation error below 1.5 % of the largest entry
        assert np.abs(Kd[:3] - Kt[:3]).max() < 0.015 * np.abs(Kd[:3]).max()


def test_every_coil_region_is_covered_interior_side_corner_and_outside(model, gain_tables):
    """Poses at the workspace corners put coils in all four table regions."""
    from host.actuator.tables import fold

    L = gain_tables.layout
    seen = set()
    xs, ys = workspace(model.geometry, 0.01)
    for pose in [(xs[0], ys[0], 0.001, 0, 0, 0), (xs[-1], ys[-1], 0.001, 0, 0, 0)]:
        _, cm = model.to_magnet_frame(pose)
        uf, vf, *_ = fold(cm[:, 0] - model.geometry.magnets.centre[0],
                          cm[:, 1] - model.geometry.magnets.centre[1])
        seen |= set(np.where(uf >= L["a_out"], 0, np.where(uf < L["a_in"], 1,
                                                             np.where(vf < L["a_in"], 2, 3))))
        Kd, Kt = model.K(pose), gain_tables.K(pose)
        assert np.abs(Kd[:3] - Kt[:3]).max() < 0.015 * np.abs(Kd[:3]).max()
    assert seen == {0, 1, 2, 3}


def test_realised_force_from_table_currents_is_within_2_percent(model, gain_tables):
    w = np.array([50.0, 50.0, 50.0, 0, 0, 0])
    for pose in _poses(model.geometry, 8, seed=1):
        real = model.K(pose) @ gain_tables.currents(pose, w)
        assert np.abs(real[:3] - w[:3]).max() < 0.02 * 50
        assert np.abs(real[3:]).max() < 0.1


def test_layered_tables_hold_their_accuracy_across_the_airgap_range(model, gain_tables,
                                                                  layered_tables):
    w = np.array([50.0, 50.0, 50.0, 0, 0, 0])
    err = {"gain": [], "layered": []}
    for pose in _poses(model.geometry, 6, gaps=(0.0018, 0.002), seed=2):
        for name, tab in (("gain", gain_tables), ("layered", layered_tables)):
            real = model.K(pose) @ tab.currents(pose, w)
            err[name].append(np.abs(real[:3] - w[:3]).max() / 50)
    assert max(err["layered"]) < 0.02
    assert max(err["layered"]) < max(err["gain"])


def test_tilted_poses_use_per_coil_airgaps(model, layered_tables):
    for pose in _poses(model.geometry, 4, gaps=(0.0015,), tilt=2e-3, seed=3):
        Kd, Kt = model.K(pose), layered_tables.K(pose)
        assert np.abs(Kd - Kt).max() < 0.02 * np.abs(Kd).max()


def test_batch_commutation_equals_one_pose_at_a_time(model, layered_tables):
    poses = np.array(_poses(model.geometry, 5, gaps=(0.001, 0.0017), tilt=1e-3, seed=4))
    w = np.random.default_rng(0).normal(0, 20, (5, 6))
    batch = layered_tables.currents_batch(poses, w)
    for p, wi, b in zip(poses, w, batch):
        assert np.allclose(layered_tables.currents_numpy(p, wi), b, rtol=1e-9, atol=1e-9)
        # the compiled path sums the float32 tables in float64: equal to ~1e-7
        assert np.abs(layered_tables.currents(p, wi) - b).max() <= 1e-6 * np.abs(b).max()


def test_table_currents_realise_the_wanted_wrench_on_the_table_model(gain_tables):
    w = np.array([3.0, -2.0, 201.0, 0.1, -0.3, 0.05])
    pose = (0.05, 0.03, 0.0012, 0, 0, 0.01)
    assert np.allclose(gain_tables.K(pose) @ gain_tables.currents(pose, w), w)


@pytest.mark.parametrize("which", ["gain_tables", "layered_tables"])
def test_tables_saved_and_loaded_give_the_same_currents(request, which, tmp_path, geometry):
    tab = request.getfixturevalue(which)
    path = tab.save(tmp_path / "tables")
    assert path.suffix == ".npz"
    back = LookupTables.load(path, geometry)
    pose, w = (0.07, 0.02, 0.0013, 0.001, 0, 0), [1, 2, 200, 0, 0, 0]
    assert np.array_equal(back.currents(pose, w), tab.currents(pose, w))


def test_loading_tables_for_another_geometry_is_refused(gain_tables, tmp_path):
    path = gain_tables.save(tmp_path / "t.npz")
    other = Geometry(magnets=MagnetArray(remanence=1.2))
    with pytest.raises(ValueError, match="were built for another geometry"):
        LookupTables.load(path, other)


def test_tables_need_a_square_array(model):
    from host.actuator.tables import _layout

    g = Geometry(magnets=MagnetArray(poles=(10, 8)))
    with pytest.raises(ValueError) as e:
        _layout(g, TableSpec())
    assert str(e.value) == "Look-up tables need a square magnet array, not poles=(10, 8)"
