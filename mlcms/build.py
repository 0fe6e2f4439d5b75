"""The main job: emit every core's Verilog, lint it, size and time it, run the loopback.

Outputs go to ``build/verilog/`` (one file per core) and
``build/summary.json``; the summary table is printed.
"""

import json
import sys
import time
from pathlib import Path

from . import BUILD


def cores():
    """``(name, factory)`` of every core the build emits.

    Each subsystem lists its cores in ``hdl/<subsystem>/cores.py``, imported
    here by name: a missing list fails the build instead of shrinking it.
    """
    from hdl.cpt import cores as cpt
    from hdl.link import cores as link
    from hdl.motion import cores as motion

    for subsystem in (link, motion, cpt):
        yield from subsystem.CORES()


def say(text):
    print(text, file=sys.stderr, flush=True)


def build_all(out=None):
    from host.link import loopback

    from hdl.link.params import THESIS_CLK_HZ

    from .toolchain import emit, ice40_fmax, ice40_stat, lint

    out = Path(out) if out else BUILD
    vdir = out / "verilog"
    vdir.mkdir(parents=True, exist_ok=True)
    rows, failures = [], []
    items = list(cores())
    for i, (name, make) in enumerate(items, 1):
        t = time.perf_counter()
        say(f"[{i}/{len(items)}] {name}: emit, lint, synthesise, place and route for iCE40 UP5K ...")
        text = emit(make(), name)
        (vdir / f"{name}.v").write_text(text)
        ok, log = lint(text, name)
        if not ok:
            failures.append(name)
            (vdir / f"{name}.lint.txt").write_text(log)
        stat = ice40_stat(text, name)
        fmax = ice40_fmax(make(), THESIS_CLK_HZ)
        if fmax < THESIS_CLK_HZ:
            failures.append(name)
        rows.append({"core": name, "lint": "clean" if ok else "FAILED", **stat,
                     "fmax_mhz": round(fmax / 1e6, 2), "seconds": round(time.perf_counter() - t, 1)})
    say("loopback on the host model (2000 packets, BER 1e-3, +1 % offset, 1 sample jitter) ...")
    lb = loopback.run(packets=2000, ber=1e-3, offset=0.01, jitter=1.0)
    summary = {"cores": rows, "loopback": lb, "verilog": str(vdir)}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")

    w = max(len(r["core"]) for r in rows) + 2
    print(f"{'core':<{w}}{'lint':<8}{'LC':>7}{'LUT4':>7}{'FF':>7}{'carry':>7}{'BRAM':>6}{'DSP':>5}"
          f"{'Fmax MHz':>10}   (iCE40 UP5K: 5280 LC, 30 BRAM, 8 DSP; clock {THESIS_CLK_HZ / 1e6:.3f} MHz)")
    for r in rows:
        slow = "  TOO SLOW" if r["fmax_mhz"] * 1e6 < THESIS_CLK_HZ else ""
        print(f"{r['core']:<{w}}{r['lint']:<8}{r['lc']:>7}{r['lut4']:>7}{r['ff']:>7}{r['carry']:>7}"
              f"{r['ram']:>6}{r['dsp']:>5}{r['fmax_mhz']:>10.1f}{slow}")
    print(f"loopback: {lb['packets']} packets at {lb['bit_rate'] / 1e6:.3f} Mbit/s, "
          f"{lb['ok'] + lb['corrected']} received ({lb['corrected']} corrected), {lb['dropped']} dropped, "
          f"{lb['undetected']} undetected, latency {lb['latency_us_mean']:.1f} us mean")
    print(f"Verilog in {vdir}, summary in {out / 'summary.json'}")
    if failures:
        print(f"FAILED: {', '.join(failures)} (lint or timing)")
    return 1 if failures else 0
