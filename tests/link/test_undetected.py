"""The exact undetected-error floor against brute force and the code's structure."""

import re
from itertools import combinations
from math import comb

import numpy as np
import pytest

from host.link import decode_packet, decode_packets, encode_packet, encode_packets
from host.link import undetected as U
from host.link.packet import CHECK, CORRECTED, ECC, OK, START_ARRAY

# Payloads from a seeded search that have weight-3 patterns escaping all
# three checks (found with host.link.undetected; kept here as data), the
# same for the 52-bit data of format version 2, and two plain ones.
ESCAPING = [0xF35196BBC152A866, 0x22508E81FA16820B]
ESCAPING_V2 = [0xC97F2F66C26E3, 0xDAF027AD3851E]
PLAIN = [0x0123456789ABCDEF, 0]


def hamming_index():
    """Index of each protected wire bit, rebuilt from docs/link.md: BODY bit j
    has the j-th index in 1..107 that is not a power of two, CHECK bit k 2**k."""
    body = [i for i in range(1, 108) if i & (i - 1)][:100]
    return body + [1 << k for k in range(7)]


def test_every_single_bit_error_is_corrected_so_weight_1_adds_nothing():
    c = U.enumerate_outcomes(PLAIN + ESCAPING, weights=(1,))[1]
    assert (c[:, CORRECTED] == 107).all()
    assert (c[:, U.UNDETECTED] == 0).all()


def test_weight_2_ecc_drops_are_the_pairs_whose_syndrome_names_no_bit():
    # i ^ j above 107 names no bit: uncorrectable, whatever the payload
    index = hamming_index()
    want = sum(1 for a, b in combinations(index, 2) if a ^ b > 107)
    c = U.enumerate_outcomes(PLAIN, weights=(2,))[2]
    assert (c[:, ECC] == want).all()
    assert (c.sum(axis=1) - c[:, U.UNDETECTED] == comb(107, 2)).all()


def test_enumeration_agrees_with_a_scalar_brute_force_over_all_123_bits():
    # Every pattern of weight <= 2 over the whole packet, START included,
    # decoded one by one with the framing decided by counting START errors.
    payload = PLAIN[0]
    clean = encode_packet(payload)
    tally = {}
    for w in (0, 1, 2):
        for pos in combinations(range(123), w):
            bits = clean.copy()
            bits[list(pos)] ^= 1
            s = int(np.count_nonzero(bits[:16] != START_ARRAY))
            got, status = decode_packet(bits)
            key = (s, w - s)
            t = tally.setdefault(key, {})
            t[status] = t.get(status, 0) + 1
            if status in ("ok", "corrected") and got != payload:
                t["undetected"] = t.get("undetected", 0) + 1
    c = U.enumerate_outcomes([payload], weights=(1, 2))
    for (s, w), t in tally.items():
        if w == 0:
            assert t == {"ok": comb(16, s)}
            continue
        want = {name: comb(16, s) * int(c[w][0, k]) for k, name in enumerate(U.OUTCOMES)
                if c[w][0, k]}
        assert t == want, (s, w)


