"""The platform design's benches (``sim/firmware/platform_bench.py``), one test per scenario,
on the platform design inside the system top: the one compile the ground, driver and
system benches share (``tests/firmware/helpers.py``)."""

import pytest

from .helpers import run


def test_setpoints_and_uplink_match_the_host_models():
    assert run("platform", "setpoints_and_uplink_match_the_host_models")


@pytest.mark.long(7)
def test_the_watchdog_on_the_top_level():
    assert run("platform", "the_watchdog_on_the_top_level")


def test_a_bus_over_voltage_shorts_the_secondary_and_stops_the_motors():
    assert run("platform", "a_bus_over_voltage_shorts_the_secondary_and_stops_the_motors")


def test_homing_zeroes_the_counts_and_the_commutation_angle():
    assert run("platform", "homing_zeroes_the_counts_and_the_commutation_angle")
