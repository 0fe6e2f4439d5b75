"""The thesis' experiments (ch. 6.3) on the model, and the cures.

Each function takes what it needs and returns plain numbers and arrays;
``mlcms control`` and ``mlcms bench control`` call them and plot or store
the results.
"""

import math
from dataclasses import dataclass

import numpy as np

from . import analysis, linktiming as lt, pid
from .loop import LoopConfig, run
from .move import Move, Ramp
from .plant import Plant

#: The five configurations of the bench (issue 8), the two synchronised ones
#: again on the ground design's SPI port as built (``LoopConfig.port``: the
#: output goes out in the next sample's frame, the uplink is timed off the
#: downlink), and the packet-rate one on each port.
CONFIGS = {
    "wired": dict(),
    "thesis": dict(synchronised=False, local_commutation=False),
    "local_commutation": dict(synchronised=False, local_commutation=True),
    "synchronised": dict(synchronised=True, local_commutation=False),
    "both": dict(synchronised=True, local_commutation=True),
    "synchronised_spi": dict(synchronised=True, local_commutation=False, port="spi", uplink_timing="downlink"),
    "both_spi": dict(synchronised=True, local_commutation=True, port="spi", uplink_timing="downlink"),
    "packet_rate": dict(synchronised=True, local_commutation=True, controller_hz="packet"),
    "packet_rate_spi": dict(synchronised=True, local_commutation=True, controller_hz="packet", port="spi",
                            uplink_timing="downlink"),
}

#: Thesis values (ch. 6.3): table 6.3 jitter (us), table 6.4 max error (mrad),
#: table 6.2 two-link delay estimate (us); ch. 6.3.2 mean delay at 1.536 (us).
THESIS_JITTER_US = {768_000: 175, 1_024_000: 157, 1_280_000: 133, 1_536_000: 154}
THESIS_MAX_ERROR_MRAD = {0: 2.0367, 768_000: 4.0180, 1_024_000: 2.8486, 1_280_000: 2.5788,
                         1_536_000: 5.5010}
THESIS_DELAY_ESTIMATE_US = {768_000: 480, 1_024_000: 360, 1_280_000: 288, 1_536_000: 240}
THESIS_MEAN_DELAY_US_1536 = 270
THESIS_TWO_LOSSES = {"phase_margin_deg": 30.0, "gain_margin_db": 10.0, "peak_sensitivity_db": 6.0}
THESIS_INSTABILITY_S = 1e19
#: Start-up dropped from every trace, s (the first packets are not yet there).
SETTLE = 5e-3
#: ASSUMED speed of the FRF measurement, rad/s (the move's peak speed): the
#: thesis measured its FRFs along a constant-velocity trajectory (ch. 5.5.1).
FRF_SPEED = 5.0


def config(name, bit_rate=None, **kw):
    """The :class:`LoopConfig` of a named configuration at a bit rate (``None``: wired)."""
    if name == "wired":
        return LoopConfig(**kw)
    return LoopConfig(bit_rate=bit_rate, **{**CONFIGS[name], **kw})


def loop_without_controller(cfg, plant, delays=(), extra=0.0):
    """Everything in the open loop but ``C``: hold, computation, link delays
    (plus a constant ``extra`` s), amplifier, plant.

    The tuner evaluates this thousands of times: on the margin grids it is
    computed once, elsewhere from the binned delays.
    """
    fs = cfg.fs
    d = np.asarray(delays, dtype=float).ravel()
    vals, counts = (np.unique(np.round(d * 4e6) / 4e6, return_counts=True) if d.size
                    else (np.zeros(1), np.ones(1)))
    weights = counts / counts.sum()

    def direct(f):
        f = np.asarray(f, dtype=float)
        w = 2 * np.pi * f
        phi = (np.exp(-1j * w[..., None] * vals) * weights).sum(axis=-1)
        return (analysis.hold(f, fs) * np.exp(-1j * w * (cfg.compute_time + extra))
                * phi * plant.response(f))

    on_grid = direct(analysis.GRID)
    cached = {analysis.GRID.shape: on_grid, analysis.TUNE_GRID.shape: on_grid[::5]}

    def L(f):
        f = np.asarray(f, dtype=float)
        if f.ndim == 1 and f.size > 1 and f[0] == analysis.GRID[0] and f.shape in cached:
            return cached[f.shape]
        return direct(f)
    return L


_DESIGNS = {}


