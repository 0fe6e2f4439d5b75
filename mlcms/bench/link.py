"""``mlcms bench link``: model throughput, undetected errors, latency, size.

Figures (keys of ``build/bench/link.json``):

- ``encode_packets_per_s``, ``decode_packets_per_s``, ``loop_packets_per_s``:
  host model throughput on one core (decode target: 1e6/s).
- ``packets`` and ``undetected_per_million``, keyed by BER: random payloads,
  independent bit errors over all 123 bits, a packet counts only if its
  START is intact (or one bit off, with the tolerance); undetected = accepted
  with a wrong payload. Both cores are used.
- ``latency_us`` keyed by bit rate: latch to valid on the thesis clock, next
  to the thesis' eq. 6.4 single-link delay 3 n_p / (2 d_r) and air time.
- ``start_tolerance_loss``: packet loss with and without the one-wrong-bit
  START tolerance at BER 1e-3 and 1e-2, and false locks per million bits.
- ``dcr_tolerance``: largest clock offset (each sign) with zero bit errors
  per peak jitter, under worst-case jitter (every run of equal bits
  shortened or lengthened by twice the jitter) and packets that hold the
  longest runs the format allows (11 bits), for an exact 16x tick and for
  the thesis clock at each rate; ``dcr_tolerance_theory`` is the spec's
  bound for L = 11.
- ``ice40_lc``: logic cells (``tx``, ``rx``) on an iCE40 UP5K: YoWASP Yosys
  ``synth_ice40``, packed by YoWASP nextpnr-ice40; ``ice40`` has the cells.
"""

import multiprocessing as mp
import time

import numpy as np

BERS = {"1e-3": 1e-3, "1e-2": 1e-2, "3e-2": 3e-2}
RATES = (768_000, 1_024_000, 1_280_000, 1_536_000)
CLK = 24_756_000


