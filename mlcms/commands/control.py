"""``mlcms control [--quick]``: the closed-loop wireless motion-control study (issue 8).

Reproduces thesis ch. 6.3 on the host models (FRFs at four bit rates, delay
distribution and jitter, Nyquist with and without two lost packets, the
position error of a move and its spectrum, the maximum error per rate, the
instability estimate), then the cures (local commutation, synchronised link,
both, controller at the packet rate), the best bit rate against BER and the
bandwidth reachable with the margins held. Plots (named after the thesis
figures) go to ``--out``; a summary table goes to stdout (``--json``: the
figures as JSON).
"""

import json
import shutil
import sys
import tempfile
from pathlib import Path

from contract.checks import check_int

from .. import BUILD
from ..cli import make_folder


def add_arguments(p):
    p.add_argument("--quick", action="store_true", help="coarser searches and sweeps (within a minute)")
    p.add_argument("--out", default=str(BUILD / "control"), help="folder for the PNG plots")
    p.add_argument("--seed", type=int, default=1, help="seed of the packet losses")
    p.add_argument("--json", action="store_true", help="print the figures as JSON instead of the table")


def check(args):
    check_int(args.seed, "Seed", minimum=0)
    make_folder(args.out)


def _table(s):
    from host.control.study import THESIS_JITTER_US, THESIS_MAX_ERROR_MRAD

    lines = ["== mlcms control: closed-loop wireless motion control (thesis ch. 6.3) ==",
             f"  {'config':<18} {'rate':>9} {'max err':>8} {'thesis':>7} {'jitter':>7} {'thesis':>7} "
             f"{'delay':>7} {'PM':>6} {'GM':>6} {'BW':>6}",
             f"  {'':<18} {'Mbit/s':>9} {'mrad':>8} {'mrad':>7} {'us':>7} {'us':>7} {'us':>7} "
             f"{'deg':>6} {'dB':>6} {'Hz':>6}"]
    rows = dict(s["configs"], packet_rate=s["packet_rate"], packet_rate_spi=s["packet_rate_spi"])
    for name, per in rows.items():
        for rate, f in per.items():
            r = int(rate)
            te = THESIS_MAX_ERROR_MRAD.get(r) if name in ("wired", "thesis") else None
            tj = THESIS_JITTER_US.get(r) if name == "thesis" else None
            lines.append(f"  {name:<18} {r / 1e6 if r else 0:>9.3f} {f['max_error_mrad']:>8.3f} "
                         f"{te if te else '':>7} {f['jitter_us']:>7.1f} {tj if tj else '':>7} "
                         f"{f['delay_us_mean']:>7.1f} {f['phase_margin_deg']:>6.1f} {f['gain_margin_db']:>6.1f} "
                         f"{f['bandwidth_hz']:>6.1f}")
    for key, port in (("goal_1280", "ideal port"), ("goal_1280_spi", "SPI port as built")):
        g = s[key]
        lines.append(f"  goal at 1.28 Mbit/s, both cures, {port}: max error {g['both_over_wired']:.3f} x wired "
                     f"({'within' if g['within_10_percent'] else 'NOT within'} 10 %); strongest line "
                     f"{g['strongest_line_hz']:.0f} Hz at {g['strongest_line_above_floor_db']:.1f} dB over the floor "
                     f"({'none' if g['no_line_above_floor'] else 'a line'} above {g['line_threshold_db']:.0f} dB)")
    for rate, d in s["instability"].items():
        every = "never (no loss)" if d["interval_s"] is None else f"once every {d['interval_s']:.3g} s"
        lines.append(f"  instability estimate {int(rate) / 1e6:.3f} Mbit/s: {d['losses_in_a_row']} losses in a row "
                     f"at loss {d['loss_ratio']:.4f}: {every} (thesis: 1e19 s, worst case)")
    for name, per in s["best_rate_by_ber"].items():
        lines.append(f"  best rate by BER ({name}): " + ", ".join(
            f"{ber}: {int(d['best_rate']) / 1e6:.3f}" for ber, d in per.items()))
    return "\n".join(lines)


def run(args):
    from host.control import study
    from mlcms.plots import save
    from mlcms.plots.control import FIGURES

    from ..progress import bar

    out = Path(args.out)
    with bar(study.FULL_STEPS + len(FIGURES), "control study", unit="step") as progress:
        def step(what):
            progress.set_postfix_str(what, refresh=False)
            progress.update(1)
        data = study.full(quick=args.quick, progress=step, seed=args.seed)
        s = study.summary(data)
        tmp = Path(tempfile.mkdtemp(prefix=".control-", dir=out))
        try:
            for name, make in FIGURES.items():
                save(make(data), tmp / name)
                step(name)
            (tmp / "summary.json").write_text(json.dumps(s, indent=2, sort_keys=True, allow_nan=False) + "\n")
            for p in tmp.iterdir():
                shutil.move(str(p), out / p.name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        json.dump(s, sys.stdout, indent=2, sort_keys=True, allow_nan=False)
        print()
    else:
        print(_table(s))
        print(f"  -> {out}/ ({len(FIGURES)} plots, summary.json)")
    return 0
