"""The CPT levels together: the long-stroke scenario (thesis ch. 7.5.3,
``docs/cpt.md``) through both designs, time-compressed
(``sim/system/cpt_bench.py``; ``docs/system.md (CPT: the levels together)``)."""

import contextlib
import gc
import warnings

import numpy as np
import pytest
from amaranth.hdl import UnusedElaboratable

from host.cpt.scenario import Scenario, default_receiver, run as run_scenario
from sim.system.cpt_bus import LiveBus, ScenarioPlant
from sim.system.cpt_levels import CLK_HZ, COMPRESSION, SELECTOR_TIMES, run_levels
from sim.system.cpt_trajectory import crossing, host_run

__all__ = ["run_levels"]      # the docs' commands import it from here too


@pytest.fixture(scope="module")
def host():
    """The host-only scenario at its defaults: ``(scenario, receiver, result)``."""
    s = Scenario()
    receiver = default_receiver(s)
    return s, receiver, run_scenario(s, receiver)


# ---------------------------------------------------------------- the compression

def test_compressed_bus_gives_the_host_scenarios_voltages(host):
    """C / S and dt / S: stepped live with the host scenario's primaries and
    switch states, the bus is the host's ``simulate_bus`` trace to rounding."""
    s, receiver, host = host
    plant = ScenarioPlant(host)
    bus = LiveBus(receiver, s.capacitance, s.dt, s.v_start, COMPRESSION)
    assert bus.capacitance == pytest.approx(s.capacitance / COMPRESSION)
    for i in range(plant.n):
        a = int(host.bus.active[i])
        bus.step(a, plant.coupling(i, a) if a >= 0 else 0.0, bool(host.bus.short[i]), plant.load(i))
    assert np.max(np.abs(np.array(bus.trace["v"]) - host.bus.v)) < 1e-9


def test_compressed_bus_drains_as_the_closed_form_in_real_time():
    """Nothing received, a constant load: ``V(t) = sqrt(V0^2 - 2 P t / C)`` at
    the real time of each compressed sample (independent of the models)."""
    bus = LiveBus(lambda v, k, shorted: (0.0, 0.0), 10e-3, 50e-6, 58.0, COMPRESSION)
    p, n = 60.0, 600                                  # 30 ms, the thesis' dead time
    for _ in range(n):
        bus.step(-1, 0.0, False, p)
    t = n * 50e-6
    assert bus.v == pytest.approx(np.sqrt(58.0 ** 2 - 2 * p * t / 10e-3), rel=1e-12)


@pytest.mark.parametrize("times, error, message", [
    ((30e-3,), TypeError, "Selector times must be a tuple (dead time, relay time), not (0.03,)"),
    ([30e-3, 5e-3], TypeError, "Selector times must be a tuple (dead time, relay time), not [0.03, 0.005]"),
    ((0, 5e-3), ValueError, "Dead time must be a positive number, not 0"),
    ((30e-3, True), TypeError, "Relay time must be a positive number, not True"),
    ((1e-9, 1e-9), ValueError, "Mode lead must be a positive integer, not 0"),
])
def test_ground_design_refuses_bad_selector_times(times, error, message):
    from firmware.ground import GroundDesign

    with unused():
        with pytest.raises(error) as e:
            GroundDesign(clk_hz=CLK_HZ, selector_times=times)
        message_got = str(e.value)
        del e
    assert message_got == message


