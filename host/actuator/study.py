"""The default study of the actuator model: the figures of ``docs/actuator.md``.

Every function returns plain numbers and arrays; the figures are drawn by
``mlcms/plots/actuator.py`` (for ``mlcms actuator``) and the benchmark is
``mlcms bench actuator``.
"""

import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from contract.checks import check_bool, check_choice, check_int

from .allocation import LITZ, SOLID, min_max, pseudo_inverse
from .coupling import CouplingModel, condition_number
from .dynamics import GRAVITY, Simulation, step_metrics
from .emf import back_emf
from .field import FieldGrid, GridSpec, default_cache_dir
from .geometry import BARE_PLATFORM, prototype
from .reference import reference_model
from .tables import LookupTables, TableSpec, build_tables, table_entries
from .thermal import ThermalNetwork

__all__ = ["Settings", "Study", "workspace", "untilted_K"]


class _NoBar:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def untilted_K(model, pose):
    """``K`` (6, n) of ``model`` at a pose without tilt, through
    :meth:`CouplingModel.local` (every coil at one height: a 2D interpolation
    per filament layer, the same numbers as ``model.K``, faster)."""
    if any(float(a) != 0.0 for a in pose[3:]):
        raise ValueError(f"Pose must have no tilt, not {tuple(pose)!r}")
    _, cm = model.to_magnet_frame(pose)
    kf, kt = model.local(cm)
    kt = kt + np.cross(cm - model.com_m, kf)
    return np.concatenate([kf.T, kt.T])


def workspace(geometry, step, size=(0.200, 0.080)):
    """Platform positions (x, y) over the measured workspace of ch. 7.2
    (200 x 80 mm), centred on the coil array. Returns ``(xs, ys)``, m."""
    co, ma = geometry.coils, geometry.magnets
    cx = (co.counts[0] - 1) * co.pitch / 2 - ma.centre[0]
    cy = (co.counts[1] - 1) * co.pitch / 2 - ma.centre[1]
    nx = int(round(size[0] / step)) + 1
    ny = int(round(size[1] / step)) + 1
    return (cx + np.linspace(-size[0] / 2, size[0] / 2, nx),
            cy + np.linspace(-size[1] / 2, size[1] / 2, ny))


@dataclass
class Settings:
    """Resolution of a study run (``quick`` trades accuracy for time)."""

    grid: GridSpec
    tables: TableSpec
    gain_tables: TableSpec
    map_step: float
    sweep_step: float
    reference_step: float
    airgaps: tuple
    nominal: float
    timing_calls: int
    batch_poses: int
    long_stroke: float
    long_stroke_time: float

    @classmethod
    def make(cls, quick):
        if quick:
            return cls(grid=GridSpec(spacing_xy=0.002, spacing_z=0.001),
                       tables=TableSpec(spacing=0.002, layers=6),
                       gain_tables=TableSpec(spacing=0.002),
                       map_step=0.02, sweep_step=0.04, reference_step=0.04,
                       airgaps=(0.001, 0.002), nominal=0.001,
                       timing_calls=2000, batch_poses=500, long_stroke=0.16 / 3,
                       long_stroke_time=0.6)
        return cls(grid=GridSpec(), tables=TableSpec(spacing=0.0005, layers=6),
                   gain_tables=TableSpec(spacing=0.0005),
                   map_step=0.004, sweep_step=0.01, reference_step=0.02,
                   airgaps=(0.001, 0.00125, 0.0015, 0.00175, 0.002), nominal=0.001,
                   timing_calls=20000, batch_poses=2000, long_stroke=0.16, long_stroke_time=2.0)


