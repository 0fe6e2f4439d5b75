"""cocotb bench: the quadrature decoder's Verilog against the model and the motion.

Parameters (:func:`sim.harness.params`): ``filter_length``, ``scenario``
(see :func:`sim.motion.encoder.scenario`), ``seed``, ``cycles``; ``rates``,
``phases`` and ``out`` for the count-rate sweep. Inputs are driven at the
falling edge, half a cycle before the rising edge that samples them.
"""

import cocotb
from cocotb.triggers import FallingEdge

from host.motion.quadrature import QuadratureDecoderModel
from sim.harness import Bench, params
from sim.motion.encoder import scenario

P = params()

MASK = (1 << 20) - 1


async def reset(dut):
    """Start the bench; return at the falling edge of cycle 0."""
    for name in ("a", "b", "index", "arm"):
        getattr(dut, name).value = 0
    bench = Bench(dut)
    await bench.start()
    await FallingEdge(dut.clk)
    return bench


def outputs(dut):
    return (int(dut.position__payload.value), int(dut.errors.value), int(dut.armed.value), int(dut.homed.value))


async def drive_and_compare(dut, stim, model):
    """Drive one sample per cycle; after every edge, compare with the model."""
    a, b, index, arm = stim["a"], stim["b"], stim["index"], stim["arm"]
    expected = model.outputs()
    for k in range(len(a)):
        got = outputs(dut)
        assert got == expected, f"cycle {k}: gateware {got} != model {expected}"
        dut.a.value, dut.b.value = int(a[k]), int(b[k])
        dut.index.value, dut.arm.value = int(index[k]), int(arm[k])
        expected = model.step(a[k], b[k], index[k], arm[k])
        await FallingEdge(dut.clk)
    # let the pipeline drain with the lines held
    for _ in range(20):
        assert outputs(dut) == expected
        dut.arm.value = 0
        expected = model.step(a[-1], b[-1], index[-1], 0)
        await FallingEdge(dut.clk)
    return outputs(dut)


@cocotb.test()
async def encoder_bench(dut):
    length = P["filter_length"]
    name = P["scenario"]
    stim = scenario(name, length, n=P.get("cycles", 12000), seed=P.get("seed", 1))
    await reset(dut)
    count, errors, armed, homed = await drive_and_compare(
        dut, stim, QuadratureDecoderModel(filter_length=length))
    # independent of the model: what the motion itself says
    origin = stim["home"] if stim["home"] is not None else stim["start"]
    true = (stim["end"] - origin - 2 * len(stim["jumps"])) & MASK
    if name == "over_rate":
        assert count != true or errors > 0, "counted correctly above the maximum count rate"
        return
    assert errors == len(stim["jumps"]), f"{errors} errors, {len(stim['jumps'])} illegal jumps injected"
    assert count == true, f"count {count}, motion says {true}"
    assert homed == (stim["home"] is not None)
    if name == "motion":
        assert homed, "scenario has an index pulse after arm; expected homed"


@cocotb.test()
async def count_rate_sweep(dut):
    """Constant speed at each of ``RATES`` (counts/cycle, rising): the highest counted exactly.

    Each rate runs ``PHASES`` times from reset with a random edge phase; a
    rate passes when every run ends with the count equal to the motion's and
    no error. Writes ``{"rates": [...], "passed": [...], "max_rate": r}`` to ``OUT``.
    """
    import json

    import numpy as np

    from sim.motion.encoder import lines, state_position

    length = P["filter_length"]
    rates = [float(r) for r in P["rates"]]
    phases = P.get("phases", 3)
    rng = np.random.default_rng(9)
    bench = await reset(dut)
    passed = []
    for rate in rates:
        ok = True
        for _ in range(phases):
            n = 1500
            v = np.full(n, rate)
            v[-60:] = 0.0
            x = rng.uniform(0, 1) + np.cumsum(v)
            a, b = lines(x, rng, skew=(0.0, 0.0), noise=0.0)
            dut.a.value, dut.b.value = int(a[0]), int(b[0])
            await bench.reset()
            await FallingEdge(dut.clk)
            for k in range(n):
                dut.a.value, dut.b.value = int(a[k]), int(b[k])
                await FallingEdge(dut.clk)
            moved = (state_position(int(a[-1]), int(b[-1]), x[-1])
                     - state_position(int(a[0]), int(b[0]), x[0])) & MASK
            if int(dut.errors.value) or int(dut.position__payload.value) != moved:
                ok = False
                break
        passed.append(ok)
        if not ok:
            break
    good = [r for r, ok in zip(rates, passed) if ok]
    result = {"rates": rates[:len(passed)], "passed": passed, "max_rate": max(good) if good else 0.0,
              "filter_length": length}
    dut._log.info("count rate sweep: %s", result["max_rate"])
    if P.get("out"):
        with open(P["out"], "w") as f:
            json.dump(result, f)


@cocotb.test()
async def asynchronous_glitches(dut):
    """Pulses on A or B at random phases, not aligned to the clock.

    A pulse shorter than ``filter_length - 1`` clock periods is sampled at
    most ``filter_length - 1`` times, whatever its phase, so the filter never
    takes it: position and errors never move. A pulse longer than
    ``filter_length`` periods is sampled at least ``filter_length`` times and
    is always taken (position steps and steps back), so the watch can fail.
    """
    import random

    from cocotb.triggers import Timer

    length = P["filter_length"]
    rng = random.Random(P.get("seed", 1))
    bench = await reset(dut)
    period = bench.period_ps
    moves = []

    async def watch():
        while True:
            await dut.position__payload.value_change
            moves.append(int(dut.position__payload.value))

    for _ in range(length + 6):
        await FallingEdge(dut.clk)
    cocotb.start_soon(watch())

    async def pulse(line, width_ps):
        await Timer(rng.randrange(1, period), unit="ps")
        line.value = 1
        await Timer(width_ps, unit="ps")
        line.value = 0
        await Timer((length + 6) * period, unit="ps")

    for _ in range(P.get("pulses", 100)):
        await pulse(rng.choice([dut.a, dut.b]), (length - 1) * period - rng.randrange(1, period // 2))
    assert moves == [], f"a pulse shorter than {length - 1} periods moved the count: {moves[:6]}"
    assert int(dut.errors.value) == 0
    seen = 0
    for _ in range(10):
        before = len(moves)
        await pulse(dut.a, length * period + rng.randrange(1, period // 2))
        seen += len(moves) > before
    assert seen == 10, f"only {seen} of 10 pulses longer than {length} periods were taken"
    assert int(dut.position__payload.value) == 0 and int(dut.errors.value) == 0
