# amaranth: UnusedElaboratable=no
"""The register protocol and the register file: the frame codec against
the RevEng CRC and byte-by-byte layouts, the model's error handling, the
core's ports from the map, and the bench on the Verilog."""

import random

import pytest

from contract import payload
from contract import regmap as rm
from hdl.ground.regfile import RegisterFile, downlink_payload
from host.ground.protocol import (ProtocolError, Reply, ReplyParser, crc16, decode_reply,
                                  encode_command, encode_reply, read_command, write_command)
from host.ground.regfile import RegisterFileModel

from .helpers import BAUD, CLK_HZ, run_regfile

MAP = rm.regmap()


def test_crc_is_crc16_ibm_3740_from_the_reveng_catalogue():
    assert crc16(b"123456789") == 0x29B1          # RevEng check value
    from amaranth.lib.crc import catalog

    ref = catalog.CRC16_IBM_3740(data_width=8)
    rng = random.Random(1)
    for n in (0, 1, 5, 70):
        data = rng.randbytes(n)
        assert crc16(data) == ref.compute(data)
    assert rm.CRC_NAME == "CRC-16/IBM-3740"


def test_a_read_command_byte_by_byte():
    frame = read_command(0x08, 6, tag=2)
    c = crc16(bytes([0x21, 0x08, 0x06]))
    assert frame == bytes([0xA5, 0x21, 0x08, 0x06, c >> 8, c & 0xFF])
    assert crc16(frame[1:]) == 0                  # the appended CRC leaves a zero residue


def test_a_write_command_carries_big_endian_words():
    frame = write_command(0x0D, [0x01020304, 0xA5])
    assert frame[:4] == bytes([0xA5, 0x02, 0x0D, 0x02])
    assert frame[4:12] == bytes([1, 2, 3, 4, 0, 0, 0, 0xA5])
    assert len(frame) == rm.command_bytes(rm.WRITE, 2) == 14


def test_replies_decode_and_bad_replies_are_protocol_errors():
    frame = encode_reply(rm.READ | 3 << 4, 8, 2, 0, [7, 0xFFFFFFFF])
    assert frame[:5] == bytes([0xA5, 0xB1, 8, 2, 0])
    r = decode_reply(frame)
    assert r == Reply(0x31, 8, 2, 0, [7, 0xFFFFFFFF]) and r.ok and r.tag == 3 and r.op == rm.READ
    nack = decode_reply(encode_reply(rm.WRITE, 0, 1, rm.STATUS["READ_ONLY"]))
    assert not nack.ok and nack.error == "READ_ONLY"
    for bad in (frame[:-1], frame[:-1] + bytes([frame[-1] ^ 1]), b"\x00" + frame[1:],
                read_command(0, 1) + b"\x00"):
        with pytest.raises(ProtocolError):
            decode_reply(bad)


def test_the_reply_parser_skips_garbage_and_bad_frames_and_takes_split_input():
    a = encode_reply(rm.READ, 0, 1, 0, [MAP.design_id])
    b = encode_reply(rm.WRITE, 8, 5, 0)
    corrupt = a[:-1] + bytes([a[-1] ^ 0xFF])
    stream = b"\x00\x13" + corrupt + a + b
    parser = ReplyParser()
    got = []
    for k in range(0, len(stream), 3):
        got += parser.feed(stream[k:k + 3])
    assert got == [decode_reply(a), decode_reply(b)]
    assert parser.skipped >= 2 and parser.bad == 1


def test_command_encoders_check_their_parameters():
    with pytest.raises(ValueError) as info:
        encode_command(0, 256, 1)
    assert str(info.value) == "Address must be an integer in 0..255, not 256"
    with pytest.raises(ValueError) as info:
        write_command(0, [1 << 32])
    assert str(info.value) == "Register word must be an integer in 0..4294967295, not 4294967296"
    with pytest.raises(ValueError) as info:
        read_command(0, 1, tag=8)
    assert str(info.value) == "Tag must be an integer in 0..7, not 8"


