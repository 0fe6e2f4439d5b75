"""The bit-exact models of the two cores, and the cores' parameter checks."""

import gc
import random
import warnings

import pytest
from amaranth.hdl import UnusedElaboratable

from hdl.cpt.buffer import BufferController as BufferCore
from hdl.cpt.selector import PrimarySelector as SelectorCore
from host.cpt.buffer import BufferController
from host.cpt.selector import ON, PrimarySelector, position_code, thesis_layout
from sim.cpt.properties import check_break_before_make


def rejection(exc, cls, **kwargs):
    """The message ``cls(**kwargs)`` raises ``exc`` with.

    A core whose constructor raises still exists as an Amaranth elaboratable
    that was never used; it is collected here, with that warning silenced,
    instead of surfacing in whichever test runs next.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnusedElaboratable)
        with pytest.raises(exc) as e:
            cls(**kwargs)
        message = str(e.value)
        del e
        gc.collect()
    return message


# -- selector ---------------------------------------------------------------


def thesis_selector(dead_time=30, mode_lead=5):
    # 1 um LSB and the 1 mm dead zone of ch. 7.5.3; dead time in cycles.
    return PrimarySelector(thesis_layout(), 1000, dead_time, mode_lead)


def settle(sel, x, y=0, cycles=None):
    for _ in range(cycles or sel.dead_time + 3):
        en, mode = sel.step(True, x, y)
    return en, mode


def test_position_word_rounds_to_the_nearest_micrometre_and_saturates():
    assert position_code(12.5e-3) == 12500
    assert position_code(-0.4e-6) == 0
    assert position_code(-0.6e-6) == -1
    assert position_code(1.0) == (1 << 19) - 1
    assert position_code(-1.0) == -(1 << 19)


def test_thesis_layout_puts_5_mm_on_coil_86_and_41_5_mm_on_its_neighbour():
    sel = thesis_selector()
    assert sel.region(position_code(5e-3), 0) == 1
    assert sel.region(position_code(41.5e-3), 0) == 4
    assert sel.region(position_code(12.499e-3), 0) == 1
    assert sel.region(position_code(12.5e-3), 0) == 4


def test_ch_7_5_3_hand_over_at_13_mm_going_right_and_12_mm_going_left():
    sel = thesis_selector()
    assert settle(sel, 5000)[0] == 1 << 1
    switched = []
    for x in list(range(11000, 14001)) + list(range(14000, 10999, -1)):
        before = sel.enable
        sel.step(True, x, 0)
        sel.step(True, x, 0)         # the registered position acts one cycle later
        if before and not sel.enable:
            switched.append(x)
        while sel.busy:
            sel.step(True, x, 0)
    assert switched == [13000, 11999]


def test_dead_time_and_mode_lead_are_exact():
    sel = thesis_selector(dead_time=30, mode_lead=5)
    settle(sel, 5000)
    trace = []
    for _ in range(50):
        trace.append(sel.step(True, 20000, 0))
    fall = next(i for i, (en, _) in enumerate(trace) if en == 0)
    rise = next(i for i, (en, _) in enumerate(trace) if i > fall and en)
    assert rise - fall == 30
    mode_new = next(i for i, (_, m) in enumerate(trace) if m == 1 << 4)
    assert rise - mode_new == 5
    mode_old_off = next(i for i, (_, m) in enumerate(trace) if i > fall and m == 0)
    assert mode_old_off - fall == 5


def test_no_enable_rises_within_a_dead_time_of_reset():
    sel = thesis_selector(dead_time=30, mode_lead=5)
    trace = [sel.step(True, 5000, 0) for _ in range(40)]
    first = next(i for i, (en, _) in enumerate(trace) if en)
    assert first + 1 == 30 and sel.state == ON     # trace[i] follows edge i + 1


def test_reset_drops_the_enable_at_once_and_releases_the_relay_a_mode_lead_later():
    # docs/cpt.md: the relay never moves with current in it, reset included.
    sel = thesis_selector(dead_time=30, mode_lead=5)
    settle(sel, 5000)
    assert (sel.enable, sel.mode) == (1 << 1, 1 << 1)
    sel.reset()
    trace = [(sel.enable, sel.mode)] + [sel.step(True, 5000, 0) for _ in range(30)]
    assert [en for en, _ in trace[:30]] == [0] * 30 and trace[30][0] == 1 << 1
    assert [mode for _, mode in trace[:5]] == [1 << 1] * 5      # held mode_lead cycles
    assert trace[5][1] == 0 and trace[25][1] == 1 << 1          # actuator, then MAKE


def test_random_trajectories_on_the_model_never_make_before_break():
    rnd = random.Random(7)
    sel = PrimarySelector(thesis_layout(lsb=1e-4), 10, 9, 2, position_bits=16)
    trace, x, y, v = [], 0, 0, 0
    for _ in range(30000):
        if rnd.random() < 0.01:
            v = rnd.randint(-12, 12)
        if rnd.random() < 0.002:
            x, y = rnd.randint(-500, 800), rnd.randint(-900, 900)
        x += v
        y += rnd.randint(-3, 3)
        trace.append(sel.step(rnd.random() < 0.6, x, y))
    assert check_break_before_make(trace, 9, 2) >= 20


def test_break_before_make_check_catches_a_violation():
    good = [(0, 1), (1, 1), (0, 1), (0, 0), (0, 2), (2, 2)]
    assert check_break_before_make(good, 3, 1) == 1
    with pytest.raises(AssertionError, match="rose 3 cycles after a fall"):
        check_break_before_make(good, 4, 1)
    with pytest.raises(AssertionError, match="two enables at once"):
        check_break_before_make([(3, 3)], 1, 1)


SELECTOR_ERRORS = [
    (dict(position_bits=1), ValueError, "Position width must be an integer in 2..32, not 1"),
    (dict(position_bits=20.0), TypeError, "Position width must be an integer in 2..32, not 20.0"),
    (dict(position_bits=True), TypeError, "Position width must be an integer in 2..32, not True"),
    (dict(layout=()), ValueError, "Coil layout must be a non-empty sequence of rectangles, not ()"),
    (dict(layout=5), TypeError, "Coil layout must be a non-empty sequence of rectangles, not 5"),
    (dict(layout=((0, 1, 0),)), TypeError,
     "Coil rectangle must be 4 integers (x_lo, x_hi, y_lo, y_hi), not (0, 1, 0)"),
    (dict(layout=((0, 1, 0, 1.0),)), TypeError,
     "Coil rectangle must be 4 integers (x_lo, x_hi, y_lo, y_hi), not (0, 1, 0, 1.0)"),
    (dict(layout=((1, 0, 0, 1),)), ValueError,
     "Coil rectangle must have x_lo < x_hi and y_lo < y_hi, not (1, 0, 0, 1)"),
    (dict(layout=((0, 1 << 20, 0, 1),)), ValueError,
     "Coil rectangle must lie within the 20-bit position range, not (0, 1048576, 0, 1)"),
    (dict(layout=((0, 10, 0, 10), (5, 15, 5, 15))), ValueError,
     "Coil rectangles must not overlap, not (0, 10, 0, 10) and (5, 15, 5, 15)"),
    (dict(dead_zone=3), ValueError, "Dead zone must be a non-negative even integer, not 3"),
    (dict(dead_zone=-2), ValueError, "Dead zone must be a non-negative even integer, not -2"),
    (dict(dead_zone=2.0), TypeError, "Dead zone must be a non-negative even integer, not 2.0"),
    (dict(mode_lead=0), ValueError, "Mode lead must be a positive integer, not 0"),
    (dict(mode_lead=True), TypeError, "Mode lead must be a positive integer, not True"),
    (dict(dead_time=10, mode_lead=5), ValueError, "Dead time must be an integer >= 11, not 10"),
    (dict(dead_time=30.0), TypeError, "Dead time must be an integer >= 11, not 30.0"),
]


@pytest.mark.parametrize("cls", [PrimarySelector, SelectorCore], ids=["model", "core"])
@pytest.mark.parametrize("changes,exc,message", SELECTOR_ERRORS)
def test_bad_selector_parameters_are_rejected_with_exact_messages(cls, changes, exc, message):
    kwargs = dict(layout=thesis_layout(), dead_zone=1000, dead_time=30, mode_lead=5, position_bits=20)
    kwargs.update(changes)
    assert rejection(exc, cls, **kwargs) == message


# -- buffer controller --------------------------------------------------------


def test_default_threshold_codes_follow_the_documented_transfer():
    # 12 bits, 2.5 V reference, 1/30 divider: 58.5 V -> 3194.9 -> 3195 (ceil),
    # 57.5 V -> 3140.3 -> 3140 (floor), 61 V -> 3331.4 -> 3332, window 547..3822.
    m = BufferController()
    assert m.codes == {"low": 3140, "high": 3195, "over": 3332, "min": 547, "max": 3822}
    assert BufferCore().codes == m.codes
    assert m.code(58.0) == 3167


def test_buffer_model_releases_below_and_shorts_above_the_band():
    m = BufferController(min_on=1, min_off=1)
    assert m.outputs().shorted == 1
    assert m.step(True, m.code(57.0)).shorted == 0
    assert m.step(True, m.code(58.4)).shorted == 0
    assert m.step(True, m.code(58.6)).shorted == 1
    assert m.step(True, m.code(57.6)).shorted == 1
    assert m.step(True, m.code(57.4)).shorted == 0


def test_buffer_model_fault_latches_and_clear_releases_it():
    m = BufferController(min_on=1, min_off=1, timeout=4)
    m.step(True, m.code(57.0))
    out = m.step(True, m.code(62.0))
    assert out.shorted and out.fault and out.fault_over
    for _ in range(3):
        assert m.step(True, m.code(57.0)).fault
    out = m.step(True, m.code(57.0), clear=True)
    assert not out.fault and out.shorted == 0
    for _ in range(3):
        assert not m.step(False).fault
    out = m.step(False)
    assert out.fault_timeout and out.shorted


def test_buffer_error_counter_saturates():
    m = BufferController(error_bits=2)
    for _ in range(5):
        out = m.step(True, 0)
    assert out.errors == 3 and out.fault_range


BUFFER_ERRORS = [
    (dict(adc_bits=3), ValueError, "ADC width must be an integer in 4..24, not 3"),
    (dict(adc_bits=12.0), TypeError, "ADC width must be an integer in 4..24, not 12.0"),
    (dict(adc_bits=True), TypeError, "ADC width must be an integer in 4..24, not True"),
    (dict(vref=0), ValueError, "ADC reference must be a positive number, not 0"),
    (dict(vref="2.5"), TypeError, "ADC reference must be a positive number, not '2.5'"),
    (dict(vref=float("nan")), ValueError, "ADC reference must be a positive number, not nan"),
    (dict(divider=2), ValueError, "Divider ratio must be a number > 0 and <= 1, not 2"),
    (dict(v_low=-1), ValueError, "Lower threshold must be a non-negative number, not -1"),
    (dict(v_high=None), TypeError, "Upper threshold must be a non-negative number, not None"),
    (dict(v_low=59.0), ValueError, "Voltages must satisfy v_min < v_low < v_high < v_over <= v_max, "
                                   "not 10.0 < 59.0 < 58.5 < 61.0 <= 70.0"),
    (dict(v_max=80.0, v_over=61.0), ValueError,
     "Window maximum must be below the ADC full scale of 75 V, not 80.0"),
    (dict(min_on=0), ValueError, "Minimum on time must be a positive integer, not 0"),
    (dict(min_off=1.5), TypeError, "Minimum off time must be a positive integer, not 1.5"),
    (dict(timeout=0), ValueError, "Timeout must be a positive integer, not 0"),
    (dict(error_bits=0), ValueError, "Error counter width must be an integer in 1..32, not 0"),
    (dict(error_bits=False), TypeError, "Error counter width must be an integer in 1..32, not False"),
    # Issue 10: a 4-bit ADC puts 58.5 V (12.48) and 58.6 V (12.50) both on
    # code 13 (ceil), so every short would be an over-voltage fault.
    (dict(adc_bits=4, v_over=58.6), ValueError,
     "Threshold codes must satisfy min < low < high < over <= max, not 3 < 12 < 13 < 13 <= 14"),
    # A 56 V window minimum on a 4-bit ADC lands on the release code (11.95
    # -> 12 by ceil, 57.5 V 12.27 -> 12 by floor): no word could release.
    (dict(adc_bits=4, v_min=56.0, v_low=57.5), ValueError,
     "Threshold codes must satisfy min < low < high < over <= max, not 12 < 12 < 13 < 14 <= 14"),
]


@pytest.mark.parametrize("cls", [BufferController, BufferCore], ids=["model", "core"])
@pytest.mark.parametrize("changes,exc,message", BUFFER_ERRORS)
def test_bad_buffer_parameters_are_rejected_with_exact_messages(cls, changes, exc, message):
    assert rejection(exc, cls, **changes) == message


def test_four_bit_adc_with_distinct_codes_is_accepted():
    # 10, 57.5, 58.5, 61, 70 V -> 2.13, 12.27, 12.48, 13.01, 14.93 codes.
    assert BufferController(adc_bits=4).codes == {"low": 12, "high": 13, "over": 14, "min": 3,
                                                  "max": 14}


def test_buffer_model_releases_no_sooner_than_the_min_on_th_edge_after_reset():
    m = BufferController(min_on=5, min_off=1)
    assert [m.step(True, m.code(50.0)).shorted for _ in range(7)] == [1, 1, 1, 1, 0, 0, 0]
