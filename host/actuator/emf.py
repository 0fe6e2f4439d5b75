"""Back-EMF of the coils (thesis ch. 2.3) and the flux linkage it comes from.

With ``N`` turns per coil the back-EMF vector is ``E^T = v^T K N``
(eq. 2.49), where ``v = (vx, vy, vz, wx, wy, wz)`` is the platform's
velocity and angular velocity (world axes, angular about the centre of mass)
and ``K`` the coupling matrix at the pose. ``E`` is the voltage the moving
array induces in each coil, counted in the direction of positive current, so
that ``i . E`` is the mechanical power the coils deliver.

:func:`flux_linkage` computes the flux of the array through one coil straight
from magpylib (no grid), so that ``K_F = dLambda/dx`` (eq. 2.45, virtual work
against Lorentz, ch. 2.1.1) can be checked independently.
"""

import numpy as np

__all__ = ["back_emf", "flux_linkage"]


def back_emf(K, velocity, turns):
    """Back-EMF per coil (n,), V, for ``velocity`` (6,) in m/s and rad/s.

    ``turns`` is a scalar or one number per coil.
    """
    return (np.asarray(velocity, float) @ np.asarray(K, float)) * np.asarray(turns, float)


def flux_linkage(geometry, coil_centre_m, n_r=60, n_phi=64):
    """Flux of the array through one coil per turn, averaged over its filaments, Wb.

    Parameters
    ----------
    geometry : Geometry
    coil_centre_m : array (3,), m
        Coil centre in the magnet frame (axis vertical).
    n_r, n_phi : int
        Polar integration grid per filament layer.
    """
    co, fi = geometry.coils, geometry.filaments
    col = geometry.magnets.magpylib_collection()
    radii = co.inner_radius + (np.arange(fi.radial) + 0.5) * co.bundle_width / fi.radial
    zs = -co.bundle_height / 2 + (np.arange(fi.axial) + 0.5) * co.bundle_height / fi.axial
    rmax = radii.max()
    # Midpoint rule in r on [0, rmax] with nodes aligned so every loop radius is an edge.
    edges = np.linspace(0, rmax, n_r + 1)
    rm = 0.5 * (edges[1:] + edges[:-1])
    ph = 2 * np.pi * (np.arange(n_phi) + 0.5) / n_phi
    Rm, Ph = np.meshgrid(rm, ph, indexing="ij")
    total = 0.0
    c = np.asarray(coil_centre_m, float)
    for z in zs:
        pts = np.stack([c[0] + Rm * np.cos(Ph), c[1] + Rm * np.sin(Ph),
                        np.full(Rm.shape, c[2] + z)], axis=-1).reshape(-1, 3)
        Bz = col.getB(pts)[:, 2].reshape(Rm.shape)
        ring = (Bz.mean(axis=1) * 2 * np.pi * rm * np.diff(edges))
        cum = np.concatenate([[0.0], np.cumsum(ring)])
        for r in radii:
            total += np.interp(r, edges, cum)
    return total / (fi.radial * fi.axial)
