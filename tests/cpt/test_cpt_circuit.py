"""Steady state (eqs. 3.1-3.19): closed forms against the full phasor solution."""

import math

import numpy as np
import pytest

from host.cpt.circuit import (TABLE_3_3_PRIMARIES, TABLE_3_3_SECONDARY, Coil, SeriesSeries,
                              resonant_capacitance, table_3_3)

#: Table 3.3's listed capacitances (two digits), F: primaries 1-3, secondary.
TABLE_3_3_CAPACITANCES = (0.73e-9, 0.76e-9, 0.82e-9, 14.1e-9)


def table_3_1(**changes):
    """Table 3.1's nominal circuit (fig. 3.3): 100 kHz, 50 uH, k 0.5, 100 ohm, 0.5 ohm."""
    p = dict(f0=100e3, l1=50e-6, l2=50e-6, k=0.5, rl=100.0, r1=0.5, r2=0.5)
    p.update(changes)
    return SeriesSeries(Coil.tuned(p["l1"], p["r1"], p["f0"]), Coil.tuned(p["l2"], p["r2"], p["f0"]),
                        p["k"], p["rl"], p["f0"])


def test_tuned_closed_forms_equal_the_phasor_solution_of_eqs_3_2_and_3_3():
    c = table_3_1()
    assert abs(c.z1.imag) < 1e-9 and abs(c.reflected_impedance.imag) < 1e-9
    assert c.z1.real == pytest.approx(c.tuned_z1, rel=1e-12)
    assert c.reflected_impedance.real == pytest.approx(c.tuned_reflected_resistance, rel=1e-12)
    p_in, p_out = c.powers(100.0)
    assert p_out / p_in == pytest.approx(c.efficiency, rel=1e-12)
    i1, i2 = c.phasors(100.0)
    # eq. 3.12: I2 leads I1 by 90 degrees, with |G| = omega M / (R2 + RL)
    assert math.degrees(np.angle(i2 / i1)) == pytest.approx(90.0, abs=1e-9)
    assert abs(i2 / i1) == pytest.approx(c.tuned_gain, rel=1e-12)


def test_table_3_1_nominal_efficiency_from_eq_3_15():
    # omega^2 M^2 = (2 pi 1e5)^2 0.25 (50e-6)^2 = 246.74 ohm^2; eq. 3.15 by hand:
    wm2 = (2 * math.pi * 1e5) ** 2 * 0.25 * 2.5e-9
    eta = 100 * wm2 / ((0.25 + 50 + wm2) * 100.5)
    assert table_3_1().efficiency == pytest.approx(eta, rel=1e-12)
    assert eta == pytest.approx(0.8267, abs=1e-4)


def test_supply_voltage_and_current_deliver_the_wanted_power():
    c = table_3_1()
    for p in (10.0, 250.0, 1000.0):
        v1 = c.supply_voltage(p)
        p_in, p_out = c.powers(v1)
        assert p_out == pytest.approx(p, rel=1e-9)
        # eq. 3.13: P_in = I1^2 Z1 with I1 of eq. 3.16
        assert p_in == pytest.approx(c.supply_current(p) ** 2 * c.tuned_z1, rel=1e-9)
        assert abs(c.phasors(v1)[0]) == pytest.approx(c.supply_current(p), rel=1e-9)


def test_table_3_3_secondary_tuned_1_khz_off_changes_the_power_by_under_a_permille():
    # Table 3.3: primary 1 at 190 kHz, secondary at 191 kHz; eq. 3.17 assumes both tuned.
    c = table_3_3()
    assert c.powers(c.supply_voltage(250.0))[1] == pytest.approx(250.0, rel=1e-3)


