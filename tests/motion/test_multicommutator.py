# amaranth: UnusedElaboratable=no
"""Time-shared commutator: parameters, schedule, and the Verilog bench for the platform's motors."""

import json
from fractions import Fraction

import numpy as np
import pytest

from hdl.motion.multicommutator import MultiCommutator, multicommutator_timing
from host.motion.commutator import MultiCommutatorModel
from mlcms.toolchain import run_bench

ROTARY = Fraction(157080, 9)     # 157 080 counts/rev, 9 pole pairs (assumed): not an integer
LINEAR = 30000                   # 1 um counts, 30 mm electrical period (assumed)
PLATFORM = (LINEAR, LINEAR, ROTARY)
CLK_HZ = 24_756_000              # thesis oscillator


@pytest.mark.parametrize("cls", [MultiCommutator, MultiCommutatorModel])
@pytest.mark.parametrize("args, kwargs, exc, message", [
    ((30000,), {}, TypeError,
     "Counts per electrical period of each channel must be a non-empty tuple or list, not 30000"),
    (((),), {}, ValueError,
     "Counts per electrical period of each channel must be a non-empty tuple or list, not ()"),
    (((30000, 0),), {}, ValueError,
     "Counts per electrical period must be a positive integer or Fraction, not 0"),
    (((30000, 1.5),), {}, TypeError,
     "Counts per electrical period must be a positive integer or Fraction, not 1.5"),
    (((100,),), {"angle_bits": 10}, ValueError,
     "Angle width must exceed the table address width by more than 2, not 10 with 8"),
    (((100,),), {"counter_bits": True}, TypeError, "Counter width must be a positive integer, not True"),
])
def test_bad_parameters_are_rejected_with_exact_messages(cls, args, kwargs, exc, message):
    with pytest.raises(exc) as info:
        cls(*args, **kwargs)
    assert str(info.value) == message


def test_gateware_and_model_share_one_schedule():
    core, ref = MultiCommutator(PLATFORM), MultiCommutatorModel(PLATFORM)
    assert multicommutator_timing(PLATFORM) == {
        "loop_cycles": ref.loop_cycles, "latency_cycles": ref.latency_cycles,
        "sample_offsets": ref.sample_offsets, "cycles_per_update": ref.cycles_per_update}
    assert core.cycles_per_update == ref.cycles_per_update


def test_model_strobes_each_channel_once_per_round_at_its_closed_form_cycles():
    ref = MultiCommutatorModel(PLATFORM)
    ready, valid = [[] for _ in PLATFORM], [[] for _ in PLATFORM]
    for cycle in range(3 * ref.cycles_per_update):
        r, v, _ = ref.step([0] * 3, [1000] * 3, [0] * 3, [1] * 3, [0] * 3)
        for k in range(3):
            if r[k]:
                ready[k].append(cycle)
            if v[k]:
                valid[k].append(cycle)
    for k in range(3):
        assert ready[k] == [ref.sample_cycle(k, j) for j in range(3)]
        assert valid[k] == [ref.update_cycle(k, j) for j in range(3)]


def bench(tmp_path, cpps, **params):
    out = tmp_path / "multicommutator.json"
    run_bench("multicommutator", lambda: MultiCommutator(cpps), "sim.motion.multicommutator_bench",
              params={"cpp": [[Fraction(c).numerator, Fraction(c).denominator] for c in cpps],
                      "out": str(out), **params},
              key=tuple(Fraction(c) for c in cpps))
    return json.loads(out.read_text())


@pytest.mark.long(6)
def test_three_motors_match_model_and_float_math_and_update_at_50_khz(sim_name, tmp_path):
    """Every cycle of every channel equal to the model; every update within 2 LSB of float."""
    result = bench(tmp_path, PLATFORM, seed=3, frames=80)
    assert result["error_lsb_max"] <= 2.0
    assert all(n >= 80 for n in result["updates_checked"]), result["updates_checked"]
    assert all(n >= 2 for n in result["wrap_crossings"]), result["wrap_crossings"]
    # one interval between the updates of each motor, as the Verilog showed it
    assert len({tuple(i) for i in result["cycles_per_update_measured"]}) == 1
    (interval,), = {tuple(i) for i in result["cycles_per_update_measured"]}
    assert CLK_HZ / interval >= 50e3


@pytest.mark.parametrize("angle_bits", [19, 20])
@pytest.mark.parametrize("cpp", [LINEAR, ROTARY], ids=["linear", "rotary"])
def test_v_angle_from_u_quotient_and_remainder_is_exact_at_every_position(cpp, angle_bits):
    """The identity the core uses instead of a second divider, at every r in 0 .. 3p - 1:
    floor(((r - p) mod 3p) 2**N / 3p) = floor(r 2**N / 3p) - floor(2**N / 3) - (R < p (2**N mod 3))
    mod 2**N, R being the remainder of r 2**N / 3p."""
    p = Fraction(cpp).numerator
    modulus = 3 * p
    r = np.arange(modulus, dtype=np.int64)
    quotient, remainder = np.divmod(r << angle_bits, modulus)
    direct = (((r - p) % modulus) << angle_bits) // modulus
    borrow = remainder < p * ((1 << angle_bits) % 3)
    derived = (quotient - (1 << angle_bits) // 3 - borrow) % (1 << angle_bits)
    assert np.array_equal(direct, derived)


@pytest.mark.parametrize("cpp, measured", [(ROTARY, 93), (LINEAR, 92)], ids=["rotary", "linear"])
def test_model_loop_of_one_motor_is_the_single_cores(cpp, measured):
    """``CommutatorModel.cycles_per_update`` (new, for the schedule) against the single core's
    loop, as the gateware computes it and as measured on its Verilog (docs/motion.md)."""
    from hdl.motion.commutator import commutator_timing
    from host.motion.commutator import CommutatorModel

    assert CommutatorModel(cpp).cycles_per_update == commutator_timing(cpp)["cycles_per_update"] == measured