def controller_for(cfg, plant):
    """The thesis' PID, tuned on the wired loop at this configuration's sample rate."""
    key = (cfg.fs, cfg.compute_time, plant)
    if key not in _DESIGNS:
        _DESIGNS[key] = pid.tune(loop_without_controller(LoopConfig(controller_hz=cfg.fs,
                                                                    compute_time=cfg.compute_time),
                                                         plant), cfg.fs)
    return _DESIGNS[key]


def open_loop(cfg, plant, design, delays=(), extra=0.0):
    base = loop_without_controller(cfg, plant, delays, extra)
    return lambda f: design.response(f, cfg.fs) * base(f)


@dataclass
class Result:
    """One configuration at one rate: the move, its delays and margins."""

    name: str
    bit_rate: object
    trace: object
    margins: dict
    two_losses: dict
    max_error_mrad: float
    max_true_error_mrad: float
    delay_us_mean: float
    jitter_us: float
    jitter_with_losses_us: float
    bandwidth_hz: float

    def figures(self):
        """The bench's six keys."""
        return {"max_error_mrad": round(self.max_error_mrad, 4), "jitter_us": round(self.jitter_us, 2),
                "delay_us_mean": round(self.delay_us_mean, 2),
                "phase_margin_deg": round(self.margins["phase_margin_deg"], 2),
                "gain_margin_db": round(self.margins["gain_margin_db"], 2),
                "bandwidth_hz": round(self.bandwidth_hz, 2)}


def move_run(name, bit_rate, plant=Plant(), move=Move(), seed=1, **kw):
    cfg = config(name, bit_rate, **kw)
    design = controller_for(cfg, plant)
    return cfg, design, run(cfg, plant, design, move, move.duration, seed=seed).after(SETTLE)


def evaluate(name, bit_rate, plant=Plant(), move=Move(), seed=1, bandwidth=True, **kw):
    """Run the move and compute every figure of one configuration."""
    cfg, design, tr = move_run(name, bit_rate, plant, move, seed, **kw)
    d = tr.delays if not cfg.wired else np.zeros(1)
    m = analysis.margins(open_loop(cfg, plant, design, d))
    if cfg.wired:
        two = m
    else:
        two = analysis.margins(open_loop(cfg, plant, design, d, extra=2 * lt.packet_period(cfg.bit_rate)))
    dl = tr.delay[np.isfinite(tr.delay)]
    bw = max_bandwidth(cfg, plant, d) if bandwidth else float("nan")
    return Result(name, bit_rate, tr, m, two,
                  float(np.abs(tr.error).max() * 1e3), float(np.abs(tr.true_error).max() * 1e3),
                  float(np.mean(d) * 1e6), float((d.max() - d.min()) * 1e6),
                  float((dl.max() - dl.min()) * 1e6) if dl.size else 0.0, bw)


def multisine(fs, period_samples, fmin=10.0, fmax=1000.0, lines=30, rms=2.0, seed=3):
    """Excitation for the FRF (A): log-spaced lines on the period's bins, random
    phases, amplitude rising with frequency (the plant falls as 1/f^2)."""
    df = fs / period_samples
    bins = np.unique(np.rint(np.geomspace(fmin, fmax, lines) / df).astype(int))
    f = bins * df
    amp = (f / f[0]) ** 1.0
    rng = np.random.default_rng(seed)
    ph = rng.uniform(0, 2 * np.pi, f.size)
    k = np.arange(period_samples)
    one = (amp[:, None] * np.cos(2 * np.pi * bins[:, None] * k[None, :] / period_samples + ph[:, None])).sum(0)
    one *= rms / one.std()
    return f, lambda idx: one[np.asarray(idx) % period_samples]


def frf(name, bit_rate, plant=Plant(), periods=8, period_s=0.1, seed=1, **kw):
    """Measured FRF current amplitude -> position read, as SigLab did (ch. 6.3.2).

    A multisine is added to the controller's output while the arm turns at
    :data:`FRF_SPEED`; ``Y/U`` at the excited lines, averaged over the
    periods after the first. Returns ``(f, frf, trace)``.
    """
    cfg = config(name, bit_rate, **kw)
    design = controller_for(cfg, plant)
    n = int(round(period_s * cfg.fs))
    f, inj = multisine(cfg.fs, n)
    tr = run(cfg, plant, design, Ramp(FRF_SPEED), periods * n / cfg.fs, injection=inj, seed=seed)
    # the ramp is not periodic: take the position relative to it (the ramp's
    # own spectrum is no part of the response to the excitation)
    H = analysis.estimate_frf(tr.command, tr.position_read - tr.reference, cfg.fs, f, n)
    return f, H, tr