def _throughput(n):
    from host.link import decode_packets, encode_packets, loopback

    rng = np.random.default_rng(0)
    p = rng.integers(0, 2**63, size=n, dtype=np.uint64)
    encode_packets(p[:1000])
    t = time.perf_counter()
    bits = encode_packets(p)
    enc = n / (time.perf_counter() - t)
    t = time.perf_counter()
    decode_packets(bits)
    dec = n / (time.perf_counter() - t)
    m = max(256, n // 200)
    t = time.perf_counter()
    loopback.run(packets=m, seed=2)
    loop = m / (time.perf_counter() - t)
    return enc, dec, loop


def _error_chunk(args):
    """Count (sent, start-lost, accepted, undetected) for one chunk."""
    from host.link import decode_packets, encode_packets
    from host.link.packet import START_ARRAY

    ber, n, seed, tol = args
    rng = np.random.default_rng(seed)
    p = rng.integers(0, 2**63, size=n, dtype=np.uint64) * np.uint64(2) + rng.integers(0, 2, size=n, dtype=np.uint64)
    bits = encode_packets(p)
    # sparse errors: draw the count per packet, then positions
    k = rng.binomial(123, ber, size=n)
    rows = np.repeat(np.arange(n), k)
    cols = rng.integers(0, 123, size=rows.size)
    np.bitwise_xor.at(bits, (rows, cols), 1)
    start_err = (bits[:, :16] != START_ARRAY).sum(axis=1)
    framed = start_err <= tol
    got, status = decode_packets(bits[framed])
    accepted = status <= 1
    wrong = accepted & (got != p[framed])
    return n, int(np.count_nonzero(~framed)), int(np.count_nonzero(accepted)), int(np.count_nonzero(wrong))


def _errors(ber, total, tol=0, chunk=1_000_000, seed=10):
    jobs = [(ber, min(chunk, total - i), seed + j, tol) for j, i in enumerate(range(0, total, chunk))]
    with mp.get_context("fork").Pool(2) as pool:
        res = pool.map(_error_chunk, jobs)
    sent = sum(r[0] for r in res)
    lost_start = sum(r[1] for r in res)
    accepted = sum(r[2] for r in res)
    wrong = sum(r[3] for r in res)
    return {"packets": sent, "start_lost": lost_start, "accepted": accepted, "undetected": wrong,
            "loss": 1 - (accepted - wrong) / sent}


def _false_locks(ber, packets, tol):
    """START candidates that are not real packet starts, per million bits."""
    from host.link import channel
    from host.link.receiver import find_candidates

    rng = np.random.default_rng(5)
    s = channel.packet_stream(rng.integers(0, 2**63, size=packets, dtype=np.uint64))
    bits, _ = channel.flip_bits(s.bits, ber, rng)
    k, _ = find_candidates(bits, tol)
    real = set(range(122, bits.size, 123))
    false = sum(1 for x in k.tolist() if x not in real)
    return 1e6 * false / bits.size


def _dcr_tolerance(clk_hz, bit_rate, jitter, packets, offsets):
    """Largest |offset| (both signs) with zero bit errors at this jitter."""
    from host.link import channel, dcr
    from host.link.timing import strobe_cycles

    rng = np.random.default_rng(3)
    worst, _ = channel.long_run_payloads(search=50_000)
    p = np.concatenate([np.array(worst, np.uint64), rng.integers(0, 2**63, size=packets, dtype=np.uint64)])
    s = channel.packet_stream(p)
    cps = clk_hz / (16 * bit_rate)
    def error_free(e):
        n = int(40 + (s.bits.size + 2) * 16 * cps / (1 + e)) + 64
        for phase in (1, -1):  # worst-case jitter, both alignments
            for t0 in (40.0, 40.37, 40.71):  # and a few sampling phases
                line = channel.line_from_bits(s.bits, 16, n, cycles_per_sample=cps, offset=e,
                                              jitter=jitter, t0=t0, worst_case=phase)
                ticks = strobe_cycles(clk_hz, 16 * bit_rate, n)
                bits, _ = dcr.recover(line[ticks])
                win = np.lib.stride_tricks.sliding_window_view(bits, 16)
                first = np.nonzero((win == s.bits[:16]).all(axis=1))[0]
                if not (first.size and np.array_equal(bits[first[0]:first[0] + s.bits.size], s.bits)):
                    return False
        return True

    best = {}
    for sign in (1, -1):
        best[sign] = 0.0
        for off in offsets:
            if not error_free(sign * off):
                break
            best[sign] = off
    return {"plus": best[1], "minus": -best[-1]}


def measure(quick):
    from hdl.link.params import THESIS_CLK_HZ
    from hdl.link.receiver import Receiver
    from hdl.link.transmitter import Transmitter
    from host.link import loopback

    from ..hdltools import emit, ice40_stat

    out = {}
    enc, dec, loop = _throughput(200_000 if quick else 2_000_000)
    out["encode_packets_per_s"] = round(enc)
    out["decode_packets_per_s"] = round(dec)
    out["loop_packets_per_s"] = round(loop)

    sizes = {"1e-3": 2_000_000 if quick else 100_000_000, "1e-2": 1_000_000 if quick else 20_000_000,
             "3e-2": 1_000_000 if quick else 10_000_000}
    out["packets"], out["undetected_per_million"], out["undetected"], out["loss"] = {}, {}, {}, {}
    for key, ber in BERS.items():
        r = _errors(ber, sizes[key])
        out["packets"][key] = r["packets"]
        out["undetected"][key] = r["undetected"]
        out["undetected_per_million"][key] = 1e6 * r["undetected"] / r["packets"]
        out["loss"][key] = r["loss"]

    out["latency_us"], out["thesis_eq_6_4_us"], out["air_time_us"] = {}, {}, {}
    # thesis table 6.2: added closed-loop delay of two links, us
    out["thesis_table_6_2_us"] = {"768000": 480, "1024000": 360, "1280000": 288, "1536000": 240}
    for rate in RATES:
        r = loopback.run(bit_rate=rate, clk_hz=CLK, packets=256 if quick else 2048, seed=4)
        out["latency_us"][str(rate)] = r["latency_us_mean"]
        out["thesis_eq_6_4_us"][str(rate)] = 1e6 * 3 * 123 / (2 * rate)
        out["air_time_us"][str(rate)] = 1e6 * 107 / rate

    n = 200_000 if quick else 5_000_000
    out["start_tolerance_loss"] = {}
    for key in ("1e-3", "1e-2"):
        without = _errors(BERS[key], n, tol=0, seed=20)
        with_ = _errors(BERS[key], n, tol=1, seed=20)
        out["start_tolerance_loss"][key] = {"without": without["loss"], "with": with_["loss"],
                                            "undetected_with": with_["undetected"]}
    fl_packets = 2000 if quick else 40_000
    out["false_locks_per_million_bits"] = {
        "without": _false_locks(1e-2, fl_packets, 0), "with": _false_locks(1e-2, fl_packets, 1)}

    offsets = np.round(np.arange(0.0025, 0.0601, 0.0025), 4).tolist()
    pk = 20 if quick else 120
    out["dcr_tolerance"] = {"exact_tick": {}, "thesis_clock": {}}
    for j in (0, 1, 2, 3):
        out["dcr_tolerance"]["exact_tick"][f"jitter_{j}"] = _dcr_tolerance(
            16 * 1_280_000, 1_280_000, j, pk, offsets)
    for rate in RATES:
        out["dcr_tolerance"]["thesis_clock"][str(rate)] = {
            f"jitter_{j}": _dcr_tolerance(CLK, rate, j, pk, offsets) for j in (0, 1, 2)}

    # docs/link.md: with offset > 0 meaning the transmitter is fast (bits
    # shorter), an 11-bit run is counted right for
    # -(8 - 2j) / 176 < offset <= (7 - 2j) / 176 (the spec rounds 7 to 6).
    out["dcr_tolerance_theory"] = {
        f"jitter_{j}": {"plus": (7 - 2 * j) / 176, "minus": -(8 - 2 * j) / 176} for j in (0, 1, 2, 3)}
    tx = ice40_stat(emit(Transmitter(clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000), "link_tx"), "link_tx")
    rx = ice40_stat(emit(Receiver(clk_hz=THESIS_CLK_HZ, bit_rate=1_280_000), "link_rx"), "link_rx")
    out["ice40_lc"] = {"tx": tx["lc"], "rx": rx["lc"]}
    out["ice40"] = {"tx": tx, "rx": rx}
    return out
