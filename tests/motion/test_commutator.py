# amaranth: UnusedElaboratable=no
"""Commutator: parameters, accuracy over all angles (model), and the Verilog bench."""

from fractions import Fraction

import numpy as np
import pytest

from hdl.motion.commutator import Commutator, commutator_timing
from host.motion.commutator import CommutatorModel

from .helpers import run

ROTARY = Fraction(157080, 9)     # 157 080 counts/rev, 9 pole pairs (assumed): not an integer
LINEAR = 30000                   # 1 um counts, 30 mm electrical period (assumed)


@pytest.mark.parametrize("cls", [Commutator, CommutatorModel])
@pytest.mark.parametrize("args, kwargs, exc, message", [
    ((0,), {}, ValueError, "Counts per electrical period must be a positive integer or Fraction, not 0"),
    ((True,), {}, TypeError, "Counts per electrical period must be a positive integer or Fraction, not True"),
    ((1.5,), {}, TypeError, "Counts per electrical period must be a positive integer or Fraction, not 1.5"),
    ((100,), {"angle_bits": 10}, ValueError,
     "Angle width must exceed the table address width by more than 2, not 10 with 8"),
    ((100,), {"table_bits": 0}, ValueError, "Table address width must be a positive integer, not 0"),
    ((100,), {"counter_bits": "20"}, TypeError, "Counter width must be a positive integer, not '20'"),
])
def test_bad_parameters_are_rejected_with_exact_messages(cls, args, kwargs, exc, message):
    with pytest.raises(exc) as info:
        cls(*args, **kwargs)
    assert str(info.value) == message


def test_sine_is_within_2_lsb_of_float_at_every_angle_and_amplitude():
    m = CommutatorModel(ROTARY)
    theta = np.arange(1 << 20)
    exact = np.sin(2 * np.pi * theta / (1 << 20))
    for amplitude in (-32768, -32767, -20000, -1, 1, 77, 12345, 32767):
        err = m.setpoint(theta, amplitude) - amplitude * exact
        limit = 1.0 if amplitude == -32768 else 2.0   # -32768 saturates by exactly 1 at 270 deg
        assert np.abs(err).max() <= limit, (amplitude, np.abs(err).max())


def test_angle_is_exact_for_a_non_integer_period_across_counter_wraps():
    m = CommutatorModel(ROTARY)
    n = np.arange(-5, 3 * (1 << 20) + 5, 9973)
    for value in n:
        theta, _, _ = m.update(int(value) % (1 << 20), 1000, 0)
        exact = (Fraction(int(value)) / ROTARY) % 1 * (1 << 20)
        assert theta == int(exact), (value, theta, exact)


def test_model_is_within_2_lsb_of_float_for_an_integer_period():
    """A walk across several counter wraps: the wrap tracking keeps the angle exact."""
    rng = np.random.default_rng(4)
    m = CommutatorModel(LINEAR)
    n = 0
    for step in rng.integers(-20000, 20000, 3000):
        n += int(step)
        amp = int(rng.integers(-32767, 32768))
        _, u, v = m.update(n % (1 << 20), amp, 0)
        eu, ev = m.exact(n, amp, 0)
        assert abs(u - eu) <= 2 and abs(v - ev) <= 2, (n, amp, u, eu, v, ev)


def cycles(cpp):
    return commutator_timing(cpp)["cycles_per_update"]


@pytest.mark.parametrize("cpp", [ROTARY], ids=["rotary"])
def test_gateware_matches_model_and_float_math(sim_name, cpp):
    cpp = Fraction(cpp)
    run("commutator", {"counts_per_period": cpp}, cpp_num=cpp.numerator, cpp_den=cpp.denominator,
        seed=3, updates=250, cycles_per_update=cycles(cpp))


def test_commutation_rate_is_at_least_100_khz_at_the_thesis_clock():
    assert 24.756e6 / cycles(ROTARY) >= 100e3


def test_angle_lag_at_speed_is_the_latency(sim_name, tmp_path):
    """The displayed angle trails the motion by latency .. latency + one update."""
    import json
    cpp = ROTARY
    core = commutator_timing(cpp)
    rate = 0.4
    out = tmp_path / "lag.json"
    run("commutator", {"counts_per_period": cpp}, testcase="angle_lag_at_speed",
        cpp_num=cpp.numerator, cpp_den=cpp.denominator, rate=rate, out=str(out),
        cycles_per_update=core['cycles_per_update'])
    lag = json.loads(out.read_text())
    deg_per_cycle = rate / float(cpp) * 360
    assert lag["lag_deg_max"] <= (core['latency_cycles'] + core['cycles_per_update'] + 2) * deg_per_cycle
    assert lag["lag_deg_min"] >= (core['latency_cycles'] - 1) * deg_per_cycle
