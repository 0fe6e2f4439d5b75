"""The CPT cores: parameter checks, lint, and the cocotb benches on their Verilog."""

import pytest

from hdl.cpt.buffer import BufferController
from hdl.cpt.selector import PrimarySelector
from host.cpt import selector as selector_model
from mlcms.toolchain import emit, lint, run_bench

# Small-but-real sizes: short times so that random runs see many events.
BUFFER = dict(adc_bits=12, vref=2.5, divider=1 / 30, v_low=57.5, v_high=58.5, v_over=61.0,
              v_min=10.0, v_max=70.0, min_on=6, min_off=9, timeout=60, error_bits=8)
SELECTOR = dict(layout=selector_model.thesis_layout(lsb=1e-4), dead_zone=10, dead_time=13,
                mode_lead=3, position_bits=16)
# The smallest legal timings, where counters shrink to zero width.
BUFFER_MINIMAL = dict(BUFFER, min_on=1, min_off=1, timeout=1, error_bits=1)
SELECTOR_MINIMAL = dict(layout=((-5, 5, -5, 5), (5, 15, -5, 5), (-5, 5, 5, 15)), dead_zone=0,
                        dead_time=3, mode_lead=1, position_bits=6)


def _run(name, make, core, test, **params):
    return run_bench(name, lambda: make(**core), f"sim.cpt.{name.split('_')[1]}_bench", testcase=test,
                     params={"core": core, **params}, key=tuple(sorted(map(repr, core.items()))))


@pytest.mark.parametrize("test", [
    "random_bus_matches_model",
    "thresholds_and_minimum_times_hold",
    "silent_adc_trips_the_watchdog_on_the_exact_cycle",
    "over_voltage_and_garbage_words_fail_safe_and_are_counted",
    "chatter_is_limited_by_the_minimum_times",
])
@pytest.mark.long(7)
def test_buffer_controller_matches_model_cycle_for_cycle(sim_name, test):
    _run("cpt_buffer", BufferController, BUFFER, test, cycles=15000)


@pytest.mark.parametrize("test", [
    "random_trajectories_match_model_and_break_before_make",
    "handover_happens_at_the_dead_zone_edges",
    "reset_while_on_drops_the_enable_and_holds_the_relay",
])
def test_primary_selector_matches_model_cycle_for_cycle(sim_name, test):
    _run("cpt_selector", PrimarySelector, SELECTOR, test, cycles=15000)


def test_buffer_controller_with_minimal_timings_matches_model(sim_name):
    # A one-cycle watchdog needs a word on every cycle outside the silences.
    _run("cpt_buffer", BufferController, BUFFER_MINIMAL, "random_bus_matches_model",
         cycles=15000, valid_rate=1.0)


def test_primary_selector_with_minimal_timings_matches_model(sim_name):
    _run("cpt_selector", PrimarySelector, SELECTOR_MINIMAL,
         "random_trajectories_match_model_and_break_before_make", cycles=5000)


def test_thesis_cores_emit_lint_clean_verilog():
    from hdl.cpt.cores import CORES

    names = []
    for name, make in CORES():
        ok, out = lint(emit(make(), name), name)
        assert ok, out
        names.append(name)
    assert names == ["cpt_buffer_controller", "cpt_primary_selector"]


def test_input_streams_are_always_ready_and_the_adc_core_connects():
    from amaranth.hdl import Module
    from amaranth.lib import wiring

    from hdl.motion.adc import AD7476AInterface

    buffer = BufferController(**BUFFER)
    selector = PrimarySelector(**SELECTOR)
    assert buffer.adc.signature.always_ready and selector.position.signature.always_ready
    adc = AD7476AInterface(sample_period=100)
    m = Module()
    m.submodules.adc = adc
    m.submodules.buffer = buffer
    m.submodules.selector = selector
    wiring.connect(m, adc.sample, buffer.adc)
    assert "connected" in emit(m, "connected", ports={"shorted": (buffer.shorted, None),
                                                      "enable": (selector.enable, None)})


def test_gateware_thesis_layout_is_the_host_models_layout():
    from hdl.cpt.cores import thesis_layout

    assert thesis_layout() == selector_model.thesis_layout()
