"""Square-wave transient (eqs. 3.20-3.30) and the thesis' ch. 3.2 simulations."""

import math

import numpy as np
import pytest

from host.cpt.circuit import table_3_3
from host.cpt.transient import settling_time, simulate_square, square_amplitude, state_space

F_SQUARE = 191e3   # ch. 3.2.1: 1 kHz above resonance, so the bridge sees an inductive load


def thesis_250w():
    c = table_3_3()
    return c, square_amplitude(c.supply_voltage(250.0))


def test_a_matrix_is_eq_3_26_as_printed_and_b_solves_eqs_3_20_3_21():
    c = table_3_3()
    a, b, cm, d = state_space(c)
    l1, l2 = c.primary.inductance, c.secondary.inductance
    c1, c2 = c.primary.capacitance, c.secondary.capacitance
    r1, r2 = c.primary.resistance, c.secondary.resistance + c.load
    m = c.mutual
    al = m * m - l1 * l2
    printed = np.array([[0, 1, 0, 0],
                        [l2 / (c1 * al), l2 * r1 / al, m / (c2 * al), m * r2 / al],
                        [0, 0, 0, 1],
                        [m / (c1 * al), m * r1 / al, l1 / (c2 * al), l1 * r2 / al]])
    assert np.allclose(a, printed, rtol=1e-14, atol=0)
    # Put x' = A x + B u back into eqs. 3.20 and 3.21 with a random state.
    rng = np.random.default_rng(1)
    x = rng.normal(size=4) * [1e-6, 1, 1e-6, 1]
    u = 123.0
    dx = a @ x + b * u
    q1, i1, q2, i2 = x
    assert u == pytest.approx(r1 * i1 + l1 * dx[1] + q1 / c1 - m * dx[3], rel=1e-9)
    assert m * dx[1] == pytest.approx(r2 * i2 + l2 * dx[3] + q2 / c2, rel=1e-9, abs=1e-9)
    assert np.array_equal(cm @ x, [i1, i2]) and not d.any()


def test_exact_discretisation_agrees_with_solve_ivp():
    c, amp = thesis_250w()
    ex = simulate_square(c, amp, 12 / F_SQUARE, frequency=F_SQUARE)
    iv = simulate_square(c, amp, 12 / F_SQUARE, frequency=F_SQUARE, method="ivp")
    assert np.allclose(ex.state, iv.state, rtol=0, atol=1e-7 * np.abs(ex.state).max(axis=0))
    assert np.allclose(ex.p_out, iv.p_out, rtol=1e-6, atol=1e-6)
    assert np.allclose(ex.p_in, iv.p_in, rtol=1e-6, atol=1e-6)


def test_modal_solution_agrees_with_expm_while_k_changes_every_half_period():
    c, amp = thesis_250w()

    def k(t):
        return 0.28 + 0.04 * math.sin(2 * math.pi * 20e3 * t)

    ex = simulate_square(c, amp, 60 / F_SQUARE, frequency=F_SQUARE, coupling=k)
    mo = simulate_square(c, amp, 60 / F_SQUARE, frequency=F_SQUARE, coupling=k, method="modal")
    iv = simulate_square(c, amp, 8 / F_SQUARE, frequency=F_SQUARE, coupling=k, method="ivp")
    assert len(set(ex.coupling)) == len(ex.coupling), "k must change every half period"
    assert np.allclose(mo.state, ex.state, rtol=0, atol=1e-10 * np.abs(ex.state).max(axis=0))
    assert np.allclose(mo.p_out, ex.p_out, rtol=1e-9, atol=1e-9)
    assert np.allclose(mo.p_in, ex.p_in, rtol=1e-9, atol=1e-9)
    assert np.allclose(iv.p_out, mo.p_out[:len(iv.p_out)], rtol=1e-6, atol=1e-6)


def test_transient_settles_to_the_harmonic_sum_steady_state():
    c, amp = thesis_250w()
    r = simulate_square(c, amp, 0.5e-3, frequency=F_SQUARE)
    _, p_in, p_out = r.period_power()
    want_in, want_out = c.with_(frequency=F_SQUARE).square_wave_powers(amp)
    assert p_out[-1] == pytest.approx(want_out, rel=1e-6)
    assert p_in[-1] == pytest.approx(want_in, rel=1e-6)


