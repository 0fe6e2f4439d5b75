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

#: The five configurations of the bench (issue 8), plus the packet-rate one.
CONFIGS = {
    "wired": dict(),
    "thesis": dict(synchronised=False, local_commutation=False),
    "local_commutation": dict(synchronised=False, local_commutation=True),
    "synchronised": dict(synchronised=True, local_commutation=False),
    "both": dict(synchronised=True, local_commutation=True),
    "packet_rate": dict(synchronised=True, local_commutation=True, controller_hz="packet"),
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


def loop_without_controller(cfg, plant, delays=()):
    """Everything in the open loop but ``C``: hold, computation, link delays, amplifier, plant."""
    fs = cfg.fs
    on_grid = analysis.delay_response(analysis.GRID, delays)  # the costly part, once

    def L(f):
        f = np.asarray(f, dtype=float)
        phi = on_grid if f.shape == analysis.GRID.shape and f[0] == analysis.GRID[0] \
            else analysis.delay_response(f, delays)
        return (analysis.hold(f, fs) * np.exp(-2j * np.pi * f * cfg.compute_time)
                * phi * plant.response(f))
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


def open_loop(cfg, plant, design, delays=()):
    base = loop_without_controller(cfg, plant, delays)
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
    d = tr.delay_clean if not cfg.wired else np.zeros(1)
    m = analysis.margins(open_loop(cfg, plant, design, d))
    if cfg.wired:
        two = m
    else:
        two = analysis.margins(open_loop(cfg, plant, design, d + 2 * lt.packet_period(cfg.bit_rate)))
    dl = tr.delay[np.isfinite(tr.delay)]
    bw = max_bandwidth(cfg, plant, d) if bandwidth else float("nan")
    return Result(name, bit_rate, tr, m, two,
                  float(np.abs(tr.error).max() * 1e3), float(np.abs(tr.true_error).max() * 1e3),
                  float(np.mean(d) * 1e6), float((d.max() - d.min()) * 1e6),
                  float((dl.max() - dl.min()) * 1e6) if dl.size else 0.0, bw)


def max_bandwidth(cfg, plant, delays, phase_margin=pid.PHASE_MARGIN_DEG, gain_margin_db=pid.GAIN_MARGIN_DB):
    """Highest crossover (Hz) the PID structure reaches on this loop with both margins held.

    Bisection on the crossover; at each, :func:`pid.tune` must find a
    controller with exactly the margins (which it does while any exists).
    """
    base = loop_without_controller(cfg, plant, delays)

    def ok(fc):
        try:
            pid.tune(base, cfg.fs, fc, phase_margin, gain_margin_db)
            return True
        except ValueError:
            return False
    lo, hi = 5.0, 400.0
    if not ok(lo):
        return float("nan")
    for _ in range(18):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        if hi / lo < 1.002:
            break
    return lo


def multisine(fs, period_samples, fmin=10.0, fmax=1000.0, lines=30, rms=0.4, seed=3):
    """Excitation for the FRF: log-spaced lines on the period's bins, Schroeder-like
    random phases, amplitude rising with frequency (the plant falls as 1/f^2)."""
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


def frf(name, bit_rate, plant=Plant(), periods=5, period_s=0.1, seed=1, **kw):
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
    H = analysis.estimate_frf(tr.command, tr.position_read, cfg.fs, f, n)
    return f, H, tr


def spectrum_lines(trace, f_link, signal="error"):
    """Spectrum of the error and the first two beat lines against the noise floor."""
    x = getattr(trace, signal)
    f, a = analysis.spectrum(x, trace.fs)
    out = []
    for f0 in analysis.beat_lines(f_link, trace.fs):
        out.append(dict(zip(("f_hz", "amplitude", "above_floor_db"), analysis.line_above_floor(f, a, f0)),
                        expected_hz=f0))
    return f, a, out


def instability_interval(cfg, plant, design, delays, loss):
    """The thesis' estimate: ``n`` consecutive losses on one link add ``n`` packet
    periods of delay; the smallest ``n`` that makes the loop unstable, and the
    mean time between such runs of losses for independent losses on both links,
    ``1 / (2 f_p loss^n)`` (s)."""
    tp = lt.packet_period(cfg.bit_rate)
    for n in range(1, 400):
        m = analysis.margins(open_loop(cfg, plant, design, np.asarray(delays) + n * tp))
        if not (m["phase_margin_deg"] > 0 and m["gain_margin_db"] > 0):
            break
    rate = 2 / tp * loss ** n if loss > 0 else 0.0
    return n, (1 / rate if rate > 0 else float("inf"))
