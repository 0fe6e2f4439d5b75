"""Look-up-table commutation of the coil currents (thesis ch. 2.4).

The coupling of one coil depends, for small tilts, only on where its centre is
in the magnet frame and on the airgap. The array's symmetries cut the tables
needed to three, all computed with the direct model at the nominal airgap:

* **interior**: one pole pitch square (``tau x tau``) around the array centre.
  A shift by one pitch flips the sign of the whole coupling (eqs. 2.54-2.56,
  2.58-2.60, 2.62-2.64), and the transposition of the x- and y-components
  (eqs. 2.57, 2.65) follows from the diagonal mirror.
* **side**: the right side, ``tau`` along it (one pitch, with the same sign
  flip per pitch) and ``d_in + d_out`` across it (eqs. 2.69-2.86 give the
  other three sides from it).
* **corner**: the top-right corner, ``(d_in + d_out)`` square (eqs. 2.87-2.106
  give the other corners).

The other sides and corners follow from the point symmetries of a square
array about its centre. For an arrangement whose polarisation pattern maps to
``s`` times itself under an in-plane orthogonal map ``G`` (``s = -1`` for the
axis mirrors and quarter turns of an array with an even number of poles, ``+1``
for the diagonal mirrors and the half turn), and a coil that maps to itself
with its current direction multiplied by ``det G``, the Lorentz integrals give

    K_F(G c) = s G K_F(c),        K_T'(G c) = s det(G) G K_T'(c),

with ``K_T'`` the torque about the coil centre (eq. 2.61). Every one of the
thesis' eqs. 2.54-2.106 is an instance of these two lines except for two
signs (eqs. 2.86 and 2.88; see ``docs/actuator.md``), and the tests check the
symmetries against the direct model. A coil position is folded into the
wedge ``0 <= v <= u`` by at most three reflections, looked up with bilinear
interpolation, and unfolded with the signs above.

The airgap enters either as a gain per component fitted by least squares
over the interior table at a few airgaps (ch. 2.4.4, ``TableSpec(layers=1)``),
or through the whole 2D set at several airgaps interpolated linearly (the 3D
look-up table, ``layers > 1``); both use the airgap of each coil, so tilts
are followed per coil.
"""

import math
import time
from pathlib import Path

import numpy as np

from contract.checks import check_int, check_real
from .coupling import rotation, rotation_matrix

__all__ = ["TableSpec", "LookupTables", "build_tables", "table_entries", "fold"]

_TABLE_NAMES = ("zero", "interior", "side", "corner")


class TableSpec:
    """Resolution and extent of the look-up tables.

    Parameters
    ----------
    spacing : float, m
        Distance between table entries (the thesis: 0.5 mm, ch. 7.2). Rounded
        down so that it divides the pole pitch.
    depth_in, depth_out : float, in pole pitches
        How far the side and corner tables reach inside and outside the
        outermost pole centres.
    gain_airgaps : int
        Number of airgaps over the grid's airgap range where the z gain is fitted.
    gain_stride : int
        Use every ``gain_stride``-th interior entry for the gain fit.
    layers : int
        1 (default): 2D tables at the nominal airgap with the z gain of ch.
        2.4.4. ``n >= 2``: 3D tables, the full 2D set at ``n`` airgaps spread
        evenly over ``layer_range``, interpolated linearly in the airgap (the
        "3D look-up table" of ch. 2.4.4; more memory, no gain error).
    layer_range : (float, float), m
        Airgaps of the first and last layer.
    """

    def __init__(self, spacing=0.0005, depth_in=1.5, depth_out=2.0, gain_airgaps=11,
                 gain_stride=4, layers=1, layer_range=(0.0005, 0.003)):
        spacing = check_real(spacing, "Table spacing", minimum=0, above=True)
        depth_in = check_real(depth_in, "Table depth inside", minimum=0, above=True)
        depth_out = check_real(depth_out, "Table depth outside", minimum=0, above=True)
        gain_airgaps = check_int(gain_airgaps, "Gain airgap count", minimum=2)
        gain_stride = check_int(gain_stride, "Gain stride", minimum=1)
        layers = check_int(layers, "Table layers", minimum=1)
        if not isinstance(layer_range, tuple) or len(layer_range) != 2:
            raise TypeError(f"Layer range must be a pair of numbers, not {layer_range!r}")
        lo = check_real(layer_range[0], "Layer range low", minimum=0, above=True)
        hi = check_real(layer_range[1], "Layer range high", minimum=0, above=True)
        if layers > 1 and not lo < hi:
            raise ValueError(f"Layer range must be 0 < low < high, not {layer_range!r}")
        self.layers = layers
        self.layer_range = (float(lo), float(hi))
        self.spacing = spacing
        self.depth_in = depth_in
        self.depth_out = depth_out
        self.gain_airgaps = gain_airgaps
        self.gain_stride = gain_stride

    def as_dict(self):
        return dict(spacing=self.spacing, depth_in=self.depth_in, depth_out=self.depth_out,
                    gain_airgaps=self.gain_airgaps, gain_stride=self.gain_stride,
                    layers=self.layers, layer_range=self.layer_range)