def link_rate_hz(bit_rate, ppm=None):
    """Free-running packet rate of the ground FPGA (Hz)."""
    from .loop import PPM_GROUND
    return 1 / lt.packet_period(bit_rate, lt.Clock(ppm=PPM_GROUND if ppm is None else ppm))


def spectrum_lines(trace, lines_hz, signal="error"):
    """Spectrum of the error, the given lines against the noise floor, and the
    strongest line anywhere above 500 Hz."""
    x = getattr(trace, signal)
    f, a = analysis.spectrum(x, trace.fs)
    out = []
    for f0 in lines_hz:
        out.append(dict(zip(("f_hz", "amplitude", "above_floor_db"), analysis.line_above_floor(f, a, f0)),
                        expected_hz=f0))
    fs, above = analysis.strongest_line(f, a)
    return f, a, out, {"f_hz": fs, "above_floor_db": above}


def instability_interval(cfg, plant, design, delays, loss):
    """The thesis' estimate: ``n`` consecutive losses on one link add ``n`` packet
    periods of delay; the smallest ``n`` that makes the loop unstable, and the
    mean time between such runs of losses for independent losses on both links,
    ``1 / (2 f_p loss^n)`` (s)."""
    tp = lt.packet_period(cfg.bit_rate)
    L0 = open_loop(cfg, plant, design, delays)(analysis.GRID)
    shift = np.exp(-2j * np.pi * analysis.GRID * tp)
    for n in range(1, 2000):
        L0 = L0 * shift
        m = analysis.margins(lambda f, L=L0: L)
        if not (m["phase_margin_deg"] > 0 and m["gain_margin_db"] > 0):
            break
    rate = 2 / tp * loss ** n if loss > 0 else 0.0
    return n, (1 / rate if rate > 0 else float("inf"))


def thesis_lines(bit_rate):
    """Where the thesis' chattering lines fall for a rate: the difference of the
    free-running link and the 8 kHz controller, and its aliased second harmonic."""
    from .loop import CONTROLLER_HZ
    return analysis.beat_lines(link_rate_hz(bit_rate), CONTROLLER_HZ)


def ber_sweep(bers, rates=lt.RATES, names=("thesis", "both"), plant=Plant(), move=Move(), progress=None,
              seed=1):
    """Max error and loss against BER (the same on both links and at every rate)."""
    out = {}
    for name in names:
        out[name] = {}
        for ber in bers:
            row = {}
            for rate in rates:
                cfg, design, tr = move_run(name, rate, plant, move, seed, ber=ber)
                row[rate] = {"max_error_mrad": float(np.abs(tr.error).max() * 1e3),
                             "rms_error_mrad": float(np.sqrt(np.mean(tr.error ** 2)) * 1e3),
                             "loss": tr.packets["loss_ratio"]}
                if progress:
                    progress()
            # max errors are quantised to encoder counts and often tie: RMS breaks ties
            best = min(row, key=lambda r: (round(row[r]["max_error_mrad"], 6), row[r]["rms_error_mrad"]))
            out[name][ber] = {"rates": row, "best_rate": best}
    return out


def speed_sweep(speeds, bit_rate=1_280_000, names=("wired", "thesis", "both"), plant=Plant(), seed=1):
    """Max error against the move's peak speed (the chattering grows with speed);
    acceleration kept at the move's 50 rad/s^2, the stroke long enough to cruise."""
    out = {}
    for name in names:
        out[name] = {}
        for v in speeds:
            base = Move()
            mv = Move(stroke=max(base.stroke, 1.25 * v * v / base.accel), speed=v, accel=base.accel)
            cfg, design, tr = move_run(name, None if name == "wired" else bit_rate, plant, mv, seed)
            out[name][v] = float(np.abs(tr.error).max() * 1e3)
    return out