@contextlib.contextmanager
def unused():
    """Designs built here and never elaborated are collected inside, with
    Amaranth's "created but never used" warning silenced (it would surface
    in whichever test runs next)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnusedElaboratable)
        yield
        gc.collect()


def selector_of(**kwargs):
    from firmware.ground import GroundDesign

    with unused():
        return GroundDesign(clk_hz=CLK_HZ, **kwargs)._selector


def test_ground_design_selector_times_in_cycles():
    shipped = selector_of()
    assert (shipped["dead_time"], shipped["mode_lead"]) == (round(30e-3 * CLK_HZ), round(5e-3 * CLK_HZ))
    fast = selector_of(selector_times=SELECTOR_TIMES)
    assert (fast["dead_time"], fast["mode_lead"]) == (round(300e-6 * CLK_HZ), round(50e-6 * CLK_HZ))


# ---------------------------------------------------------------- the 6-DOF path and the beam

def test_host_run_on_the_reference_profile_is_the_host_scenario(host):
    """The host models on a given x(t) (the 6-DOF path's) reproduce
    ``host.cpt.scenario.run`` exactly when that x(t) is the reference profile."""
    s, receiver, ref = host
    h = host_run(s, receiver, np.arange(len(ref.x)) * s.dt, ref.x, reference=ref)
    assert np.array_equal(h.bus.active, ref.bus.active)
    assert np.array_equal(h.bus.v, ref.bus.v)
    assert h.dead_windows == ref.dead_windows == [(10001, 10601), (30143, 30743)]


def test_host_run_moves_the_hand_over_with_the_trajectory(host):
    """The platform 2 ms behind the profile: the host selector hands over 2 ms
    later (to its 50 us sample), the dead window the same length."""
    s, receiver, ref = host
    t = np.arange(len(ref.x)) * s.dt
    h = host_run(s, receiver, t + 2e-3, ref.x, reference=ref)
    (a0, b0), (a1, b1) = ref.dead_windows[0], h.dead_windows[0]
    assert (a1 - a0, b1 - a0) == (40, b0 - a0 + 40)


def test_crossing_of_a_line():
    t = np.array([0.0, 1.0, 2.0])
    assert crossing(t, [0.0, 2.0, 4.0], 3.0, True) == pytest.approx(1.5)
    assert crossing(t, [4.0, 2.0, 0.0], 1.0, False) == pytest.approx(1.5)
    assert crossing(t, [0.0, 2.0, 4.0], 5.0, True) is None


def test_beam_speed_gives_the_scenarios_loads(host):
    """The beam's speed integrated from its acceleration reproduces every
    load of the host scenario through ``motor_power`` (the mechanical term
    needs the speed: wrong by 1 % it would be off by up to 0.4 W)."""
    from host.cpt.scenario import motor_power
    from sim.system.cpt_manipulator import beam_speed

    s, _, ref = host
    v = beam_speed(ref)
    p = [s.electronics + motor_power(s, float(vi), float(ai)) for vi, ai in zip(v, ref.beam_accel)]
    assert np.max(np.abs(np.array(p) - ref.bus.p_load)) < 1e-3
    assert np.max(np.abs(v)) == pytest.approx(s.beam_speed, rel=1e-4)


def test_applied_load_by_hand():
    """Equal currents: the scenario's load at the acceleration they give;
    opposite currents (no force): the copper of both three-phase motors,
    ``2 x 1.5 R I^2``, and the idle power: 5 + 10 + 3 x 22.6 = 82.8 W at 1 A."""
    from host.cpt.scenario import motor_power
    from sim.system.cpt_manipulator import applied_load

    s = Scenario()
    i = s.beam_mass * 10.0 / (2 * s.motor_constant)
    assert applied_load(s, 0.3, i, i) == pytest.approx(s.electronics + motor_power(s, 0.3, 10.0))
    assert applied_load(s, 0.3, 1.0, -1.0) == pytest.approx(82.8)
    assert applied_load(s, 0.3, 0.0, 0.0) == pytest.approx(15.0)


# ---------------------------------------------------------------- the levels together

@pytest.mark.long(41)
def test_long_stroke_hands_over_as_the_host_scenario_through_both_designs(tmp_path):
    """The scenario's platform x written over the UART, the selector gateware's
    pins driving the host bus model, the buffer gateware reading it through
    the ADC model and shorting it: the same primaries at the host's hand-over
    times (a fall no later than the position's age allows, a rise a dead time
    after it), never two primaries on, each hand-over's bus minimum within the
    range the host model gives for the hysteresis phase and the lag, the
    energy the loads take in it the scenario's over the host's window moved by
    that lag, the bus never below 53.1 V; and at the same time the beam's two
    motors commanded over the SPI port and the radio, every applied DAC word
    a frame's, the bus load from the applied currents, the dead-window
    energy the commanded currents' at the measured delays."""
    r = run_levels(tmp_path, manipulator={})
    h = r["handovers"]
    # the start-up dead time, then 86 (index 1) -> right-hand coil (4) -> 86
    assert [(x["from"], x["to"]) for x in h] == [(-1, 1), (1, -1), (-1, 4), (4, -1), (-1, 1)]
    assert abs(h[0]["delta_ms"]) <= 0.1, h[0]          # start-up: two host samples
    for x in h[1:]:
        if x["kind"] == "off":
            assert -0.1 <= x["delta_ms"] <= r["lag_bound_ms"], x
        else:
            assert x["dead_time_ms"] == pytest.approx(30.0, abs=0.01), x
    assert r["lag_bound_ms"] < 8.0                    # 3.5 ms between writes, twice
    assert r["overlaps"] == 0 and r["pin_events"] >= 2 * len(h)
    assert all(abs(x - 5.0) <= 0.01 for x in r["relay_lead_ms"]), r["relay_lead_ms"]
    assert r["min_bus_v"] >= r["v_limit"] == 53.1
    for (_, v_min), e, span in zip(r["handover_drops_v"], r["deadtime_energy_j"], r["handover_ranges"]):
        assert span["min_v"][0] <= v_min <= span["min_v"][1], (v_min, span)
        assert span["energy_at_lag_j"][0] - 1e-9 <= e <= span["energy_at_lag_j"][1] + 1e-9, (e, span)
    assert r["failed"] == []
    assert len(r["handover_ranges"]) == 2
    # the deepest drop is the first hand-over's, on the beam's peak acceleration (the host's too)
    assert r["min_bus_v"] == pytest.approx(r["handover_drops_v"][0][1], abs=1e-3)
    assert r["host_min_bus_v"] == pytest.approx(r["host_handover_drops_v"][0][1], abs=1e-3)
    assert r["dead_time_cycles"] == round(300e-6 * CLK_HZ)
    assert r["switch_changes"] > 50                   # the buffer gateware did hold the band
    # the beam over the link: every applied word a frame's, the loads on the bus
    # the commanded currents' at the measured delays (analyse's checks, above)
    m = r["manipulator"]
    assert m["frames"] >= 150 and m["unexplained_updates"] == 0 and m["dac_updates_decoded"] > 500
    assert m["peak_word"] == round(1.5 * 10.0 / (2 * 8.1) / 15.3 * 32767)   # 0.926 A at 10 m/s^2
    assert len(m["deadtime_energy_predicted"]) == 2
    assert r["configured_us"] < 200.0
