"""The compiled per-sample commutation against the numpy path it replaces."""

import numpy as np

from host.actuator.fastpath import columns_3d


def test_compiled_commutation_matches_numpy_path(layered_tables):
    tab = layered_tables
    assert tab.layers > 1
    rng = np.random.default_rng(0)
    for _ in range(200):
        pose = np.array([rng.uniform(-0.03, 0.22), rng.uniform(-0.03, 0.10),
                         rng.uniform(0.0008, 0.0022), rng.uniform(-2e-3, 2e-3),
                         rng.uniform(-2e-3, 2e-3), rng.uniform(-0.05, 0.05)])
        wrench = rng.normal(size=6) * [20, 20, 200, 1, 1, 1]
        Kt = tab._columns(pose)
        assert np.abs(columns_3d(pose, *tab._fast_args()) - Kt).max() <= 1e-5 * np.abs(Kt).max()
        a, b = tab.currents(pose, wrench), tab.currents_numpy(pose, wrench)
        assert np.abs(a - b).max() <= 1e-5 * np.abs(b).max()
        # and it does what it is for: the wrench is realised
        assert np.allclose(Kt.T @ a, wrench, rtol=1e-6, atol=1e-6 * np.abs(wrench).max())
