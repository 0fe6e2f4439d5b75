"""cocotb bench: the DAC interface against two AD5754R models decoding its frames.

Parameters (:func:`sim.harness.params`): ``half`` (SCLK half period, cycles),
``out`` (JSON path for the measured update interval).
"""

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles, FallingEdge, RisingEdge

from host.motion.dac import AD5754RInterfaceModel, RANGE_PM10V
from sim.harness import Bench, params
from sim.motion.spi_devices import AD5754R

P = params()


def pack(values):
    """The flattened ``setpoint.payload`` port: element ``i`` in bits ``16 i .. 16 i + 15``."""
    return sum((v & 0xFFFF) << (16 * i) for i, v in enumerate(values))


@cocotb.test()
async def every_update_writes_all_six_setpoints(dut):
    period_ns = 40          # 25 MHz, about the thesis 24.756 MHz: SCLK 12.5 MHz at half period 1
    model = AD5754RInterfaceModel(sclk_half_period=P["half"])
    rng = np.random.default_rng(5)
    chips = [AD5754R(dut, 0), AD5754R(dut, 1)]
    dut.setpoint__payload.value = 0
    await Bench(dut, period_ns=period_ns).start()
    await RisingEdge(dut.started)
    for c in chips:
        assert c.frames == [w[c.lane] for w in model.startup_frames()], [hex(f) for f in c.frames]
        assert c.range[:3] == [RANGE_PM10V] * 3 and c.power == 0x1F
    sent = []
    for k in range(12):
        await RisingEdge(dut.update)
        await FallingEdge(dut.clk)
        values = [int(v) for v in rng.integers(-32768, 32768, 6)]
        values[k % 6] = [-32768, 32767, 0, -1, 1, 12345][k % 6]
        dut.setpoint__payload.value = pack(values)
        sent.append(values)
    await RisingEdge(dut.update)
    await ClockCycles(dut.clk, 3)
    for c in chips:
        assert not c.errors, c.errors
    # setpoints driven after LDAC k are latched for, and appear at, LDAC k + 1
    times = [t for t, _ in chips[0].updates]
    gaps = set(np.round(np.diff(times) / period_ns).astype(int))
    if P.get("out"):
        import json
        with open(P["out"], "w") as f:
            json.dump({"cycles_per_update": sorted(int(g) for g in gaps)}, f)
    assert gaps == {model.cycles_per_update}, gaps
    got = [chips[0].updates[i][1][:3] + chips[1].updates[i][1][:3] for i in range(len(times))]
    # setpoints set just after update k are the ones LDAC'd at update k + 1
    for k, values in enumerate(sent[:-1]):
        assert got[k + 1] == values, (k, got[k + 1], values)
    frames = chips[0].frames[2:5]
    assert frames == [w[0] for w in model.update_frames(got[0])], frames
    frames = chips[1].frames[5:8]
    assert frames == [w[1] for w in model.update_frames(got[1])], frames
