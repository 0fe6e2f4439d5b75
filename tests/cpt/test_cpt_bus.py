"""The platform bus: hand-over drop (ch. 7.5.3), hysteresis, rectifier, capacitor sizing."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from host.cpt.bus import (Receiver, bus_after_dead_time, min_capacitance_constant_load,
                          prototype_receiver, simulate_bus)
from host.cpt.circuit import Coil, SeriesSeries


@pytest.fixture(scope="module")
def receiver():
    return prototype_receiver()


def test_ch_7_5_3_thirty_ms_hand_over_at_57_w_drops_10_mf_from_58_v_to_55_v():
    """Circular by construction: bookkeeping, not a reproduction of the thesis.

    Measured: 58 V -> 55 V at peak beam acceleration. 57 W is not measured:
    it is the draw that drop implies, C (58^2 - 55^2) / 2 / 30 ms = 56.5 W.
    So this only checks that the bus model's energy balance undoes that
    arithmetic (tolerance 0.1 V); the long-stroke scenario's loads are the
    model's own account of the drop (tests/cpt/test_cpt_scenario.py).
    """
    assert bus_after_dead_time(57.0, 30e-3, 10e-3, 58.0) == pytest.approx(55.0, abs=0.1)


def test_bus_discharge_matches_the_closed_form_and_solve_ivp():
    p, c, v0, t = 40.0, 4.7e-3, 58.0, 50e-3
    r = simulate_bus(t, 20e-6, p, capacitance=c, v0=v0)
    closed = np.sqrt(v0 ** 2 - 2 * p * r.t / c)
    assert np.allclose(r.v, closed, rtol=1e-9)
    sol = solve_ivp(lambda _, v: [-p / (c * v[0])], (0, t), [v0], rtol=1e-10, atol=1e-12)
    assert r.v[-1] == pytest.approx(sol.y[0, -1], abs=1e-6)


def test_hysteresis_keeps_the_bus_between_the_thresholds(receiver):
    r = simulate_bus(0.5, 20e-6, 30.0, receiver=receiver, v0=57.0)
    settled = r.t > 0.05
    # Overshoot is bounded by one sample of the net power (under 150 W here).
    step = 150 * 20e-6 / (10e-3 * 57.5)
    assert r.v[settled].max() <= 58.5 + step and r.v[settled].min() >= 57.5 - step
    toggles = np.count_nonzero(np.diff(r.short.astype(int)))
    assert toggles >= 4, "the switch must cycle"
    # While shorted nothing reaches the bus, and the source draws only a few watts (ch. 7.5.1).
    assert not r.p_rx[r.short].any()
    assert 0 < r.p_drawn[r.short].max() < 5.0


def test_receiver_solves_the_rectifier_load_consistently(receiver):
    # Independent of the tables: at the solved operating point, P = V_dc I_dc
    # with I_dc the rectified mean of I2 and RL = 8/pi^2 V_dc / I_dc.
    c = receiver.circuit.with_(coupling=0.2)
    p_rx, p_dr = receiver.exact(58.0, 0.2)
    i_dc = p_rx / 58.0
    rl = 8 / math.pi ** 2 * 58.0 / i_dc
    _, i2 = c.with_(load=rl).phasors(receiver.supply_rms)
    assert abs(i2) * 2 * math.sqrt(2) / math.pi == pytest.approx(i_dc, rel=1e-6)
    assert c.with_(load=rl).powers(receiver.supply_rms)[0] == pytest.approx(p_dr, rel=1e-6)
    # The tabulated receiver agrees with the exact solve off its grid points.
    for v, k in ((57.73, 0.213), (55.1, 0.195)):
        assert receiver(v, k)[0] == pytest.approx(receiver.exact(v, k)[0], rel=2e-3)


def test_series_series_secondary_behaves_as_a_current_source(receiver):
    # For a tuned SS link the secondary current is about V1 / (omega M): the
    # received power grows in proportion to the bus voltage.
    a = receiver.exact(50.0, 0.2)[0]
    b = receiver.exact(60.0, 0.2)[0]
    assert b / a == pytest.approx(60 / 50, rel=0.03)


def test_prototype_source_is_sized_for_the_measured_140_w_peak_draw(receiver):
    assert receiver.exact(58.0, 0.2)[1] == pytest.approx(140.0, rel=1e-6)


def test_minimum_capacitor_closed_form_is_the_smallest_that_survives_the_dead_time():
    p, td, v0, vmin = 57.0, 30e-3, 57.5, 53.1
    c = min_capacitance_constant_load(p, td, v0, vmin)
    assert bus_after_dead_time(p, td, c, v0) == pytest.approx(vmin, abs=1e-3)
    assert bus_after_dead_time(p, td, c * 0.98, v0) < vmin < bus_after_dead_time(p, td, c * 1.02, v0)


def test_bad_bus_arguments_are_rejected_with_exact_messages():
    with pytest.raises(ValueError) as e:
        simulate_bus(1.0, 1e-3, 5.0, capacitance=0)
    assert str(e.value) == "Capacitance must be a positive number, not 0"
    with pytest.raises(ValueError) as e:
        min_capacitance_constant_load(5.0, 0.03, 50.0, 53.0)
    assert str(e.value) == "Start voltage must be a number > 53, not 50.0"


def test_receiver_blocks_when_the_bus_is_above_what_the_secondary_can_drive():
    c = SeriesSeries(Coil.tuned(1e-3, 8.0, 158e3), Coil.tuned(49e-6, 0.3, 158e3), 0.2, 10.0, 158e3)
    r = Receiver(c, 5.0, v_grid=[1.0, 100.0], k_grid=[0.1, 0.3])
    assert r.exact(1000.0, 0.2)[0] == 0.0
