"""Bounded model checks (Yosys ``sat``) of the cores' safety properties.

Every input sequence up to the depth, not a random sample of them; small
configurations keep each proof to a few seconds. Each check is also run on a
property that must fail, to show the check can fail.
"""

import pytest

from hdl.cpt.buffer import BufferController
from hdl.cpt.selector import PrimarySelector
from mlcms.hdltools import emit
from sim.cpt.formal import bmc, buffer_monitor, selector_monitor

LAYOUT = ((-5, 5, -5, 5), (5, 15, -5, 5), (-5, 5, 5, 15))


def selector_sources(dead_time, mode_lead, claimed):
    core = PrimarySelector(LAYOUT, dead_zone=2, dead_time=dead_time, mode_lead=mode_lead,
                           position_bits=6)
    return {"sel.v": emit(core, "cpt_selector"),
            "bmc.v": selector_monitor("cpt_selector", len(LAYOUT), 6, claimed)}


def buffer_sources(min_on, min_off, claimed_on, claimed_off):
    core = BufferController(adc_bits=6, min_on=min_on, min_off=min_off, timeout=6, error_bits=2)
    return {"buf.v": emit(core, "cpt_buffer"),
            "bmc.v": buffer_monitor("cpt_buffer", 6, 2, claimed_on, claimed_off)}


def test_selector_never_makes_before_break_for_any_input_sequence():
    ok, log = bmc(selector_sources(5, 1, claimed=5), depth=30)
    assert ok, log


def test_selector_check_catches_a_dead_time_one_cycle_longer_than_built():
    ok, _ = bmc(selector_sources(5, 1, claimed=6), depth=30)
    assert not ok


def test_buffer_controller_fails_safe_and_never_chatters_for_any_input_sequence():
    ok, log = bmc(buffer_sources(3, 4, 3, 4), depth=25)
    assert ok, log


@pytest.mark.parametrize("claimed_on,claimed_off", [(4, 4), (3, 5)])
def test_buffer_check_catches_minimum_times_longer_than_built(claimed_on, claimed_off):
    ok, _ = bmc(buffer_sources(3, 4, claimed_on, claimed_off), depth=25)
    assert not ok
