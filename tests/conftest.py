"""Shared test helpers.

cocotb benches run through :func:`mlcms.toolchain.run_bench`; a bench whose
simulator is missing skips with the reason instead of passing silently.
"""

import pytest


@pytest.fixture(scope="session")
def sim_name():
    from mlcms.toolchain import SimulatorMissing, simulator

    try:
        return simulator()
    except SimulatorMissing as e:
        pytest.skip(str(e))
