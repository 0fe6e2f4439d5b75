# amaranth: UnusedElaboratable=no
"""UART: parameters, the cycle models against the 8N1 definition, the
receiver's rate tolerance, and the bench on the Verilog."""

import random

import pytest

from hdl.ground.uart import UARTReceiver, UARTTransmitter
from host.ground.uart import (UARTReceiverModel, UARTTransmitterModel, decode_line, frame_bits,
                              line_samples, tolerance)

from .helpers import BAUD, CLK_HZ, run_uart

DATA = bytes([0x00, 0xFF, 0x55, 0xAA, 0xA5, 0x01, 0x80]) + random.Random(7).randbytes(60)


@pytest.mark.parametrize("cls", [UARTReceiver, UARTTransmitter, UARTReceiverModel, UARTTransmitterModel])
@pytest.mark.parametrize("kwargs, exc, message", [
    ({"clk_hz": 24_756_000, "baud": 7_000_000}, ValueError,
     "Baud rate must be an integer in 1..6189000, not 7000000"),
    ({"clk_hz": 24_756_000, "baud": 0}, ValueError, "Baud rate must be an integer in 1..6189000, not 0"),
    ({"clk_hz": 24_756_000, "baud": 3e6}, TypeError,
     "Baud rate must be an integer in 1..6189000, not 3000000.0"),
    ({"clk_hz": 24_756_000, "baud": True}, TypeError, "Baud rate must be an integer in 1..6189000, not True"),
    ({"clk_hz": 2, "baud": 1}, ValueError, "Clock frequency must be an integer >= 4, not 2"),
    ({"clk_hz": 24.756e6, "baud": 1}, TypeError, "Clock frequency must be an integer >= 4, not 24756000.0"),
])
def test_bad_parameters_are_rejected_with_exact_messages(cls, kwargs, exc, message):
    with pytest.raises(exc) as info:
        cls(**kwargs)
    assert str(info.value) == message


def test_a_frame_is_start_eight_data_bits_lsb_first_and_stop():
    # 0x35 = 0b00110101 goes out as 1,0,1,0,1,1,0,0 between start 0 and stop 1
    assert frame_bits(0x35) == [0, 1, 0, 1, 0, 1, 1, 0, 0, 1]


def test_the_transmitter_sends_8n1_at_the_exact_long_run_rate():
    line = UARTTransmitterModel(clk_hz=CLK_HZ, baud=BAUD).send(DATA)
    assert decode_line(line + [1] * 20, CLK_HZ, BAUD) == DATA
    # back to back, no idle cycle between frames: the line lasts 10 bits per byte
    ideal = len(DATA) * 10 * CLK_HZ / BAUD
    assert line.index(0) == 1                      # the start bit follows the cycle it is taken in
    assert abs(len(line) - 1 - ideal) <= 1, (len(line), ideal)
    # every bit edge lies within one clock cycle of its ideal time (8.252 cycles per bit)
    b = CLK_HZ / BAUD
    edges = [t for t in range(1, len(line)) if line[t] != line[t - 1]]
    assert all(abs((t - 1) - round((t - 1) / b) * b) < 1 for t in edges)


def test_the_receiver_reads_what_an_ideal_receiver_reads_at_every_edge_phase():
    for phase in range(12):
        samples = line_samples(DATA, CLK_HZ, BAUD, start=5 + phase / 12)
        assert decode_line(samples, CLK_HZ, BAUD) == DATA
        model = UARTReceiverModel(clk_hz=CLK_HZ, baud=BAUD)
        assert bytes(b for _, b in model.run(samples)) == DATA
        assert model.framing_errors == 0


def _received(offset, phases=16):
    ok = True
    for p in range(phases):
        samples = line_samples(DATA[:20], CLK_HZ, BAUD * (1 + offset), start=3 + p / phases)
        model = UARTReceiverModel(clk_hz=CLK_HZ, baud=BAUD)
        ok &= bytes(b for _, b in model.run(samples)) == DATA[:20] and model.framing_errors == 0
    return ok


def test_the_receiver_tolerates_a_sender_off_by_the_stated_tolerance_and_not_much_more():
    fast, slow = tolerance(CLK_HZ, BAUD)
    assert round(100 * fast, 1) == 3.9 and round(100 * slow, 1) == 4.0   # docs/regmap.md
    assert _received(0.98 * fast) and _received(-0.98 * slow)
    assert not _received(1.3 * fast) and not _received(-1.3 * slow)


def _bits_to_samples(bits, start=3.5):
    b = CLK_HZ / BAUD
    n = int(start + len(bits) * b) + 1
    return [1 if c + 1 < start else bits[min(int((c + 1 - start) / b), len(bits) - 1)] for c in range(n)]


def test_a_low_stop_bit_is_one_framing_error_and_a_break_counts_once():
    bad_stop = frame_bits(0x3C)[:-1] + [0] + [1] * 3
    brk = [0] * 40 + [1] * 3
    line = _bits_to_samples(bad_stop + brk + frame_bits(0x81) + [1] * 3)
    model = UARTReceiverModel(clk_hz=CLK_HZ, baud=BAUD)
    assert [b for _, b in model.run(line)] == [0x81]
    assert model.framing_errors == 2


def test_receiver_and_transmitter_on_the_verilog_match_their_models(sim_name):
    run_uart(offsets=[0.035, -0.035])
