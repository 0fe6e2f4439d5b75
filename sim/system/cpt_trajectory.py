"""The long-stroke platform trajectory from the planar actuator's 6-DOF simulation.

The CPT scenario (``host/cpt/scenario.py``) moves the platform along its
reference profile (5 mm -> 41.5 mm and back, each stroke 0.6 s with a
sinusoidal acceleration); the platform it carries would follow that
reference with the tracking error of its controller. :func:`simulate` runs
the actuator's closed loop (``host/actuator/dynamics.py``: 6-DOF rigid body,
the levitated 20.5 kg, PD per DOF at 10 Hz without feed-forward, currents
from the 3D look-up tables one sample late, the direct model as plant) with
the scenario's x as its set-point, and writes the simulated x(t) to a JSON
file that ``sim/system/cpt_bench.py`` takes as its ``trajectory`` param.

The actuator frame: the scenario's x is the platform's x in it (the same
number); y is the actuator's set-point of ch. 7.4.2 (14 mm, an
assumption: the scenario's y is the CPT layout's, 0 there), the airgap
1 mm, no tilt. The selector only reads x.

:func:`host_run` is the host-only scenario on a given trajectory: the loads
(the beam's schedule does not depend on the platform), the selector model
fed with the trajectory's position codes and the host bus, as
:func:`host.cpt.scenario.run` does them, so the bench's checks hold the
gateware to the host models on the same x(t).

Commands (progress on stderr)::

    .venv/bin/python -m sim.system.cpt_trajectory [--quick] [--out build/system-cpt/trajectory-6dof.json]
    .venv/bin/python -m sim.system.cpt_trajectory --bench [--quick]   # then the levels bench on it

:func:`measure_six_dof` is the second as a function (for ``mlcms bench``).
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from contract.checks import check_bool, check_real

__all__ = ["DEFAULT_PATH", "default_path", "simulate", "load", "host_run", "crossing", "measure_six_dof"]

ROOT = Path(__file__).resolve().parents[2]
#: Where :func:`simulate` writes by default (the bench's ``trajectory`` param).
DEFAULT_PATH = ROOT / "build" / "system-cpt" / "trajectory-6dof.json"


def crossing(t, x, level, rising):
    """First time (s) ``x`` crosses ``level`` (m) upwards (``rising``) or
    downwards, linear between samples; ``None`` if it never does."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    d = x - level
    idx = np.nonzero((d[:-1] < 0) & (d[1:] >= 0) if rising else (d[:-1] > 0) & (d[1:] <= 0))[0]
    if not len(idx):
        return None
    i = int(idx[0])
    return float(t[i] + (t[i + 1] - t[i]) * (0 - d[i]) / (d[i + 1] - d[i]))


