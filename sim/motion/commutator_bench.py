"""cocotb bench: the commutator's Verilog against the model and against float math.

Parameters (:func:`sim.harness.params`): ``cpp_num``/``cpp_den`` (counts per
electrical period), ``seed``, ``updates``, ``cycles_per_update``; ``rate``
(counts per clock cycle), ``lag_updates`` and ``out`` (JSON path) for the
angle-lag measurement. Inputs are driven at the falling edge.
"""

import json
from fractions import Fraction

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles, FallingEdge, RisingEdge

from host.motion.commutator import CommutatorModel
from sim.harness import Bench, params

P = params()

N_BITS = 20
WRAP = 1 << 20


def model():
    return CommutatorModel(Fraction(P["cpp_num"], P.get("cpp_den", 1)))


async def start(dut, count=0, amplitude=0, offset=0, enable=1):
    set_inputs(dut, count, amplitude, offset, enable)
    dut.rezero.value = 0
    await Bench(dut).start()
    await FallingEdge(dut.clk)


def set_inputs(dut, count, amplitude, offset, enable=1):
    dut.position__payload.value = count % WRAP
    dut.amplitude.value = amplitude
    dut.offset.value = offset
    dut.enable.value = enable


def outputs(dut):
    raw = int(dut.phases__payload.value)      # u: bits 0..15, v: 16..31, angle: 32..
    signed16 = lambda x: x - (1 << 16) if x >> 15 else x  # noqa: E731
    return raw >> 32, signed16(raw & 0xFFFF), signed16((raw >> 16) & 0xFFFF)


async def next_update(dut):
    """Wait for the update strobe; return at the falling edge inside that cycle."""
    await RisingEdge(dut.phases__valid)
    await FallingEdge(dut.clk)


@cocotb.test()
async def matches_model_and_float_math(dut):
    """Random walk across the 2**20 wrap, all amplitudes, offsets, enable; plus corner angles."""
    rng = np.random.default_rng(P.get("seed", 1))
    ref = model()
    n_updates = P.get("updates", 300)
    # inputs: (unwrapped n, A, offset, enable)
    n = -3000          # the core starts at count 0: this is 3000 counts below it
    seq = []
    for k in range(n_updates):
        n += int(rng.integers(-2500, 4000))
        amp = int(rng.choice([-32768, 32767, int(rng.integers(-32768, 32768)), int(rng.integers(-50, 50))]))
        off = int(rng.integers(0, 1 << N_BITS)) if k % 7 == 0 else 0
        seq.append((n, amp, off, int(k % 23 != 5)))
    # corner angles: quadrant edges and the ends of the table, from count 0 through the offset
    for base in (0, 1 << 18, 2 << 18, 3 << 18):
        for d in (-1025, -1024, -1, 0, 1, 1023, 1024):
            seq.append((0, 32767, (base + d) % (1 << N_BITS), 1))
    seq.append((0, -32768, 3 << 18, 1))       # A sin = +32768: saturates to 32767
    seq.append((0, -32768, 1 << 18, 1))       # A sin = -32768: representable

    await start(dut, *seq[0])
    got_interval = []
    expected = ref.update(seq[0][0] % WRAP, *seq[0][1:])
    last = None
    worst = 0.0
    for k in range(1, len(seq) + 1):
        await next_update(dut)
        now = cocotb.utils.get_sim_time("ns")
        if last is not None:
            got_interval.append(round((now - last) / 10))
        last = now
        await FallingEdge(dut.clk)                  # the SAMPLE cycle: new outputs, inputs taken at its end
        got = outputs(dut)
        if k < len(seq):
            set_inputs(dut, *seq[k])
        assert got == expected, f"update {k - 1} {seq[k - 1]}: gateware {got} != model {expected}"
        nk, amp, off, en = seq[k - 1]
        eu, ev = ref.exact(nk, amp, off)
        if en:
            worst = max(worst, abs(got[1] - eu), abs(got[2] - ev))
        else:
            assert got[1:] == (0, 0), "disabled: outputs must be exactly zero"
        if k < len(seq):
            expected = ref.update(seq[k][0] % WRAP, *seq[k][1:])
    assert worst <= 2.0, f"error against float math {worst:.3f} LSB"
    assert set(got_interval) == {P["cycles_per_update"]}, set(got_interval)
    dut._log.info("max error against float %.3f LSB over %d updates", worst, len(seq))


@cocotb.test()
async def enable_low_zeroes_outputs_next_cycle(dut):
    await start(dut, 1234, 30000, 0, 1)
    await next_update(dut)
    await FallingEdge(dut.clk)
    assert outputs(dut)[1] != 0
    await ClockCycles(dut.clk, 17)
    await FallingEdge(dut.clk)
    dut.enable.value = 0
    await FallingEdge(dut.clk)
    assert outputs(dut)[1:] == (0, 0)
    for _ in range(3):                           # and stays zero through updates
        await next_update(dut)
        await FallingEdge(dut.clk)
        assert outputs(dut)[1:] == (0, 0)


@cocotb.test()
async def rezero_clears_the_wrap_correction(dut):
    """After wraps, a re-homed counter with rezero gives the angle of the count alone."""
    ref = model()
    await start(dut, WRAP - 100, 20000, 0, 1)
    ref.update(WRAP - 100, 20000, 0)
    for n in (WRAP + 50, 2 * WRAP + 10, 2 * WRAP + 5000):   # two forward wraps
        await next_update(dut)
        await FallingEdge(dut.clk)
        set_inputs(dut, n, 20000, 0)
        ref.update(n % WRAP, 20000, 0)
    await next_update(dut)
    await FallingEdge(dut.clk)
    set_inputs(dut, 0, 20000, 0)
    dut.rezero.value = 1
    await FallingEdge(dut.clk)
    dut.rezero.value = 0
    await next_update(dut)
    await FallingEdge(dut.clk)
    await next_update(dut)
    await FallingEdge(dut.clk)
    angle, u, v = outputs(dut)
    fresh = CommutatorModel(ref.counts_per_period)
    assert (angle, u, v) == fresh.update(0, 20000, 0)


@cocotb.test()
async def angle_lag_at_speed(dut):
    """Count ramp at ``RATE`` counts/cycle: lag of the displayed angle behind the motion."""
    rate = float(P.get("rate", 0.25))
    ref = model()
    cpp = float(ref.counts_per_period)
    await start(dut, 0, 20000, 0, 1)
    fresh, stale, intervals = [], [], []
    k, last_update = 0, 0
    updates = 0
    while updates < P.get("lag_updates", 40):
        await FallingEdge(dut.clk)
        k += 1
        n = int(np.floor(rate * k))
        true_turns = rate * (k - 0.5) / cpp        # mid-cycle: the count at this falling edge
        angle = outputs(dut)[0] / (1 << N_BITS)
        lag = ((true_turns - angle) % 1.0) * 360.0
        if int(dut.phases__valid.value):
            if updates > 1:
                stale.append(lag)
                intervals.append(k - last_update)
            last_update = k
            updates += 1
        elif updates > 1 and stale and len(fresh) < len(stale):
            fresh.append(lag)
        dut.position__payload.value = n % WRAP
    result = {"lag_deg_max": max(stale), "lag_deg_min": min(fresh),
              "rate_counts_per_cycle": rate, "cycles_per_update_measured": sorted(set(intervals))}
    dut._log.info("lag %s", result)
    if P.get("out"):
        with open(P["out"], "w") as f:
            json.dump(result, f)
