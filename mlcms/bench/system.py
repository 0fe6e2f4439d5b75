"""``mlcms bench system``: the whole loop's latency, jitter and losses on the simulated designs.

Every run is the cocotb system bench (``sim/system/system_bench.py``): both
FPGA designs in one simulation (``firmware/system.py``) on two crystals
(+50 ppm ground, -50 ppm platform), joined by the channel model in both
directions; the driver configures the ground design over the simulated UART
and a controller sends one SPI frame per control period (:func:`control_hz`).
The bench holds every DAC word, uplink position and counter to the host
models; a run whose checks fail is an error here, not a figure.

Runs, two at a time: each thesis bit rate in both modes (``sync``: one
packet per SPI frame, START at chip select; ``free``: the ground transmitter
back to back with the latest SPI payload) on a clean channel, for the
delays; a loss run at 1.28 Mbit/s, BER 1e-3, synchronised (the issue's CI
sample); a fault scenario at 1.28 Mbit/s on the same channel (a stuck
downlink for 14 frames, then a garbage burst of 4 frames) for the watchdog. Every run's own figures
go to ``build/bench/system_runs.json``, the plot to
``build/bench/system_delays.png``.

Keys of ``build/bench/system.json`` (rates as strings in bit/s):

- ``loop_delay_us[mode][rate]`` = ``{mean, min, max}``: end of a frame's
  setpoints (the SCLK edge sampling MOSI bit 63) to the positions sampled in
  answer to it readable at the ground port; ``jitter_us[mode][rate]`` its
  max - min;
- ``dac_delay_us[mode][rate]`` = ``{mean, min, max}``: the same frame end to
  the first DAC update (LDAC) with that frame's currents;
- ``watchdog_us_max``: last good downlink packet to zero current, the worst
  of all runs (the fault scenario trips it);
- ``packets``: frames sent, all runs; ``packets_lost``: frames whose setpoints
  never reached the platform (:func:`lost`), all runs, the loss run's and the
  fault scenario's included; ``undetected``: packets taken that nobody sent; ``garbage_enables``:
  DAC updates with a motor on that no valid packet commanded (must be 0).

- ``link_identity``: two systems in one room (issue 21), two ground +
  platform pairs of format 2 on one downlink channel, each platform's
  receiver captured by the other pair's ground for 375 us of every 1000 us
  (``sim/system/two_pairs_bench.py``, :data:`TWO_PAIRS_FRAMES` frames a
  pair): ``cured`` with two identities, ``baseline`` with both pairs built
  and configured with one; per platform (``platform_a``, ``platform_b``)
  and summed: ``foreign_taken`` (packets of the other pair the link's own
  checks passed), ``foreign_dropped`` (the platform's ``downlink_dropped``
  counter), ``foreign_obeyed`` (passed on to its watchdog and motors),
  ``foreign_frames_on_dac`` (the other pair's frames whose currents its DACs
  showed), ``own_taken``, ``own_obeyed``, ``own_frames_on_dac``,
  ``undetected``, and ``frames`` per pair.

Uplink losses are not in ``packets_lost``: the bench does not report how
many uplink packets the platform sent, so a loss count of them would be a
guess (``mlcms system`` shows the ground receiver's dropped decodes).
"""

import json
import sys
import tempfile
import threading
import time
from pathlib import Path

from firmware.system import CLK_HZ, NAME

