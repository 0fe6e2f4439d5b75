"""``mlcms system --packets N``: the whole loop on the simulated designs (docs/system.md).

Runs the cocotb system bench (``sim/system/system_bench.py``: both FPGA
designs, two crystals at +-50 ppm, the radio both ways, the driver over the
UART, the controller over SPI) for N control periods, every DAC word, uplink
position and counter held to the host models; prints the loop and DAC
delays beside the thesis' figures and writes, in ``--out``, ``system.json``
(the keys of ``build/bench/system.json`` for this one run), ``run.json``
(the bench's own figures) and ``system_delays.png``.
"""

import json
import sys
from pathlib import Path

from contract.checks import check_choice, check_int, check_real

from .. import BUILD
from ..bench.system import MAX_FRAMES, RATES
from ..cli import UsageError, check_folder, check_outputs
from ..output import staged


#: The most control periods of one run (about 12 min): the bench's bound.
MAX_PACKETS = MAX_FRAMES
#: About how long a run takes: per frame, and the run's fixed part, s
#: (measured on this 2-core machine at load 1.2-1.8: 30 frames 9.8 s, 100 frames 19.3 s).
SECONDS_PER_FRAME = 0.14
SECONDS_PER_RUN = 5.0
#: A first build of a bit rate's design, as measured (issue 20's fresh clone).
FIRST_BUILD = "140 s on a fresh clone"
#: What --help says of the run time (measured; docs/system.md).
TIMES = ("Measured on this 2-core machine (load 1.2-1.8): about 0.14 s per frame, plus about 5 s per run "
         "(emit, start-up, the UART configuration, the checks); 30 frames took 9.8 s, 100 frames 19.3 s. "
         "The first run of a bit rate compiles its design first: 22 s more at load 1.3 with the Verilator "
         "runtime compiled, 140 s on a fresh clone (nothing cached); then it is cached in build/sim/ "
         "(docs/system.md)")


def add_arguments(p):
    p.add_argument("--packets", type=int, default=100,
                   help=f"control periods (SPI frames) to send (default 100, at most {MAX_PACKETS}). {TIMES}")
    p.add_argument("--rate", type=int, default=1_280_000,
                   help="bit/s: 768000, 1024000, 1280000 (default) or 1536000 (the thesis' rates); the controller "
                        "runs at 8 kHz (6 kHz at 768000, whose packet is longer than 125 us) with SCLK 6 MHz "
                        "(f_clk / 4 at 1536000: docs/system.md)")
    p.add_argument("--mode", choices=("sync", "free"), default="sync",
                   help="sync: one packet per SPI frame, START at chip select (default); free: the ground "
                        "transmitter back to back with the latest SPI payload")
    p.add_argument("--ber", type=float, default=0.0, help="bit error ratio of both radio links, 0..0.5")
    p.add_argument("--seed", type=int, default=1, help="seed of the channels' errors, a non-negative integer")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object, nothing else")
    p.add_argument("--out", default=str(BUILD / "system"),
                   help="folder for system.json, run.json and system_delays.png (default build/system)")


def check(args):
    """Every argument, before any work (one line on stderr, exit 2)."""
    for flag, test in (
        ("--packets", lambda: check_int(args.packets, "Packet count", minimum=1, maximum=MAX_PACKETS)),
        ("--rate", lambda: check_choice(args.rate, "Bit rate", RATES)),
        ("--ber", lambda: check_real(args.ber, "BER", minimum=0, maximum=0.5)),
        ("--seed", lambda: check_int(args.seed, "Seed", minimum=0)),
    ):
        try:
            test()
        except (TypeError, ValueError) as e:
            raise UsageError(f"argument {flag}: {e}") from None
    check_folder(args.out)
    check_outputs(BUILD / "sim", what="the build folder")   # the compiled designs
    try:
        from .. import toolchain

        toolchain.simulator()
    except Exception as e:  # SimulatorMissing, or a bad SIM value
        raise UsageError(f"the system bench needs a simulator: {e}") from None


#: Why a frame has no answer by design (the bench's ``unanswered_by_design``).
NO_ANSWER = ("its downlink packet came while the platform's uplink sent a filler (the motors-off state's "
             "back-to-back packets), and the platform drops the uplink trigger of a packet that comes during "
             "a filler (firmware/platform.py): the first frame after the start-up or an outage is applied "
             "(its DAC delay is there) but never answered (docs/system.md)")