def eq_3_18(c):
    """d eta / d RL of eq. 3.18 with its misprint corrected: ``- R1 RL^2``.

    As printed (``+ R1 RL^2``) the slope could never vanish, and eq. 3.19
    follows only from ``-`` (docs/cpt.md).
    """
    r1, r2, rl = c.primary.resistance, c.secondary.resistance, c.load
    wm2 = (c.omega * c.mutual) ** 2
    return wm2 * (r1 * r2 ** 2 + r2 * wm2 - r1 * rl ** 2) \
        / ((r2 + rl) ** 2 * (r1 * r2 + r1 * rl + wm2) ** 2)


def test_optimal_load_of_eq_3_19_maximises_eq_3_15():
    c = table_3_1()
    loads = np.geomspace(0.1, 1e4, 20001)
    etas = [c.with_(load=float(r)).efficiency for r in loads]
    best = loads[int(np.argmax(etas))]
    assert c.optimal_load == pytest.approx(best, rel=1e-3)
    assert eq_3_18(c.with_(load=c.optimal_load)) == pytest.approx(0.0, abs=1e-12)


def test_corrected_eq_3_18_matches_the_numerical_derivative_of_eq_3_15():
    c = table_3_1()
    for rl in (1.0, 10.0, 100.0, 1000.0):
        h = rl * 1e-6
        num = (c.with_(load=rl + h).efficiency - c.with_(load=rl - h).efficiency) / (2 * h)
        assert eq_3_18(c.with_(load=rl)) == pytest.approx(num, rel=1e-5)


@pytest.mark.parametrize("name,values,rising", [
    ("l1", (20e-6, 50e-6, 200e-6), True),
    ("l2", (20e-6, 50e-6, 200e-6), True),
    ("f0", (50e3, 100e3, 200e3), True),
    ("k", (0.1, 0.3, 0.6), True),
    ("r1", (0.1, 0.5, 2.0), False),
    ("r2", (0.1, 0.5, 2.0), False),
])
def test_fig_3_3_trends_efficiency_rises_with_l_f_k_and_falls_with_r(name, values, rising):
    etas = [table_3_1(**{name: v}).efficiency for v in values]
    assert etas == sorted(etas, reverse=not rising)


def test_table_3_3_capacitors_match_eq_3_9_within_two_and_a_half_percent():
    # The listed capacitances (two digits) and resonances disagree by up to 2.2 %.
    for (l, _, f), c_table in zip(TABLE_3_3_PRIMARIES + (TABLE_3_3_SECONDARY,), TABLE_3_3_CAPACITANCES):
        assert resonant_capacitance(l, f) == pytest.approx(c_table, rel=0.025)


def test_table_3_3_primary_1_reaches_about_95_percent_at_250_w():
    # ch. 3.2.1: 95 % in simulation (tuned steady state, tolerance 1 point)
    c = table_3_3()
    assert c.efficiency == pytest.approx(0.95, abs=0.01)


@pytest.mark.parametrize("kwargs,message", [
    (dict(coupling=1.0), "Coupling must be a number in [0, 1), not 1.0"),
    (dict(coupling=-0.1), "Coupling must be a number in [0, 1), not -0.1"),
    (dict(load=-1.0), "Load must be a non-negative number, not -1.0"),
    (dict(frequency=0), "Frequency must be a positive number, not 0"),
])
def test_bad_circuit_parameters_are_rejected_with_exact_messages(kwargs, message):
    with pytest.raises(ValueError) as e:
        table_3_3().with_(**kwargs)
    assert str(e.value) == message


def test_bad_coil_and_setup_parameters_are_rejected_with_exact_messages():
    with pytest.raises(ValueError) as e:
        Coil(0.0, 1.0, 1e-9)
    assert str(e.value) == "Inductance must be a positive number, not 0.0"
    with pytest.raises(ValueError) as e:
        Coil(1e-3, -1.0, 1e-9)
    assert str(e.value) == "Resistance must be a non-negative number, not -1.0"
    with pytest.raises(ValueError) as e:
        table_3_3(primary=4)
    assert str(e.value) == "Primary must be one of 1, 2, 3, not 4"