#: The thesis' bit rates (spec/system.md), bit/s.
RATES = (768_000, 1_024_000, 1_280_000, 1_536_000)
MODES = ("sync", "free")
#: The crystals' offsets, ground and platform (the issue: +-50 ppm at least).
PPM = (50.0, -50.0)
#: Frames per run, full and quick.
FRAMES = {False: 100, True: 10}
#: The loss run: the issue's CI sample (1.28 Mbit/s, BER 1e-3), frames (full, quick).
LOSS = dict(bit_rate=1_280_000, mode="sync", ber=1e-3)
LOSS_FRAMES = {False: 300, True: 10}
#: The fault scenario (full, quick): a stuck downlink long enough to trip
#: the watchdog (8 packet periods: 769 us at 1.28 Mbit/s, 6.2 frames at 8 kHz;
#: full: 14 frames, past twice that, so the bench also checks that the
#: uplink reports the trip), then a garbage burst, and frames after each
#: for the link to come back (the bench checks it). Both stuck faults start
#: at frame 5, so the last good packet is frame 4's, whose enables (motors 0
#: and 2) share one with frame 3's (motor 2): the bench times the trip to the
#: first all-zero DAC update after the last good packet, and a frame that
#: moves the only enable from one motor to another gives one 12 us after it
#: (the time-shared commutator half way round; measured with the stuck
#: downlink from frame 2).
FAULT_RATE = 1_280_000
FAULTS = {
    False: dict(frames=40, faults=[{"kind": "stuck", "direction": "down", "frame": 5, "frames": 14},
                                   {"kind": "garbage", "direction": "down", "frame": 25, "frames": 4}]),
    True: dict(frames=26, faults=[{"kind": "stuck", "direction": "down", "frame": 5, "frames": 8},
                                  {"kind": "garbage", "direction": "down", "frame": 16, "frames": 2}]),
}


class RunFailed(RuntimeError):
    """A system run whose checks failed (the message names the run and its log)."""


def design(bit_rate):
    """The system benches' one top (``firmware.system.simulation_top``), so
    that the suite and these commands share one compile per bit rate."""
    from firmware.system import simulation_top

    return simulation_top(bit_rate)


#: One emit at a time (Amaranth elaborates in this process; runs go two at a
#: time in threads), and once per bit rate in a process.
_EMIT_LOCK = threading.Lock()
_VERILOG = {}


def control_hz(bit_rate):
    """The controller's rate at ``bit_rate``: the thesis' 8 kHz (ch. 6.3) where
    a packet (123 bits) fits in its period; 6 kHz at 0.768 Mbit/s, whose packet
    (160 us) is longer than 125 us (8 kHz would skip every other frame)."""
    from host.link.packet import PACKET_BITS

    return 8000.0 if PACKET_BITS / bit_rate <= 1 / 8000 else 6000.0


def sclk_hz_for(bit_rate):
    """The controller's SCLK at ``bit_rate``, Hz: the bench's 6 MHz, but at
    1.536 Mbit/s the nominal f_clk / 4 (6.189 MHz), the only SCLK whose 64
    bits are in before the synchronised transmitter latches, 16 bit times
    after chip select (docs/spi-frame.md); with 6 MHz every frame comes in
    after its latch (measured: the platform took only the all-zero idle
    payload, motors off)."""
    return CLK_HZ / 4 if bit_rate > 1_280_000 else 6.0e6


#: The most frames of one run: about 0.14 s each on this 2-core machine, and
#: the recorded lines grow with them (``mlcms system --packets`` has the same bound).
MAX_FRAMES = 5000


