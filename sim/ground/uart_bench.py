"""cocotb bench: the UART receiver and transmitter against their cycle models.

The DUT (``tests/ground/helpers.py`` ``UARTPair``) is a receiver and a
transmitter side by side: ``rx`` -> ``data__valid``/``data__payload`` and
``framing_errors``; ``tx_data__*`` -> ``tx``. Lines are driven by
cocotbext-uart's ``UartSource`` (and by hand for broken frames) and read by
its ``UartSink``; every cycle is compared with ``host/ground/uart.py``.
Parameters (:func:`sim.harness.params`): ``clk_hz``, ``baud``, ``seed``,
``offsets`` (sender rate offsets to try, fractions).
"""

import random

import cocotb
from cocotb.triggers import ReadOnly, RisingEdge, Timer
from cocotbext.uart import UartSink, UartSource

from host.ground.uart import UARTReceiverModel, UARTTransmitterModel, frame_bits
from sim.harness import DRIVE_NS, Bench, params
from sim.ground.common import off_grid, sample_each_cycle

P = params()
CLK_HZ = P.get("clk_hz", 24_756_000)
BAUD = P.get("baud", 3_000_000)
SEED = P.get("seed", 5)
OFFSETS = P.get("offsets", [0.035, -0.035])
PERIOD_PS = round(1e12 / CLK_HZ)


async def start(dut):
    dut.tx_data__valid.value = 0
    dut.tx_data__payload.value = 0
    bench = Bench(dut, period_ps=PERIOD_PS)
    await bench.start()
    return bench


def compare_receiver(samples):
    """Feed the sampled ``rx`` to the model; assert every cycle matches; return the bytes."""
    model = UARTReceiverModel(clk_hz=CLK_HZ, baud=BAUD)
    got = []
    for c, (rx, out) in enumerate(samples):
        expect = model.step(rx)
        seen = out["data__payload"] if out["data__valid"] else None
        assert seen == expect, f"cycle {c}: DUT {seen!r}, model {expect!r}"
        assert out["framing_errors"] == model.framing_errors, f"cycle {c}: framing errors"
        if seen is not None:
            got.append(seen)
    return bytes(got)


async def receive(dut, bench, send, margin_bits=30):
    """Run ``send()`` (a coroutine that drives ``rx``) with the per-cycle monitor."""
    samples, done = [], [False]
    monitor = cocotb.start_soon(sample_each_cycle(
        dut, "rx", ("data__valid", "data__payload", "framing_errors"), samples, lambda: done[0]))
    await send()
    await Timer(int(margin_bits * 1e9 / BAUD), unit="ns")
    done[0] = True
    await monitor
    await Timer(1, unit="ps")               # out of the monitor's ReadOnly phase
    return compare_receiver(samples)


@cocotb.test()
async def bytes_from_cocotbext_uart_are_received_cycle_for_cycle_as_the_model(dut):
    source = UartSource(dut.rx, baud=BAUD, bits=8, stop_bits=1)
    bench = await start(dut)
    data = bytes([0x00, 0xFF, 0x55, 0xAA, 0xA5]) + random.Random(SEED).randbytes(40)

    async def send():
        await off_grid()
        await source.write(data)
        await source.wait()

    got = await receive(dut, bench, send)
    assert got == data
    assert int(dut.framing_errors.value) == 0


@cocotb.test()
async def a_sender_off_the_nominal_rate_within_tolerance_is_received(dut):
    bench = await start(dut)
    for offset in OFFSETS:
        # one source per rate (its baud setter restarts nothing); the DUT is
        # idle in between, where a fresh model starts too
        source = UartSource(dut.rx, baud=BAUD * (1 + offset), bits=8, stop_bits=1)
        data = random.Random(SEED + 1).randbytes(30)

        async def send():
            await off_grid()
            await source.write(data)
            await source.wait()

        got = await receive(dut, bench, send)
        assert got == data, f"sender {offset:+.1%} off: {got.hex()} != {data.hex()}"


async def drive_bits(dut, bits, bit_ns):
    """Drive ``bits`` onto ``rx``, one per ``bit_ns``, then leave the line high."""
    for b in bits:
        dut.rx.value = b
        await Timer(bit_ns, unit="ns")
    dut.rx.value = 1


@cocotb.test()
async def a_low_stop_bit_and_a_break_are_framing_errors_and_the_line_recovers(dut):
    dut.rx.value = 1
    bench = await start(dut)
    bit_ns = round(1e9 / BAUD)
    bad_stop = frame_bits(0x3C)[:-1] + [0]
    brk = [0] * 40                          # a held-low line counts once
    tail = frame_bits(0x81) + frame_bits(0x7E)

    async def send():
        await off_grid()
        await drive_bits(dut, bad_stop + [1, 1] + brk + [1, 1], bit_ns)
        dut.rx.value = 0                    # a start bit too short to reach its centre
        await Timer(round(bit_ns / 4), unit="ns")
        dut.rx.value = 1
        await Timer(3 * bit_ns, unit="ns")
        await drive_bits(dut, tail, bit_ns)

    got = await receive(dut, bench, send)
    assert got == bytes([0x81, 0x7E]), got.hex()
    assert int(dut.framing_errors.value) == 2


@cocotb.test()
async def transmitted_bytes_match_the_model_and_cocotbext_uart_reads_them(dut):
    sink = UartSink(dut.tx, baud=BAUD, bits=8, stop_bits=1)
    bench = await start(dut)
    data = bytes([0xA5, 0x00, 0xFF]) + random.Random(SEED + 2).randbytes(20)
    model = UARTTransmitterModel(clk_hz=CLK_HZ, baud=BAUD)
    queue = list(data)
    pause = range(60, 200)                  # no byte offered in these cycles
    c = 0
    while queue or model.busy:
        await bench.at_cycle(c, DRIVE_NS)
        offered = queue[0] if queue and c not in pause else None
        dut.tx_data__valid.value = int(offered is not None)
        dut.tx_data__payload.value = offered or 0
        await ReadOnly()
        busy = model.busy
        ready, tx = model.step(offered)
        assert int(dut.tx.value) == tx, f"cycle {c}: tx {int(dut.tx.value)}, model {tx}"
        assert int(dut.tx_data__ready.value) == int(ready), f"cycle {c}: ready"
        assert int(dut.tx_busy.value) == int(busy), f"cycle {c}: busy"
        if ready and offered is not None:
            queue.pop(0)
        c += 1
    await RisingEdge(dut.clk)
    dut.tx_data__valid.value = 0
    await Timer(int(3e9 / BAUD), unit="ns")
    assert bytes(sink.read_nowait()) == data
