"""cocotb bench: the ADC interface against an AD7476A-family responder.

Parameters (:func:`sim.harness.params`): ``sample_period``,
``sclk_half_period``, ``adc_bits`` (the core's), ``frames``.
"""

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles, FallingEdge

from host.motion.adc import AD7476AInterfaceModel
from sim.harness import Bench, params
from sim.motion.spi_devices import AD7476A

PERIOD_NS = 40          # 25 MHz
P = params()


async def setup(dut, codes, bits):
    adc = AD7476A(dut, codes, bits=bits)
    await Bench(dut, period_ns=PERIOD_NS).start()
    return adc


def core_params():
    return {k: P[k] for k in ("sample_period", "sclk_half_period", "adc_bits")}


@cocotb.test()
async def codes_stream_out_and_bad_frames_are_counted(dut):
    p = core_params()
    model = AD7476AInterfaceModel(**p)
    rng = np.random.default_rng(11)
    bits = p["adc_bits"]

    def codes():
        code = int(rng.integers(0, 1 << bits))
        corrupt = 0
        if rng.random() < 0.25:
            # one of the four leading zeros set (or a trailing zero, for the 10/8-bit parts)
            places = [15, 14, 13, 12] + list(range(12 - bits))
            corrupt = 1 << int(rng.choice(places))
        return code, corrupt

    adc = await setup(dut, codes, bits)
    got = []
    n = P.get("frames", 40)
    while len(adc.sent) < n:
        await FallingEdge(dut.clk)
        if int(dut.sample__valid.value):
            got.append(int(dut.sample__payload.value))
    await ClockCycles(dut.clk, p["sample_period"])
    await FallingEdge(dut.clk)
    expected = []
    for code, corrupt in adc.sent[:-1]:
        out = model.receive(model.frame(code) ^ corrupt)
        if out is not None:
            expected.append(out)
    assert got[:len(expected)] == expected
    assert int(dut.frame_errors.value) >= model.frame_errors
    assert sum(1 for _, c in adc.sent[:len(adc.sent) - 1] if c) == model.frame_errors
    assert not adc.errors, adc.errors
    gaps = set(np.round(np.diff(adc.conversions) / PERIOD_NS).astype(int))
    assert gaps == {p["sample_period"]}, gaps


@cocotb.test()
async def each_code_is_one_valid_cycle_and_held_until_the_next(dut):
    """The stream cannot wait (``always_ready``): every code is one
    ``sample.valid`` cycle, one per conversion, and the payload holds it."""
    p = core_params()
    code = 0x5A5 & ((1 << p["adc_bits"]) - 1)
    adc = await setup(dut, lambda: (code, 0), p["adc_bits"])
    valid_cycles, held = 0, True
    while len(adc.sent) < 5:
        await FallingEdge(dut.clk)
        if int(dut.sample__valid.value):
            valid_cycles += 1
        elif valid_cycles:
            held &= int(dut.sample__payload.value) == code
    completed = len(adc.sent) - 1                # the last conversion is still under way
    assert valid_cycles == completed, (valid_cycles, completed)
    assert held, "the payload changed between codes"
    assert int(dut.frame_errors.value) == 0