def run(bit_rate, mode, frames, *, ber=0.0, faults=(), seed=1, ppm=PPM, sclk_hz=None, on_progress=None,
        poll_s=0.25):
    """One system bench run; returns its figures (the bench's ``result`` JSON).

    Parameters
    ----------
    bit_rate : int, bit/s
    mode : ``"sync"`` or ``"free"``
    frames : int
        Control periods (SPI frames) to send, at :func:`control_hz`.
    ber : float
        Bit error ratio of both channels.
    faults : list of dict
        The bench's fault schedule.
    seed : int
    ppm : (float, float)
        Ground and platform crystal offsets, ppm.
    sclk_hz : float or None, Hz
        The controller's SCLK (None: :func:`sclk_hz_for`).
    on_progress : callable or None
        ``on_progress(phase, k)`` every ``poll_s`` seconds: ``phase`` is
        ``"emit"``, ``"compile"`` (once per design content, cached in
        ``build/sim/``), ``"configure"`` (the simulation up to the first
        frame: the driver over the UART) or ``"simulate"``; ``k`` the frames
        sent so far (the bench's progress file, every 10 frames).

    Raises
    ------
    RunFailed
        The bench's checks failed (the first failure and the simulator log).
    ValueError
        ``frames`` above :data:`MAX_FRAMES` (memory and time: the recorded
        lines grow with the run).
    """
    from contract.checks import check_int

    from .. import toolchain

    check_int(frames, "Frame count", minimum=1, maximum=MAX_FRAMES)

    with tempfile.TemporaryDirectory(prefix="mlcms-system-") as tmp:
        result = Path(tmp) / "result.json"
        progress = Path(tmp) / "progress"
        progress.write_text("")
        params = {"bit_rate": bit_rate, "mode": mode, "frames": frames, "ber": ber, "ppm": list(ppm),
                  "control_hz": control_hz(bit_rate), "faults": list(faults), "seed": seed,
                  "result": str(result), "progress": str(progress)}
        params["sclk_hz"] = float(sclk_hz_for(bit_rate) if sclk_hz is None else sclk_hz)
        state = {"phase": "emit"}

        # What run_bench does, in steps, so that the phase can be shown.
        def job():
            with _EMIT_LOCK:
                if bit_rate not in _VERILOG:
                    _VERILOG[bit_rate] = toolchain.emit(design(bit_rate), NAME)
            state["phase"] = "compile"
            build_dir = toolchain.compile_design(NAME, {f"{NAME}.v": _VERILOG[bit_rate]}, NAME)
            state["phase"] = "configure"
            toolchain.simulate(build_dir, NAME, "sim.system.system_bench", params=params)

        def phase(lines):
            if len(lines) >= 2 and state["phase"] == "configure":
                state["phase"] = "simulate"
            return state["phase"]

        def failed(text):
            first = text[1] if len(text) > 1 and text[0].startswith("cocotb tests failed") else text[0]
            log = next((line for line in text if "simulator log" in line), "")
            return f"{bit_rate} bit/s {mode}: {first[:300]}{' ' + log if log else ''}"

        _follow(job, f"system-{bit_rate}-{mode}", progress, phase, failed, on_progress, poll_s)
        if on_progress is not None:
            on_progress("done", frames)
        return json.loads(result.read_text())


def _follow(work, name, progress, phase, failed, on_progress, poll_s):
    """Run ``work()`` in a thread (the simulator itself runs in a
    subprocess) and follow it: every ``poll_s`` seconds ``on_progress(
    phase(lines), k)``, ``k`` the newest count of the bench's ``progress``
    file (its lines). An ``AssertionError`` (the bench's checks) becomes
    :class:`RunFailed` with ``failed(its non-empty lines)``; any other
    error is raised as it is."""
    error = []

    def job():
        try:
            work()
        except BaseException as e:       # handed to the caller's thread
            error.append(e)

    worker = threading.Thread(target=job, name=name, daemon=True)
    worker.start()
    k = 0
    while worker.is_alive():
        worker.join(poll_s)
        lines = progress.read_text().split()
        if len(lines) >= 2:
            k = int(lines[-2])
        if on_progress is not None:
            on_progress(phase(lines), k)
    if error and isinstance(error[0], AssertionError):
        text = [line.strip() for line in str(error[0]).strip().splitlines() if line.strip()]
        raise RunFailed(failed(text)) from None
    if error:
        raise error[0]


#: The link identity's two-pair runs: frames per pair (full, quick).
TWO_PAIRS_FRAMES = {False: 500, True: 12}


def two_pairs_jobs(quick):
    """The two-pair runs: two identities (``cured``), and one identity for
    both pairs, built and configured alike (``baseline``)."""
    from sim.system.two_pairs import IDENTITIES

    same = (IDENTITIES[0],) * 2
    frames = TWO_PAIRS_FRAMES[quick]
    return [dict(kind="two_pairs", case="cured", frames=frames, identities=IDENTITIES,
                 ground_identities=IDENTITIES),
            dict(kind="two_pairs", case="baseline", frames=frames, identities=same, ground_identities=same)]


