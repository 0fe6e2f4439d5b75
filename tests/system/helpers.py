"""Run the system bench (``sim/system/system_bench.py``) on both designs in one top."""

import json

from mlcms.toolchain import run_bench



def run(tmp_path, bit_rate=1_280_000, **params):
    """One system run; returns its figures (the bench's ``result`` JSON)."""
    from firmware.system import NAME, simulation_key, simulation_top

    result = tmp_path / f"system-{bit_rate}-{params.get('mode', 'sync')}.json"
    run_bench(NAME, lambda: simulation_top(bit_rate), "sim.system.system_bench",
              params={**params, "bit_rate": bit_rate, "result": str(result)},
              key=simulation_key(bit_rate))
    return json.loads(result.read_text())
