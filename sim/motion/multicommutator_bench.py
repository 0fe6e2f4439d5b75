"""cocotb bench: the time-shared commutator's Verilog against its cycle model and float math.

Parameters (:func:`sim.harness.params`): ``cpp`` (a list of ``[num, den]``,
counts per electrical period of each channel), ``seed``, ``frames`` (rounds
of all channels in the random walk), ``corners`` (run the corner angles
after it), ``out`` (JSON path: update intervals and the error against float
math). Inputs are driven at the falling edge; every cycle, every channel's
``position.ready``, ``phases.valid`` and payload are compared with
:class:`host.motion.commutator.MultiCommutatorModel`.
"""

import json
from fractions import Fraction

import numpy as np

import cocotb
from cocotb.triggers import FallingEdge

from host.motion.commutator import MultiCommutatorModel
from sim.harness import Bench, params

P = params()

N_BITS = 20
WRAP = 1 << 20


def signed16(x):
    return x - (1 << 16) if x >> 15 else x


class Channel:
    """One motor's stimulus: a random walk of its count, its amplitude, offset and enable."""

    def __init__(self, dut, k, rng, start, drift):
        self.k, self.rng, self.drift = k, rng, drift
        self.pos = getattr(dut, f"position__{k}__payload")
        self.ready = getattr(dut, f"position__{k}__ready")
        self.amp_port = getattr(dut, f"amplitude__{k}")
        self.off_port = getattr(dut, f"offset__{k}")
        self.en_port = getattr(dut, f"enable__{k}")
        self.rz_port = getattr(dut, f"rezero__{k}")
        self.valid = getattr(dut, f"phases__{k}__valid")
        self.payload = getattr(dut, f"phases__{k}__payload")
        self.n, self.amp, self.off, self.en, self.rz = start, 0, 0, 1, 0
        self.hold = False            # after a rezero: keep the count until the channel samples it
        self.sampled = None          # (n, amp, off) taken at the last sample
        self.check = None            # ... and strobed last cycle: compare with float math now
        self.crossings = 0           # samples on the other side of a counter wrap than the last
        self.rehomed = False
        self.drive()

    def drive(self):
        self.pos.value = self.n % WRAP
        self.amp_port.value = self.amp
        self.off_port.value = self.off
        self.en_port.value = self.en
        self.rz_port.value = self.rz

    def walk(self, direction):
        rng = self.rng
        self.n += direction * self.drift + int(rng.integers(-30000, 30001))
        self.amp = int(rng.choice([-32768, 32767, int(rng.integers(-32768, 32768)),
                                   int(rng.integers(-50, 50))]))
        if rng.random() < 0.2:
            self.off = int(rng.integers(0, WRAP))
        self.en = int(rng.random() > 0.08)

    def shown(self):
        raw = int(self.payload.value)          # u: bits 0..15, v: 16..31, angle: 32..
        return raw >> 32, signed16(raw & 0xFFFF), signed16((raw >> 16) & 0xFFFF)


def periods():
    return [Fraction(num, den) for num, den in P["cpp"]]


