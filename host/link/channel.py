"""Channel models for the link: what a radio does to the line.

The line is modelled as a sequence of bits sent at the transmitter's bit
period, turned into edge times, distorted, and sampled on the receiver's
clock. Times are in receiver clock cycles (floats) so that clock offset and
jitter are exact and independent of the clock frequency.

Impairments
-----------
- independent bit errors at a BER (:func:`flip_bits`) and bursts of errors
  (:func:`burst_errors`, a Gilbert-Elliott two-state channel);
- clock offset between the two ends (``offset``: the transmitter's clock is
  ``1 + offset`` times the nominal, so its bits are shorter for
  ``offset > 0``);
- edge jitter, uniform in ``[-jitter, +jitter]`` receiver samples;
- noise bursts (random levels), a dead line (constant level), truncated
  packets and a transmitter restart mid-packet (:func:`packet_stream`).
"""

from dataclasses import dataclass

import numpy as np

from contract.checks import check_choice, check_int, check_real, is_real

from .packet import PACKET_BITS, as_bits, encode_packets

#: The clock offsets the line model takes (``line_from_bits``): the receiver
#: itself loses every packet well inside this (about +-4 %, docs/link.md).
OFFSET_LIMIT = 0.2


def _check_probability(name, p):
    if not is_real(p):
        raise TypeError(f"{name} must be a probability in [0, 1], not {p!r}")
    if not 0 <= p <= 1:  # NaN fails both
        raise ValueError(f"{name} must be a probability in [0, 1], not {p!r}")
    return float(p)


def check_offset(offset):
    """A clock offset the line model can represent: a number in (-0.2, 0.2)."""
    if not is_real(offset):
        raise TypeError(f"Clock offset must be a number within +-20 % (-0.2 < offset < 0.2), "
                        f"not {offset!r}")
    if not -OFFSET_LIMIT < offset < OFFSET_LIMIT:
        raise ValueError(f"Clock offset must be a number within +-20 % (-0.2 < offset < 0.2), "
                         f"not {offset!r}")
    return float(offset)


def check_jitter(jitter, samples_per_bit=16):
    """A peak edge jitter the line model can represent: [0, half a bit) samples."""
    half = samples_per_bit / 2
    if not is_real(jitter):
        raise TypeError(f"Jitter must be a number of samples in [0, {half:g}), not {jitter!r}")
    if not 0 <= jitter < half:
        raise ValueError(f"Jitter must be a number of samples in [0, {half:g}), not {jitter!r}")
    return float(jitter)


def _check_rng(rng, optional=False):
    if rng is None and optional:
        return np.random.default_rng()
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"Random generator must be a numpy.random.Generator, not {rng!r}")
    return rng


def _bits_1d(bits, what="Bits"):
    bits = as_bits(bits, what)
    if bits.ndim != 1:
        raise ValueError(f"{what} must be a 1-D sequence, not shape {bits.shape!r}")
    return bits


def flip_bits(bits, ber, rng):
    """Flip each bit independently with probability ``ber``; returns (bits, mask)."""
    _check_probability("BER", ber)
    _check_rng(rng)
    bits = as_bits(bits, "Bits")
    mask = (rng.random(bits.shape) < ber).astype(np.uint8)
    return bits ^ mask, mask


def burst_errors(bits, p_enter, p_exit, ber_bad, rng, ber_good=0.0):
    """Gilbert-Elliott errors: a good and a bad state with their own BER.

    ``p_enter`` / ``p_exit`` are the per-bit probabilities of entering and
    leaving the bad state. Returns ``(bits, mask)``.
    """
    for name, p in (("Burst entry probability", p_enter), ("Burst exit probability", p_exit),
                    ("Bad-state BER", ber_bad), ("Good-state BER", ber_good)):
        _check_probability(name, p)
    _check_rng(rng)
    bits = _bits_1d(bits)
    bad = np.zeros(bits.size, dtype=bool)
    state = False
    u = rng.random(bits.size)
    for i in range(bits.size):
        state = (u[i] >= p_exit) if state else (u[i] < p_enter)
        bad[i] = state
    ber = np.where(bad, ber_bad, ber_good)
    mask = (rng.random(bits.size) < ber).astype(np.uint8)
    return bits ^ mask, mask


@dataclass
class Stream:
    """Bits on the wire and which packet each bit belongs to."""

    bits: np.ndarray       # uint8
    packet: np.ndarray     # index of the packet each bit belongs to (-1: idle)
    payloads: np.ndarray   # uint64, the payload of each packet


def packet_stream(payloads, truncate=None, restart=None, idle_bits=0, rng=None):
    """Back-to-back packets, optionally damaged at the transmitter.

    Parameters
    ----------
    truncate : dict {packet index: bits kept}
        Cut a packet after that many bits and leave the line idle (low) for
        ``idle_bits`` bit times, as when a transmitter stops mid-packet.
    restart : dict {packet index: bits kept}
        Cut a packet and start the next one at once (a transmitter reset).
    """
    pk = encode_packets(payloads)
    payloads = np.asarray(payloads, dtype=np.uint64)
    idle_bits = check_int(idle_bits, "Idle bits", minimum=0)
    truncate, restart = truncate or {}, restart or {}
    for what, cuts in (("Truncate", truncate), ("Restart", restart)):
        if not isinstance(cuts, dict):
            raise TypeError(f"{what} must be a dict {{packet index: bits kept}}, not {cuts!r}")
        for i, kept in cuts.items():
            check_int(i, f"{what} packet index", minimum=0, maximum=max(0, payloads.size - 1))
            check_int(kept, f"{what} bits kept", minimum=0, maximum=PACKET_BITS)
    parts, owner = [], []
    for i in range(payloads.size):
        bits = pk[i]
        if i in truncate:
            bits = bits[:truncate[i]]
            parts += [bits, np.zeros(idle_bits, np.uint8)]
            owner += [np.full(bits.size, i), np.full(idle_bits, -1)]
        elif i in restart:
            bits = bits[:restart[i]]
            parts.append(bits)
            owner.append(np.full(bits.size, i))
        else:
            parts.append(bits)
            owner.append(np.full(PACKET_BITS, i))
    return Stream(np.concatenate(parts).astype(np.uint8), np.concatenate(owner), payloads)