def _plural(n, word):
    return f"{n} {word}{'' if n == 1 else 's'}"


def _counts(c):
    """A receiver's counters: the packets it lost, and the false STARTs apart."""
    dropped = c["ecc"] + c["code"] + c["crc"]
    return (f"{c['corrected']} corrected; {_plural(dropped, 'dropped decode')} (packets lost to ecc/code/crc); "
            f"{_plural(c.get('false_start', 0), 'false START')} (a START pattern inside or between packets: "
            f"not a lost packet, docs/link.md)")


def _details(r):
    g, p = r["ground_counters"], r["platform_counters"]
    applied = {int(k) for k in r.get("dac_delay_by_frame_us", {})}
    answered = {int(k) for k in r.get("loop_delay_by_frame_us", {})}
    by_design = sorted(r.get("unanswered_by_design", []))
    unanswered = sorted((applied | set(range(r["frames"]))) - answered - set(by_design))
    why = ""
    if unanswered:
        why = (f"; not answered: frame{'s' if len(unanswered) > 1 else ''} " + ", ".join(map(str, unanswered)))
    rows = [
        ("run", f"{r['bit_rate'] / 1e6:.3f} Mbit/s, {r['mode']}, {r['frames']} frames at "
                f"{r['control_hz'] / 1e3:g} kHz, BER {r['ber']:g}, crystals {r['ppm'][0]:+g}/{r['ppm'][1]:+g} ppm"),
        ("downlink", f"{r['down_taken']} packets taken by the platform ({_counts(p)})"),
        ("uplink", f"{r['up_taken']} packets taken by the ground ({_counts(g)})"),
        ("answered", f"{r['answered']} of {r['frames'] - len(by_design)} frames that get an answer (the uplink "
                     f"carrying their enables back reached the ground){why}"),
    ]
    if by_design:
        rows.append(("no answer by design",
                     f"frame{'s' if len(by_design) > 1 else ''} {', '.join(map(str, by_design))}: {NO_ANSWER}"))
    rows.append(("bit errors injected", f"{r['errors_injected'][0]} down, {r['errors_injected'][1]} up"))
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{w}}  {v}" for k, v in rows)


def run(args):
    from ..bench import system as bench
    from ..plots import save
    from ..plots.system import delays
    from ..progress import bar

    t = SECONDS_PER_RUN + SECONDS_PER_FRAME * args.packets
    print(f"mlcms system: {args.rate / 1e6:.3f} Mbit/s, {args.mode}, {args.packets} frames: the design is "
          f"emitted and built first (compiled once per bit rate: {FIRST_BUILD}; then cached in build/sim/), then "
          f"simulated" + (f" (about {t / 60:.0f} min on this project's 2-core machine)" if t > 60 else ""),
          file=sys.stderr, flush=True)
    names = {"emit": "emitting the Verilog", "compile": "building (cached per design)",
             "configure": "configuring over the UART", "simulate": "simulating", "done": "checking"}
    with bar(args.packets, "system", unit="frame") as b:
        shown = [None]

        def follow(phase, k):
            # a new phase is drawn at once (the bar itself redraws at most
            # every few seconds), so the user sees where the run is
            b.set_postfix_str(names[phase], refresh=phase != shown[0])
            shown[0] = phase
            b.update(k - b.n)
        try:
            r = bench.run(args.rate, args.mode, args.packets, ber=args.ber, seed=args.seed, on_progress=follow)
        except bench.RunFailed as e:
            failed = e
        else:
            failed = None
    if failed is not None:                      # after the bar has cleared its line
        print(f"mlcms system: error: the system bench's checks failed: {failed}", file=sys.stderr, flush=True)
        return 1
    fig = bench.figures([r])
    out = Path(args.out)
    with staged(out) as tmp:      # all three files or none
        (tmp / "system.json").write_text(json.dumps(fig, indent=2, sort_keys=True) + "\n")
        (tmp / "run.json").write_text(json.dumps(r, indent=2, sort_keys=True) + "\n")
        save(delays(fig), tmp / "system_delays.png")
    if args.json:
        print(json.dumps({**fig, "run": r}, sort_keys=True))
    else:
        print("== mlcms system: controller -> ground -> radio -> platform -> radio -> ground ==")
        print(bench.table(fig))
        print(_details(r))
        print(f"  -> {out}/ (system.json, run.json, system_delays.png)")
    return 0