@cocotb.test()
async def matches_model_and_float_math(dut):
    """Independent random walks across the 2**20 wrap (over a turn of the counter each way
    at 80 frames), one rezero per channel after a homing jump, enable toggled, then the
    corner angles; every cycle against the cycle model, every update within 2 LSB of
    float math."""
    rng = np.random.default_rng(P.get("seed", 1))
    cpps = periods()
    ref = MultiCommutatorModel(cpps)
    n_ch = len(cpps)
    frame = ref.cycles_per_update
    frames = P.get("frames", 80)
    # starts below 0 cross the wrap backwards at the first sample (the core starts at count 0)
    starts = [-3000, 200000, -100000, 50000][:n_ch] + [0] * max(0, n_ch - 4)
    # more than a turn of the counter each way at 80 frames, under 2**18 between two samples
    drifts = [60000, -50000, 70000, -40000][:n_ch] + [40000] * max(0, n_ch - 4)
    chans = [Channel(dut, k, rng, starts[k], drifts[k]) for k in range(n_ch)]
    await Bench(dut).start()

    change_at = [0] * n_ch
    rezero_frame = [frames // 3 + 3 * k for k in range(n_ch)]
    corners = []
    for base in (0, 1 << 18, 2 << 18, 3 << 18):
        for d in (-1025, -1024, -1, 0, 1, 1023, 1024):
            corners.append((32767, (base + d) % WRAP))
    corners += [(-32768, 3 << 18), (-32768, 1 << 18)]    # A sin = +32768 saturates; -32768 does not
    corner_left = [list(corners) if P.get("corners", True) else [] for _ in range(n_ch)]
    walk_cycles = frames * frame
    valid_cycles = [[] for _ in range(n_ch)]
    prev_en = [1] * n_ch
    done = [False] * n_ch        # the last sample after the walk (and corners) has been checked
    last = [False] * n_ch
    worst, checked = 0.0, [0] * n_ch
    cycle = 0
    while not all(done):
        await FallingEdge(dut.clk)
        got = [(bool(int(c.ready.value)), bool(int(c.valid.value)), c.shown()) for c in chans]
        walking = cycle < walk_cycles
        if cycle % frame == 0:
            change_at = [int(rng.integers(0, frame)) for _ in range(n_ch)]
        for k, c in enumerate(chans):
            ready_now = got[k][0]
            if not prev_en[k]:
                assert got[k][2][1:] == (0, 0), f"cycle {cycle} channel {k}: enable low, outputs {got[k][2]}"
            c.rz = 0
            if walking:
                if c.hold:
                    c.hold = not ready_now
                elif cycle // frame == rezero_frame[k] and cycle % frame == change_at[k] and not ready_now:
                    c.n = int(rng.integers(0, WRAP))   # re-homed: a jump that is no wrap
                    c.rz, c.hold, c.rehomed = 1, True, True
                elif cycle % frame == change_at[k]:
                    c.walk(1 if cycle < walk_cycles // 2 else -1)     # there and back
            elif ready_now:
                if corner_left[k]:
                    if not c.hold:
                        # once: to a whole number of periods (r = 0), then step the offset
                        p = cpps[k].numerator
                        c.n = int(round(c.n / p)) * p
                        c.hold = True
                    c.amp, c.off = corner_left[k].pop(0)
                    c.en = 1
                else:
                    last[k] = True
            c.drive()
            prev_en[k] = c.en
        expected = ref.step([c.n % WRAP for c in chans], [c.amp for c in chans], [c.off for c in chans],
                            [c.en for c in chans], [c.rz for c in chans])
        for k, c in enumerate(chans):
            ready_now, valid_now, shown = got[k]
            want = (expected[0][k], expected[1][k], expected[2][k])
            assert got[k] == want, f"cycle {cycle} channel {k}: gateware {got[k]} != model {want}"
            if c.check is not None:          # the update strobed last cycle is shown now
                nk, amp, off = c.check
                eu, ev = ref.channels[k].exact(nk, amp, off)
                err = max(abs(shown[1] - eu), abs(shown[2] - ev))
                assert err <= 2.0, f"cycle {cycle} channel {k} {c.check}: {shown} vs float {eu, ev}"
                worst = max(worst, err)
                checked[k] += 1
                c.check = None
            if ready_now:
                if c.sampled is not None and c.sampled[0] // WRAP != c.n // WRAP and not c.rehomed:
                    c.crossings += 1
                c.rehomed = False
                c.sampled = (c.n, c.amp, c.off)
            if valid_now:
                valid_cycles[k].append(cycle)
                if c.en:
                    c.check = c.sampled
                done[k] = done[k] or last[k]
        cycle += 1
    intervals = [sorted(set(np.diff(v).tolist())) for v in valid_cycles]
    for k in range(n_ch):
        assert valid_cycles[k][0] == ref.update_cycle(k, 0), (k, valid_cycles[k][0])
        assert intervals[k] == [frame], (k, intervals[k])
    dut._log.info("max error against float %.3f LSB, updates checked %s, intervals %s",
                  worst, checked, intervals)
    if P.get("out"):
        with open(P["out"], "w") as f:
            json.dump({"cycles_per_update_measured": intervals, "error_lsb_max": worst,
                       "updates_checked": checked, "first_update_cycle": [v[0] for v in valid_cycles],
                       "wrap_crossings": [c.crossings for c in chans]}, f)
