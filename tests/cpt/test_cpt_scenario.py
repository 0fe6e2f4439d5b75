"""The long-stroke study of ch. 7.5.3 on the models (small time step kept)."""

import numpy as np
import pytest

from host.cpt import scenario as sc
from host.cpt.bus import simulate_bus


@pytest.fixture(scope="module")
def result():
    return sc.run(sc.Scenario(dt=100e-6))


def test_two_hand_overs_at_the_dead_zone_edges(result):
    act = result.bus.active
    offs = np.nonzero((act[:-1] >= 0) & (act[1:] < 0))[0]
    assert len(offs) == 2
    # Going right at 13 mm, left at 12 mm (1 um words, one sample of motion).
    assert result.x[offs[0]] == pytest.approx(13e-3, abs=20e-6)
    assert result.x[offs[1]] == pytest.approx(12e-3, abs=20e-6)
    # Nothing is received during a 30 ms dead time (+- one sample).
    for i in offs:
        j = i + 1 + np.nonzero(act[i + 1:] >= 0)[0][0]
        assert (j - i - 1) * 100e-6 == pytest.approx(30e-3, abs=1e-9)
        assert not result.bus.p_rx[i + 1:j].any()


#: Ch. 7.5.3's hand-overs on 10 mF: the energy each measured drop implies, J.
MEASURED_58_TO_55 = 0.5 * 10e-3 * (58.0 ** 2 - 55.0 ** 2)   # 1.695 J, at peak acceleration
MEASURED_58_TO_57 = 0.5 * 10e-3 * (58.0 ** 2 - 57.0 ** 2)   # 0.575 J, at constant speed


def test_first_hand_over_takes_the_energy_of_the_measured_58_to_55_v_drop(result):
    """Circular by construction: the phase resistance (22.6 ohm) is calibrated to this.

    It fails if the motor model, the beam schedule or the hand-over timing
    change without a new calibration; it does not confirm the model.
    """
    first, _ = result.deadtime_energy()
    assert first == pytest.approx(MEASURED_58_TO_55, rel=0.01)
    # Energy is linear in the phase resistance: the calibration, recomputed.
    s = result.scenario
    at_zero = sc.run(s.with_(phase_resistance=0.0)).deadtime_energy()[0]
    calibrated = s.phase_resistance * (MEASURED_58_TO_55 - at_zero) / (first - at_zero)
    assert calibrated == pytest.approx(22.6, abs=0.15)


def test_second_hand_over_at_constant_speed_drops_about_1_v_as_measured(result):
    # Not calibrated: at constant speed only the electronics and the drives'
    # idle power load the bus. "58 V to 57 V" is read to the volt, so a drop
    # between 0.5 and 1.5 V (0.29-0.86 J) agrees with it.
    (a0, a1), (b0, b1) = result.handovers
    assert 0.5 < b0 - b1 < 1.5
    assert b0 - b1 < a0 - a1
    assert 0.5 * MEASURED_58_TO_57 < result.deadtime_energy()[1] < 1.5 * MEASURED_58_TO_57
    s = result.summary()
    assert s["min_bus_v"] == pytest.approx(a1)
    assert 0.5 < s["efficiency"] <= 1.0
    assert s["energy_drawn_j"] > s["energy_received_j"] > 0


def test_minimum_capacitor_search_is_bounded_by_the_worst_case_closed_form():
    s = sc.Scenario(dt=200e-6)
    rx = sc.default_receiver(s)
    c = sc.min_capacitance(s, rx, rel_tol=0.05)
    assert c <= sc.worst_case_capacitance(s) * 1.05
    assert sc.run(s.with_(capacitance=c), rx).summary()["min_bus_v"] >= s.v_limit
    assert sc.run(s.with_(capacitance=c / 1.06), rx).summary()["min_bus_v"] < s.v_limit


def test_worst_phase_capacitor_brings_the_worst_hand_over_from_57_5_v_to_the_limit(result):
    s = result.scenario
    c = result.min_capacitance()
    worst = int(np.argmax(result.deadtime_energy()))
    i, j = result.dead_windows[worst]
    loads = result.bus.p_load[i:j]
    r = simulate_bus(len(loads) * s.dt, s.dt, lambda t: loads[min(int(round(t / s.dt)), len(loads) - 1)],
                     capacitance=c, v0=s.v_low)
    assert r.v[-1] == pytest.approx(s.v_limit, abs=1e-6)
    assert c <= sc.worst_case_capacitance(s)


def test_buffer_controller_model_in_the_loop_behaves_like_the_comparator(result):
    r = sc.run(result.scenario.with_(buffer_model=True))
    lsb = 2.5 * 30 / 4096
    settled = r.t > 0.2
    assert r.bus.v[settled].max() < 58.5 + 2 * lsb
    # The switch acts on the voltage at the start of a sample (the previous sample's end).
    d = np.diff(r.bus.short.astype(int))
    shorts, releases = np.nonzero(d > 0)[0], np.nonzero(d < 0)[0]
    assert len(shorts) > 10 and len(releases) > 10
    assert (r.bus.v[shorts] >= 58.5 - lsb).all()
    assert (r.bus.v[releases] <= 57.5 + lsb).all()
    for (a0, a1), (b0, b1) in zip(r.handovers, result.handovers):
        assert a0 - a1 == pytest.approx(b0 - b1, abs=0.1)


def test_coupling_map_meets_what_the_thesis_states_of_the_final_secondary():
    s = sc.Scenario()
    half = sc.PITCH / 2
    centre = sc.coupling_map(s, 0.0, 0.0)
    corner = sc.coupling_map(s, half, half)
    # ch. 4.4: 0.22 is the highest coupling obtainable at the workspace corner.
    assert corner <= 0.22
    assert centre == pytest.approx(0.22) and corner == pytest.approx(0.22 * 0.88)
    # ch. 8.2: the final prototype varies by under 12 % and keeps a mean above 0.2.
    diagonal = [sc.coupling_map(s, d, d) for d in np.linspace(0, half, 101)]
    assert (max(diagonal) - min(diagonal)) / max(diagonal) <= 0.12 + 1e-12
    assert np.mean(diagonal) > 0.2
    assert sc.coupling_map(s, 2 * half, 2 * half) == pytest.approx(corner)


def test_without_a_dead_zone_both_hand_overs_happen_at_the_boundary():
    # Solid-state switches need no dead zone (docs/cpt.md): 0 is a valid zone.
    r = sc.run(sc.Scenario(dead_zone=0.0, dt=200e-6))
    act = r.bus.active
    offs = np.nonzero((act[:-1] >= 0) & (act[1:] < 0))[0]
    assert len(offs) == 2
    for i in offs:
        assert r.x[i] == pytest.approx(12.5e-3, abs=50e-6)


def test_a_stroke_that_misses_the_hand_over_is_rejected():
    with pytest.raises(ValueError) as e:
        sc.run(sc.Scenario(x_end=12.8e-3))
    assert str(e.value) == ("The stroke must cross the hand-over at 12.5 mm +- half the dead zone, "
                            "not 0.005 m to 0.0128 m")
