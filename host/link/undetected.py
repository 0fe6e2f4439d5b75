"""The link's undetected-error floor from the code structure, not from luck.

An undetected error is a packet that passes all three checks (Hamming
syndrome, 8b10b code groups, CRC-16) with a wrong payload. Monte-Carlo
runs of 1e8 packets see none below BER 1e-3; here the probability is
computed instead:

- **Exact part**: for each payload of a sample, every error pattern of
  weight 1, 2 and 3 in the 107 protected bits is decoded (107, 5 671 and
  198 485 patterns). The decoder never looks at START, which only decides
  whether the packet is framed (at most ``start_tolerance`` wrong START
  bits), so every pattern of weight <= 3 over all 123 bits is covered by
  these counts and the binomial number of ways to put the rest in START.
- **Sampled part** (heavier patterns, needed only at high BER): random
  patterns of each weight 4..10, decoded, their escape fraction measured.
- **Remainder**: the probability of more than 10 errors in the protected
  bits, a bound (every such packet counted as undetected).

With ``n`` the number of bits, ``q = 1 - p`` and ``u_w`` the fraction of
weight-``w`` patterns that escape, the probability of an undetected packet
at BER ``p`` is ``P_frame(p) * sum_w C(107, w) p^w q^(107 - w) u_w``, where
``P_frame = sum_{s <= tol} C(16, s) p^s q^(16 - s)``; the exact figure
keeps only the terms of total weight ``s + w <= 3``.

Everything here models a packet framed at its own START, as the
Monte-Carlo bench does; a false START (a window that looks like START
inside or across packets) is a separate way to accept a wrong payload,
not computed here (``docs/link.md``).
"""

from itertools import combinations
from math import comb

import numpy as np

from contract.checks import check_choice, check_int, check_real

from .packet import (
    CHECK, FORMAT_VERSIONS, PROTECTED_BITS, START_BITS, STATUSES, V2_DATA_BITS, decode_packets,
    encode_packets,
)

#: Columns of an outcome count: the decoder statuses, then "undetected"
#: (accepted with a wrong payload; also counted under "ok"/"corrected").
OUTCOMES = (*STATUSES, "undetected")
UNDETECTED = len(STATUSES)
#: Weights enumerated exactly, and sampled.
EXACT_WEIGHTS = (1, 2, 3)
SAMPLED_WEIGHTS = tuple(range(4, 11))


def error_patterns(weight, n=PROTECTED_BITS):
    """Every pattern of ``weight`` ones in ``n`` bits: ``(C(n, weight), n)`` uint8."""
    weight = check_int(weight, "Weight", minimum=0, maximum=n)
    pos = np.array(list(combinations(range(n), weight)), dtype=np.int64).reshape(-1, weight)
    e = np.zeros((pos.shape[0], n), dtype=np.uint8)
    e[np.arange(pos.shape[0])[:, None], pos] = 1
    return e


def random_payloads(n, rng, version=1):
    """``n`` random payloads of a format version (52 data bits for version 2)."""
    bits = 64 if version == 1 else V2_DATA_BITS
    return rng.integers(0, 1 << bits, size=n, dtype=np.uint64, endpoint=False)


def _outcomes(got, status, want):
    counts = np.bincount(status, minlength=UNDETECTED + 1)[:UNDETECTED + 1].astype(np.int64)
    counts[UNDETECTED] = np.count_nonzero((status <= 1) & (got != want))
    return counts


def enumerate_outcomes(payloads, weights=EXACT_WEIGHTS, version=1, progress=None):
    """Decode every error pattern of each weight on each payload.

    Parameters
    ----------
    payloads : 1-D sequence of int
        Payloads (52-bit data for ``version=2``).
    weights : iterable of int
        Error weights in the 107 protected bits.
    version : 1 or 2
        Format version of encoder and decoder.
    progress : callable(int) or None
        Called with 1 after each payload.

    Returns
    -------
    dict {weight: numpy.ndarray (len(payloads), len(OUTCOMES)) int64}
        How many of the ``C(107, weight)`` patterns ended in each outcome.
    """
    check_choice(version, "Format version", FORMAT_VERSIONS)
    weights = [check_int(w, "Weight", minimum=1, maximum=PROTECTED_BITS) for w in weights]
    payloads = np.asarray(payloads, dtype=np.uint64)
    clean = encode_packets(payloads, version)[:, START_BITS:]
    patterns = {w: error_patterns(w) for w in weights}
    out = {w: np.zeros((payloads.size, len(OUTCOMES)), dtype=np.int64) for w in weights}
    for i, (row, want) in enumerate(zip(clean, payloads)):
        for w, e in patterns.items():
            got, status = decode_packets(e ^ row, version)
            out[w][i] = _outcomes(got, status, want)
        if progress:
            progress(1)
    return out


