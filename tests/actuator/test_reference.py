"""``K`` against a continuous winding, not against its own filaments.

The reference is magpylib's own force computation (``getFT``: the exact field
of every cuboid, magpylib's meshing of ``Circle`` currents) on a
Gauss-Legendre bundle of a different order from the model's, and the
continuous-winding reference of ``host/actuator/reference.py`` that the bench
uses (itself held to ``getFT`` here).
"""

import magpylib
import numpy as np
import pytest

from host.actuator import (REFERENCE_FILAMENTS, CouplingModel, FieldGrid, Filaments, Geometry,
                           GridSpec, MagnetArray, prototype, reference_model)
from host.actuator.reference import exact_coil_force

GAP = 0.0012


def _getft(geometry, centre, filaments=Filaments(12, 5, 64), meshing=256):
    """Force per ampere-turn on the array from magpylib.getFT: no grid, no code of ours
    beyond placing the loops."""
    r, z, w = filaments.nodes(geometry.coils)
    loops = magpylib.Collection(*[
        magpylib.current.Circle(current=w[i, j], diameter=2 * r[i],
                                position=np.asarray(centre) + [0, 0, z[j]])
        for i in range(len(r)) for j in range(len(z))])
    F, T = magpylib.getFT(geometry.magnets.magpylib_collection(), loops,
                          pivot=np.asarray(centre), meshing=meshing)
    return -F, -T  # Newton's third law: the array feels the opposite


def _centres(geometry, n, seed=0):
    """Coil centres in the magnet frame: interior and beyond the array's edge."""
    ma, co = geometry.magnets, geometry.coils
    z = -(GAP + co.cover + co.bundle_height / 2)
    rng = np.random.default_rng(seed)
    half = (ma.poles[0] - 1) / 2 * ma.pole_pitch
    uv = rng.uniform(-half - ma.pole_pitch, half + ma.pole_pitch, (n, 2))
    return np.column_stack([uv + ma.centre[:2], np.full(n, z)])


@pytest.fixture(scope="module")
def small():
    """A 4 x 4-pole array: the production grid spacing (1 mm) and reach, cheap."""
    return Geometry(magnets=MagnetArray(poles=(4, 4)))


def test_reference_rule_shares_no_loop_or_point_with_the_production_rule():
    co = prototype().coils
    prod, ref = prototype().filaments, REFERENCE_FILAMENTS
    (r1, z1, _), (r2, z2, _) = prod.nodes(co), ref.nodes(co)
    assert np.abs(r1[:, None] - r2[None]).min() > 1e-4
    assert np.abs(z1[:, None] - z2[None]).min() > 1e-4
    a1 = (np.arange(prod.segments) + 0.5) / prod.segments
    a2 = (np.arange(ref.segments) + 0.5) / ref.segments
    assert np.abs(a1[:, None] - a2[None]).min() > 1e-3


def test_gauss_legendre_weights_are_the_cross_section_average():
    co = prototype().coils
    for fil in (Filaments(10, 3, 48), Filaments(5, 3, 48, rule="midpoint")):
        r, z, w = fil.nodes(co)
        assert w.sum() == pytest.approx(1.0)
        # the rule integrates r (the loop length) exactly: the mean radius
        assert (w.sum(axis=1) @ r) == pytest.approx(co.inner_radius + co.bundle_width / 2)
        assert co.inner_radius < r.min() and r.max() < co.outer_radius
        assert np.abs(z).max() < co.bundle_height / 2


@pytest.mark.long(7)
def test_production_winding_rule_is_within_3e_4_of_the_continuous_winding():
    """The exact field on the production filaments against getFT on another
    Gauss-Legendre bundle; the 5 x 3 midpoint bundle the model used before is
    0.2-0.3 % low, which this test would catch."""
    g = prototype()
    for c in _centres(g, 2, seed=1):
        ref, _ = _getft(g, c)
        scale = np.abs(ref).max()
        prod = exact_coil_force(g, c, g.filaments)
        assert np.abs(prod - ref).max() < 3e-4 * scale
        old = exact_coil_force(g, c, Filaments(5, 3, 48, rule="midpoint"))
        assert np.abs(old - ref).max() > 1.5e-3 * scale


def test_reference_model_agrees_with_magpylib_getFT(small):
    ref = reference_model(small, (GAP,), spacing_xy=0.002, cache_dir=False)
    cs = _centres(small, 3, seed=2)
    kf, kt = ref.local(cs)
    for c, f, t in zip(cs, kf, kt):
        F, T = _getft(small, c)
        assert np.abs(f - F).max() < 2e-4 * np.abs(F).max()
        assert np.abs(t - T).max() < 2e-4 * np.abs(F).max() * 0.05


@pytest.mark.long(9)
def test_direct_model_on_the_production_grid_is_within_0p2_percent_of_the_reference(small):
    """The production rule on the production grid spacing (trilinear, 1 mm x
    0.49 mm): what remains is the grid's interpolation, about 0.1 %."""
    field = FieldGrid(small, GridSpec(), cache_dir=False)
    model = CouplingModel(small, field)
    ref = reference_model(small, (GAP,), spacing_xy=0.002, cache_dir=False)
    cs = _centres(small, 100, seed=3)  # > 64: the table-build path, one plane per layer
    kf, _ = model.local(cs)
    rf, _ = ref.local(cs)
    scale = np.abs(rf).max()
    assert np.abs(kf - rf).max() < 2e-3 * scale
    big = np.abs(rf) > 0.3 * scale
    gain = kf[big] / rf[big]
    assert 0.997 < gain.min() and gain.max() < 1.001
