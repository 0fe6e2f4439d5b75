"""The driver against the simulated ground design: ``sim/driver/driver_bench.py``
(both of its tests in one simulator run) on the ground design inside the system
top, the compile shared with the ground, platform and system benches
(``tests/firmware/helpers.py``)."""

import json

import pytest

from tests.firmware.helpers import run_system


@pytest.mark.long(31)
def test_the_driver_and_the_monitor_on_the_simulated_ground_design(sim_name, tmp_path):
    result = tmp_path / "monitor.jsonl"
    passed = run_system("sim.driver.driver_bench",
                        monitor={"count": 3, "interval": 0.3e-3, "result": str(result)})
    assert sorted(passed) == ["driver_against_the_ground_design", "monitor_samples_the_ground_design"]
    snaps = [json.loads(line) for line in result.read_text().splitlines()]
    assert [s["refresh"] for s in snaps] == [1, 2, 3]
    # the motor moves between refreshes (the bench's uplink stream: +40 counts a packet)
    assert snaps[1]["motors"][0]["position"] > snaps[0]["motors"][0]["position"]
    assert snaps[-1]["uplink"]["lost"] is True
