"""cocotb bench: the UART register file against its model (``host/ground/regfile.py``).

Commands go in through cocotbext-uart's ``UartSource`` on ``rx``; replies
come out through its ``UartSink`` on ``tx``. Every reply is compared byte
for byte with the model's, the design-facing outputs with the model's
register values after every command, and the design's inputs (uplink,
counters, selector state) are driven with random values that the model
also holds. Parameters (:func:`sim.harness.params`): ``clk_hz``, ``baud``,
``timeout`` (the core's frame timeout, cycles), ``seed``.
"""

import random

import cocotb
from cocotb.triggers import ReadOnly, RisingEdge, Timer
from cocotbext.uart import UartSink, UartSource

from contract import regmap as rm
from host.ground.protocol import decode_reply, encode_command, read_command, write_command
from host.ground.regfile import RegisterFileModel
from sim.harness import Bench, params
from sim.ground.common import off_grid

P = params()
CLK_HZ = P.get("clk_hz", 24_756_000)
BAUD = P.get("baud", 3_000_000)
TIMEOUT = P.get("timeout", 1000)
SEED = P.get("seed", 3)
PERIOD_PS = round(1e12 / CLK_HZ)
MAP = rm.regmap()
BYTE_NS = 10e9 / BAUD


def port_fields(r):
    return list(r.fields) if r.writable else [f for f in r.fields if f.hw == "w"]


def port_value(r, word):
    """The packed port value of register ``r`` holding ``word`` (fields in bit order)."""
    value, at = 0, 0
    for f in port_fields(r):
        value |= ((word >> f.offset) & ((1 << f.width) - 1)) << at
        at += f.width
    return value


def port_word(r, value):
    """The register word of a packed port value."""
    word, at = 0, 0
    for f in port_fields(r):
        word |= ((value >> at) & ((1 << f.width) - 1)) << f.offset
        at += f.width
    return word


class Harness:
    def __init__(self, dut):
        self.dut = dut
        self.source = UartSource(dut.rx, baud=BAUD, bits=8, stop_bits=1)
        self.sink = UartSink(dut.tx, baud=BAUD, bits=8, stop_bits=1)
        self.model = RegisterFileModel()
        self.rng = random.Random(SEED)
        self.pulses = []        # cycles with send high
        self.written = []       # cycles with selector_x_written high
        self.changes = []       # (cycle, register) of each output change
        for r in MAP:
            if not r.writable and port_fields(r):
                getattr(dut, r.name).value = 0

    async def start(self):
        self.bench = Bench(self.dut, period_ps=PERIOD_PS)
        await self.bench.start()
        cocotb.start_soon(self.watch())

    async def watch(self):
        outs = [r for r in MAP if r.writable]
        last = {r.name: None for r in outs}
        while True:
            await RisingEdge(self.dut.clk)
            await ReadOnly()
            c = self.bench.now_cycle()
            if int(self.dut.send.value):
                self.pulses.append(c)
            if int(self.dut.selector_x_written.value):
                self.written.append(c)
            for r in outs:
                v = int(getattr(self.dut, r.name).value)
                if last[r.name] is not None and v != last[r.name]:
                    self.changes.append((c, r.name))
                last[r.name] = v

    def set_inputs(self):
        """Random values on every input register, the same in the model."""
        for name in self.model.inputs:
            r = MAP[name]
            word = 0
            for f in port_fields(r):
                word |= f.encode(self.rng.getrandbits(f.width))
            self.model.inputs[name] = word
            getattr(self.dut, name).value = port_value(r, word)

    async def send(self, data, replies=None, quiet=False, overrun=b""):
        """Send ``data``; wait for the replies the model expects (``replies``:
        how many), compare them byte for byte; return them decoded.
        ``quiet``: the frame is cut short, wait out the frame timeout first.
        ``overrun``: frames sent right after ``data`` that find two replies pending."""
        expected = self.model.feed(data) + self.model.feed(overrun, overrun=True)
        await off_grid()
        await self.source.write(data + overrun)
        await self.source.wait()
        if quiet:
            await Timer(int((TIMEOUT + 200) * PERIOD_PS), unit="ps")
            expected += self.model.timeout()
        want = b"".join(expected)
        n = len(want)
        for _ in range(int(n * BYTE_NS / 1000) + 50):
            if self.sink.count() >= n:
                break
            await Timer(1, unit="us")
        await Timer(int(2 * BYTE_NS), unit="ns")     # nothing more may come
        got = bytes(self.sink.read_nowait())
        assert got == want, f"after {data.hex()}: replies {got.hex()}, model {want.hex()}"
        if replies is not None:
            assert len(expected) == replies
        self.check_outputs()
        return [decode_reply(f) for f in expected]

    def check_outputs(self):
        for name, word in self.model.values.items():
            r = MAP[name]
            got = port_word(r, int(getattr(self.dut, name).value))
            mask = sum(f.mask for f in r.fields if not f.singlepulse)
            assert got & mask == word & mask, f"{name}: port 0x{got:08X}, model 0x{word:08X}"

    async def read(self, first, count=1):
        (reply,) = await self.send(read_command(MAP[first].index, count), replies=1)
        assert reply.ok, reply
        return list(reply.words)

    async def write(self, first, words):
        (reply,) = await self.send(write_command(MAP[first].index, words), replies=1)
        return reply