def _layout(geometry, spec):
    ma = geometry.magnets
    if ma.poles[0] != ma.poles[1]:
        raise ValueError(f"Look-up tables need a square magnet array, not poles={ma.poles!r}")
    tau = ma.pole_pitch
    m = max(1, int(math.ceil(tau / spec.spacing - 1e-9)))
    h = tau / m
    n = ma.poles[0]
    A = (n - 1) / 2 * tau
    n_in = int(round(spec.depth_in * m))
    n_out = int(round(spec.depth_out * m))
    a_in = A - n_in * h
    a_out = A + n_out * h
    k0 = (n - 1) // 2  # pole index of the cell nearest the centre
    start = (k0 - (n - 1) / 2) * tau  # u of that cell's first pole centre (rel. centre)
    return dict(n=n, tau=tau, m=m, h=h, A=A, a_in=a_in, a_out=a_out, n_cross=n_in + n_out,
                k0=k0, start=start, s_mirror=(-1.0) ** (n - 1))


def _positions(L, z):
    """Table node positions (relative to the array centre) for each table."""
    m, h, start = L["m"], L["h"], L["start"]
    cell = start + h * np.arange(m + 1)
    cross = L["a_in"] + h * np.arange(L["n_cross"] + 1)
    grids = {"interior": (cell, cell), "side": (cross, cell), "corner": (cross, cross)}
    out = {}
    for name, (us, vs) in grids.items():
        U, V = np.meshgrid(us, vs, indexing="ij")
        out[name] = np.stack([U.ravel(), V.ravel(), np.full(U.size, z)], axis=1), U.shape
    return out


def _coil_z(geometry, airgap):
    co = geometry.coils
    return -(airgap + co.cover + co.bundle_height / 2)


_WORKER_MODEL = None


def _local_in_worker(q):
    return _WORKER_MODEL.local(q)


