"""Transmitter against the cycle-level model (``host/link/transmitter.py``).

Parameters (:func:`sim.harness.params`): clk_hz, bit_rate, packets, seed.
"""

import random

import cocotb
import numpy as np

from host.link import transmitter as model

from sim.harness import Bench, params

from .common import line_edges, record_edges, record_rising

P = params()

CLK_HZ = P.get("clk_hz", 24_756_000)
BIT_RATE = P.get("bit_rate", 1_280_000)
PACKETS = P.get("packets", 12)
SEED = P.get("seed", 1)

CORNERS = [0, (1 << 64) - 1, 0xAAAAAAAAAAAAAAAA, 0x5555555555555555, 0x0123456789ABCDEF]


def payload_list(n, rng):
    out = list(CORNERS)
    while len(out) < n:
        out.append(rng.getrandbits(64))
    return out[:n]


def assert_same_edges(got, want):
    for i, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"line edge {i}: gateware {g}, model {w} (cycle, value)"
    assert len(got) == len(want), f"{len(got)} line edges from the gateware, {len(want)} from the model"


@cocotb.test()
async def test_free_running_line_matches_model(dut):
    rng = random.Random(SEED)
    payloads = payload_list(PACKETS, rng)
    b = Bench(dut)
    dut.data__payload.value = payloads[0]
    dut.trigger.value = 0
    await b.start()
    edges, latches = [], []
    cocotb.start_soon(record_edges(b, dut.tx, edges))
    cocotb.start_soon(record_rising(b, dut.data__ready, latches))
    n_cycles = int(model.nth_strobe(CLK_HZ, BIT_RATE, PACKETS * 123 - 1)) + 1
    for i in range(1, PACKETS):
        while len(latches) < i:
            await b.at_cycle(b.now_cycle() + 1)
        # payload i is presented in the cycle after latch i - 1
        await b.at_cycle(latches[-1] + 1)
        dut.data__payload.value = payloads[i]
    await b.at_cycle(n_cycles, 0)
    trace = model.free_running(CLK_HZ, BIT_RATE, payloads, n_cycles)
    assert latches == list(trace.latch_cycles), f"latch cycles {latches} != model {list(trace.latch_cycles)}"
    assert_same_edges(edges, line_edges(trace.line, n_cycles))


@cocotb.test()
async def test_triggered_line_matches_model(dut):
    rng = random.Random(SEED + 1)
    b = Bench(dut)
    dut.data__payload.value = 0
    dut.trigger.value = 0
    await b.start()
    edges = []
    cocotb.start_soon(record_edges(b, dut.tx, edges))
    packet_cycles = int(model.nth_strobe(CLK_HZ, BIT_RATE, 123)) + 2
    # triggers: spaced by more than a packet, plus some too early (overruns)
    n_corner = min(len(CORNERS), PACKETS - 1)
    starts, triggers, c = [], [], 40
    for i in range(PACKETS):
        starts.append(c)
        if i >= n_corner and rng.random() < 0.25:
            triggers.append(c + rng.randrange(1, packet_cycles))
        c += packet_cycles + rng.randrange(0, 3 * packet_cycles // 10)
    triggers = sorted(set(triggers + starts))
    n_cycles = c + packet_cycles
    # the first packets carry the corner payloads (set with their trigger),
    # then the payload changes at random cycles, many times per packet
    values = {starts[i]: CORNERS[i] for i in range(n_corner)}
    for cy in rng.sample(range(starts[n_corner], n_cycles), PACKETS * 20):
        values.setdefault(cy, rng.getrandbits(64))
    changes = sorted(values)
    events = sorted([(cy, "p") for cy in changes] + [(cy, "t") for cy in triggers])
    for cy, kind in events:
        await b.at_cycle(cy)
        if kind == "p":
            dut.data__payload.value = values[cy]
        else:
            dut.trigger.value = 1
            await b.at_cycle(cy + 1)
            dut.trigger.value = 0
    await b.at_cycle(n_cycles, 0)

    def payload_at(cycle, keys=changes):
        i = np.searchsorted(keys, cycle, side="right") - 1
        return values[keys[i]] if i >= 0 else 0

    trace = model.triggered(CLK_HZ, BIT_RATE, payload_at, triggers, n_cycles)
    assert_same_edges(edges, line_edges(trace.line, n_cycles))
    assert int(dut.overruns.value) == trace.overruns, (int(dut.overruns.value), trace.overruns)
    assert trace.overruns > 0, "the bench must exercise an overrun"
    sent = set(int(p) for p in trace.payloads)
    assert set(CORNERS[:n_corner]) <= sent, "the corner payloads were not all sent"