def simulate(path=DEFAULT_PATH, quick=False, y=0.014, airgap=0.001, progress=True, cache_dir=None):
    """The 6-DOF simulation of the scenario's stroke; writes and returns the trajectory.

    Parameters
    ----------
    path : path or None
        JSON file to write (its folder is made); ``None``: not written.
    quick : bool
        The study's quick tables (2 mm) instead of the production 0.5 mm set.
    y, airgap : float, m
        Where in the actuator's frame the stroke runs.
    progress : bool
        Progress bars on stderr (table build, simulation).
    cache_dir : path or None
        The actuator's cache (default ``build/actuator/cache``, where
        ``mlcms actuator`` keeps its field grid and tables): tables there are
        loaded, missing ones built (about 15 min for the production set).

    Returns
    -------
    dict: ``t_s`` (the simulated pose's times, s), ``x_m`` (its x, m),
    ``x_ref_m`` (the scenario's x at those times), run figures.
    """
    from host.actuator.dynamics import Simulation
    from host.actuator.study import Study
    from host.cpt.scenario import HANDOVER_X, Scenario, run

    check_bool(quick, "Quick")
    check_real(y, "Y")
    check_real(airgap, "Airgap", minimum=0, above=True)
    cpu, wall = time.process_time(), time.perf_counter()

    def bar(total, desc):
        from mlcms.progress import bar as _bar
        return _bar(total, desc, enabled=progress)

    def say(text):
        if progress:
            print(f"cpt_trajectory: {text}", file=sys.stderr, flush=True)

    s = Scenario()
    say("the host scenario's reference")
    ref_run = run(s)
    ts = np.arange(len(ref_run.x)) * s.dt
    xs = np.asarray(ref_run.x, float)
    say(f"{'quick' if quick else 'production'} field grid and tables from build/actuator/cache, "
        "built if missing (docs/actuator.md, this machine: 932 s for the production tables, "
        "4 min for the whole quick study)")
    study = Study(quick=quick, cache_dir=cache_dir, progress=bar, workers=min(2, os.cpu_count() or 1))
    tables = study.tables("production")
    prep_cpu = time.process_time() - cpu
    sim = Simulation(study.geometry, study.model, tables)
    start = np.array([xs[0], y, airgap, 0.0, 0.0, 0.0])

    def reference(t):
        r = start.copy()
        r[0] = np.interp(t, ts, xs)
        return r

    duration = len(xs) * s.dt
    n = int(round(duration / sim.Ts))
    with bar(n, "6-DOF long stroke") as b:
        res = sim.run(reference, duration, start, progress=b.update if progress else None)
    # pose[k] is the state after sample k's integration: at (k + 1) Ts
    t = np.concatenate([[0.0], res["t"] + sim.Ts])
    x = np.concatenate([[start[0]], res["pose"][:, 0]])
    x_ref = np.interp(t, ts, xs)
    err = x_ref - x
    pose_err = np.abs(np.array([reference(tt) for tt in t[1:]]) - res["pose"]).max(axis=0)
    out = {
        "t_s": [round(float(v), 9) for v in t],
        "x_m": [float(v) for v in x],
        "x_ref_m": [float(v) for v in x_ref],
        "quick": quick, "y_m": y, "airgap_m": airgap,
        "mass_kg": study.geometry.platform.mass, "Ts_s": sim.Ts,
        "peak_x_error_um": float(np.abs(err).max() * 1e6),
        "peak_pose_error": [float(v) for v in pose_err],
        "peak_current_at": float(res["currents"].max()),
        "k_evaluations": sim.k_evaluations,
        "prepare_cpu_s": prep_cpu,
        "simulate_cpu_s": time.process_time() - cpu - prep_cpu,
        "wall_s": time.perf_counter() - wall,
    }
    # where the selector hands over: the 12.5 mm boundary +- half the dead zone
    for name, level, rising in (("cross_right", HANDOVER_X + s.dead_zone / 2, True),
                                ("cross_left", HANDOVER_X - s.dead_zone / 2, False)):
        tr, tsim = crossing(t, x_ref, level, rising), crossing(t, x, level, rising)
        out[name] = {"level_m": level, "reference_s": tr, "simulated_s": tsim,
                     "lag_ms": None if tr is None or tsim is None else (tsim - tr) * 1e3,
                     "error_um": float(np.interp(tr, t, err) * 1e6) if tr is not None else None,
                     "speed_m_s": float(np.interp(tr, t[1:], np.diff(x_ref) / np.diff(t)))
                     if tr is not None else None}
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(out))
        os.replace(tmp, path)
        say(f"wrote {path}")
    return out


def load(path):
    """``(t, x)`` arrays (s, m) of a trajectory file written by :func:`simulate`."""
    d = json.loads(Path(path).read_text())
    t, x = np.asarray(d["t_s"], float), np.asarray(d["x_m"], float)
    if t.ndim != 1 or t.shape != x.shape or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise ValueError(f"Trajectory must have increasing times and one x per time, not {path!r}")
    return t, x


def host_run(scenario, receiver, t, x, reference=None):
    """The host-only scenario with the platform on ``(t, x)`` instead of its reference.

    The loads are :func:`host.cpt.scenario.run`'s (the beam keeps its
    schedule); the selector model takes the trajectory's position code every
    sample and the host bus (:func:`host.cpt.bus.simulate_bus`, the ideal
    comparator) runs on its primaries and the coupling at the trajectory's x.
    ``reference``: ``run(scenario, receiver)`` if already run. Returns a
    :class:`host.cpt.scenario.ScenarioResult`.
    """
    from host.cpt.bus import simulate_bus
    from host.cpt.scenario import ScenarioResult, coupling_map, run
    from host.cpt.selector import PrimarySelector, position_code, thesis_layout

    s = scenario
    if s.buffer_model:
        raise ValueError("Scenario must use the ideal comparator (buffer_model False), not True")
    ref = run(s, receiver) if reference is None else reference
    n = len(ref.x)
    ts = np.arange(n) * s.dt
    xs = np.interp(ts, t, x)
    loads = np.asarray(ref.bus.p_load, float)
    layout = thesis_layout(lsb=s.lsb)
    zone = 2 * int(round(s.dead_zone / s.lsb / 2))
    selector = PrimarySelector(layout, zone, s.dead_cycles, s.mode_lead)
    active = np.full(n, -1, dtype=int)
    for i in range(n):
        en, _ = selector.step(True, position_code(float(xs[i]), s.lsb), 0)
        active[i] = en.bit_length() - 1 if en else -1
    centres = [((r[0] + r[1]) / 2 * s.lsb, (r[2] + r[3]) / 2 * s.lsb) for r in layout]

    def coupling(tt, idx):
        i = min(int(round(tt / s.dt)), n - 1)
        cx, cy = centres[idx]
        return coupling_map(s, float(xs[i]) - cx, 0.0 - cy)

    bus = simulate_bus(n * s.dt, s.dt, lambda tt: loads[min(int(round(tt / s.dt)), n - 1)],
                       capacitance=s.capacitance, v0=s.v_start, v_low=s.v_low, v_high=s.v_high,
                       receiver=receiver, primary=lambda i, tt: int(active[min(i, n - 1)]),
                       coupling=coupling)
    handovers, windows = [], []
    for i in np.nonzero((active[:-1] >= 0) & (active[1:] < 0))[0]:
        on = np.nonzero(active[i + 1:] >= 0)[0]
        j = i + 1 + (on[0] if len(on) else n - i - 2)
        handovers.append((float(bus.v[i]), float(np.min(bus.v[i:j + 1]))))
        windows.append((int(i + 1), int(j)))
    return ScenarioResult(s, bus.t, xs, ref.beam_accel, bus, handovers, windows)