def build_tables(model, spec=None, airgap=None, progress=None, workers=1):
    """Compute the table set with the direct model.

    Parameters
    ----------
    model : CouplingModel
    spec : TableSpec
    airgap : float, m
        Airgap of the tables; default the field grid's nominal airgap.
    progress : callable(int) or None
        Called with the number of table entries done, for a progress bar.
    workers : int
        Processes that share the work (forked; the field grid is shared, not
        copied).

    The result's ``build_s`` is the wall-clock time of the build (kept by
    :meth:`LookupTables.save`).

    Returns
    -------
    LookupTables
    """
    t0 = time.perf_counter()
    if spec is not None and not isinstance(spec, TableSpec):
        raise TypeError(f"Table spec must be a TableSpec, not {spec!r}")
    spec = spec or TableSpec()
    workers = check_int(workers, "Workers", minimum=1)
    geometry = model.geometry
    airgap = model.field.spec.nominal_airgap if airgap is None else airgap
    L = _layout(geometry, spec)
    centre = geometry.magnets.centre
    if spec.layers > 1:
        layer_gaps = np.linspace(spec.layer_range[0], spec.layer_range[1], spec.layers)
    else:
        layer_gaps = np.array([airgap])
    tables = {}
    jobs = []
    step = 4096
    for li, lg in enumerate(layer_gaps):
        pos = _positions(L, _coil_z(geometry, lg))
        for name, (p, shape) in pos.items():
            tables.setdefault(name, np.empty((len(layer_gaps),) + shape + (6,)))
            for a in range(0, len(p), step):
                jobs.append((name, li, a, p[a:a + step] + [centre[0], centre[1], 0.0]))

    def store(job, kf, kt):
        name, li, a, q = job
        flat = tables[name][li].reshape(-1, 6)
        flat[a:a + len(q), :3] = kf
        flat[a:a + len(q), 3:] = kt
        if progress:
            progress(len(q))

    if workers > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        global _WORKER_MODEL
        _WORKER_MODEL = model  # inherited by the forked workers, not pickled
        try:
            with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as ex:
                for job, (kf, kt) in zip(jobs, ex.map(_local_in_worker, [j[3] for j in jobs])):
                    store(job, kf, kt)
        finally:
            _WORKER_MODEL = None
    else:
        for job in jobs:
            store(job, *model.local(job[3]))
    if spec.layers > 1:
        tab = LookupTables(geometry, L, tables, layer_gaps, np.ones((len(layer_gaps), 6)),
                           airgap, spec, key=model.geometry.key(
                               "tables", spec.as_dict(), model.field.spec.__dict__, airgap))
        tab.build_s, tab.build_workers = time.perf_counter() - t0, workers
        return tab
    pos = _positions(L, _coil_z(geometry, airgap))
    # z gains from the interior cell at several airgaps.
    lo, hi = model.field.spec.airgap_range
    gaps = np.linspace(lo, hi, spec.gain_airgaps)
    p, shape = pos["interior"]
    sub = np.arange(len(p)).reshape(shape)[::spec.gain_stride, ::spec.gain_stride].ravel()
    ref = tables["interior"][0].reshape(-1, 6)[sub]
    gains = np.ones((len(gaps), 6))
    for gi, g in enumerate(gaps):
        q = p[sub] + [centre[0], centre[1], 0.0]
        q[:, 2] = _coil_z(geometry, g)
        kf, kt = model.local(q)
        v = np.concatenate([kf, kt], axis=1)
        for comps in ((0, 1), (2,), (3, 4), (5,)):
            den = float(np.sum(ref[:, comps] ** 2))
            if den > 1e-30:
                gains[gi, list(comps)] = float(np.sum(v[:, comps] * ref[:, comps])) / den
        if progress:
            progress(len(q))
    tab = LookupTables(geometry, L, tables, gaps, gains, airgap, spec,
                       key=model.geometry.key("tables", spec.as_dict(), model.field.spec.__dict__,
                                              airgap))
    tab.build_s, tab.build_workers = time.perf_counter() - t0, workers
    return tab


def table_entries(geometry, spec=None):
    """Number of coil positions ``build_tables`` evaluates (for progress bars)."""
    spec = spec or TableSpec()
    L = _layout(geometry, spec)
    m, c = L["m"] + 1, L["n_cross"] + 1
    sub = len(range(0, m, spec.gain_stride)) ** 2
    if spec.layers > 1:
        return spec.layers * (m * m + c * m + c * c)
    return m * m + c * m + c * c + spec.gain_airgaps * sub


def fold(u, v):
    """Fold coil positions (relative to the array centre) into ``0 <= v <= u``.

    Returns ``(uf, vf, mx, my, swap)``: folded coordinates and which of the
    mirror in x, mirror in y and diagonal swap were applied (booleans).
    """
    mx = u < 0
    my = v < 0
    au, av = np.abs(u), np.abs(v)
    swap = av > au
    return np.maximum(au, av), np.minimum(au, av), mx, my, swap


