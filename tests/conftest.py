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


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "long(seconds): the test takes about that many seconds from an empty "
        "build/ (its compiles included); the longest run first, so that the two xdist "
        "workers finish together instead of one waiting on the other's tail")


def pytest_collection_modifyitems(config, items):
    # Longest first (a stable sort: the rest keep their order). Every xdist
    # worker sorts the same way, and --dist loadgroup hands out one test at a
    # time in this order. The seconds are a schedule, not a check: a stale
    # figure costs balance, never a result.
    def seconds(item):
        mark = item.get_closest_marker("long")
        if mark is None:
            return 0
        if len(mark.args) != 1 or not isinstance(mark.args[0], (int, float)) or mark.args[0] <= 0:
            raise pytest.UsageError(f"{item.nodeid}: pytest.mark.long takes one positive number "
                                    f"of seconds, not {mark.args!r}")
        return mark.args[0]

    items.sort(key=lambda item: -seconds(item))
