"""Force and torque per ampere-turn of every coil on the magnet array (ch. 2.1-2.2).

Each round coil is a bundle of circular filament loops spread uniformly over
its winding cross-section (``Filaments``). The Lorentz force on a filament
element is ``dF_c = i dl x B`` (eq. 2.8); the magnet array feels the opposite
(eq. 2.14) and the torque about its centre of mass ``-r x (i dl x B)`` with the
arm ``r`` of each element (eq. 2.15). Summing per coil with one ampere-turn
gives that coil's column of the coupling matrix ``K`` (6 x n, eq. 2.33).

The cross-section is integrated with the rule of ``Filaments`` (Gauss-Legendre
in radius and height by default), each loop with the midpoint rule on the
exact circle (points at angles ``2 pi (k + 1/2) / n``, tangential
``dl = r dphi``), which for a periodic integrand converges fast and keeps the
point set symmetric under the quarter turns and mirrors used by the look-up
tables.

Pose ``(x, y, z, theta, psi, phi)``: ``x, y`` displacement of the magnet frame
from the zero pose, ``z`` the airgap between the resin surface and the bottom
of the magnets, rotations about x, y, z (``R = Rz(phi) Ry(psi) Rx(theta)``)
about the centre of mass. Wrenches are the force on the platform and the
torque about its centre of mass, both in world axes.
"""

import math

import numpy as np
from numba import njit

from contract.checks import check_int

__all__ = ["rotation", "rotation_matrix", "CouplingModel", "condition_number"]


@njit(cache=True)
def rotation_matrix(theta, psi, phi):
    """``Rz(phi) @ Ry(psi) @ Rx(theta)`` (3, 3) for scalar angles, rad.

    The one rotation matrix of the actuator code: compiled, so that the
    per-sample commutation (:mod:`host.actuator.fastpath`) calls it too.
    """
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    cf, sf = math.cos(phi), math.sin(phi)
    R = np.empty((3, 3))
    R[0, 0] = cf * cp
    R[0, 1] = cf * sp * st - sf * ct
    R[0, 2] = cf * sp * ct + sf * st
    R[1, 0] = sf * cp
    R[1, 1] = sf * sp * st + cf * ct
    R[1, 2] = sf * sp * ct - cf * st
    R[2, 0] = -sp
    R[2, 1] = cp * st
    R[2, 2] = cp * ct
    return R


@njit(cache=True)
def _rotations(theta, psi, phi):
    out = np.empty((len(theta), 3, 3))
    for k in range(len(theta)):
        out[k] = rotation_matrix(theta[k], psi[k], phi[k])
    return out


def rotation(theta, psi, phi):
    """:func:`rotation_matrix` for arrays of angles: (..., 3, 3), broadcast."""
    theta, psi, phi = np.broadcast_arrays(*(np.asarray(a, float) for a in (theta, psi, phi)))
    if theta.ndim == 0:
        return rotation_matrix(float(theta), float(psi), float(phi))
    R = _rotations(theta.ravel(), psi.ravel(), phi.ravel())
    return R.reshape(theta.shape + (3, 3))


