"""cocotb bench: the ADC interface against an AD7476A-family responder."""

import os

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, FallingEdge

from host.motion.adc import AD7476AInterfaceModel
from sim.motion.spi_devices import AD7476A

PERIOD_NS = 40          # 25 MHz


async def setup(dut, codes, bits):
    dut.sample__ready.value = 1
    adc = AD7476A(dut, codes, bits=bits)
    Clock(dut.clk, PERIOD_NS, unit="ns").start()
    dut.rst.value = 1
    await ClockCycles(dut.clk, 2)
    dut.rst.value = 0
    return adc


def params():
    return dict(sample_period=int(os.environ["SAMPLE_PERIOD"]),
                sclk_half_period=int(os.environ["HALF"]), adc_bits=int(os.environ["BITS"]))


@cocotb.test()
async def codes_stream_out_and_bad_frames_are_counted(dut):
    p = params()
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
    n = int(os.environ.get("FRAMES", "40"))
    while len(adc.sent) < n:
        await FallingEdge(dut.clk)
        if int(dut.sample__valid.value) and int(dut.sample__ready.value):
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
async def an_unconsumed_code_is_replaced_and_counted_as_overrun(dut):
    p = params()
    adc = await setup(dut, lambda: (0x5A5 & ((1 << p["adc_bits"]) - 1), 0), p["adc_bits"])
    dut.sample__ready.value = 0
    while len(adc.sent) < 4:
        await FallingEdge(dut.clk)
    await ClockCycles(dut.clk, p["sample_period"])
    await FallingEdge(dut.clk)
    assert int(dut.sample__valid.value) == 1
    completed = len(adc.sent) - 1                # the last conversion is still under way
    assert int(dut.overruns.value) == completed - 1, (int(dut.overruns.value), completed)
    assert int(dut.sample__payload.value) == 0x5A5 & ((1 << p["adc_bits"]) - 1)
    assert int(dut.frame_errors.value) == 0