class LookupTables:
    """A table set and the real-time commutation that uses it.

    Use :func:`build_tables` to make one and :meth:`save` / :meth:`load` to
    keep it.
    """

    def __init__(self, geometry, layout, tables, gaps, gains, airgap, spec, key):
        self.geometry = geometry
        self.layout = L = layout
        self.tables = tables
        self.gaps = np.asarray(gaps, float)
        self.gains = np.asarray(gains, float)
        self.airgap = float(airgap)
        self.spec = spec
        self.key = key
        #: Wall-clock seconds and processes of the build (``None`` if unknown).
        self.build_s = None
        self.build_workers = 0
        # One flat array: a zero block, then interior, side, corner; then the same
        # with x and y components swapped (the diagonal fold costs no work then).
        nl = tables["interior"].shape[0]
        self.layers = nl
        blocks = [np.zeros((2, 2, 6)), tables["interior"][0], tables["side"][0],
                  tables["corner"][0]]
        self._off = np.cumsum([0] + [b.shape[0] * b.shape[1] for b in blocks])[:-1]
        self._ncol = np.array([b.shape[1] for b in blocks])
        self._nrow2 = np.array([b.shape[0] - 2 for b in blocks])
        self._ncol2 = self._ncol - 2
        per_layer = []
        for li in range(nl):
            lb = [np.zeros((2, 2, 6)), tables["interior"][li], tables["side"][li],
                  tables["corner"][li]]
            per_layer.append(np.concatenate([b.reshape(-1, 6) for b in lb]))
        self._layer_size = len(per_layer[0])
        flat = np.concatenate(per_layer)
        self._swap_off = len(flat)
        flat = np.concatenate([flat, flat[:, [1, 0, 2, 4, 3, 5]]])
        # Each row holds the four corners of its interpolation cell, so that one
        # gather serves the bilinear interpolation.
        ncol_row = np.concatenate([np.full(b.shape[0] * b.shape[1], b.shape[1])
                                   for b in blocks] * (2 * nl))
        idx = np.arange(len(flat))
        pad = np.concatenate([flat, np.zeros((int(ncol_row.max()) + 2, 6))])
        quad = np.concatenate([pad[idx], pad[idx + 1], pad[idx + ncol_row],
                               pad[idx + ncol_row + 1]], axis=1)
        if nl > 1:
            # 3D tables: each row also holds the step to the next airgap layer, so
            # that one gather serves the trilinear interpolation (float32 halves
            # the memory; the tables are accurate to far fewer digits).
            nxt = np.roll(quad, -self._layer_size, axis=0)
            last = np.zeros(len(quad), bool)
            for half in (0, self._swap_off):
                last[half + (nl - 1) * self._layer_size:half + nl * self._layer_size] = True
            nxt[last] = quad[last]
            quad = np.concatenate([quad, nxt - quad], axis=1).astype(np.float32)
        self._quad = quad
        co = geometry.coils
        self.centres = co.centres()
        self.com_m = geometry.com_magnet_frame()
        self.centre = geometry.magnets.centre
        self._cover = co.cover + co.bundle_height / 2
        self._inv_h = 1.0 / L["h"]
        self._inv_tau = 1.0 / L["tau"]
        self._ginv = 1.0 / (self.gaps[1] - self.gaps[0]) if len(self.gaps) > 1 else 0.0
        # Signs of the unfolding for code = mx + 2 my + 4 swap + 8 odd-parity.
        sm = L["s_mirror"]
        sg = np.empty((16, 6))
        for code in range(16):
            mx, my, sw, par = code & 1, (code >> 1) & 1, (code >> 2) & 1, (code >> 3) & 1
            common = sm ** (mx + my) * (-1.0) ** par
            ax, by = (-1.0) ** mx, (-1.0) ** my
            dt = ax * by * (-1.0) ** sw
            sg[code] = [common * ax, common * by, common, common * ax * dt, common * by * dt,
                        common * dt]
        self._signs = sg
        # Airgap gains resampled every 10 um for a nearest-entry look-up.
        self._gstep = 1e-5
        fine = np.arange(self.gaps[0], self.gaps[-1] + self._gstep / 2, self._gstep)
        self._gfine = np.stack([np.interp(fine, self.gaps, self.gains[:, c]) for c in range(6)],
                               axis=1)
        self._gmax = len(fine) - 1
        self._g_zero = -self._cover - self.gaps[0] + 0.5 * self._gstep
        self._g_scale = 1 / self._gstep

    # -- files --------------------------------------------------------------------------

    def save(self, path):
        """Write the tables to ``path`` (``.npz``)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, interior=self.tables["interior"], side=self.tables["side"],
                 corner=self.tables["corner"], gaps=self.gaps, gains=self.gains,
                 airgap=self.airgap, spec=np.array(repr(self.spec.as_dict())),
                 key=np.array(self.key), geometry=np.array(self.geometry.key()),
                 build_s=np.nan if self.build_s is None else self.build_s,
                 build_workers=self.build_workers)
        return path

    @classmethod
    def load(cls, path, geometry):
        """Read tables written by :meth:`save` for ``geometry``.

        Raises
        ------
        ValueError
            If the file was made for another geometry.
        """
        import ast

        with np.load(path) as f:
            if str(f["geometry"]) != geometry.key():
                raise ValueError(f"Tables in {str(path)!r} were built for another geometry")
            spec = TableSpec(**ast.literal_eval(str(f["spec"])))
            tables = {k: f[k].copy() for k in ("interior", "side", "corner")}
            tab = cls(geometry, _layout(geometry, spec), tables, f["gaps"].copy(),
                      f["gains"].copy(), float(f["airgap"]), spec, str(f["key"]))
            if "build_s" in f and np.isfinite(f["build_s"]):
                tab.build_s, tab.build_workers = float(f["build_s"]), int(f["build_workers"])
            return tab

    # -- coupling ------------------------------------------------------------------------

    def local(self, cm):
        """Table coupling ``(kf, kt')`` (..., 3) for coil centres ``cm`` (..., 3) in the
        magnet frame, including the airgap gain."""
        val = self._local6(cm)
        return val[..., :3], val[..., 3:]

    def _local6(self, cm):
        """``(kf, kt')`` side by side (..., 6)."""
        L = self.layout
        u = cm[..., 0] - self.centre[0]
        v = cm[..., 1] - self.centre[1]
        uf, vf, mx, my, sw = fold(u, v)
        a_in, m = L["a_in"], L["m"]
        pu = (uf - L["start"]) * self._inv_tau
        pv = (vf - L["start"]) * self._inv_tau
        ku = pu.astype(np.intp)  # pu, pv >= 0 after folding
        kv = pv.astype(np.intp)
        inner = uf < a_in
        corner = vf >= a_in
        region = (2 + corner - inner) * (uf < L["a_out"])
        cu = (uf - a_in) * self._inv_h
        r = cu + inner * ((pu - ku) * m - cu)
        fv = (pv - kv) * m
        q = fv + corner * ((vf - a_in) * self._inv_h - fv)
        ncol = self._ncol[region]
        i = np.minimum(r.astype(np.intp), self._nrow2[region])
        j = np.minimum(q.astype(np.intp), self._ncol2[region])
        t = r - i
        s = q - j
        ts = t * s
        w = np.empty(r.shape + (4,))
        w[..., 3] = ts
        w[..., 1] = s - ts
        w[..., 2] = t - ts
        w[..., 0] = 1 - s - w[..., 2]
        base = self._off[region] + i * ncol + j + sw * self._swap_off
        if self.layers > 1:
            gl = (-cm[..., 2] - self._cover - self.gaps[0]) * self._ginv
            gl = np.minimum(np.maximum(gl, 0.0), self.layers - 1 - 1e-9)
            li = gl.astype(np.intp)
            lam = (gl - li)[..., None]
            base = base + li * self._layer_size
            Q = np.take(self._quad, base, axis=0).reshape(base.shape + (8, 6))
            w8 = np.concatenate([w, w * lam], axis=-1).astype(np.float32)
            val = np.einsum("...k,...kc->...c", w8, Q)  # float32 throughout: fast
            par = (kv * ~corner + ku * inner) & 1
            code = mx + 2 * my + 4 * sw + 8 * par
            return val * np.take(self._signs, code, axis=0)
        Q = np.take(self._quad, base, axis=0).reshape(base.shape + (4, 6))
        val = np.einsum("...k,...kc->...c", w, Q)
        par = (kv * ~corner + ku * inner) & 1
        code = mx + 2 * my + 4 * sw + 8 * par
        gi = ((self._g_zero - cm[..., 2]) * self._g_scale).astype(np.intp)
        gi = np.minimum(np.maximum(gi, 0), self._gmax)
        val *= np.take(self._signs, code, axis=0)
        val *= np.take(self._gfine, gi, axis=0)
        return val

    def _columns(self, pose):
        """``K^T`` (n, 6) at ``pose``: the per-sample work of the commutation."""
        R = rotation_matrix(float(pose[3]), float(pose[4]), float(pose[5]))
        rw = self.centres - (float(pose[0]) + self.com_m[0], float(pose[1]) + self.com_m[1],
                             float(pose[2]) + self.com_m[2])
        cm = rw @ R + self.com_m
        val = self._local6(cm)
        kfw = val[:, :3] @ R.T
        # world torque: R kt' + (R r) x (R kf), with R r = rw the world arm
        a = rw[:, [1, 2, 0]] * kfw[:, [2, 0, 1]] - rw[:, [2, 0, 1]] * kfw[:, [1, 2, 0]]
        return np.concatenate([kfw, val[:, 3:] @ R.T + a], axis=1)

    def K(self, pose):
        """Coupling matrix (6, n) at ``pose`` from the tables."""
        return self._columns(pose).T

    def currents(self, pose, wrench):
        """Ampere-turns (n,) for ``wrench`` at ``pose`` by the pseudo-inverse (eq. 2.34).

        With 3D tables this is the compiled per-sample path of
        :mod:`host.actuator.fastpath` (the same arithmetic); otherwise numpy.
        """
        if self.layers > 1:
            from .fastpath import columns_3d, currents_from_columns

            Kt = columns_3d(np.asarray(pose, float), *self._fast_args())
            return currents_from_columns(Kt, np.asarray(wrench, float))
        return self.currents_numpy(pose, wrench)

    def currents_numpy(self, pose, wrench):
        """:meth:`currents` in numpy, the reference the compiled path is held to."""
        Kt = self.K(pose).T
        return Kt @ np.linalg.solve(Kt.T @ Kt, wrench)

    def _fast_args(self):
        if getattr(self, "_fast", None) is None:
            L = self.layout
            as_int = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
            self._fast = (
                np.ascontiguousarray(self.centres, float), np.asarray(self.com_m, float),
                np.asarray(self.centre, float), float(L["start"]), float(L["a_in"]),
                float(L["a_out"]), float(L["m"]), float(self._inv_tau), float(self._inv_h),
                as_int(self._off), as_int(self._ncol), as_int(self._nrow2), as_int(self._ncol2),
                int(self._swap_off), int(self._layer_size), int(self.layers), float(self._cover),
                float(self.gaps[0]), float(self._ginv), np.ascontiguousarray(self._quad),
                np.ascontiguousarray(self._signs, float))
        return self._fast

    def K_batch(self, poses):
        """Coupling matrices (P, 6, n) for poses (P, 6)."""
        poses = np.asarray(poses, float)
        R = rotation(poses[:, 3], poses[:, 4], poses[:, 5])  # (P, 3, 3)
        com_w = poses[:, :3] + self.com_m
        cm = self.com_m + np.einsum("pnj,pji->pni", self.centres[None] - com_w[:, None], R)
        kf, kt = self.local(cm)
        kt = kt + np.cross(cm - self.com_m, kf)
        KF = np.einsum("pij,pnj->pin", R, kf)
        KT = np.einsum("pij,pnj->pin", R, kt)
        return np.concatenate([KF, KT], axis=1)

    def currents_batch(self, poses, wrenches):
        """Ampere-turns (P, n) for wrenches (P, 6) at poses (P, 6)."""
        K = self.K_batch(poses)
        A = K @ np.transpose(K, (0, 2, 1))
        y = np.linalg.solve(A, np.asarray(wrenches, float)[..., None])
        return (np.transpose(K, (0, 2, 1)) @ y)[..., 0]