class Study:
    """Model, tables and the study's computations.

    Parameters
    ----------
    quick : bool
    geometry : Geometry or None
    cache_dir : path or None
        Field grids and built tables are kept here (``build/actuator/cache``).
    progress : callable(total, desc) -> context with ``update(n)``, or None
    workers : int
        Processes for building tables (forked).
    """

    def __init__(self, quick=False, geometry=None, cache_dir=None, progress=None, workers=1):
        self.quick = check_bool(quick, "Quick")
        self.settings = s = Settings.make(quick)
        self.geometry = geometry or prototype()
        self.cache_dir = Path(cache_dir) if cache_dir else default_cache_dir()
        self.progress = progress
        self.workers = check_int(workers, "Workers", minimum=1)
        t = time.perf_counter()
        with self._bar(None, "field grid (planes)") as bar:
            self.field = FieldGrid(self.geometry, s.grid, cache_dir=self.cache_dir,
                                   progress=bar.update if bar is not None else None)
        #: seconds to build (or load) the field grid
        self.field_s = time.perf_counter() - t
        self.model = CouplingModel(self.geometry, self.field)
        self._tables = {}
        self._reference = {}

    def _bar(self, total, desc):
        """A progress context from ``progress`` (or a do-nothing one)."""
        if self.progress:
            return self.progress(total, desc)
        return _NoBar()

    def tables(self, which="production"):
        """The 3D (``"production"``) or z-gain (``"gain"``) table set, built once
        and kept under the cache directory (with the time the build took,
        ``build_s``)."""
        check_choice(which, "Table set", ("production", "gain"))
        if which in self._tables:
            return self._tables[which]
        spec = self.settings.tables if which == "production" else self.settings.gain_tables
        key = self.geometry.key("tables", spec.as_dict(), self.settings.grid.__dict__)
        path = self.cache_dir / f"tables-{key}.npz"
        if path.exists():
            tab = LookupTables.load(path, self.geometry)
        else:
            total = table_entries(self.geometry, spec)
            with self._bar(total, f"tables ({which}, {self.workers} processes)") as bar:
                tab = build_tables(self.model, spec, workers=self.workers,
                                   progress=bar.update if bar is not None else None)
            tmp = tab.save(path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz"))
            os.replace(tmp, path)
        self._tables[which] = tab
        return tab

    def reference(self, airgaps):
        """The independent continuous-winding reference for coils at ``airgaps``
        (:func:`host.actuator.reference.reference_model`; exact field planes on
        a 1 mm lattice, 2 mm with ``quick``), kept under the cache directory."""
        key = tuple(round(float(g), 9) for g in airgaps)
        if self._reference.get(key) is None:
            with self._bar(None, "reference field (planes)") as bar:
                self._reference[key] = reference_model(
                    self.geometry, key, spacing_xy=0.002 if self.quick else 0.001,
                    cache_dir=self.cache_dir, progress=bar.update if bar is not None else None)
        return self._reference[key]

    # -- accuracy -----------------------------------------------------------------------

    def accuracy(self, tables, step, airgaps, wrench=(50.0, 50.0, 50.0, 0.0, 0.0, 0.0),
                 plant=None, desc="accuracy"):
        """Realised wrench when the table currents drive ``plant`` (default the
        direct model; :meth:`reference` for the error against physics).

        Returns dict with ``xs, ys, airgaps`` and ``realised`` (G, X, Y, 6), plus
        the force error in percent of the commanded force per axis and the
        torque error in N m.
        """
        plant = plant or self.model
        xs, ys = workspace(self.geometry, step)
        w = np.asarray(wrench, float)
        out = np.empty((len(airgaps), len(xs), len(ys), 6))
        poses = [(x, y, g, 0.0, 0.0, 0.0) for g in airgaps for x in xs for y in ys]
        flat = out.reshape(-1, 6)
        with self._bar(len(poses), desc) as bar:
            for k, pose in enumerate(poses):
                flat[k] = untilted_K(plant, pose) @ tables.currents(pose, w)
                if bar is not None:
                    bar.update(1)
        fcmd = np.abs(w[:3]).max()
        ferr = (out[..., :3] - w[:3]) / fcmd * 100
        terr = out[..., 3:] - w[3:]
        return dict(xs=xs, ys=ys, airgaps=np.asarray(airgaps), realised=out,
                    peak_force_error_pct=float(np.abs(ferr).max()),
                    rms_force_error_pct=float(np.sqrt(np.mean(ferr ** 2))),
                    peak_torque_error_nm=float(np.abs(terr).max()))

    def coil_error(self, tables, airgap, extent=2.0, step=None):
        """One coil moved under the array from the centre to beyond the top-right
        corner (fig. 2.7-like): direct ``K_F`` and the table's, (X, Y, 3) each."""
        ma = self.geometry.magnets
        tau = ma.pole_pitch
        step = step or (tau / 20 if self.quick else tau / 40)
        A = (ma.poles[0] - 1) / 2 * tau
        us = np.arange(A - 3 * tau, A + extent * tau + 1e-12, step)
        U, V = np.meshgrid(us, us, indexing="ij")
        co = self.geometry.coils
        z = -(airgap + co.cover + co.bundle_height / 2)
        cm = np.stack([U.ravel() + ma.centre[0], V.ravel() + ma.centre[1],
                       np.full(U.size, z)], axis=1)
        kf, _ = self.model.local(cm)
        kft, _ = tables.local(cm)
        return dict(u=us, direct=kf.reshape(U.shape + (3,)), table=kft.reshape(U.shape + (3,)))

    def condition(self, step, airgap):
        """Condition number of the direct ``K`` over the workspace (X, Y)."""
        xs, ys = workspace(self.geometry, step)
        c = np.empty((len(xs), len(ys)))
        with self._bar(c.size, "condition number") as bar:
            for i, x in enumerate(xs):
                for j, y in enumerate(ys):
                    c[i, j] = condition_number(untilted_K(self.model, (x, y, airgap, 0, 0, 0)))
                if bar is not None:
                    bar.update(len(ys))
        return dict(xs=xs, ys=ys, cond=c, max=float(c.max()))

    def back_emf_peaks(self, airgaps=(0.001, 0.002), turns=(684, 240)):
        """Peak back-EMF (V) of one coil moving at 1 m/s in x anywhere over one
        pole pitch around the array centre (ch. 7.1.4), per airgap and turns:
        ``{airgap_mm: {turns: V}}``."""
        ma, co = self.geometry.magnets, self.geometry.coils
        u = np.linspace(-ma.pole_pitch / 2, ma.pole_pitch / 2, 21)
        U, V = np.meshgrid(u, u, indexing="ij")
        out = {}
        for gap in airgaps:
            c = np.stack([U.ravel() + ma.centre[0], V.ravel() + ma.centre[1],
                          np.full(U.size, -(gap + co.cover + co.bundle_height / 2))], axis=1)
            kf, _ = self.model.local(c)
            K = np.zeros((6, len(c)))
            K[:3] = kf.T
            out[round(gap * 1e3, 3)] = {n: float(np.abs(back_emf(K, [1, 0, 0, 0, 0, 0], n)).max())
                                        for n in turns}
        return out

    # -- allocation and thermal ---------------------------------------------------------

    def allocation(self, step, airgap, lift=None):
        """Levitation at the worst-case position: pseudo-inverse against min-max.

        ``lift`` defaults to the platform weight rounded up as in ch. 7.3
        (210 N for 20.5 kg). The worst case is the workspace position where the
        pseudo-inverse needs the largest coil current.
        """
        m = self.geometry.platform.mass
        lift = lift if lift is not None else float(np.ceil(m * GRAVITY / 10) * 10)
        w = np.array([0, 0, lift, 0, 0, 0.0])
        xs, ys = workspace(self.geometry, step)
        best = None
        with self._bar(len(xs) * len(ys), "allocation") as bar:
            for x in xs:
                for y in ys:
                    pose = (x, y, airgap, 0, 0, 0)
                    K = untilted_K(self.model, pose)
                    i = pseudo_inverse(K, w)
                    peak = np.abs(i).max()
                    if best is None or peak > best[0]:
                        best = (peak, pose, K, i)
                if bar is not None:
                    bar.update(len(ys))
        peak, pose, K, i2 = best
        ii = min_max(K, w)
        res = {"pose": pose, "lift_n": lift}
        net = ThermalNetwork()
        for name, i in (("pinv", i2), ("minmax", ii)):
            res[name] = dict(
                currents_at=i, peak_at=float(np.abs(i).max()),
                peak_litz_a=float(LITZ.current(np.abs(i).max())),
                residual=float(np.abs(K @ i - w).max()),
                dissipation_solid_w=float(SOLID.dissipation(i).sum()),
                peak_coil_w_litz=float(LITZ.dissipation(i).max()),
                hotspot_litz_c=net.solve(float(LITZ.dissipation(i).max()))["T_hot"])
        return res

    # -- timing ----------------------------------------------------------------------------

    def timing(self, tables, calls):
        """One commutation (99 coils: pose -> K -> pseudo-inverse) on this core.

        Returns ``(cpu_us, wall_us)``: medians over ``calls`` calls of the
        thread's CPU time and of the wall-clock time. On a shared machine the
        wall clock also counts the time other processes held the core; the CPU
        time is the cost of the computation itself.
        """
        rng = np.random.default_rng(0)
        xs, ys = workspace(self.geometry, 0.01)
        poses = np.stack([rng.uniform(xs[0], xs[-1], 64), rng.uniform(ys[0], ys[-1], 64),
                          rng.uniform(0.001, 0.002, 64), rng.uniform(-1e-3, 1e-3, 64),
                          rng.uniform(-1e-3, 1e-3, 64), rng.uniform(-0.02, 0.02, 64)], axis=1)
        w = np.array([10.0, -5.0, 201.0, 0.1, -0.2, 0.05])
        for p in poses[:8]:
            tables.currents(p, w)
        cpu = np.empty(calls)
        wall = np.empty(calls)
        tclock, wclock = time.thread_time_ns, time.perf_counter_ns
        for k in range(calls):
            p = poses[k & 63]
            c0, w0 = tclock(), wclock()
            tables.currents(p, w)
            cpu[k] = tclock() - c0
            wall[k] = wclock() - w0
        return float(np.median(cpu) / 1e3), float(np.median(wall) / 1e3)

    def batch_rate(self, tables, n):
        """Poses per second through the batch commutation."""
        rng = np.random.default_rng(1)
        xs, ys = workspace(self.geometry, 0.01)
        poses = np.stack([rng.uniform(xs[0], xs[-1], n), rng.uniform(ys[0], ys[-1], n),
                          rng.uniform(0.001, 0.002, n), np.zeros(n), np.zeros(n),
                          np.zeros(n)], axis=1)
        w = np.tile([10.0, -5.0, 201.0, 0.1, -0.2, 0.05], (n, 1))
        tables.currents_batch(poses[:10], w[:10])
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            tables.currents_batch(poses, w)
            best = min(best, time.perf_counter() - t0)
        return float(n / best)

    # -- simulation --------------------------------------------------------------------

    def start_pose(self, airgap=0.001):
        """The set-point of the thesis' auto-alignment run (ch. 7.4.2): x = 5.5 mm,
        y = 14 mm, no tilt; a position without mirror symmetry in the coil array."""
        return np.array([0.0055, 0.014, airgap, 0, 0, 0])

    def toleranced_plant(self, sigma=(1e-4, 1e-4, 5e-5), seed=7):
        """The direct model with every coil displaced by a random offset (std
        ``sigma`` in x, y, z, m): the coil-placement part of the error sources
        the thesis lists in ch. 7.2 (height std 52 um there)."""
        plant = CouplingModel(self.geometry, self.field)
        rng = np.random.default_rng(seed)
        plant.centres = plant.centres + rng.normal(0, 1, plant.centres.shape) * np.asarray(sigma)
        return plant

    def _run(self, sim, ref, duration, start, desc):
        with self._bar(int(round(duration / sim.Ts)), desc) as bar:
            return sim.run(ref, duration, start, progress=bar.update if bar is not None else None)

    def bare_geometry(self):
        """This geometry with the bare platform of ch. 7.4.3 (13.7 kg,
        0.2 / 0.2 / 0.4 kg m^2): the configuration of the closed-loop tests."""
        return replace(self.geometry, platform=replace(
            BARE_PLATFORM, com_height=self.geometry.platform.com_height))

    def step_response(self, tables, size=1e-4, duration=None, t_step=None, plant=None):
        """0.1 mm step in x at 1 mm airgap, 25 N feedback limit, bare platform
        (ch. 7.4.3); the platform levitates from rest at the set-point first."""
        t_step = (0.15 if self.quick else 0.25) if t_step is None else t_step
        duration = (t_step + 0.3 if self.quick else t_step + 0.5) if duration is None else duration
        x0 = self.start_pose()
        sim = Simulation(self.bare_geometry(), plant or self.model, tables, force_limit=25.0)

        def ref(t):
            r = x0.copy()
            if t >= t_step:
                r[0] += size
            return r

        res = self._run(sim, ref, duration, x0,
                        "step response" + (" (coil tolerances)" if plant else ""))
        res["metrics"] = step_metrics(res, 0, t_step)
        res["t_step"] = t_step
        res["k_evaluations"] = sim.k_evaluations
        return res

    def levitation(self, tables, duration=0.3):
        """Static levitation at 1 mm airgap, starting 0.2 mm low, bare platform
        (the sensors of ch. 7.4.3)."""
        x0 = self.start_pose()
        start = x0.copy()
        start[2] -= 0.0002
        sim = Simulation(self.bare_geometry(), self.model, tables)
        res = self._run(sim, lambda t: x0, duration, start, "levitation")
        res["final_error"] = res["pose"][-1] - x0
        return res

    def long_stroke(self, tables, distance=None, move_time=None):
        """Move in x over ``distance`` with a smooth (7th-order) profile, the
        levitated 20.5 kg (platform and manipulator, ch. 7.5)."""
        s = self.settings
        distance = s.long_stroke if distance is None else distance
        move_time = s.long_stroke_time if move_time is None else move_time
        x0 = self.start_pose()
        xs, _ = workspace(self.geometry, 0.01)
        x0[0] = 0.5 * (xs[0] + xs[-1]) - distance / 2  # centred in the workspace
        sim = Simulation(self.geometry, self.model, tables)
        t0 = 0.05

        def ref(t):
            r = x0.copy()
            q = np.clip((t - t0) / move_time, 0.0, 1.0)
            r[0] += distance * (35 * q ** 4 - 84 * q ** 5 + 70 * q ** 6 - 20 * q ** 7)
            return r

        res = self._run(sim, ref, move_time + 0.3, x0, "long stroke")
        err = res["reference"] - res["pose"]
        res["peak_error"] = np.abs(err).max(axis=0)
        res["k_evaluations"] = sim.k_evaluations
        return res