def full(quick=False, progress=None, seed=1, rates=lt.RATES, bandwidth=True, bers=None, speeds=None):
    """Every experiment of docs/control.md; ``progress(step_name)`` per step.

    ``rates``, ``bandwidth``, ``bers`` and ``speeds`` narrow the study (the
    tests run a small one). Returns a dict of plain data (numbers and arrays)
    for the plots and the bench.
    """
    from .loop import packet_loss
    tick = progress or (lambda *_: None)
    plant = Plant()
    out = {"quick": quick, "results": {}, "frf": {}, "lines": {}, "instability": {}}
    # the configurations, every rate
    for name in CONFIGS:
        out["results"][name] = {}
        for rate in ((None,) if name == "wired" else rates):
            r = evaluate(name, rate, plant, seed=seed, bandwidth=False)
            cfg = config(name, rate)
            if bandwidth:
                r.bandwidth_hz = max_bandwidth(cfg, plant, r.trace.delays if rate else np.zeros(1),
                                               rel_tol=0.25 if quick else 0.005)
            out["results"][name][rate or 0] = r
            tick(f"{name} {rate or 'wired'}")
    # FRFs (fig. 6.6) and the delay read from their phase
    periods = 4 if quick else 10
    f, Hw, _ = frf("wired", None, plant, periods=periods, seed=seed)
    out["frf"]["wired"] = {0: {"f": f, "H": Hw}}
    for name in ("thesis", "both"):
        out["frf"][name] = {}
        for rate in rates:
            f, H, tr = frf(name, rate, plant, periods=periods, seed=seed)
            d, per_f = analysis.delay_from_phase(f, H, Hw, fmax=500)
            tr = tr.after(SETTLE)
            out["frf"][name][rate] = {"f": f, "H": H, "delay_us": d * 1e6, "delay_per_f_us": per_f * 1e6,
                                      "sample_delay_us": float(np.nanmean(tr.delay) * 1e6)}
            tick(f"FRF {name} {rate}")
    # chattering lines (fig. 6.11) for every configuration at every rate
    for name, per in out["results"].items():
        out["lines"][name] = {}
        for rate, r in per.items():
            ref = thesis_lines(rate or 1_280_000)
            f, a, lines, strongest = spectrum_lines(r.trace, ref)
            out["lines"][name][rate] = {"lines": lines, "strongest": strongest,
                                        "f": f if (rate in (0, 1_280_000)) else None,
                                        "a": a if (rate in (0, 1_280_000)) else None}
    # the thesis' instability estimate, per rate
    for rate in rates:
        r = out["results"]["thesis"][rate]
        cfg = config("thesis", rate)
        loss = packet_loss(cfg.bit_error_rate, cfg.start_tolerance)
        n, interval = instability_interval(cfg, plant, controller_for(cfg, plant), r.trace.delays, loss)
        out["instability"][rate] = {"losses_in_a_row": n, "loss_ratio": loss, "interval_s": interval}
    tick("instability")
    # best bit rate against BER
    if bers is None:
        bers = (1e-5, 1e-2) if quick else (1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2)
    out["ber"] = ber_sweep(bers, rates=rates, plant=plant, seed=seed)
    tick("BER sweep")
    if speeds is None:
        speeds = (5.0,) if quick else (2.0, 5.0, 10.0, 20.0)
    out["speed"] = speed_sweep(speeds, plant=plant, seed=seed)
    # both cures with the uplink timed as firmware/platform.py times it
    out["platform_timing"] = {}
    for rate in rates:
        r = evaluate("both", rate, plant, seed=seed, bandwidth=False, uplink_timing="downlink")
        if bandwidth:
            r.bandwidth_hz = max_bandwidth(config("both", rate, uplink_timing="downlink"), plant, r.trace.delays,
                                           rel_tol=0.25 if quick else 0.005)
        out["platform_timing"][rate] = r
    tick("uplink timed off the downlink")
    out["lossless"] = {name: evaluate(name, 1_280_000 if 1_280_000 in rates else rates[0], plant,
                                      seed=seed, bandwidth=False, ber=0.0) for name in ("thesis", "both", "both_spi")}
    tick("speed sweep")
    return out


#: Steps :func:`full` reports to ``progress`` (for a progress bar's total).
FULL_STEPS = 1 + (len(CONFIGS) - 1) * len(lt.RATES) + 2 * len(lt.RATES) + 4


def _r(x, nd=4):
    return None if x is None or not np.isfinite(x) else round(float(x), nd)


