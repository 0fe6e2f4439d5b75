"""Shared, deliberately coarse actuator models: real code paths at sizes that
keep the whole area's tests within a couple of minutes on two cores."""

import pytest

from host.actuator import (CouplingModel, FieldGrid, Filaments, Geometry, GridSpec, TableSpec,
                           build_tables)


@pytest.fixture(scope="session")
def geometry():
    # Gauss-Legendre 5 x 3 instead of the production 10 x 3: half the points,
    # so the table fixtures build as fast as before; the production rule is
    # held to the continuous winding on its own (test_reference).
    return Geometry(filaments=Filaments(radial=5, axial=3, segments=48))


@pytest.fixture(scope="session")
def model(geometry):
    # 2 mm in-plane, ~1 mm vertical: the direct model stays within 0.5 % of
    # magpylib's own force (see test_coupling).
    field = FieldGrid(geometry, GridSpec(spacing_xy=0.002, spacing_z=0.001))
    return CouplingModel(geometry, field)


@pytest.fixture(scope="session")
def gain_tables(model):
    return build_tables(model, TableSpec(spacing=0.002))


@pytest.fixture(scope="session")
def layered_tables(model):
    return build_tables(model, TableSpec(spacing=0.002, layers=3, layer_range=(0.001, 0.002)))


def pytest_configure(config):
    # Known without xdist too (``-p no:xdist``), so the mark is no warning there.
    config.addinivalue_line("markers", "xdist_group(name): run these tests on one xdist worker")