def run_two_pairs(job, on_progress=None, poll_s=0.25):
    """One two-pair run (``sim.system.two_pairs.run``), followed as :func:`run`
    follows a system run; returns its figures.

    Raises
    ------
    RunFailed
        The bench's checks failed.
    """
    from sim.system.two_pairs import run as two_pairs

    with tempfile.TemporaryDirectory(prefix="mlcms-two-pairs-") as tmp:
        progress = Path(tmp) / "progress"
        progress.write_text("")
        result = {}

        def work():
            result.update(two_pairs(frames=job["frames"], identities=job["identities"],
                                    ground_identities=job["ground_identities"],
                                    progress=str(progress), emit_lock=_EMIT_LOCK))

        _follow(work, f"two-pairs-{job['case']}", progress, lambda lines: "simulate" if lines else "build",
                lambda text: f"two pairs ({job['case']}): {' '.join(text[:2])[:300]}", on_progress, poll_s)
        if on_progress is not None:
            on_progress("done", job["frames"])
        return result


#: Per platform, the ``link_identity`` keys and the two-pair bench's names for them.
IDENTITY_KEYS = (("foreign_taken", "taken_foreign"), ("foreign_dropped", "downlink_dropped"),
                 ("foreign_obeyed", "passed_foreign"), ("foreign_frames_on_dac", "foreign_frames_on_dac"),
                 ("own_taken", "taken_own"), ("own_obeyed", "passed_own"),
                 ("own_frames_on_dac", "own_frames_on_dac"), ("undetected", "undetected"))


def identity_figures(cured, baseline):
    """``link_identity`` from the two two-pair runs' figures."""
    out = {}
    for case, r in (("cured", cured), ("baseline", baseline)):
        per = {x: {k: r[x][v] for k, v in IDENTITY_KEYS} for x in ("platform_a", "platform_b")}
        out[case] = {**per, **{k: sum(p[k] for p in per.values()) for k, _ in IDENTITY_KEYS},
                     "frames": r["frames"], "identities": r["identities"]}
    return out


def triple(stats):
    """``{mean, min, max}`` of a bench statistic (None where nothing was measured)."""
    if not stats:
        return {"mean": None, "min": None, "max": None}
    return {k: stats[k] for k in ("mean", "min", "max")}


def lost(r):
    """Frames of a run whose setpoints never reached the platform.

    A frame is taken when a DAC update shows its currents or an uplink
    packet carries its enables back (the bench's ``dac_delay_by_frame_us``
    and ``loop_delay_by_frame_us``; the enables of any 7 frames in a row
    differ). In ``sync`` mode that is ``frames - down_taken`` (one packet per
    frame); in ``free`` mode a frame's payload may go out in several
    back-to-back packets or in none (superseded by the next frame before a
    latch sends it). Either record alone undercounts: an answer lost on the
    uplink, or a DAC update later than the bench looks (40 DAC updates,
    255 us, which a free-running 0.768 Mbit/s frame can exceed).
    """
    taken = set(r["dac_delay_by_frame_us"]) | set(r["loop_delay_by_frame_us"])
    return r["frames"] - len(taken)


def figures(runs, extra=()):
    """The bench's keys from system runs.

    Parameters
    ----------
    runs : list of dict
        Bench results (each has its ``mode`` and ``bit_rate``): the delays.
    extra : list of dict
        Further runs (the loss run, the fault scenario) that count into the
        totals and the watchdog only.
    """
    out = {"loop_delay_us": {}, "jitter_us": {}, "dac_delay_us": {}}
    for r in runs:
        mode, rate = r["mode"], str(r["bit_rate"])
        loop = triple(r["loop_delay_us"])
        out["loop_delay_us"].setdefault(mode, {})[rate] = loop
        out["jitter_us"].setdefault(mode, {})[rate] = (None if loop["max"] is None
                                                      else loop["max"] - loop["min"])
        out["dac_delay_us"].setdefault(mode, {})[rate] = triple(r["dac_delay_us"])
    every = list(runs) + list(extra)
    trips = [r["watchdog_us_max"] for r in every if r["watchdog_us_max"] is not None]
    out["watchdog_us_max"] = max(trips) if trips else None
    out["packets"] = sum(r["frames"] for r in every)
    out["packets_lost"] = sum(lost(r) for r in every)
    out["undetected"] = sum(r["undetected"] for r in every)
    out["garbage_enables"] = sum(r["garbage_enables"] for r in every)
    return out


