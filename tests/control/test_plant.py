"""The plant's closed-form steps against an ODE solver, and its encoder."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from host.control.move import Move
from host.control.plant import Plant, PlantState


def test_closed_form_steps_match_an_ode_solver_with_friction():
    p = Plant()
    i_ref, factor = 0.3, 0.9
    st = PlantState(p, omega=-0.2)
    ts = np.linspace(0, 0.02, 401)
    got = []
    for t in ts[1:]:
        st.advance(t, i_ref, factor)
        got.append((st.theta, st.omega))

    def f(t, x):
        th, w, i = x
        fr = p.coulomb * math.tanh(w / 0.01) + p.viscous * w
        return [w, (p.motor_constant * factor * i - fr) / p.inertia, (i_ref - i) / p.amplifier_tau]
    ref = solve_ivp(f, (0, 0.02), [0.0, -0.2, 0.0], t_eval=ts[1:], rtol=1e-10, atol=1e-12, method="LSODA")
    got = np.array(got)
    # friction is held over each 50 us sub-step (explicit through the speed
    # reversal): within one encoder count (40 urad) over 20 ms and 51 mrad
    assert np.max(np.abs(got[:, 0] - ref.y[0])) < 40e-6
    assert np.max(np.abs(got[:, 1] - ref.y[1])) < 2e-3


def test_encoder_counts_are_40_urad_and_floor():
    p = Plant()
    assert p.resolution == pytest.approx(40e-6, rel=1e-3)       # thesis ch. 5.1
    assert p.count(0.0) == 0
    assert p.count(p.resolution * 2.999) == 2
    assert p.count(-1e-9) == -1


def test_current_words_are_16_bit_of_the_peak_current():
    p = Plant()
    assert p.current_word(15.3) == 32767
    assert p.current_word(100.0) == 32767
    assert p.current_word(-100.0) == -32768
    assert p.word_current(p.current_word(1.0)) == pytest.approx(1.0, abs=15.3 / 32767)


def test_plant_parameters_are_checked():
    with pytest.raises(ValueError, match=r"^Inertia must be a positive number, not 0$"):
        Plant(inertia=0)
    with pytest.raises(TypeError, match=r"^Pole pairs must be a positive integer, not True$"):
        Plant(pole_pairs=True)


def test_the_move_goes_out_and_back_at_the_stated_speed():
    m = Move()
    t = np.linspace(0, m.duration, 20001)
    x = m.position(t)
    assert x[0] == 0 and abs(x[-1]) < 1e-12
    assert x.max() == pytest.approx(1.0)
    assert np.abs(m.velocity(t)).max() == pytest.approx(5.0, rel=1e-3)
    with pytest.raises(ValueError, match=r"^Speed must allow a cruise within the stroke, not 10.0$"):
        Move(speed=10.0)