def test_escapes_are_hamming_codewords_counted_by_their_multiplicity():
    # After correction the residual error is a codeword of the Hamming code:
    # a weight-2 pattern {i, j} leaves {i, j, i^j} (3 patterns per weight-3
    # codeword), a weight-3 pattern with syndrome 0 is a weight-3 codeword,
    # any other correctable one a weight-4 codeword (4 patterns each). So the
    # escapes must be 3 A3 and A3 + 4 A4, with A3, A4 the escaping codewords.
    index = hamming_index()
    where = {v: k for k, v in enumerate(index)}
    # each codeword once: its third (fourth) bit comes after the others on the wire
    threes = [(where[a], where[b], where[a ^ b]) for a, b in combinations(index, 2)
              if a ^ b in where and where[a ^ b] > where[b]]
    fours = [(where[a], where[b], where[c], where[a ^ b ^ c]) for a, b, c in combinations(index, 3)
             if a ^ b ^ c in where and where[a ^ b ^ c] > where[c]]
    in_range = sum(1 for a, b in combinations(index, 2) if a ^ b <= 107)
    assert 3 * len(threes) == in_range
    for payload in ESCAPING + PLAIN[:1]:
        clean = encode_packets([payload])[0, 16:]
        counts = {}
        for name, words in (("a3", threes), ("a4", fours)):
            rows = np.tile(clean, (len(words), 1))
            rows[np.arange(len(words))[:, None], np.array(words)] ^= 1
            got, status = decode_packets(rows)
            assert (status != CORRECTED).all()  # a codeword has syndrome 0
            counts[name] = int(np.count_nonzero((status == OK) & (got != payload)))
        c = U.enumerate_outcomes([payload], weights=(2, 3))
        assert c[2][0, U.UNDETECTED] == 3 * counts["a3"]
        assert c[3][0, U.UNDETECTED] == counts["a3"] + 4 * counts["a4"]
    assert counts  # the loop ran


def test_the_version_2_check_catches_what_escapes_the_link_checks():
    c = U.enumerate_outcomes(ESCAPING, weights=(3,))[3]
    assert (c[:, U.UNDETECTED] > 0).all()
    c2 = U.enumerate_outcomes(ESCAPING_V2, weights=(3,), version=2)
    assert (c2[3][:, CHECK] > 0).all() and (c2[3][:, U.UNDETECTED] == 0).all()
    assert U.reserved_check_misses(c2) == (int(c2[3][:, CHECK].sum()), 0)
    # The same packets read as thesis payloads (64 bits, the CRC-12 inside):
    # the link's checks alone let exactly those patterns through.
    full, _ = decode_packets(encode_packets(ESCAPING_V2, version=2))
    c1 = U.enumerate_outcomes(full, weights=(3,))[3]
    assert (c1[:, U.UNDETECTED] == c2[3][:, CHECK]).all()


def test_exact_undetected_is_the_binomial_sum_over_123_bits():
    u = {1: 0.0, 2: 1e-5, 3: 4e-6}
    p = 1e-4
    q = 1 - p
    tol0 = comb(107, 2) * p**2 * q**121 * u[2] + comb(107, 3) * p**3 * q**120 * u[3]
    tol1 = tol0 + 16 * comb(107, 2) * p**3 * q**120 * u[2]
    assert U.exact_undetected(u, p, 0) == pytest.approx(tol0, rel=1e-12)
    assert U.exact_undetected(u, p, 1) == pytest.approx(tol1, rel=1e-12)
    assert U.framing_probability(p, 0) == pytest.approx(q**16)
    assert U.framing_probability(p, 1) == pytest.approx(q**16 + 16 * p * q**15)


def test_sampled_patterns_have_the_weight_asked_for():
    rng = np.random.default_rng(2)
    c = U.sample_outcomes(1, 5000, rng)
    assert c[CORRECTED] == 5000 and c[U.UNDETECTED] == 0


@pytest.mark.parametrize("call, error, message", [
    (lambda: U.error_patterns(-1), ValueError, "Weight must be an integer in 0..107, not -1"),
    (lambda: U.enumerate_outcomes([1], weights=(0,)), ValueError, "Weight must be an integer in 1..107, not 0"),
    (lambda: U.enumerate_outcomes([1], version=3), ValueError, "Format version must be one of 1, 2, not 3"),
    (lambda: U.sample_outcomes(3, 0, np.random.default_rng()), ValueError,
     "Sample count must be a positive integer, not 0"),
    (lambda: U.framing_probability(1.5, 0), ValueError, "BER must be a number in 0..1, not 1.5"),
    (lambda: U.framing_probability(1e-3, 2), ValueError, "START tolerance must be one of 0, 1, not 2"),
])
def test_bad_arguments_are_refused(call, error, message):
    with pytest.raises(error, match=f"^{re.escape(message)}$"):
        call()