def prediction_us(bit_rate):
    """The synchronised loop's air time: two packets' 107 bits after START, us."""
    return 2 * 107 * 1e6 / bit_rate


def _num(v, fmt="8.1f"):
    return f"{v:{fmt}}" if v is not None else f"{'-':>{len(format(0.0, fmt))}}"


def table(fig):
    """The figures beside the thesis' (table 6.2 estimate, table 6.3 jitter), as text."""
    from host.control.study import THESIS_DELAY_ESTIMATE_US, THESIS_JITTER_US

    lines = [f"  {'mode':<5} {'rate':>7} {'loop mean':>9} {'min':>8} {'max':>8} {'jitter':>8} "
             f"{'2x107 bit':>9} {'dac mean':>8} {'min':>8} {'max':>8} {'thesis 6.2':>10} {'thesis 6.3':>10}",
             f"  {'':<5} {'Mbit/s':>7} {'us':>9} {'us':>8} {'us':>8} {'us':>8} {'us':>9} {'us':>8} {'us':>8} "
             f"{'us':>8} {'delay us':>10} {'jitter us':>10}"]
    for mode, per in fig["loop_delay_us"].items():
        for rate, loop in per.items():
            r = int(rate)
            dac = fig["dac_delay_us"][mode][rate]
            lines.append(f"  {mode:<5} {r / 1e6:>7.3f} {_num(loop['mean'], '9.1f')} {_num(loop['min'])} "
                         f"{_num(loop['max'])} {_num(fig['jitter_us'][mode][rate], '8.2f')} "
                         f"{prediction_us(r):>9.1f} {_num(dac['mean'])} {_num(dac['min'])} {_num(dac['max'])} "
                         f"{THESIS_DELAY_ESTIMATE_US[r]:>10} {THESIS_JITTER_US[r]:>10}")
    wd = fig["watchdog_us_max"]
    lines.append(f"  thesis measured: 270 us mean added closed-loop delay at 1.536 Mbit/s (free running, "
                 f"commutation in the controller)")
    lines.append(f"  packets {fig['packets']}, downlink lost {fig['packets_lost']}, undetected "
                 f"{fig['undetected']}, garbage enables {fig['garbage_enables']}, watchdog "
                 f"{'-' if wd is None else f'{wd:.1f} us'} (last good packet to zero current, worst)")
    return "\n".join(lines)


def _say(text):
    print(text, file=sys.stderr, flush=True)


#: Written next to ``system.json``: every run's own figures, and the plot.
RUNS_FILE = "system_runs.json"
FIGURE = "system_delays.png"