def condition_number(K):
    """Ratio of the largest to the smallest singular value of ``K`` (eq. 2.39)."""
    s = np.linalg.svd(np.asarray(K), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


class CouplingModel:
    """The direct (filament) model of ``K``.

    Parameters
    ----------
    geometry : Geometry
    field : FieldGrid
        Flux density of the array in the magnet frame.
    chunk : int
        Points evaluated per block (bounds memory).
    filaments : Filaments or None
        The winding rule; default ``geometry.filaments``. (The continuous-
        winding reference of :mod:`host.actuator.reference` passes its own.)
    """

    def __init__(self, geometry, field, chunk=400_000, filaments=None):
        self.geometry = geometry
        self.field = field
        self.chunk = check_int(chunk, "Chunk size", minimum=1)
        co = geometry.coils
        fi = self.filaments = filaments or geometry.filaments
        r, z, weight = fi.nodes(co)
        ang = 2 * np.pi * (np.arange(fi.segments) + 0.5) / fi.segments
        R, Z, A = np.meshgrid(r, z, ang, indexing="ij")
        share = weight[:, :, None, None]  # of one ampere-turn, per loop
        dphi = 2 * np.pi / fi.segments
        #: segment points (S, 3) relative to the coil centre, m
        self.points = np.stack([R * np.cos(A), R * np.sin(A), Z], axis=-1).reshape(-1, 3)
        #: segment vectors times their share of one ampere-turn (S, 3), m
        self.dl = (share * dphi * np.stack([-R * np.sin(A), R * np.cos(A), np.zeros_like(R)],
                                           axis=-1)).reshape(-1, 3)
        self.centres = co.centres()
        self.com_m = geometry.com_magnet_frame()
        # Coils whose every point is at least this far outside the grid have K = 0.
        self._reach = field.spec.reach + co.outer_radius

    # -- coil in the magnet frame, axis vertical (tables) -------------------------------

    def local(self, centres):
        """Force and arm-free torque per ampere-turn for coils with vertical axes.

        Parameters
        ----------
        centres : array (M, 3), m
            Coil centres in the magnet frame.

        Returns
        -------
        kf : ndarray (M, 3), N/At
            Force on the magnet array.
        kt : ndarray (M, 3), N m/At
            Torque on the magnet array about the coil centre (the part of the
            torque that no single arm explains, eq. 2.61).
        """
        c = np.atleast_2d(np.asarray(centres, float))
        M = len(c)
        kf = np.empty((M, 3))
        kt = np.empty((M, 3))
        S = len(self.points)
        step = max(1, self.chunk // S)
        # Table builds put every coil at one height: then each filament layer
        # lies in one horizontal plane and a 2D interpolation serves.
        planes = None
        if (M > 64 or getattr(self.field, "planes_only", False)) and np.all(c[:, 2] == c[0, 2]):
            zs = np.unique(self.points[:, 2])
            planes = [(np.flatnonzero(self.points[:, 2] == z), self.field.plane(c[0, 2] + z))
                      for z in zs]
        for a in range(0, M, step):
            cc = c[a:a + step]
            if planes is None:
                B = self.field(cc[:, None, :] + self.points[None])
            else:
                B = np.empty((len(cc), S, 3))
                for idx, pl in planes:
                    B[:, idx] = self.field.on_plane(pl, cc[:, None, :2] + self.points[None, idx, :2])
            dfc = np.cross(self.dl[None], B)  # force on the coil
            kf[a:a + step] = -dfc.sum(axis=1)
            kt[a:a + step] = -np.cross(self.points[None], dfc).sum(axis=1)
        return kf, kt

    # -- whole coil array at a pose -------------------------------------------------------

    def to_magnet_frame(self, pose):
        """Rotation ``R`` (3, 3) and coil centres in the magnet frame (n, 3)."""
        x, y, z, th, ps, ph = (float(v) for v in pose)
        R = rotation(th, ps, ph)
        com_w = np.array([x, y, z]) + self.com_m
        cm = self.com_m + (self.centres - com_w) @ R  # R^T (p - com_w)
        return R, cm

    def active(self, cm):
        """Mask of coils that can see any field (centre within reach of the grid)."""
        c = self.geometry.magnets.centre
        hx = (self.geometry.magnets.poles[0] - 1) / 2 * self.geometry.magnets.pole_pitch
        hy = (self.geometry.magnets.poles[1] - 1) / 2 * self.geometry.magnets.pole_pitch
        return ((np.abs(cm[:, 0] - c[0]) < hx + self._reach)
                & (np.abs(cm[:, 1] - c[1]) < hy + self._reach))

    def K(self, pose):
        """Coupling matrix (6, n) at ``pose``: wrench on the platform per ampere-turn."""
        R, cm = self.to_magnet_frame(pose)
        act = np.flatnonzero(self.active(cm))
        K = np.zeros((6, len(self.centres)))
        if not len(act):
            return K
        # Segment positions and directions in the magnet frame.
        pts = cm[act][:, None, :] + self.points @ R  # R^T s for each segment
        dl = self.dl @ R
        B = self.field(pts)
        dfc = np.cross(dl[None], B)
        f = -dfc.sum(axis=1)
        t = -np.cross(pts - self.com_m, dfc).sum(axis=1)
        K[:3, act] = R @ f.T
        K[3:, act] = R @ t.T
        return K
