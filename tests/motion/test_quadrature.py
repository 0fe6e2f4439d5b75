# amaranth: UnusedElaboratable=no
# (the parameter tests construct cores that raise before they can be used)
"""Quadrature decoder: parameters, and the cocotb encoder bench on the Verilog."""

import pytest

from hdl.motion.quadrature import QuadratureDecoder
from host.motion.quadrature import QuadratureDecoderModel

from sim.motion.encoder import scenario as scenario_stimulus

from .helpers import run


@pytest.mark.parametrize("cls", [QuadratureDecoder, QuadratureDecoderModel])
@pytest.mark.parametrize("kwargs, exc, message", [
    ({"filter_length": 0}, ValueError, "Filter length must be a positive integer, not 0"),
    ({"filter_length": 2.0}, TypeError, "Filter length must be a positive integer, not 2.0"),
    ({"counter_bits": True}, TypeError, "Counter width must be a positive integer, not True"),
    ({"error_bits": -1}, ValueError, "Error counter width must be a positive integer, not -1"),
    ({"sync_stages": 1}, ValueError, "Synchroniser stages must be an integer >= 2, not 1"),
])
def test_bad_parameters_are_rejected_with_exact_messages(cls, kwargs, exc, message):
    with pytest.raises(exc) as info:
        cls(**kwargs)
    assert str(info.value) == message


@pytest.mark.parametrize("length", [1, 2, 4, 7])
@pytest.mark.parametrize("scenario", ["motion", "faults", "max_rate", "over_rate"])
def test_model_follows_the_motion(length, scenario):
    """The model alone against the motion, for filter lengths the Verilog bench does not build."""
    stim = scenario_stimulus(scenario, length, n=12000, seed=7)
    count, errors, _, homed = QuadratureDecoderModel(filter_length=length).run_arrays(
        stim["a"], stim["b"], stim["index"], stim["arm"])
    origin = stim["home"] if stim["home"] is not None else stim["start"]
    true = (stim["end"] - origin - 2 * len(stim["jumps"])) % (1 << 20)
    if scenario == "over_rate":
        assert count[-1] != true or errors[-1] > 0
    else:
        assert (count[-1], errors[-1], homed[-1]) == (true, len(stim["jumps"]), int(stim["home"] is not None))


@pytest.mark.parametrize("length, scenario", [
    (4, "motion"), (4, "faults"), (4, "max_rate"), (4, "over_rate"), (1, "motion"), (1, "max_rate")])
def test_decoder_matches_model_and_motion(sim_name, length, scenario):
    """Reversals at speed, jitter, glitches, illegal jumps and index homing,
    cycle by cycle against the model; final count, errors and homed against
    the motion itself; counting exact at the documented maximum count rate
    and lost above the ideal limit."""
    run("quadrature", {"filter_length": length}, testcase="encoder_bench",
        filter_length=length, scenario=scenario, seed=7, cycles=12000)


def test_asynchronous_glitches_shorter_than_filter_length_minus_one_are_never_seen(sim_name):
    run("quadrature", {"filter_length": 4}, testcase="asynchronous_glitches",
        filter_length=4, seed=3, pulses=100)