def measure(quick):
    from concurrent.futures import ThreadPoolExecutor

    from ..plots import save
    from ..plots.system import delays
    from ..progress import bar
    from . import folder

    frames = FRAMES[quick]
    # by mode, so that the two workers build two different designs at a time
    jobs = [dict(bit_rate=rate, mode=mode, frames=frames) for mode in MODES for rate in RATES]
    jobs.append(dict(LOSS, frames=LOSS_FRAMES[quick]))
    jobs.append(dict(bit_rate=FAULT_RATE, mode="sync", ber=LOSS["ber"], **FAULTS[quick]))
    # the link identity's runs first: the longest of the full bench
    pairs = two_pairs_jobs(quick)
    jobs = pairs + jobs
    t0 = time.perf_counter()
    _say(f"bench system: {len(jobs) - 4} delay runs of {frames} frames (4 rates x sync/free, clean channel), "
         f"a loss run ({LOSS_FRAMES[quick]} frames, BER {LOSS['ber']:g}) and a fault scenario "
         f"({FAULTS[quick]['frames']} frames, the same BER), and the link identity's two runs of two pairs on one "
         f"channel ({TWO_PAIRS_FRAMES[quick]} frames a pair), two at a time; each design is emitted and built once "
         f"(Verilator: 1-2 min each, then cached in build/sim/)")
    lock = threading.Lock()
    done = {}
    failures = []
    with bar(sum(j["frames"] for j in jobs), "bench system", unit="frame") as b:
        def one(i, job):
            if job.get("kind") == "two_pairs":
                name = f"two pairs on one channel, {job['case']}"
            else:
                name = (f"{job['bit_rate'] / 1e6:.3f} Mbit/s {job['mode']}"
                        f"{' faults' if job.get('faults') else ''}{' BER %g' % job['ber'] if job.get('ber') else ''}")
            phases = {}

            def follow(phase, k):
                with lock:
                    if phases.get("last") != phase:
                        phases["last"] = phase
                        b.write(f"  [{i}/{len(jobs)}] {name}: {phase} (t = {time.perf_counter() - t0:.0f} s)",
                                file=sys.stderr)
                    b.update(k - done.get(i, 0))
                    done[i] = k

            try:
                if job.get("kind") == "two_pairs":
                    return run_two_pairs(job, on_progress=follow)
                return run(on_progress=follow, **job)
            except RunFailed as e:
                with lock:
                    b.write(f"  [{i}/{len(jobs)}] {name}: FAILED {e}", file=sys.stderr)
                    failures.append(str(e))
                return None

        pool = ThreadPoolExecutor(2)
        try:
            results = list(pool.map(one, range(1, len(jobs) + 1), jobs))
        except BaseException:
            # Ctrl-C: start none of the queued runs; those under way end as
            # mlcms.cli ends every process they start
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
    if failures:
        raise RuntimeError(f"{len(failures)} system run(s) failed, nothing written: " + "; ".join(failures))
    results, identity = results[len(pairs):], results[:len(pairs)]
    out = figures(results[:-2], extra=results[-2:])
    out["link_identity"] = identity_figures(*identity)
    dest = folder()
    (dest / RUNS_FILE).write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    save(delays(out), dest / FIGURE)
    return out


#: How long a run takes (docs/system.md, this 2-core machine, shared).
ESTIMATE = {False: "about 20 min with the six designs built at load 3-4 (the two-pair runs, 500 frames a pair, "
                   "14 min 25 s of it, both at once; the single-pair runs 4 min 48 s at load 2-2.7), a few "
                   "min more for their first builds (6 Verilator compiles, two at a time)",
            True: "about 1-2 min with the six designs built (69 s at load 0.5, the two-pair runs done "
                  "after 26 s; 2 min 3 s at load 3.8), about 3-6 min with none (3 min 4 s with the machine "
                  "busy with a test run, 5 min 47 s at load 3-4)"}
#: The table after a run (``mlcms bench`` prints it), then these figures.
summary_table = table
HEADLINE = (
    ("packets", "frames sent, all runs", ""),
    ("packets_lost", "frames lost (setpoints never reached the platform)", ""),
    ("undetected", "packets taken that nobody sent", ""),
    ("garbage_enables", "motor enables no valid packet commanded", ""),
    ("watchdog_us_max", "watchdog: last good packet to zero current, worst", "us"),
    ("link_identity.cured.foreign_taken", "two pairs, two identities: packets of the other pair taken", ""),
    ("link_identity.cured.foreign_dropped", "  dropped and counted (downlink_dropped)", ""),
    ("link_identity.cured.foreign_obeyed", "  obeyed", ""),
    ("link_identity.baseline.foreign_obeyed", "two pairs, one identity: packets of the other pair obeyed", ""),
)
#: Folders of build/ the runs write besides build/bench/ (the compiled designs).
OUTPUTS = ("sim",)
