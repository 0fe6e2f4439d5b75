"""An independent continuous-winding reference for ``K``, and the convergence
study that chose the production winding rule.

The production model (:class:`~host.actuator.coupling.CouplingModel` with the
default ``Filaments``) integrates each coil's cross-section with a 10 x 3
Gauss-Legendre rule and 48 points per loop, on the field grid interpolated
trilinearly. The reference shares none of those discretisation choices:

* **winding**: ``REFERENCE_FILAMENTS``, Gauss-Legendre 15 x 4 with 64 points
  per loop: not one loop radius, height or point angle in common with the
  production rule (tested), and each direction converged to a few 1e-5
  (``convergence_table``);
* **field**: :class:`ReferenceField`, the exact field on the plane of every
  reference layer (no interpolation in z) on a 0.5 mm lattice, interpolated
  in x-y by cubic B-splines, instead of the 1 mm x 0.49 mm grid interpolated
  trilinearly.

It is itself held to magpylib's own force computation (``magpylib.getFT`` on
a Gauss-Legendre bundle of ``Circle`` currents, the exact field of every
cuboid, no grid) in ``tests/actuator/test_reference.py``. What the two models
do share is the Lorentz sum ``-sum i dl x B`` and the field outside the grid
(zero, 125 mm beyond the outer pole centres), which is why the test against
``getFT`` exists.

``python -m host.actuator`` prints the convergence study
(exact magpylib field, about a minute).
"""

import numpy as np

from contract.checks import check_real
from .coupling import CouplingModel
from .field import FieldGrid, GridSpec
from .geometry import Filaments

__all__ = ["REFERENCE_FILAMENTS", "ReferenceField", "reference_model", "exact_coil_force",
           "convergence_table"]

#: The reference winding rule: shares no loop or point with the default one.
REFERENCE_FILAMENTS = Filaments(radial=15, axial=4, segments=64)


class ReferenceField:
    """The exact field of the array on the horizontal planes of the reference
    winding's layers, interpolated in x-y by cubic B-splines.

    Each plane is computed at the exact height of one layer of
    ``REFERENCE_FILAMENTS`` for one airgap (no interpolation in z), on a
    lattice of ``spacing_xy`` with the shifted-copy superposition of
    :class:`~host.actuator.field.FieldGrid` (which equals magpylib's at every
    node, tested), and kept under the cache directory.

    Parameters
    ----------
    geometry : Geometry
    airgaps : sequence of float, m
        Airgaps (coil axes vertical) the reference serves.
    spacing_xy : float, m
        Lattice spacing (rounded down to divide ``tau / 2``).
    cache_dir : path, None or False
        As for ``FieldGrid``.
    progress : callable(int) or None
        Called once per plane computed.
    """

    #: :meth:`CouplingModel.local` must use :meth:`plane`: there is no 3D grid.
    planes_only = True

    def __init__(self, geometry, airgaps, spacing_xy=0.0005, cache_dir=None, progress=None):
        from scipy import ndimage

        co = geometry.coils
        heights = REFERENCE_FILAMENTS.nodes(co)[1]
        gaps = [check_real(g, "Reference airgap", minimum=0, above=True) for g in airgaps]
        if not gaps:
            raise ValueError(f"Reference airgaps must be at least one airgap, not {airgaps!r}")
        zs = sorted({round(-(g + co.cover + co.bundle_height / 2) + h, 12)
                     for g in gaps for h in heights})
        spec = GridSpec(spacing_xy=spacing_xy, airgap_range=(min(gaps) / 2, max(gaps) * 2),
                        nominal_airgap=min(gaps))
        self.grid = FieldGrid(geometry, spec, cache_dir=cache_dir, progress=progress,
                              z_levels=zs)
        self.spec = spec
        self.origin = self.grid.origin
        self._inv = 1.0 / self.grid.spacing[:2]
        self._hi = np.array(self.grid.shape[:2]) - 1
        self._planes = {}
        for k, z in enumerate(self.grid.z_levels):
            self._planes[round(float(z), 9)] = np.stack([
                ndimage.spline_filter(self.grid.B[:, :, k, c].astype(float), order=3,
                                      mode="mirror") for c in range(3)])

    def plane(self, z):
        """Spline coefficients (3, nx, ny) of the plane at height ``z``.

        Raises
        ------
        ValueError
            If no plane was computed at ``z``.
        """
        try:
            return self._planes[round(float(z), 9)]
        except KeyError:
            raise ValueError(f"Reference field has no plane at z = {z!r} m") from None

    def on_plane(self, plane, xy):
        """B at ``xy`` (..., 2) on a plane from :meth:`plane`, T (..., 3); zero
        outside the lattice, as for the grid."""
        from scipy import ndimage

        p = np.asarray(xy, float)
        shp = p.shape[:-1]
        f = (p.reshape(-1, 2) - self.origin[:2]) * self._inv
        inside = ((f[:, 0] >= 0) & (f[:, 0] <= self._hi[0]) & (f[:, 1] >= 0)
                  & (f[:, 1] <= self._hi[1]))
        out = np.stack([ndimage.map_coordinates(plane[c], f.T, order=3, prefilter=False,
                                                mode="mirror") for c in range(3)], axis=-1)
        out *= inside[:, None]
        return out.reshape(shp + (3,))

    def __call__(self, points):
        raise ValueError("Reference field is evaluated per plane (coil axes vertical)")