def default_path(quick=False):
    """:data:`DEFAULT_PATH`, or ``trajectory-6dof-quick.json`` beside it for ``quick``."""
    return DEFAULT_PATH.with_name("trajectory-6dof-quick.json") if quick else DEFAULT_PATH


def measure_six_dof(out_dir=None, quick=False, manipulator=None, progress=True, fresh=False, path=None):
    """The levels bench on the 6-DOF trajectory: the figures to compare.

    The trajectory is ``path`` (default :func:`default_path`) if it is there
    and ``fresh`` is false, else :func:`simulate` writes it there. Then one run of the bench (``sim.system.cpt_levels.run_levels``,
    compile cached in ``build/sim``) with it as ``trajectory``.

    Returns
    -------
    dict: ``handovers`` (each with ``reference_s``: the host-only scenario on
    its profile, ``host_s``: the host models on the 6-DOF x, ``bench_s``: the
    gateware; ``host_lag_ms`` = ``host_s - reference_s``, the 6-DOF tracking
    lag on the selector's 50 us grid), the trajectory's crossings
    (``cross_right``, ``cross_left``), bus minima, ``failed`` (the bench's
    failed checks: empty when it passed).
    """
    import threading

    from sim.system.cpt_levels import run_levels

    out_dir = Path(out_dir) if out_dir else ROOT / "build" / "system-cpt-6dof"
    path = Path(path) if path else default_path(quick)
    if fresh or not path.exists():
        traj = simulate(path, quick=quick, progress=progress)
    else:
        traj = json.loads(path.read_text())
        if progress:
            print(f"cpt_trajectory: the 6-DOF trajectory from {path}", file=sys.stderr, flush=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    prog = out_dir / "progress.txt"
    prog.write_text("")
    stop = threading.Event()

    def follow():
        from mlcms.progress import bar
        with bar(None, "levels bench (real-time samples)", enabled=progress) as b:
            done = 0
            while not stop.wait(2.0):
                lines = prog.read_text().split()
                if len(lines) >= 2:
                    n, total = int(lines[-2]), int(lines[-1])
                    b.total = total
                    b.update(n - done)
                    done = n

    watcher = threading.Thread(target=follow, daemon=True)
    watcher.start()
    params = {"trajectory": str(path.resolve()), "progress": str(prog.resolve())}
    if manipulator is not None:
        params["manipulator"] = manipulator
    try:
        try:
            r = run_levels(out_dir, **params)
        except AssertionError:
            r = json.loads((out_dir / "cpt-levels.json").read_text())
    finally:
        stop.set()
        watcher.join()
    keys = ("handovers", "min_bus_v", "host_min_bus_v", "reference_min_bus_v", "handover_drops_v",
            "host_handover_drops_v", "reference_handover_drops_v", "lag_bound_ms", "failed",
            "wall_s", "sim_ms")
    out = {k: r[k] for k in keys}
    out.update({k: traj[k] for k in ("cross_right", "cross_left", "peak_x_error_um", "quick")})
    if "manipulator" in r:
        out["manipulator"] = {k: v for k, v in r["manipulator"].items() if k != "updates"}
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m sim.system.cpt_trajectory",
                                description="The CPT long stroke from the actuator's 6-DOF simulation.")
    p.add_argument("--quick", action="store_true", help="the study's quick (2 mm) tables")
    p.add_argument("--out", default=None,
                   help=f"JSON file (default {DEFAULT_PATH}, with --quick trajectory-6dof-quick.json beside it)")
    p.add_argument("--bench", action="store_true",
                   help="then run the levels bench on it (the trajectory file reused if there), "
                        "with the manipulator's beam over the link")
    args = p.parse_args(argv)
    out = Path(args.out) if args.out else default_path(args.quick)
    if out.is_dir():
        p.error(f"--out must be a file, not the folder {str(out)!r}")
    if args.bench:
        print(json.dumps(measure_six_dof(quick=args.quick, manipulator={}, path=out), indent=1))
        return
    r = simulate(out, quick=args.quick)
    print(json.dumps({k: v for k, v in r.items() if k not in ("t_s", "x_m", "x_ref_m")}, indent=1))


if __name__ == "__main__":
    main()