def line_from_bits(bits, samples_per_bit, n_cycles, *, cycles_per_sample=1.0, offset=0.0,
                   jitter=0.0, t0=0.0, rng=None, idle=0, worst_case=0):
    """Sample a bit sequence on the receiver's clock.

    Parameters
    ----------
    samples_per_bit : float
        Receiver samples per nominal bit (16).
    cycles_per_sample : float
        Receiver clock cycles per sample (1 for an exact 16x tick).
    offset : float
        Relative clock offset of the transmitter (0.02 = 2 % fast).
    jitter : float, samples
        Peak edge jitter (uniform).
    t0 : float, cycles
        When the first bit starts.
    worst_case : 0, 1 or -1
        0: uniform random jitter. +-1: every bit boundary moved by exactly
        ``jitter``, alternating in sign, so that every other run of equal
        bits is ``2 jitter`` samples shorter and the others as much longer
        (the sign picks which): the worst case for the clock recovery.

    Returns the line value in each of ``n_cycles`` cycles; before ``t0`` and
    after the last bit the line is ``idle``.
    """
    samples_per_bit = check_real(samples_per_bit, "Samples per bit", minimum=0, above=True)
    n_cycles = check_int(n_cycles, "Cycle count", minimum=0)
    cycles_per_sample = check_real(cycles_per_sample, "Cycles per sample", minimum=0, above=True)
    offset = check_offset(offset)
    jitter = check_jitter(jitter, samples_per_bit)
    t0 = check_real(t0, "Start time t0")
    check_choice(idle, "Idle level", (0, 1))
    check_choice(worst_case, "Worst case", (0, 1, -1))
    bits = _bits_1d(bits)
    period = samples_per_bit * cycles_per_sample / (1.0 + offset)
    edges = t0 + period * np.arange(bits.size + 1, dtype=np.float64)
    if jitter and worst_case:
        change = np.nonzero(bits[1:] != bits[:-1])[0] + 1  # boundaries where the level changes
        sign = worst_case * np.where(np.arange(change.size) % 2 == 0, 1.0, -1.0)
        edges[change] += sign * jitter * cycles_per_sample
    elif jitter:
        rng = _check_rng(rng, optional=True)
        edges[1:-1] += rng.uniform(-jitter, jitter, bits.size - 1) * cycles_per_sample
        edges = np.maximum.accumulate(edges)
    # A cycle samples the line at its start: bit i covers [edges[i], edges[i+1]).
    t = np.arange(n_cycles, dtype=np.float64)
    i = np.searchsorted(edges, t, side="right") - 1
    inside = (i >= 0) & (i < bits.size)
    out = np.full(n_cycles, idle, dtype=np.uint8)
    out[inside] = bits[i[inside]]
    return out


def noise_burst(line, start, length, rng, mean_run=3.0):
    """Overwrite ``length`` cycles from ``start`` with random levels."""
    line = _bits_1d(line, "Line values").copy()
    start = check_int(start, "Burst start", minimum=0)
    length = check_int(length, "Burst length", minimum=0)
    _check_rng(rng)
    mean_run = check_real(mean_run, "Mean run", minimum=0, above=True)
    end = min(line.size, start + length)
    c = start
    level = int(rng.integers(2))
    while c < end:
        run = 1 + int(rng.exponential(mean_run))
        line[c:min(end, c + run)] = level
        level ^= 1
        c += run
    return line


def dead_line(line, start, length, level=0):
    """Hold the line at ``level`` for ``length`` cycles from ``start``."""
    line = _bits_1d(line, "Line values").copy()
    start = check_int(start, "Dead-line start", minimum=0)
    length = check_int(length, "Dead-line length", minimum=0)
    check_choice(level, "Level", (0, 1))
    line[start:start + length] = level
    return line


def long_run_payloads(n=4, search=200_000, seed=7):
    """Payloads whose packet, followed by the next START, holds the longest
    runs of equal bits the format allows (around the raw CHECK bits)."""
    search = check_int(search, "Search size", minimum=1)
    n = check_int(n, "Payload count", minimum=1, maximum=search)
    seed = check_int(seed, "Seed", minimum=0)
    rng = np.random.default_rng(seed)
    p = rng.integers(0, 2**63, size=search, dtype=np.uint64) * np.uint64(2) + np.uint64(1)
    bits = encode_packets(p)
    tail = np.concatenate([bits[:, 90:], np.tile(bits[0, :8], (p.size, 1))], axis=1)
    runs = np.zeros(p.size, dtype=np.int64)
    cur = np.ones(p.size, dtype=np.int64)
    for k in range(1, tail.shape[1]):
        cur = np.where(tail[:, k] == tail[:, k - 1], cur + 1, 1)
        runs = np.maximum(runs, cur)
    best = np.argsort(runs)[::-1][:n]
    return [int(x) for x in p[best]], int(runs[best[0]])