def summary(out):
    """The study's figures as JSON-able data (what ``mlcms bench control`` stores)."""
    res = out["results"]
    configs = {name: {str(rate): r.figures() for rate, r in per.items()}
               for name, per in res.items() if not name.startswith("packet_rate")}
    for per in configs.values():
        for fig in per.values():
            for k, v in fig.items():
                fig[k] = _r(v, 2 if k != "max_error_mrad" else 4)
    wired = res["wired"][0].max_error_mrad

    def goal(name):
        both = res[name][1_280_000]
        line = out["lines"][name][1_280_000]["strongest"]
        return {"both_over_wired": _r(both.max_error_mrad / wired),
                "within_10_percent": bool(both.max_error_mrad <= 1.1 * wired),
                "strongest_line_hz": _r(line["f_hz"], 1),
                "strongest_line_above_floor_db": _r(line["above_floor_db"], 1),
                "line_threshold_db": analysis.LINE_THRESHOLD_DB,
                "no_line_above_floor": bool(line["above_floor_db"] < analysis.LINE_THRESHOLD_DB)}
    return {
        "configs": configs,
        "packet_rate": {str(rate): {k: _r(v) for k, v in r.figures().items()}
                        for rate, r in res["packet_rate"].items()},
        "packet_rate_spi": {str(rate): {k: _r(v) for k, v in r.figures().items()}
                            for rate, r in res["packet_rate_spi"].items()},
        "both_uplink_timed_off_downlink": {str(rate): {k: _r(v) for k, v in r.figures().items()}
                                           for rate, r in out["platform_timing"].items()},
        "two_losses": {str(rate): {k: _r(r.two_losses[k], 2) for k in
                                   ("phase_margin_deg", "gain_margin_db", "peak_sensitivity_db")}
                       for rate, r in res["thesis"].items()},
        "frf_delay_us": {name: {str(rate): {"from_phase": _r(d["delay_us"], 1),
                                            "per_sample_mean": _r(d["sample_delay_us"], 1)}
                                for rate, d in per.items() if "delay_us" in d}
                         for name, per in out["frf"].items() if name != "wired"},
        "chattering_lines": {name: {str(rate): {"lines": [{k: _r(v, 1) for k, v in ln.items()}
                                                          for ln in d["lines"]],
                                                "strongest": {k: _r(v, 1) for k, v in d["strongest"].items()}}
                                    for rate, d in per.items()}
                             for name, per in out["lines"].items()},
        "instability": {str(rate): {"losses_in_a_row": d["losses_in_a_row"], "loss_ratio": _r(d["loss_ratio"], 6),
                                    "interval_s": float(f"{d['interval_s']:.3g}")
                                    if math.isfinite(d["interval_s"]) else None}
                        for rate, d in out["instability"].items()},
        "best_rate_by_ber": {name: {f"{ber:g}": {"best_rate": str(d["best_rate"]),
                                                 "loss": _r(next(iter(d["rates"].values()))["loss"], 6),
                                                 "max_error_mrad": {str(r): _r(v["max_error_mrad"])
                                                                    for r, v in d["rates"].items()}}
                                     for ber, d in per.items()}
                             for name, per in out["ber"].items()},
        "chatter_rms_urad": {name: {str(rate): _r(analysis.rms_above(r.trace.error, r.trace.fs) * 1e6, 2)
                                    for rate, r in per.items()} for name, per in res.items()},
        "chatter_rms_urad_lossless": {name: {str(r.bit_rate): _r(analysis.rms_above(r.trace.error, r.trace.fs) * 1e6, 2)}
                                      for name, r in out["lossless"].items()},
        "max_error_vs_speed_mrad": {name: {f"{v:g}": _r(e) for v, e in per.items()}
                                    for name, per in out["speed"].items()},
        "goal_1280": goal("both"),
        "goal_1280_spi": goal("both_spi"),
        "thesis": {"max_error_mrad": {str(k): v for k, v in THESIS_MAX_ERROR_MRAD.items()},
                   "jitter_us": {str(k): v for k, v in THESIS_JITTER_US.items()},
                   "delay_estimate_us": {str(k): v for k, v in THESIS_DELAY_ESTIMATE_US.items()},
                   "mean_delay_us_1536000": THESIS_MEAN_DELAY_US_1536,
                   "two_losses": THESIS_TWO_LOSSES, "instability_interval_s": THESIS_INSTABILITY_S,
                   "wired": {"bandwidth_hz": pid.BANDWIDTH_HZ, "phase_margin_deg": pid.PHASE_MARGIN_DEG,
                             "gain_margin_db": pid.GAIN_MARGIN_DB}},
    }


def max_bandwidth(cfg, plant, delays, rel_tol=0.005):
    """Highest crossover (Hz) the PID structure reaches on this loop with the
    thesis' margins held (46 deg, 15 dB): bisection on the crossover, each
    step a :func:`pid.tune` that must succeed."""
    base = loop_without_controller(cfg, plant, delays)

    def ok(fc):
        try:
            pid.tune(base, cfg.fs, fc)
            return True
        except ValueError:
            return False
    lo, hi = 5.0, 400.0
    if not ok(lo):
        return float("nan")
    while hi / lo > 1 + rel_tol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo
