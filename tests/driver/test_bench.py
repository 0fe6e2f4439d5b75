"""The driver against the simulated ground design: ``sim/driver/driver_bench.py``
(both of its tests in one simulator run) on the ground design's top level,
the compile shared with ``sim/firmware/ground_bench.py`` (the same Verilog)."""

import json

from mlcms.toolchain import run_bench

CLK_HZ = 24_756_000


def _design():
    from firmware.designs import design

    return design("ground", CLK_HZ, selector=True)


def test_the_driver_and_the_monitor_on_the_simulated_ground_design(sim_name, tmp_path):
    result = tmp_path / "monitor.jsonl"
    passed = run_bench("ground", _design, "sim.driver.driver_bench",
                       params={"monitor": {"count": 3, "interval": 0.3e-3, "result": str(result)}},
                       key=("ground", CLK_HZ, True))
    assert sorted(passed) == ["driver_against_the_ground_design", "monitor_samples_the_ground_design"]
    snaps = [json.loads(line) for line in result.read_text().splitlines()]
    assert [s["refresh"] for s in snaps] == [1, 2, 3]
    # the motor moves between refreshes (the bench's uplink stream: +40 counts a packet)
    assert snaps[1]["motors"][0]["position"] > snaps[0]["motors"][0]["position"]
    assert snaps[-1]["uplink"]["lost"] is True
