import numpy as np
import pytest

from host.actuator import FieldGrid, GridSpec


def test_sampled_grid_equals_magpylib_superposition_at_the_nodes(geometry, tmp_path):
    field = FieldGrid(geometry, GridSpec(spacing_xy=0.004, spacing_z=0.002), cache_dir=tmp_path)
    rng = np.random.default_rng(3)
    idx = np.stack([rng.integers(0, n, 300) for n in field.shape], axis=1)
    pts = field.origin + idx * field.spacing
    ref = geometry.magnets.magpylib_collection().getB(pts)
    assert np.abs(field(pts) - ref).max() < 1e-5 * np.abs(ref).max()


def test_field_grid_is_cached_by_geometry_and_reloads_identically(geometry, tmp_path):
    spec = GridSpec(spacing_xy=0.005, spacing_z=0.002)
    a = FieldGrid(geometry, spec, cache_dir=tmp_path)
    b = FieldGrid(geometry, spec, cache_dir=tmp_path)
    assert not a.from_cache and b.from_cache
    assert np.array_equal(a.B, b.B)
    assert len(list(tmp_path.glob("field-*.npy"))) == 1


def test_filament_layers_fall_on_grid_planes_at_the_nominal_airgap(model):
    co, fi = model.geometry.coils, model.geometry.filaments
    g0 = model.field.spec.nominal_airgap
    layers = -(g0 + co.cover + co.bundle_height / 2) + fi.nodes(co)[1]
    assert len(layers) == 3  # Gauss-Legendre 3: evenly spaced, so all three can
    z = model.field.z_levels
    assert all(np.min(np.abs(z - lz)) < 1e-12 for lz in layers)


def test_field_outside_the_grid_footprint_is_zero(model):
    f = model.field
    far = [[f.origin[0] - 0.01, f.origin[1] + 0.1, f.z_levels[-1]]]
    assert np.all(f(far) == 0)


@pytest.mark.parametrize("kwargs, message", [
    (dict(spacing_xy=0), "Grid spacing in x-y must be a positive number, not 0"),
    (dict(airgap_range=(0.002, 0.001)),
     "Airgap range must be 0 < low < high around the nominal airgap, not (0.002, 0.001)"),
])
def test_bad_grid_parameters_are_rejected(kwargs, message):
    with pytest.raises(ValueError) as e:
        GridSpec(**kwargs)
    assert str(e.value) == message
