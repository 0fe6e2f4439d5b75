# amaranth: UnusedElaboratable=no
"""Two systems in one room on one downlink channel: the link identity
(``sim/system/two_pairs_bench.py``; ``docs/firmware.md``, "Two pairs on one channel")."""

import os

import numpy as np
import pytest

from host.link.packet import decode_packets, encode_packets
from sim.system.two_pairs import IDENTITIES, run

IA, IB = IDENTITIES
#: A short representative run: 16 frames a pair, the other ground capturing
#: each platform for 375 us of every 1000 us (two windows each).
FRAMES = 16
# (the first test run compiles the four-design top: about 55 s of its 75)

#: The two gateware runs need a top of four designs, compiled for them
#: alone: 78 s of a fresh suite that must stay under 8 min on 2 cores
#: (docs/testing.md). The suite keeps the identity's algebra below and the
#: platform's drop-and-count on its own pins (tests/firmware/test_format2.py);
#: `mlcms bench system --quick` runs the two pairs (12 frames a pair) with
#: these same checks, and MLCMS_SLOW_SYSTEM=1 runs these two tests too.
slow = pytest.mark.skipif(not os.environ.get("MLCMS_SLOW_SYSTEM"),
                          reason="two pairs on the four-design top, 78 s fresh: set MLCMS_SLOW_SYSTEM=1 "
                                 "(or run mlcms bench system --quick; docs/firmware.md, 'Two pairs on one channel')")


def foreign(r):
    return {k: r[k] for k in ("taken_foreign", "passed_foreign", "foreign_frames_on_dac", "foreign_dac_updates")}


@slow
@pytest.mark.long(75)
def test_each_platform_obeys_only_its_own_ground_and_drops_and_counts_every_packet_of_the_other_pair():
    r = run(frames=FRAMES, ground_identities=(IA, IB))
    for x in "ab":
        p = r[f"platform_{x}"]
        # the other ground's packets did reach this platform intact: its link took them ...
        assert p["taken_foreign"] >= 3, p
        assert p["undetected"] == 0
        # ... and the CRC-12 of its identity dropped every one, counted in downlink_dropped
        assert p["passed_foreign"] == 0
        assert p["downlink_dropped"] == p["taken_foreign"], p
        # none reached its motors (the other pair's motor never had current) ...
        assert p["foreign_dac_updates"] == 0 and p["foreign_frames_on_dac"] == 0, foreign(p)
        # ... while every packet of its own pair the link took was obeyed
        assert p["passed_own"] == p["taken_own"] >= FRAMES // 3
        assert p["own_frames_on_dac"] == p["taken_own"]
        assert p["unexplained_dac_words"] == 0


@slow
@pytest.mark.long(15)
def test_the_baseline_a_foreign_ground_sealing_with_this_platforms_identity_is_obeyed():
    """The uncured case on the same build: ground B seals with platform A's
    identity (two pairs of one identity, as seen from platform A): platform A
    passes ground B's packets on and drives the motor pair B commands."""
    r = run(frames=FRAMES, ground_identities=(IA, IA))
    a = r["platform_a"]
    assert a["taken_foreign"] >= 3
    assert a["passed_foreign"] == a["taken_foreign"] and a["downlink_dropped"] == 0, a
    assert a["foreign_frames_on_dac"] == a["taken_foreign"], foreign(a)
    assert a["foreign_dac_updates"] > 0
    # platform B (built with IB) now drops all it hears, its own ground's included
    b = r["platform_b"]
    assert b["passed_own"] == b["passed_foreign"] == 0
    assert b["downlink_dropped"] == b["taken_own"] + b["taken_foreign"] > 0


def test_two_different_identities_never_accept_each_others_intact_packets():
    """Why 'every' holds for an intact packet and is not luck: the CRC-12 is
    linear in (data, seed), so the seals of one payload under two identities
    differ by a constant that depends on the identities only, never zero for
    two different ones (the host model, every identity against identity 0:
    4096 different seals of one payload, and the difference the same for
    random payloads)."""
    rng = np.random.default_rng(21)
    data = rng.integers(0, 1 << 52, size=16, dtype=np.uint64)

    def seals(identity):
        payloads, status = decode_packets(encode_packets(data, version=2, identity=identity))
        assert (status == 0).all()
        return payloads >> np.uint64(52)

    base = seals(0)
    diffs = set()
    for identity in range(1 << 12):
        d = seals(identity) ^ base
        assert len(set(d.tolist())) == 1, identity          # one constant per identity
        diffs.add(int(d[0]))
    assert len(diffs) == 1 << 12 and 0 in diffs              # all different: only identity 0 gives 0
    # and the design's reason: a foreign packet sealed with IB fails IA's check
    bits = encode_packets(data[:4], version=2, identity=IB)
    assert (decode_packets(bits, version=2, identity=IA)[1] == 5).all()   # "check"
    assert (decode_packets(bits, version=2, identity=IB)[1] == 0).all()


def test_bad_parameters_of_the_two_pair_top_and_the_capture_channel_are_refused_at_construction():
    from sim.system.shared_channel import CaptureChannel
    from sim.system.two_pairs import TwoPairsTop

    with pytest.raises(TypeError, match=r"^Identities must be a tuple \(platform A, platform B\), not \(1,\)$"):
        TwoPairsTop(identities=(1,))
    with pytest.raises(ValueError, match=r"^Link identity must be an integer in 0\.\.4095, not 5000$"):
        TwoPairsTop(identities=(5000, 1))
    with pytest.raises(ValueError, match=r"^Capture period must be a positive integer, not 0$"):
        CaptureChannel(None, None, None, period_ps=0, other_ps=0)
    with pytest.raises(ValueError, match=r"^Capture time of the other transmitter must be an integer "
                                         r"in 0\.\.10, not 11$"):
        CaptureChannel(None, None, None, period_ps=10, other_ps=11)
