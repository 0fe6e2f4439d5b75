"""Flux density of the magnet array, sampled once on a 3D grid (ch. 2.1.3).

The field of every cuboid comes from magpylib (``magpylib.func.cuboid_field``),
the maintained implementation of the surface-charge model of eqs. 2.26-2.28.
Evaluating 280 cuboids at every filament of every coil for every table entry
would take hours, so, as the thesis does, the field is computed once on a grid
below the array and interpolated (trilinear) from there.

Computing the grid is made cheap by the array's structure: all magnets of one
kind are translated copies of each other, their offsets are multiples of
``tau / 2``, and the grid spacing divides ``tau / 2``. So the field of one
magnet of each kind is computed on a (larger) grid, using its mirror
symmetries to evaluate only one quadrant, and the array's field is the signed
sum of shifted copies. The signs are separable in the pole indices
(``(-1)**(i+j)``), which turns the sum into two passes of 1D shifts.
The result equals magpylib's own superposition at every grid node to rounding
(tested).
"""

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contract.checks import check_real, is_real

__all__ = ["GridSpec", "FieldGrid", "default_cache_dir"]


def default_cache_dir():
    """``build/actuator/cache`` of the source tree (git-ignored)."""
    return Path(__file__).resolve().parents[2] / "build" / "actuator" / "cache"


@dataclass(frozen=True)
class GridSpec:
    """Where and how finely the field is sampled.

    Parameters
    ----------
    spacing_xy : float, m
        Requested in-plane spacing; rounded down so that it divides ``tau / 2``.
    spacing_z : float, m
        Requested vertical spacing; rounded down so that it divides the
        distance between filament layers.
    reach : float, m
        How far beyond the outermost pole centres the grid extends. Outside the
        grid the field is taken as zero (thesis ch. 2.4.5, third point).
    airgap_range : (float, float), m
        Airgaps the grid must serve (the vertical extent follows from them and
        the coil height).
    nominal_airgap : float, m
        Airgap at which the filament layers fall exactly on grid planes.
    """

    spacing_xy: float = 0.001
    spacing_z: float = 0.0005
    reach: float = 0.125
    airgap_range: tuple = (0.0005, 0.003)
    nominal_airgap: float = 0.001

    def __post_init__(self):
        check_real(self.spacing_xy, "Grid spacing in x-y", minimum=0, above=True)
        check_real(self.spacing_z, "Grid spacing in z", minimum=0, above=True)
        check_real(self.reach, "Grid reach", minimum=0, above=True)
        check_real(self.nominal_airgap, "Nominal airgap", minimum=0, above=True)
        rule = "Airgap range must be 0 < low < high around the nominal airgap"
        if not isinstance(self.airgap_range, tuple) or len(self.airgap_range) != 2 \
                or not all(is_real(v) for v in self.airgap_range):
            raise TypeError(f"{rule}, not {self.airgap_range!r}")
        lo, hi = self.airgap_range
        if not 0 < lo < hi or not lo <= self.nominal_airgap <= hi:
            raise ValueError(f"{rule}, not {self.airgap_range!r}")


