"""The CPT levels together: the long-stroke scenario (thesis ch. 7.5.3,
``docs/cpt.md``) through both designs, time-compressed
(``sim/system/cpt_bench.py``; ``docs/system-cpt.md``)."""

import json

import numpy as np
import pytest

from host.cpt.scenario import Scenario, default_receiver, run as run_scenario
from mlcms.toolchain import run_bench
from sim.system.cpt_bus import LiveBus, ScenarioPlant

CLK_HZ = 24_756_000
#: Real time runs this many times faster in the bench.
COMPRESSION = 100.0
#: One bus conversion every 50 cycles: 2.02 us, 202 us of real time (the host steps 50 us).
ADC_SAMPLE_PERIOD = 50
#: The thesis' dead time and the scenario's relay time, compressed.
SELECTOR_TIMES = (30e-3 / COMPRESSION, 5e-3 / COMPRESSION)
#: The UART near its fastest (4.1 cycles per bit; the core's minimum is 4): a position
#: every 35 us, 3.5 ms of real time (3 Mbaud: 7 ms).
BAUD = 6_000_000


def run_levels(tmp_path, selector_times=SELECTOR_TIMES, **params):
    """One compressed run of the scenario through both designs; its figures.

    ``selector_times`` (s): the build's, for a mutant (the host scenario keeps 30 ms / 5 ms).
    """
    from firmware.system import SystemTop

    result = (tmp_path / "cpt-levels.json").resolve()     # the simulator runs elsewhere

    def design():
        return SystemTop(clk_hz=CLK_HZ, ground={"selector": True, "selector_times": selector_times,
                                                    "baud": BAUD},
                         platform={"adc_sample_period": ADC_SAMPLE_PERIOD})

    run_bench("system_cpt", design, "sim.system.cpt_bench",
              params={"clk_hz": CLK_HZ, "compression": COMPRESSION, "selector_times": selector_times,
                      "adc_sample_period": ADC_SAMPLE_PERIOD, "baud": BAUD,
                      "result": str(result), **params},
              key=("system_cpt", CLK_HZ, COMPRESSION, ADC_SAMPLE_PERIOD, BAUD, tuple(selector_times)))
    return json.loads(result.read_text())


# ---------------------------------------------------------------- the compression

def test_compressed_bus_gives_the_host_scenarios_voltages():
    """C / S and dt / S: stepped live with the host scenario's primaries and
    switch states, the bus is the host's ``simulate_bus`` trace to rounding."""
    s = Scenario()
    receiver = default_receiver(s)
    host = run_scenario(s, receiver)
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

    with pytest.raises(error) as e:
        GroundDesign(clk_hz=CLK_HZ, selector_times=times)
    assert str(e.value) == message


def test_ground_design_selector_times_in_cycles():
    from firmware.ground import GroundDesign

    shipped = GroundDesign(clk_hz=CLK_HZ)._selector
    assert (shipped["dead_time"], shipped["mode_lead"]) == (round(30e-3 * CLK_HZ), round(5e-3 * CLK_HZ))
    fast = GroundDesign(clk_hz=CLK_HZ, selector_times=SELECTOR_TIMES)._selector
    assert (fast["dead_time"], fast["mode_lead"]) == (round(300e-6 * CLK_HZ), round(50e-6 * CLK_HZ))


# ---------------------------------------------------------------- the levels together

def test_long_stroke_hands_over_as_the_host_scenario_through_both_designs(tmp_path):
    """The scenario's platform x written over the UART, the selector gateware's
    pins driving the host bus model, the buffer gateware reading it through
    the ADC model and shorting it: the same primaries at the host's hand-over
    times (a fall no later than the position's age allows, a rise a dead time
    after it), never two primaries on, each hand-over's bus minimum within the
    range the host model gives for the hysteresis phase and the lag, the
    energy the loads take in it the scenario's over the host's window moved by
    that lag, the bus never below 53.1 V."""
    r = run_levels(tmp_path)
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
