"""Shared, module-cached runs: the study's experiments are a few seconds each."""

import pytest

from host.control import study
from host.control.linktiming import RATES


@pytest.fixture(scope="session")
def thesis_runs():
    """The thesis configuration (free-running, commutation at the controller) at the four rates."""
    return {rate: study.evaluate("thesis", rate, bandwidth=False) for rate in RATES}


@pytest.fixture(scope="session")
def wired_run():
    return study.evaluate("wired", None, bandwidth=False)


@pytest.fixture(scope="session")
def both_1280():
    return study.evaluate("both", 1_280_000, bandwidth=False)


@pytest.fixture(scope="session")
def wired_frf():
    return study.frf("wired", None)
