"""Shared test helpers.

cocotb benches run through :mod:`sim.runner`; a bench whose simulator is
missing skips with the reason instead of passing silently.
"""

import pytest


@pytest.fixture(scope="session")
def sim_name():
    from sim.runner import SimulatorMissing, simulator

    try:
        return simulator()
    except SimulatorMissing as e:
        pytest.skip(str(e))