def sample_outcomes(weight, samples, rng, version=1, pool=4096, chunk=200_000):
    """Decode ``samples`` random patterns of ``weight`` errors on random payloads.

    Returns the outcome counts, ``(len(OUTCOMES),)`` int64.
    """
    weight = check_int(weight, "Weight", minimum=1, maximum=PROTECTED_BITS)
    samples = check_int(samples, "Sample count", minimum=1)
    payloads = random_payloads(pool, rng, version)
    clean = encode_packets(payloads, version)[:, START_BITS:]
    total = np.zeros(len(OUTCOMES), dtype=np.int64)
    left = samples
    while left:
        m = min(chunk, left)
        pos = rng.integers(0, PROTECTED_BITS, size=(m + m // 2 + 16, weight))
        pos.sort(axis=1)
        pos = pos[(np.diff(pos, axis=1) > 0).all(axis=1)][:m]  # distinct positions only
        m = pos.shape[0]
        which = rng.integers(0, pool, size=m)
        rows = clean[which].copy()
        rows[np.arange(m)[:, None], pos] ^= 1
        got, status = decode_packets(rows, version)
        total += _outcomes(got, status, payloads[which])
        left -= m
    return total


def _ber(p):
    return check_real(p, "BER", minimum=0, maximum=1)


def framing_probability(p, start_tolerance):
    """Probability that START has at most ``start_tolerance`` wrong bits at BER ``p``."""
    p = _ber(p)
    check_choice(start_tolerance, "START tolerance", (0, 1))
    return sum(comb(START_BITS, s) * p ** s * (1 - p) ** (START_BITS - s)
               for s in range(start_tolerance + 1))


def exact_undetected(fraction, p, start_tolerance):
    """Probability of an undetected packet from every pattern of weight <= 3 in 123 bits.

    Parameters
    ----------
    fraction : dict {weight: float}
        Escape fraction ``u_w`` of the weight-``w`` protected patterns, for
        ``w`` in 1..3 (exact, from :func:`enumerate_outcomes`).
    p : float
        BER.
    start_tolerance : 0 or 1
    """
    p = _ber(p)
    check_choice(start_tolerance, "START tolerance", (0, 1))
    total = 0.0
    for s in range(start_tolerance + 1):
        for w in EXACT_WEIGHTS:
            if s + w <= 3:
                k = s + w
                total += (comb(START_BITS, s) * comb(PROTECTED_BITS, w) * p ** k
                          * (1 - p) ** (START_BITS + PROTECTED_BITS - k) * fraction[w])
    return total


def weight_probability(w, p, n=PROTECTED_BITS):
    """Binomial probability of exactly ``w`` errors in ``n`` bits at BER ``p``."""
    return comb(n, w) * p ** w * (1 - p) ** (n - w)


def floor_estimate(fraction, p, start_tolerance):
    """Undetected probability with every weight: exact 1..3, sampled 4..10, bound beyond.

    ``fraction`` holds ``u_w`` for every weight in 1..10. Returns
    ``(estimate, remainder_bound)``: the estimate, and the probability of
    more than 10 protected errors on a framed packet (at most that much more).
    """
    p = _ber(p)
    frame = framing_probability(p, start_tolerance)
    est = sum(weight_probability(w, p) * fraction[w] for w in (*EXACT_WEIGHTS, *SAMPLED_WEIGHTS))
    # summed from the tail itself: 1 - (the rest) cancels to nothing at low BER
    beyond = sum(weight_probability(w, p) for w in range(SAMPLED_WEIGHTS[-1] + 1, PROTECTED_BITS + 1))
    return frame * est, frame * beyond


def reserved_check_misses(enumerated):
    """Of the patterns the link's checks miss, how many the version 2 check also misses.

    ``enumerated`` is :func:`enumerate_outcomes` run with ``version=2``:
    a pattern the link's three checks pass with a wrong payload ends as
    ``check`` (caught by the CRC-12) or ``undetected`` (missed by all four).
    Returns ``(caught, missed)`` summed over weights and payloads.
    """
    caught = sum(int(c[:, CHECK].sum()) for c in enumerated.values())
    missed = sum(int(c[:, UNDETECTED].sum()) for c in enumerated.values())
    return caught, missed