def test_ch_3_2_1_primary_1_delivers_250_w_at_95_percent_within_70_us():
    c, amp = thesis_250w()
    r = simulate_square(c, amp, 0.35e-3, frequency=F_SQUARE, substeps=32)
    t, p_in, p_out = r.period_power()
    # "the transferred real power is indeed 250 W": within 3 % (the drive is
    # 1 kHz off resonance, which eq. 3.17 ignores)
    assert p_out[-1] == pytest.approx(250.0, rel=0.03)
    # "an efficiency of approximately 95 %": within one percentage point
    assert p_out[-1] / p_in[-1] == pytest.approx(0.95, abs=0.01)
    # "within 70 us ... reaching steady state": 2 % band, 70 us +- 10 us
    assert settling_time(t, p_out, band=0.02) == pytest.approx(70e-6, abs=10e-6)
    # ch. 3.2.3: max |i1 i2| of this simulation is 3.44 A^2, within 3 %
    n = len(r.wave_i1) // 2
    assert np.max(np.abs(r.wave_i1[n:] * r.wave_i2[n:])) == pytest.approx(3.44, rel=0.03)


def _ripple(f_k, periods=2, warm=0.2e-3):
    c = table_3_3()

    def k(t):
        return 0.28 + 0.04 * math.sin(2 * math.pi * f_k * t)

    def amp(t, kk):
        return square_amplitude(c.with_(coupling=kk).supply_voltage(250.0))

    r = simulate_square(c, amp, warm + periods / f_k, frequency=F_SQUARE, coupling=k, method="modal")
    t, _, p_out = r.period_power()
    keep = t > warm
    # Quasi-static prediction: the steady state for each period's k and amplitude.
    ks = r.coupling[1::2][:len(t)][keep]
    amps = r.amplitude[1::2][:len(t)][keep]
    grid = np.linspace(0.235, 0.325, 31)
    steady = [c.with_(frequency=F_SQUARE, coupling=float(g)).square_wave_powers(
        square_amplitude(c.with_(coupling=float(g)).supply_voltage(250.0)), harmonics=31)[1]
        for g in grid]
    qs = np.interp(ks, grid, steady)
    assert np.allclose(amps, [amp(0, kk) for kk in ks])
    dev = np.max(np.abs(p_out[keep] - qs)) / np.mean(qs)
    return dev, np.ptp(p_out[keep]) / np.mean(p_out[keep])


def test_fig_3_9_slow_coupling_variation_is_quasi_static():
    # k between 0.24 and 0.32 at 100 Hz (mechanical motion): the power follows
    # the steady state within 0.5 %; at 20 kHz it does not (over 10 %).
    slow_dev, slow_ripple = _ripple(100.0, periods=1)
    fast_dev, fast_ripple = _ripple(20e3, periods=20)
    assert slow_dev < 0.005
    assert fast_dev > 0.10
    assert slow_ripple < 0.03 < fast_ripple


@pytest.mark.parametrize("kwargs,exc,message", [
    (dict(method="euler"), ValueError, "Method must be one of 'expm', 'modal', 'ivp', not 'euler'"),
    (dict(substeps=-1), ValueError, "Substeps must be a non-negative integer, not -1"),
    (dict(substeps=1.5), TypeError, "Substeps must be a non-negative integer, not 1.5"),
    (dict(duration=1e-7), ValueError,
     "Duration must cover at least half a period (2.63158e-06 s), not 1e-07"),
    (dict(duration=0), ValueError, "Duration must be a positive number, not 0"),
    (dict(frequency=-1.0), ValueError, "Frequency must be a positive number, not -1.0"),
    (dict(coupling=1.0), ValueError, "Coupling must be a number in [0, 1), not 1.0"),
    (dict(coupling=lambda t: 1.5), ValueError,
     "Coupling (from the callable) must be a number in [0, 1), not 1.5"),
    (dict(max_step_fraction=0), ValueError,
     "Maximum step fraction must be a number > 0 and <= 1, not 0"),
    (dict(x0=[0, 0, 0]), ValueError,
     "Initial state must be four finite numbers [q1, i1, q2, i2], not [0, 0, 0]"),
])
def test_bad_simulation_arguments_are_rejected_with_exact_messages(kwargs, exc, message):
    c, amp = thesis_250w()
    args = dict(duration=1e-4)
    args.update(kwargs)
    with pytest.raises(exc) as e:
        simulate_square(c, amp, **args)
    assert str(e.value) == message


def test_state_space_rejects_what_is_not_a_circuit():
    with pytest.raises(TypeError) as e:
        state_space(42)
    assert str(e.value) == "Circuit must be a SeriesSeries, not 42"