class FieldGrid:
    """Sampled flux density of the magnet array in the magnet frame.

    Parameters
    ----------
    geometry : Geometry
    spec : GridSpec
    cache_dir : path or None
        Where to keep the computed grid, keyed by the geometry and the spec;
        ``None`` uses :func:`default_cache_dir`; ``False`` disables caching.
    progress : callable(int) or None
        Called with the number of grid planes done while the grid is computed
        (``shape[2]`` of them; not called when it comes from the cache).
    z_levels : sequence of float or None, m
        Heights of the grid planes instead of the evenly spaced ones that
        ``spec`` gives (then only :meth:`plane` at exactly those heights is
        meaningful; the continuous-winding reference uses this).

    Attributes
    ----------
    origin : ndarray (3,), m
        Position of node ``[0, 0, 0]``.
    spacing : ndarray (3,), m
    B : ndarray (nx, ny, nz, 3), T, float32
    """

    def __init__(self, geometry, spec=None, cache_dir=None, progress=None, z_levels=None):
        from .geometry import Geometry

        if not isinstance(geometry, Geometry):
            raise TypeError(f"Geometry must be a Geometry, not {geometry!r}")
        if spec is not None and not isinstance(spec, GridSpec):
            raise TypeError(f"Grid spec must be a GridSpec, not {spec!r}")
        self.geometry = geometry
        self.spec = spec = spec or GridSpec()
        ma, co, fi = geometry.magnets, geometry.coils, geometry.filaments
        half = ma.pole_pitch / 2
        self.m_xy = max(1, int(np.ceil(half / spec.spacing_xy - 1e-9)))
        hxy = half / self.m_xy
        heights = np.sort(fi.nodes(co)[1])
        steps = np.diff(heights)
        if len(steps) and np.allclose(steps, steps[0], rtol=1e-9):
            # Evenly spaced filament layers (midpoint rule, or Gauss-Legendre
            # of order 2 or 3) all fall on grid planes at the nominal airgap.
            m_z = max(1, int(np.ceil(steps[0] / spec.spacing_z - 1e-9)))
            hz = steps[0] / m_z
        else:
            hz = spec.spacing_z
        # Filament layer closest to the magnets at the nominal airgap.
        z_top = -(spec.nominal_airgap + co.cover + co.bundle_height / 2) + heights[-1]
        lo, hi = spec.airgap_range
        tilt_margin = 2 * hz
        z_min = -(hi + co.cover + co.bundle_height) - tilt_margin
        z_max = -(lo + co.cover) + tilt_margin
        k_hi = int(np.floor((z_max - z_top) / hz))
        k_lo = int(np.ceil((z_min - z_top) / hz))
        self.z_levels = z_top + hz * np.arange(k_lo, k_hi + 1)
        if z_levels is not None:
            self.z_levels = np.asarray(sorted(float(z) for z in z_levels))
            hz = float("nan")
        c = ma.centre
        self.half_poles = ((ma.poles[0] - 1) * self.m_xy, (ma.poles[1] - 1) * self.m_xy)
        kx = self.half_poles[0] + int(np.ceil(spec.reach / hxy))
        ky = self.half_poles[1] + int(np.ceil(spec.reach / hxy))
        self.k = (kx, ky)
        self.origin = np.array([c[0] - kx * hxy, c[1] - ky * hxy, self.z_levels[0]])
        self.spacing = np.array([hxy, hxy, hz])
        self.shape = (2 * kx + 1, 2 * ky + 1, len(self.z_levels))
        key = geometry.key("field", spec.__dict__,
                           None if z_levels is None else [round(z, 12) for z in self.z_levels])
        if cache_dir is None:
            cache_dir = default_cache_dir()
        path = Path(cache_dir) / f"field-{key}.npy" if cache_dir is not False else None
        if path is not None and path.exists():
            B = np.load(path)
            if B.shape == self.shape + (3,):
                self.B = B
                self._prepare()
                self.from_cache = True
                return
        self.B = self._compute(progress)
        self.from_cache = False
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npy")
            np.save(tmp, self.B)
            tmp.replace(path)
        self._prepare()

    # -- building -------------------------------------------------------------------------

    def _type_quadrant(self, dim, pol, qx, qy, z):
        """Field of one cuboid centred at (0, 0, h/2) on nodes i*h, j*h >= 0 at height z."""
        import magpylib

        h = self.spacing[0]
        X, Y = np.meshgrid(np.arange(qx + 1) * h, np.arange(qy + 1) * h, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), np.full(X.size, z - self.geometry.magnets.height / 2)],
                       axis=1)
        B = magpylib.func.cuboid_field("B", pts, dimensions=np.asarray(dim, float),
                                       polarizations=np.asarray(pol, float))
        return B.reshape(qx + 1, qy + 1, 3)

    @staticmethod
    def _unfold(q, parity_x, parity_y):
        """Full grid from the quadrant; ``parity_*[c]`` is +1 (even) or -1 (odd)."""
        px = np.asarray(parity_x, float)
        py = np.asarray(parity_y, float)
        left = q[:0:-1] * px
        full_x = np.concatenate([left, q], axis=0)
        bottom = full_x[:, :0:-1] * py
        return np.concatenate([bottom, full_x], axis=1)

    def _compute(self, progress=None):
        ma = self.geometry.magnets
        br, w, d, hgt = ma.remanence, ma.main_width, ma.halbach_width, ma.height
        kx, ky = self.k
        px, py = self.half_poles
        qx = qy = max(kx + px, ky + py) + self.m_xy
        out = np.empty(self.shape + (3,), np.float32)
        m2 = 2 * self.m_xy  # grid nodes per pole pitch
        nx, ny = ma.poles
        # Offsets (in nodes) of pole centres and Halbach centres from the array centre.
        pole_x = [(-px + m2 * i) for i in range(nx)]
        pole_y = [(-py + m2 * j) for j in range(ny)]
        hal_x = [(-px + m2 * i + self.m_xy) for i in range(nx - 1)]
        hal_y = [(-py + m2 * j + self.m_xy) for j in range(ny - 1)]
        sgn_x = [(-1.0) ** i for i in range(nx)]
        sgn_y = [(-1.0) ** j for j in range(ny)]
        for iz, z in enumerate(self.z_levels):
            qm = self._type_quadrant((w, w, hgt), (0, 0, br), qx, qy, z)
            main = self._unfold(qm, (-1, 1, 1), (1, -1, 1))
            qh = self._type_quadrant((d, w, hgt), (br, 0, 0), qx, qy, z)
            hx = self._unfold(qh, (1, -1, -1), (1, -1, 1))
            # Field of a +y Halbach magnet: the +x one turned a quarter, i.e.
            # transposed in x-y with its x and y components swapped.
            hy = np.transpose(hx, (1, 0, 2))[:, :, [1, 0, 2]]
            total = np.zeros((2 * kx + 1, 2 * ky + 1, 3))
            # main: polarisation (-1)**(i+j) at (pole_x[i], pole_y[j])
            # hx: (-1)**(i+j) at (hal_x[i], pole_y[j]); hy: (-1)**(i+j) at (pole_x[i], hal_y[j])
            for field, xs, sx, ys, sy, sign in (
                    (main, pole_x, sgn_x, pole_y, sgn_y, 1.0),
                    (hx, hal_x, sgn_x[:-1], pole_y, sgn_y, 1.0),
                    (hy, pole_x, sgn_x, hal_y, sgn_y[:-1], 1.0)):
                # type grid index t = node - offset + qx (node in [-kx, kx])
                acc = np.zeros((2 * kx + 1, field.shape[1], 3))
                for off, s in zip(xs, sx):
                    a = qx - kx - off
                    acc += s * field[a:a + 2 * kx + 1]
                for off, s in zip(ys, sy):
                    b = qy - ky - off
                    total += (sign * s) * acc[:, b:b + 2 * ky + 1]
            out[:, :, iz, :] = total
            if progress:
                progress(1)
        return out

    # -- evaluation -----------------------------------------------------------------------

    def _prepare(self):
        nx, ny, nz = self.shape
        self._flat = np.ascontiguousarray(self.B.reshape(-1, 3))
        self._strides = np.array([ny * nz, nz, 1])
        self._inv = 1.0 / self.spacing
        self._hi = np.array([nx - 1, ny - 1, nz - 1])

    def __call__(self, points):
        """Trilinear interpolation of B at ``points`` (..., 3) in the magnet frame, T.

        Points outside the grid in x or y get zero field; in z they take the
        value of the nearest grid plane (the grid already covers the airgap
        range with margin).
        """
        p = np.asarray(points, float)
        shp = p.shape
        p = p.reshape(-1, 3)
        f = (p - self.origin) * self._inv
        inside = ((f[:, 0] >= 0) & (f[:, 0] <= self._hi[0]) & (f[:, 1] >= 0)
                  & (f[:, 1] <= self._hi[1]))
        f[:, 2] = np.clip(f[:, 2], 0, self._hi[2])
        f[:, :2] = np.where(inside[:, None], f[:, :2], 0.0)
        i = np.minimum(f.astype(np.intp), self._hi - 1)
        t = f - i
        base = i @ self._strides
        sx, sy, sz = self._strides
        tx, ty, tz = t[:, 0:1], t[:, 1:2], t[:, 2:3]
        F = self._flat
        c00 = F[base] * (1 - tz) + F[base + sz] * tz
        c01 = F[base + sy] * (1 - tz) + F[base + sy + sz] * tz
        c10 = F[base + sx] * (1 - tz) + F[base + sx + sz] * tz
        c11 = F[base + sx + sy] * (1 - tz) + F[base + sx + sy + sz] * tz
        c0 = c00 * (1 - ty) + c01 * ty
        c1 = c10 * (1 - ty) + c11 * ty
        out = c0 * (1 - tx) + c1 * tx
        out *= inside[:, None]
        return out.reshape(shp)

    def plane(self, z):
        """The field on the horizontal plane at height ``z`` (nx, ny, 3), linear in z
        between grid planes (exact on a grid plane).

        The last few planes are kept: a sweep over the workspace at one airgap
        asks for the same heights at every pose, and cutting a plane out of
        the grid costs more than using it.
        """
        key = float(z)
        cache = self.__dict__.setdefault("_plane_cache", {})
        if key in cache:
            return cache[key]
        f = float(np.clip((z - self.origin[2]) * self._inv[2], 0, self._hi[2]))
        k = min(int(f), self._hi[2] - 1)
        t = f - k
        if t == 0.0:
            out = np.ascontiguousarray(self.B[:, :, k, :])
        else:
            out = (self.B[:, :, k, :] * (1 - t) + self.B[:, :, k + 1, :] * t).astype(np.float32)
        if len(cache) >= 16:  # 16 planes of the default grid: 70 MB
            cache.pop(next(iter(cache)))
        cache[key] = out
        return out

    def on_plane(self, plane, xy):
        """Bilinear interpolation of ``plane`` (from :meth:`plane`) at ``xy`` (..., 2)."""
        p = np.asarray(xy, float)
        shp = p.shape[:-1]
        p = p.reshape(-1, 2)
        f = (p - self.origin[:2]) * self._inv[:2]
        inside = ((f[:, 0] >= 0) & (f[:, 0] <= self._hi[0]) & (f[:, 1] >= 0)
                  & (f[:, 1] <= self._hi[1]))
        f = np.where(inside[:, None], f, 0.0)
        i = np.minimum(f.astype(np.intp), self._hi[:2] - 1)
        t = f - i
        ny = self.shape[1]
        flat = plane.reshape(-1, 3)
        base = i[:, 0] * ny + i[:, 1]
        tx, ty = t[:, 0:1], t[:, 1:2]
        c0 = flat[base] * (1 - ty) + flat[base + 1] * ty
        c1 = flat[base + ny] * (1 - ty) + flat[base + ny + 1] * ty
        out = (c0 * (1 - tx) + c1 * tx) * inside[:, None]
        return out.reshape(shp + (3,))
