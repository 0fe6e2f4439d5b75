"""Encoder stimulus from a motor motion model, sampled at the FPGA clock.

A motion profile (piecewise-constant acceleration with reversals at high speed)
gives the true position ``x`` in counts at every clock edge. Each encoder line
switches where ``x`` plus its own fixed phase error plus per-edge noise crosses
its thresholds, so edges jitter in time. The lines are what the first
synchroniser flip-flop samples at each rising edge; for a synchronous sampler
this is all of an asynchronous waveform that matters (metastability aside).
Glitches and illegal jumps are injected where the independent expectations
(final position, number of skipped states) stay exact.
"""

import numpy as np


def profile(rng, n, v_max, accel, dwell=200):
    """Velocity (counts/cycle) ramping between random targets, ending at rest."""
    targets = [v_max, -v_max, 0.3 * v_max, 0.0, -v_max, v_max, 0.0]
    v = np.zeros(n)
    k, cur = 0, 0.0
    for target in targets:
        while k < n - dwell and abs(cur - target) > 1e-12:
            cur = min(cur + accel, target) if target > cur else max(cur - accel, target)
            v[k] = cur
            k += 1
        hold = int(rng.integers(dwell, 3 * dwell))
        v[k:k + hold] = cur
        k += hold
        if k >= n - dwell:
            break
    # come to rest before the end
    while k < n - dwell and abs(cur) > 1e-12:
        cur = max(cur - accel, 0.0) if cur > 0 else min(cur + accel, 0.0)
        v[k] = cur
        k += 1
    v[k:] = 0.0
    return v


def lines(x, rng, skew=(0.15, -0.1), noise=0.02, moving=None):
    """Quadrature and gated index lines for true positions ``x`` (counts)."""
    moving = np.ones(len(x), bool) if moving is None else moving
    na = np.floor(x + skew[0] + noise * rng.standard_normal(len(x)) * moving).astype(np.int64)
    nb = np.floor(x + skew[1] + noise * rng.standard_normal(len(x)) * moving).astype(np.int64)
    qa, qb = na & 3, nb & 3
    a = ((qa == 1) | (qa == 2)).astype(np.uint8)
    b = ((qb == 2) | (qb == 3)).astype(np.uint8)
    return a, b


def index_line(x, period):
    """Index high for one count in every ``period`` (no noise, no skew).

    The A and B thresholds are skewed against it, so an index edge never
    falls in the same sample as a count edge.
    """
    return (np.floor(x).astype(np.int64) % period == 0).astype(np.uint8)


def state_position(a, b, x):
    """The integer position nearest ``x`` whose Gray state is ``(a, b)``."""
    q = (a ^ b) | (b << 1)
    base = int(np.floor(x)) - 4
    for n in range(base, base + 9):
        if n & 3 == q and abs(n - x) <= 2:
            return n
    raise AssertionError("state inconsistent with position")


def quiet(a, b, k, width, margin):
    """True when neither line changes over ``[k - margin, k + width + margin]``."""
    lo, hi = max(0, k - margin), min(len(a), k + width + margin)
    return bool(np.all(a[lo:hi] == a[lo]) and np.all(b[lo:hi] == b[lo]))


def scenario(name, filter_length, n=12000, seed=1, clk_hz=50e6):
    """Build one stimulus; returns a dict of per-cycle arrays and expectations."""
    rng = np.random.default_rng(seed)
    L = filter_length
    safe = 1.0 / max(2.0, (L + 1) / 2)          # counts per cycle
    info = {"n": n}
    arm = np.zeros(n, np.uint8)
    if name in ("motion", "faults"):
        v = profile(rng, n, v_max=0.9 * safe, accel=0.9 * safe / 400)
        x = 3.5 + np.cumsum(v)
        jumps = []
        if name == "faults":
            rest = np.flatnonzero(v == 0.0)
            rest = rest[(rest > 100) & (rest < n - 300)]
            for k in rng.choice(rest, size=min(6, len(rest)), replace=False):
                x[k:] += 2.0
                jumps.append(int(k))
        a, b = lines(x, rng, moving=v != 0.0)
        index = index_line(x, period=64)
        # glitches on a line, only where both lines are quiet around them
        glitches = []
        widths = [w for w in range(1, L)] if name == "motion" else [L + 3, 2 * L + 1]
        tries = 0
        while widths and len(glitches) < 40 and tries < 5000:
            tries += 1
            k = int(rng.integers(50, n - 100))
            w = int(rng.choice(widths))
            if name == "faults" and v[k] != 0.0:
                continue
            if not quiet(a, b, k, w, 3 * L + 4) or np.any(index[max(0, k - 3 * L):k + w + 3 * L]):
                continue
            line = a if rng.integers(2) == 0 else b
            line[k:k + w] ^= 1
            glitches.append((k, w))
        if name == "motion":
            for k0 in range(n // 5, n):
                if not index[k0 - 40:k0 + 1].any():
                    arm[k0] = 1
                    break
        info.update(glitches=glitches, jumps=jumps)
    elif name in ("max_rate", "over_rate"):
        rate = safe if name == "max_rate" else 1.25 / max(1.0, L / 2)
        phase = rng.uniform(0, 1)
        v = np.full(n, rate)
        v[-300:] = 0.0
        x = phase + np.cumsum(v)
        a, b = lines(x, rng, skew=(0.0, 0.0), noise=0.0)
        index = np.zeros(n, np.uint8)
        info.update(rate_counts_per_cycle=rate, glitches=[], jumps=[])
    else:
        raise ValueError(f"unknown scenario {name!r}")
    info.update(a=a, b=b, index=index, arm=arm, x=x)
    info["start"] = state_position(int(a[0]), int(b[0]), x[0])
    info["end"] = state_position(int(a[-1]), int(b[-1]), x[-1])
    # homing: position of the first index rise after arm, if any
    home = None
    if arm.any():
        k0 = int(np.flatnonzero(arm)[0])
        rises = np.flatnonzero((index[1:] == 1) & (index[:-1] == 0)) + 1
        for k in rises[rises > k0]:
            run = np.argmax(index[k:] == 0) if not index[k:].all() else n - k
            if run >= L:       # the filter passes a pulse of at least L samples
                home = state_position(int(a[k]), int(b[k]), x[k])
                break
    info["home"] = home
    return info