@cocotb.test()
async def every_command_kind_is_acknowledged_and_writes_take_effect_together(dut):
    h = Harness(dut)
    await h.start()
    assert await h.read("id", 2) == [MAP.design_id, MAP["version"].reset]
    # the downlink block and send in one burst: one commit cycle, one pulse
    words = [0x8001, 0x7FFF, 0x1234, 0b1011, 1]
    reply = await h.write("downlink_amplitude0", words)
    assert reply.ok, reply
    assert h.model.output("downlink_amplitude0") == {"amplitude0": -0x7FFF}
    assert len(h.pulses) == 1
    cycles = {c for c, name in h.changes if name.startswith("downlink")}
    assert cycles == {h.pulses[0]}, (cycles, h.pulses)
    assert await h.read("downlink_amplitude0", 5) == words[:4] + [0]   # send reads 0
    # configuration and the selector position, read back
    # a burst over the read-only selector_dead_time is refused whole
    reply = await h.write("link_config", [0b11, 12345, 0xABCDE, (-5) & 0xFFFFF, 777])
    assert reply.status == rm.STATUS["READ_ONLY"], reply
    reply = await h.write("link_config", [0b11, 12345])
    assert reply.ok, reply
    reply = await h.write("selector_x", [(-5) & 0xFFFFF, 777])
    assert reply.ok, reply
    assert await h.read("link_config", 2) == [0b11, 12345]
    assert await h.read("selector_x", 2) == [0xFFFFB, 777]
    assert h.model.output("selector_x") == {"x": -5} and h.model.output("selector_y") == {"y": 777}
    assert len(h.pulses) == 1, "send pulsed again without a write of 1"
    assert len(h.written) == 1 and h.written[0] in {c for c, name in h.changes if name == "selector_x"}


@cocotb.test()
async def the_uplink_block_and_the_link_counters_are_read_in_one_burst_each(dut):
    h = Harness(dut)
    await h.start()
    for _ in range(3):
        h.set_inputs()
        await Timer(1, unit="us")
        block = MAP.uplink_block
        assert len(await h.read(block[0].name, len(block))) == len(block)
        await h.read("selector_state", 1 + 7)   # selector state, rx counters, tx overruns
        await h.read("rx_start_seen", rm.MAX_BURST)