def test_model_errors_take_the_documented_precedence():
    m = RegisterFileModel()
    nreg = len(MAP)

    def status(frame):
        (reply,) = m.feed(frame)
        return decode_reply(reply).error

    bad_crc = encode_command(0x07, 200, 0)[:-1] + b"\x00"
    assert status(bad_crc) == "BAD_CRC"                       # before anything else
    assert status(encode_command(0x07, 200, 0)) == "BAD_COMMAND"
    assert status(encode_command(rm.READ, 200, 0)) == "BAD_LENGTH"
    assert status(read_command(nreg - 1, 2)) == "BAD_ADDRESS"
    assert status(write_command(nreg - 1, [0, 0])) == "BAD_ADDRESS"
    assert status(write_command(0, [0])) == "READ_ONLY"
    assert status(read_command(nreg - 1, 1)) == "OK"
    assert m.counters["proto_ok"] == 1 and m.counters["proto_crc"] == 1
    assert m.counters["proto_address"] == 2 and m.counters["proto_readonly"] == 1


def test_model_a_frame_with_an_error_changes_nothing_and_a_short_frame_is_nacked():
    m = RegisterFileModel()
    before = dict(m.values)
    block = MAP.downlink_block
    frame = write_command(block[0].index, [1, 2, 3, 0xF, 1, 0])   # runs into link_config: fine
    assert decode_reply(m.feed(frame)[0]).ok
    assert m.commits[-1]["pulses"] == ["send.go"]
    m.values = dict(before)
    bad = write_command(MAP["selector_y"].index, [5, 5])          # runs into selector_state
    assert decode_reply(m.feed(bad)[0]).error == "READ_ONLY"
    assert m.values == before
    assert m.feed(frame[:7]) == [] and decode_reply(m.timeout()[0]).error == "SHORT"
    assert m.values == before and m.timeout() == []


def test_every_register_is_a_port_in_the_direction_the_map_gives():
    from amaranth.lib.wiring import In, Out

    core = RegisterFile(clk_hz=CLK_HZ, baud=BAUD)
    members = core.signature.members
    for r in MAP:
        if r.writable:
            assert members[r.name].flow == Out, r.name
        elif any(f.hw == "w" for f in r.fields):
            assert members[r.name].flow == In, r.name
        else:
            assert r.name not in members, r.name     # constants and the core's own counters
    assert members["selector_x_written"].flow == Out
    assert core.timeout == CLK_HZ // 1000


def test_the_frame_timeout_is_checked():
    with pytest.raises(ValueError) as info:
        RegisterFile(clk_hz=CLK_HZ, baud=BAUD, timeout=0)
    assert str(info.value) == "Frame timeout must be a positive integer, not 0"


def test_downlink_payload_packs_the_registers_as_contract_payload_does():
    from amaranth import Module, Signal
    from amaranth.sim import Simulator

    core = RegisterFile(clk_hz=CLK_HZ, baud=BAUD)
    m = Module()
    out = Signal(64)
    m.d.comb += out.eq(downlink_payload(core))
    # drive the (output) ports directly: only the packing is under test
    values = {"amplitude0": -2, "amplitude1": 0x7FFF, "amplitude2": -0x8000,
              "enable0": 1, "enable1": 0, "enable2": 1, "homing": 1}
    sim = Simulator(m)

    async def bench(ctx):
        for k in range(3):
            ctx.set(getattr(core, f"downlink_amplitude{k}"), values[f"amplitude{k}"])
        flags = core.downlink_flags
        for name in ("enable0", "enable1", "enable2", "homing"):
            ctx.set(getattr(flags, name), values[name])
        assert ctx.get(out) == payload.pack(payload.DOWNLINK, **values)

    sim.add_testbench(bench)
    sim.run()


@pytest.mark.long(8)
def test_register_file_on_the_verilog_matches_the_model(sim_name):
    run_regfile()
