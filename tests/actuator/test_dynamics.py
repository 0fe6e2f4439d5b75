import numpy as np
import pytest

from host.actuator import Simulation
from host.actuator.dynamics import GRAVITY, step_metrics
from host.actuator.study import workspace

# The table fixtures are expensive: build them once, on one worker.
pytestmark = pytest.mark.xdist_group("actuator-tables")


def _start(geometry):
    xs, ys = workspace(geometry, 0.01)
    return np.array([xs.mean() - 0.04, ys.mean(), 0.001, 0, 0, 0])


def test_platform_levitates_at_1_mm_from_a_low_start(model, gain_tables):
    x0 = _start(model.geometry)
    start = x0.copy()
    start[2] -= 2e-4
    sim = Simulation(model.geometry, model, gain_tables)
    res = sim.run(lambda t: x0, 0.35, start)
    err = res["pose"][-1] - x0
    # PD without integral action: the static error is the table error over the
    # stiffness, tens of micrometres at most.
    assert np.abs(err[:3]).max() < 5e-5
    assert np.abs(err[3:]).max() < 5e-4
    assert res["realised"][-1][2] == pytest.approx(model.geometry.platform.mass * GRAVITY, rel=0.01)


def test_step_of_0p1_mm_in_x_settles_with_small_cross_coupling(model, gain_tables):
    x0 = _start(model.geometry)

    def ref(t):
        r = x0.copy()
        r[0] += 1e-4 * (t >= 0.02)
        return r

    sim = Simulation(model.geometry, model, gain_tables, force_limit=25.0)
    res = sim.run(ref, 0.3, x0)
    m = step_metrics(res, 0, 0.02)
    assert res["pose"][-1][0] - x0[0] == pytest.approx(1e-4, abs=2e-5)
    assert 10 < m["peak_force_n"] < 26  # the 25 N limit of ch. 7.4.3 bites
    assert m["cross_coupling_pct"] < 5


def test_simulation_parameters_are_checked(model, gain_tables):
    with pytest.raises(ValueError) as e:
        Simulation(model.geometry, model, gain_tables, Ts=0)
    assert str(e.value) == "Sample time must be a positive number, not 0"
