import numpy as np
import pytest

from host.actuator import LITZ, SOLID, CoilElectrical, ThermalNetwork, min_max, pseudo_inverse


@pytest.fixture(scope="module")
def K(model):
    return model.K((0.0367, 0.0233, 0.001, 0, 0, 0))


def test_pseudo_inverse_realises_the_wrench_with_the_least_2_norm(K):
    w = np.array([5.0, -3.0, 210.0, 0.2, -0.1, 0.05])
    i = pseudo_inverse(K, w)
    assert np.allclose(K @ i, w)
    # Any other solution (add a null-space vector) has a larger 2-norm.
    null = np.linalg.svd(K)[2][-1]
    assert np.linalg.norm(i + 50 * null) > np.linalg.norm(i)


def test_min_max_allocation_lowers_the_peak_current_at_the_cost_of_dissipation(K):
    w = np.array([0, 0, 210.0, 0, 0, 0])
    i2 = pseudo_inverse(K, w)
    ii = min_max(K, w)
    assert np.allclose(K @ ii, w, atol=1e-6 * 210)
    assert np.abs(ii).max() < 0.9 * np.abs(i2).max()
    assert SOLID.dissipation(ii).sum() > SOLID.dissipation(i2).sum()
    # optimality: the LP peak is not beaten by scaling the pseudo-inverse mix
    for a in np.linspace(0, 1, 11):
        mix = a * ii + (1 - a) * i2
        assert np.abs(ii).max() <= np.abs(mix).max() + 1e-6


def test_dissipation_is_ampere_turns_squared_times_resistance_per_turn_squared():
    assert SOLID.dissipation(684.0) == pytest.approx(4.4)
    assert LITZ.dissipation(240.0 * 4.22) == pytest.approx(4.22 ** 2 * 1.0)
    with pytest.raises(ValueError) as e:
        CoilElectrical(turns=0)
    assert str(e.value) == "Turns must be a positive integer, not 0"


def test_thermal_network_reproduces_the_hotspots_of_chapter_2_5():
    net = ThermalNetwork()
    # "When Q3 is assumed zero, the predicted hotspot temperature is 105 C."
    assert net.solve(27.6, lateral=False)["T_hot"] == pytest.approx(105, abs=1.0)
    # "... 102 C based upon heat flows Q1, Q2 and Q3": the equations as printed
    # (vertical heat Q1 + Q2 in eqs. 2.136-2.138) give 100.3 C.
    hot = net.solve(27.6)
    assert hot["T_hot"] == pytest.approx(102, abs=2.0)
    assert hot["Q1"] + hot["Q2"] + hot["Q3"] == pytest.approx(27.6)
    assert hot["Q2"] > 10 * hot["Q1"]  # most heat goes to the water cooling


def test_thermal_network_scales_with_power_and_rejects_negative_power():
    net = ThermalNetwork()
    a, b = net.solve(10.0), net.solve(20.0)
    assert b["T_hot"] - 20 == pytest.approx(2 * (a["T_hot"] - 20))
    with pytest.raises(ValueError) as e:
        net.solve(-1.0)
    assert str(e.value) == "Power must be a non-negative number, not -1.0"
    with pytest.raises(ValueError) as e:
        ThermalNetwork(k_c=0)
    assert str(e.value) == "Thermal parameter k_c must be a positive number, not 0"
