"""The default study of the actuator model: the figures of ``docs/actuator.md``.

Every function returns plain numbers and arrays; plotting lives in
``mlcms actuator`` and the benchmark in ``mlcms bench actuator``.
"""

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .allocation import LITZ, SOLID, min_max, pseudo_inverse
from .coupling import CouplingModel, condition_number
from .dynamics import GRAVITY, Simulation, step_metrics
from .field import FieldGrid, GridSpec, default_cache_dir
from .geometry import prototype
from .tables import LookupTables, TableSpec, build_tables, table_entries
from .thermal import ThermalNetwork

__all__ = ["Settings", "Study", "workspace"]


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
                       map_step=0.02, sweep_step=0.04, airgaps=(0.001, 0.002), nominal=0.001,
                       timing_calls=2000, batch_poses=500, long_stroke=0.16 / 3,
                       long_stroke_time=0.6)
        return cls(grid=GridSpec(), tables=TableSpec(spacing=0.0005, layers=6),
                   gain_tables=TableSpec(spacing=0.0005),
                   map_step=0.004, sweep_step=0.01,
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
    """

    def __init__(self, quick=False, geometry=None, cache_dir=None, progress=None):
        self.quick = quick
        self.settings = s = Settings.make(quick)
        self.geometry = geometry or prototype()
        self.cache_dir = Path(cache_dir) if cache_dir else default_cache_dir()
        self.progress = progress
        t = time.perf_counter()
        self.field = FieldGrid(self.geometry, s.grid, cache_dir=self.cache_dir)
        self.field_s = time.perf_counter() - t
        self.model = CouplingModel(self.geometry, self.field)
        self._tables = {}

    def tables(self, which="production", rebuild=False, workers=1):
        """The 3D (``"production"``) or z-gain (``"gain"``) table set, built once
        and kept under the cache directory. Sets ``build_s`` when it builds."""
        if which in self._tables and not rebuild:
            return self._tables[which]
        spec = self.settings.tables if which == "production" else self.settings.gain_tables
        key = self.geometry.key("tables", spec.as_dict(), self.settings.grid.__dict__)
        path = self.cache_dir / f"tables-{key}.npz"
        if path.exists() and not rebuild:
            tab = LookupTables.load(path, self.geometry)
            tab.build_s = None
        else:
            total = table_entries(self.geometry, spec)
            t = time.perf_counter()
            if self.progress:
                with self.progress(total, f"tables ({which})") as bar:
                    tab = build_tables(self.model, spec, progress=bar.update, workers=workers)
            else:
                tab = build_tables(self.model, spec, workers=workers)
            tab.build_s = time.perf_counter() - t
            tmp = tab.save(path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz"))
            os.replace(tmp, path)
        self._tables[which] = tab
        return tab

    # -- accuracy -----------------------------------------------------------------------

    def accuracy(self, tables, step, airgaps, wrench=(50.0, 50.0, 50.0, 0.0, 0.0, 0.0)):
        """Realised wrench when the table currents drive the direct model.

        Returns dict with ``xs, ys, airgaps`` and ``realised`` (G, X, Y, 6), plus
        the force error in percent of the commanded force per axis and the
        torque error in N m.
        """
        xs, ys = workspace(self.geometry, step)
        w = np.asarray(wrench, float)
        out = np.empty((len(airgaps), len(xs), len(ys), 6))
        poses = [(x, y, g, 0.0, 0.0, 0.0) for g in airgaps for x in xs for y in ys]
        bar = self.progress(len(poses), "accuracy") if self.progress else None
        flat = out.reshape(-1, 6)
        for k, pose in enumerate(poses):
            flat[k] = self.model.K(pose) @ tables.currents(pose, w)
            if bar:
                bar.update(1)
        if bar:
            bar.close()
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
        c = np.array([[condition_number(self.model.K((x, y, airgap, 0, 0, 0))) for y in ys]
                      for x in xs])
        return dict(xs=xs, ys=ys, cond=c, max=float(c.max()))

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
        for x in xs:
            for y in ys:
                pose = (x, y, airgap, 0, 0, 0)
                K = self.model.K(pose)
                i = pseudo_inverse(K, w)
                peak = np.abs(i).max()
                if best is None or peak > best[0]:
                    best = (peak, pose, K, i)
        peak, pose, K, i2 = best
        ii = min_max(K, w)
        res = {"pose": pose, "lift_n": lift}
        net = ThermalNetwork()
        for name, i in (("pinv", i2), ("minmax", ii)):
            res[name] = dict(
                currents_at=i, peak_at=float(np.abs(i).max()),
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

    def step_response(self, tables, size=1e-4, duration=None, t_step=None, plant=None):
        """0.1 mm step in x at 1 mm airgap, 25 N feedback limit (ch. 7.4.3); the
        platform levitates from rest at the set-point first."""
        t_step = (0.15 if self.quick else 0.25) if t_step is None else t_step
        duration = (t_step + 0.3 if self.quick else t_step + 0.5) if duration is None else duration
        x0 = self.start_pose()
        sim = Simulation(self.geometry, plant or self.model, tables, force_limit=25.0)

        def ref(t):
            r = x0.copy()
            if t >= t_step:
                r[0] += size
            return r

        res = sim.run(ref, duration, x0)
        res["metrics"] = step_metrics(res, 0, t_step)
        res["t_step"] = t_step
        res["k_evaluations"] = sim.k_evaluations
        return res

    def levitation(self, tables, duration=0.3):
        """Static levitation at 1 mm airgap, starting 0.2 mm low."""
        x0 = self.start_pose()
        start = x0.copy()
        start[2] -= 0.0002
        sim = Simulation(self.geometry, self.model, tables)
        res = sim.run(lambda t: x0, duration, start)
        res["final_error"] = res["pose"][-1] - x0
        return res

    def long_stroke(self, tables, distance=None, move_time=None):
        """Move in x over ``distance`` with a smooth (7th-order) profile."""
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

        res = sim.run(ref, move_time + 0.3, x0)
        err = res["reference"] - res["pose"]
        res["peak_error"] = np.abs(err).max(axis=0)
        res["k_evaluations"] = sim.k_evaluations
        return res
