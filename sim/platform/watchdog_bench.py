"""cocotb bench: the watchdog against its cycle model (``host/platform/watchdog.py``).

Parameters (:func:`sim.harness.params`): ``timeout`` (the core's),
``events``, ``seed``, ``worst_case_cycles`` (the figure of
``docs/watchdog.md``, computed by the test from the thesis' numbers).

Every change of the outputs is recorded with its cycle and compared with
the model's, so long gaps cost no Python per cycle.
"""

import random

import cocotb
from cocotb.triggers import First, ReadOnly

from contract.payload import DOWNLINK, MOTORS, pack
from host.platform.watchdog import WatchdogModel
from sim.harness import Bench, params

P = params()
TIMEOUT = P["timeout"]
PERIOD_PS = 40_394          # 24.756 MHz


def outputs(dut):
    amp = int(dut.amplitude.value)
    amps = []
    for i in range(MOTORS):
        v = amp >> (16 * i) & 0xFFFF
        amps.append(v - (1 << 16) if v >> 15 else v)
    return (tuple(amps), int(dut.enable.value), bool(int(dut.tripped.value)), int(dut.trips.value))


async def record(bench, dut, out):
    """``(cycle, outputs)`` whenever an output changes (the last value of each cycle)."""
    signals = (dut.amplitude, dut.enable, dut.tripped, dut.trips)
    while True:
        await First(*(s.value_change for s in signals))
        await ReadOnly()
        c, now = bench.now_cycle(), outputs(dut)
        if out and out[-1][0] == c:
            out.pop()
        if not out or out[-1][1] != now:
            out.append((c, now))


def random_command(rng, enables=None):
    en = rng.getrandbits(MOTORS) if enables is None else enables
    fields = {f"amplitude{i}": rng.randint(-32768, 32767) for i in range(MOTORS)}
    fields.update({f"enable{i}": en >> i & 1 for i in range(MOTORS)})
    fields["homing"] = rng.getrandbits(1)
    fields["reserved"] = rng.getrandbits(12)
    return pack(DOWNLINK, **fields)


def schedule(rng, n):
    """``[(cycle, kind, value)]``: kind ``"packet"`` (payload), ``"garbage"``
    (payload with ``valid`` low), ``"safe"`` (cycles high)."""
    events, c = [], 4
    for _ in range(n):
        r = rng.random()
        if r < 0.35:
            gap = rng.randint(1, 400)
        elif r < 0.8:
            gap = TIMEOUT + rng.randint(-2, 2)
        elif r < 0.9:
            gap = 2 * TIMEOUT
        else:
            events.append((c + rng.randint(1, 50), "safe", rng.randint(1, 4)))
            gap = rng.randint(60, 400)
        events.append((c + 1, "garbage", (1 << 64) - 1))
        if gap > 4:
            events.append((c + gap // 2, "garbage", random_command(rng, enables=7)))
        c += gap
        events.append((c, "packet", random_command(rng)))
    events.sort(key=lambda e: e[0])
    return events, c + 2 * TIMEOUT + 10


async def drive(bench, dut, events):
    for c, kind, value in events:
        await bench.at_cycle(c)
        if kind == "packet":
            dut.packet__payload.value = value
            dut.packet__valid.value = 1
            await bench.at_cycle(c + 1)
            dut.packet__valid.value = 0
        elif kind == "garbage":
            dut.packet__payload.value = value | 1 << 64
        else:
            dut.safe.value = 1
            await bench.at_cycle(c + value)
            dut.safe.value = 0


def model_changes(events, n_cycles):
    """The model's ``(cycle, outputs)`` changes for the schedule, cycle by
    cycle (plain Python: fast enough)."""
    model = WatchdogModel(timeout=TIMEOUT)
    per_cycle = {}
    for c, kind, value in events:
        if kind == "packet":
            per_cycle.setdefault(c, {})["packet"] = value
        elif kind == "safe":
            for k in range(value):
                per_cycle.setdefault(c + k, {})["safe"] = True
    out = [(0, model.outputs())]
    for c in range(n_cycles):
        ins = per_cycle.get(c)
        if ins is None:
            model.step()
        else:
            model.step(valid="packet" in ins, data=ins.get("packet", 0), safe=ins.get("safe", False))
        if model.outputs() != out[-1][1]:
            out.append((c + 1, model.outputs()))
    return out


async def start(dut):
    dut.packet__valid.value = 0
    dut.packet__payload.value = 0
    dut.safe.value = 0
    bench = Bench(dut, period_ps=PERIOD_PS)
    await bench.start()
    got = []
    cocotb.start_soon(record(bench, dut, got))
    return bench, got


def assert_same(got, want):
    for i, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"output change {i}: gateware {g}, model {w} (cycle, outputs)"
    assert len(got) == len(want), f"{len(got)} output changes from the gateware, {len(want)} from the model"


@cocotb.test()
async def random_packets_with_gaps_around_the_timeout_match_the_model(dut):
    rng = random.Random(P.get("seed", 1))
    events, n_cycles = schedule(rng, P.get("events", 40))
    bench, got = await start(dut)
    got.append((0, outputs(dut)))
    cocotb.start_soon(drive(bench, dut, events))
    await bench.at_cycle(n_cycles, 0)
    await ReadOnly()
    want = model_changes(events, n_cycles)
    assert_same(got, want)

    # Independent of the model: an enable rises only the cycle after a valid
    # packet with its bit set, and is zero by timeout + 1 cycles after the
    # last valid packet.
    packets = {c: v for c, kind, v in events if kind == "packet"}
    last_packet, prev_enable = None, 0
    trips = 0
    for c, (amps, enable, tripped, _) in got:
        rose = enable & ~prev_enable
        if rose:
            word = packets.get(c - 1)
            assert word is not None, f"enable {rose:03b} rose in cycle {c} without a packet"
            bits = sum((word >> DOWNLINK[f"enable{i}"].offset & 1) << i for i in range(MOTORS))
            assert rose & ~bits == 0, (c, rose, bits)
        earlier = [p for p in packets if p < c]
        last_packet = max(earlier) if earlier else None
        if enable:
            assert last_packet is not None and c - last_packet <= TIMEOUT, (c, last_packet)
        if tripped:
            assert enable == 0 and amps == (0,) * MOTORS
        trips += tripped
        prev_enable = enable
    assert any(kind == "garbage" for _, kind, _ in events)
    assert trips >= 3, "the schedule never tripped the watchdog"


@cocotb.test()
async def the_line_cut_mid_move_gives_zero_current_after_the_documented_time(dut):
    bench, got = await start(dut)
    rng = random.Random(7)
    # packets every ~packet period with all motors enabled, then silence
    c = 10
    for _ in range(5):
        await bench.at_cycle(c)
        dut.packet__payload.value = random_command(rng, enables=7)
        dut.packet__valid.value = 1
        await bench.at_cycle(c + 1)
        dut.packet__valid.value = 0
        # garbage with every enable set keeps the line busy between packets
        dut.packet__payload.value = (1 << 65) - 1
        last = c
        c += 2000
    await bench.at_cycle(last + TIMEOUT + 5, 0)
    await ReadOnly()
    zero = [cyc for cyc, (amps, en, tripped, _) in got if tripped and en == 0]
    assert zero, got[-3:]
    measured = zero[0] - last
    assert measured == P["worst_case_cycles"], f"zero current {measured} cycles after the last packet"
    # still off: garbage never re-enables
    await bench.at_cycle(last + 2 * TIMEOUT, 0)
    await ReadOnly()
    assert outputs(dut)[1:3] == (0, True)
    assert int(dut.trips.value) == 1