@cocotb.test()
async def garbage_and_broken_frames_are_nacked_counted_and_survived(dut):
    h = Harness(dut)
    await h.start()
    good = read_command(0, 2, tag=5)
    # garbage with no SYNC before a frame: skipped, counted, the frame acked
    (r,) = await h.send(bytes([0x00, 0xFF, 0x13, 0x5A]) + good)
    assert r.ok and r.tag == 5
    # a SYNC in the garbage: that false frame is nacked, the host retries
    replies = await h.send(bytes([0x13, rm.SYNC, 0x01]) + good)
    assert [x.error for x in replies] == ["BAD_CRC"]
    (r,) = await h.send(good)
    assert r.ok
    # a byte inserted inside a write frame: bad CRC, nothing written
    frame = write_command(MAP["downlink_amplitude0"].index, [0x1111, 0x2222])
    (r,) = await h.send(frame[:6] + b"\x77" + frame[6:])
    assert r.error == "BAD_CRC" and h.model.values["downlink_amplitude0"] == 0
    # a corrupted CRC
    (r,) = await h.send(good[:-1] + bytes([good[-1] ^ 0x40]))
    assert r.error == "BAD_CRC"
    # lengths, addresses, commands, read-only registers
    n = len(MAP)
    cases = [
        (encode_command(rm.READ, 0, 0), "BAD_LENGTH"),
        (encode_command(rm.READ, 0, rm.MAX_BURST + 1), "BAD_LENGTH"),
        (encode_command(rm.WRITE, MAP["link_config"].index, 0), "BAD_LENGTH"),
        (read_command(n - 1, 2), "BAD_ADDRESS"),
        (read_command(200, 1), "BAD_ADDRESS"),
        (encode_command(0x07, 0, 1), "BAD_COMMAND"),
        (encode_command(rm.READ | rm.REPLY, 0, 1), "BAD_COMMAND"),
        (write_command(MAP["id"].index, [0]), "READ_ONLY"),
        (write_command(MAP["selector_y"].index, [0x123, 0x1]), "READ_ONLY"),
        (write_command(MAP["proto_ok"].index, [0]), "READ_ONLY"),
    ]
    for frame, error in cases:
        (r,) = await h.send(frame)
        assert r.error == error, (frame.hex(), r)
    assert h.model.values["selector_y"] == 0
    # the next good write commits only itself: nothing of the rejected frames comes along
    assert (await h.write("link_config", [0b10])).ok
    assert h.model.values["selector_y"] == 0 and h.model.values["downlink_amplitude0"] == 0
    # frames cut short, in the header and in the data: nacked after the timeout
    frame = write_command(MAP["downlink_amplitude0"].index, [0x4444, 0x5555])
    for cut in (2, 9):
        (r,) = await h.send(frame[:cut], quiet=True)
        assert r.error == "SHORT"
    assert h.model.values["downlink_amplitude0"] == 0
    assert not h.pulses
    # every error was counted: the counters read as the model has them
    first = MAP["uart_framing"].index
    words = await h.read("uart_framing", len(MAP) - first)
    assert words == [h.model.read_word(r.name) for r in MAP.registers[first:]]
    assert h.model.counters["proto_crc"] == 3 and h.model.counters["proto_short"] == 2


@cocotb.test()
async def commands_sent_back_to_back_are_answered_in_order(dut):
    h = Harness(dut)
    await h.start()
    h.set_inputs()
    a = read_command(MAP["id"].index, 1, tag=1)
    b = write_command(MAP["selector_x"].index, [42, 43], tag=2)
    c = read_command(MAP["selector_x"].index, 2, tag=3)
    replies = await h.send(a + b + c, replies=3)
    assert [r.tag for r in replies] == [1, 2, 3] and all(r.ok for r in replies)
    assert replies[2].words == (42, 43)
    # a third frame while one reply is on the line and one waits: counted, not executed
    x = read_command(MAP["rx_start_seen"].index, rm.MAX_BURST, tag=4)
    y = read_command(0, 1, tag=5)
    z = write_command(MAP["selector_x"].index, [7], tag=6)
    replies = await h.send(x + y, overrun=z, replies=2)
    assert [r.tag for r in replies] == [4, 5]
    assert h.model.counters["proto_overrun"] == 1 and h.model.values["selector_x"] == 42
    assert await h.read("proto_overrun") == [1]