def reference_model(geometry, airgaps, spacing_xy=0.0005, cache_dir=None, progress=None):
    """The continuous-winding reference: ``REFERENCE_FILAMENTS`` on a
    :class:`ReferenceField` (a :class:`CouplingModel`, so ``local`` works as
    for the production model, for coils with vertical axes at ``airgaps``)."""
    field = ReferenceField(geometry, airgaps, spacing_xy, cache_dir=cache_dir, progress=progress)
    return CouplingModel(geometry, field, filaments=REFERENCE_FILAMENTS)


def exact_coil_force(geometry, centre, filaments):
    """Force per ampere-turn on the array (3,) of one coil at ``centre`` (magnet
    frame, axis vertical), with the exact field of every cuboid (magpylib, no
    grid) on the points of ``filaments``. Slow: for the convergence study."""
    import magpylib

    co = geometry.coils
    r, z, weight = filaments.nodes(co)
    ang = 2 * np.pi * (np.arange(filaments.segments) + 0.5) / filaments.segments
    R, Z, A = np.meshgrid(r, z, ang, indexing="ij")
    pts = np.stack([R * np.cos(A), R * np.sin(A), Z], axis=-1).reshape(-1, 3)
    dl = (weight[:, :, None, None] * (2 * np.pi / filaments.segments)
          * np.stack([-R * np.sin(A), R * np.cos(A), np.zeros_like(R)], axis=-1)).reshape(-1, 3)
    B = geometry.magnets.magpylib_collection().getB(np.asarray(centre, float) + pts)
    return -np.cross(dl, B).sum(axis=0)


def convergence_table(geometry=None, airgap=0.001, fine=(16, 12, 192)):
    """Error of Gauss-Legendre rules against a fine one, one direction at a time.

    Returns rows ``(direction, order, worst relative error)`` over two coil
    positions (interior and near an edge of the array) at ``airgap``; the
    other two directions are held at ``fine``. Also the 5 x 3 midpoint rule.
    """
    from .geometry import prototype

    g = geometry or prototype()
    ma, co = g.magnets, g.coils
    z = -(airgap + co.cover + co.bundle_height / 2)
    centres = [(ma.centre[0] + 0.011, ma.centre[1] + 0.006, z),
               (ma.centre[0] + 0.19, ma.centre[1] + 0.05, z)]
    nr, nz, ns = fine
    refs = [exact_coil_force(g, c, Filaments(nr, nz, ns)) for c in centres]

    def worst(fil):
        return max(float(np.abs(exact_coil_force(g, c, fil) - ref).max() / np.abs(ref).max())
                   for c, ref in zip(centres, refs))

    rows = [("radial", n, worst(Filaments(n, nz, ns))) for n in (4, 6, 8, 10, 12)]
    rows += [("axial", n, worst(Filaments(nr, n, ns))) for n in (2, 3, 4)]
    rows += [("segments", n, worst(Filaments(nr, nz, n))) for n in (32, 48, 64)]
    rows += [("5 x 3 midpoint, 48", 0, worst(Filaments(5, 3, 48, rule="midpoint")))]
    return rows
