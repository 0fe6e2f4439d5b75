"""Bad input to the public functions and constructors of ``host.link``.

The policy of ``contract/checks.py``: ``TypeError`` for the wrong type,
``ValueError`` out of range, messages ``"<What> must be <rule>, not <value!r>"``,
pinned here exactly. ``docs/testing.md`` lists the same cases.
"""

import re

import numpy as np
import pytest

from host.link import channel, crc, dcr, hamming, line8b10b, loopback, transmitter
from host.link.receiver import Receiver, find_candidates
from host.link.timing import nth_strobe, ratio, strobe_cycles

RNG = np.random.default_rng(0)
CLK, RATE = 24_756_000, 1_280_000
BITS = np.zeros(50, np.uint8)
OFFSET = "Clock offset must be a number within +-20 % (-0.2 < offset < 0.2), not "

CASES = [
    # timing
    ("ratio(0, 1)", lambda: ratio(0, 1), ValueError, "Clock frequency must be a positive integer, not 0"),
    ("ratio(10.0, 1)", lambda: ratio(10.0, 1), TypeError, "Clock frequency must be a positive integer, not 10.0"),
    ("ratio(10, True)", lambda: ratio(10, True), TypeError, "Rate must be a positive integer, not True"),
    ("ratio(10, 20)", lambda: ratio(10, 20), ValueError, "Rate 20 Hz is higher than the clock frequency 10 Hz"),
    ("strobe_cycles(CLK, RATE, -1)", lambda: strobe_cycles(CLK, RATE, -1), ValueError,
     "Cycle count must be a non-negative integer, not -1"),
    ("nth_strobe(CLK, RATE, -1)", lambda: nth_strobe(CLK, RATE, -1), ValueError,
     "Strobe index must be a non-negative integer, not -1"),
    # receiver
    ("Receiver(CLK, 0)", lambda: Receiver(CLK, 0), ValueError, "Bit rate must be a positive integer, not 0"),
    ("Receiver(CLK, -1)", lambda: Receiver(CLK, -1), ValueError, "Bit rate must be a positive integer, not -1"),
    ("Receiver(CLK, 1.28e6)", lambda: Receiver(CLK, 1.28e6), TypeError,
     "Bit rate must be a positive integer, not 1280000.0"),
    ("Receiver(CLK, 2_000_000)", lambda: Receiver(CLK, 2_000_000), ValueError,
     "Bit rate 2000000 bit/s needs a 16x sample tick of 32000000 Hz, above the clock frequency "
     "24756000 Hz (at most 1547250 bit/s)"),
    ("Receiver(CLK, RATE, start_tolerance=2)", lambda: Receiver(CLK, RATE, 2), ValueError,
     "START tolerance must be 0 or 1, not 2"),
    ("Receiver(CLK, RATE, start_tolerance=True)", lambda: Receiver(CLK, RATE, True), ValueError,
     "START tolerance must be 0 or 1, not True"),
    ("Receiver(...).run([0, 2, 1])", lambda: Receiver(CLK, RATE).run([0, 2, 1]), ValueError,
     "Line values must be 0 or 1, not 2"),
    ("find_candidates([0.5])", lambda: find_candidates([0.5]), ValueError, "Bits must be 0 or 1, not 0.5"),
    # transmitter
    ("free_running(CLK, RATE, [1], -5)", lambda: transmitter.free_running(CLK, RATE, [1], -5), ValueError,
     "Cycle count must be a non-negative integer, not -5"),
    ("free_running(CLK, 0, [1], 10)", lambda: transmitter.free_running(CLK, 0, [1], 10), ValueError,
     "Bit rate must be a positive integer, not 0"),
    ("free_running(CLK, RATE, 5, 10)", lambda: transmitter.free_running(CLK, RATE, 5, 10), TypeError,
     "Payloads must be a 1-D sequence of integers, not 5"),
    ("triggered(CLK, RATE, 5, [0], 10)", lambda: transmitter.triggered(CLK, RATE, 5, [0], 10), TypeError,
     "Payload source must be a callable(cycle) -> int, not 5"),
    ("triggered(..., triggers=[-1])", lambda: transmitter.triggered(CLK, RATE, lambda c: 0, [-1], 10),
     ValueError, "Trigger cycles must be non-negative integers, not -1"),
    # channel
    ("flip_bits(BITS, 2, rng)", lambda: channel.flip_bits(BITS, 2, RNG), ValueError,
     "BER must be a probability in [0, 1], not 2"),
    ("flip_bits(BITS, nan, rng)", lambda: channel.flip_bits(BITS, float("nan"), RNG), ValueError,
     "BER must be a probability in [0, 1], not nan"),
    ("flip_bits(BITS, True, rng)", lambda: channel.flip_bits(BITS, True, RNG), TypeError,
     "BER must be a probability in [0, 1], not True"),
    ("flip_bits(BITS, 0.1, 5)", lambda: channel.flip_bits(BITS, 0.1, 5), TypeError,
     "Random generator must be a numpy.random.Generator, not 5"),
    ("flip_bits([256], 0.1, rng)", lambda: channel.flip_bits([256], 0.1, RNG), ValueError,
     "Bits must be 0 or 1, not 256"),
    ("burst_errors(BITS, -0.1, ...)", lambda: channel.burst_errors(BITS, -0.1, 0.5, 0.5, RNG), ValueError,
     "Burst entry probability must be a probability in [0, 1], not -0.1"),
    ("packet_stream([1], truncate={3: 10})", lambda: channel.packet_stream([1], truncate={3: 10}), ValueError,
     "Truncate packet index must be an integer in 0..0, not 3"),
    ("packet_stream([1], restart={0: 200})", lambda: channel.packet_stream([1], restart={0: 200}), ValueError,
     "Restart bits kept must be an integer in 0..123, not 200"),
    ("packet_stream([1], idle_bits=-1)", lambda: channel.packet_stream([1], idle_bits=-1), ValueError,
     "Idle bits must be a non-negative integer, not -1"),
    ("line_from_bits(BITS, 16, 100, offset=0.5)", lambda: channel.line_from_bits(BITS, 16, 100, offset=0.5),
     ValueError, OFFSET + "0.5"),
    ("line_from_bits(BITS, 16, 100, offset=-1)", lambda: channel.line_from_bits(BITS, 16, 100, offset=-1),
     ValueError, OFFSET + "-1"),
    ("line_from_bits(BITS, 16, 100, offset=nan)",
     lambda: channel.line_from_bits(BITS, 16, 100, offset=float("nan")), ValueError, OFFSET + "nan"),
    ("line_from_bits(BITS, 16, 100, offset='1')", lambda: channel.line_from_bits(BITS, 16, 100, offset="1"),
     TypeError, OFFSET + "'1'"),
    ("line_from_bits(BITS, 16, 100, jitter=-1)", lambda: channel.line_from_bits(BITS, 16, 100, jitter=-1),
     ValueError, "Jitter must be a number of samples in [0, 8), not -1"),
    ("line_from_bits(BITS, 16, 100, jitter=8)", lambda: channel.line_from_bits(BITS, 16, 100, jitter=8),
     ValueError, "Jitter must be a number of samples in [0, 8), not 8"),
    ("line_from_bits(BITS, 0, 100)", lambda: channel.line_from_bits(BITS, 0, 100), ValueError,
     "Samples per bit must be a positive number, not 0"),
    ("line_from_bits(BITS, 16, -1)", lambda: channel.line_from_bits(BITS, 16, -1), ValueError,
     "Cycle count must be a non-negative integer, not -1"),
    ("line_from_bits(BITS, 16, 100, worst_case=2)", lambda: channel.line_from_bits(BITS, 16, 100, worst_case=2),
     ValueError, "Worst case must be one of 0, 1, -1, not 2"),
    ("noise_burst(BITS, -1, 5, rng)", lambda: channel.noise_burst(BITS, -1, 5, RNG), ValueError,
     "Burst start must be a non-negative integer, not -1"),
    ("dead_line(BITS, 0, 5, level=2)", lambda: channel.dead_line(BITS, 0, 5, level=2), ValueError,
     "Level must be one of 0, 1, not 2"),
    ("long_run_payloads(n=0)", lambda: channel.long_run_payloads(n=0, search=10), ValueError,
     "Payload count must be an integer in 1..10, not 0"),
    # clock recovery
    ("dcr.recover([0, 1, 3])", lambda: dcr.recover([0, 1, 3]), ValueError, "Samples must be 0 or 1, not 3"),
    ("dcr.recover([[0, 1]])", lambda: dcr.recover([[0, 1]]), ValueError,
     "Samples must be a 1-D sequence, not shape (1, 2)"),
    # codes
    ("encode_symbol(256, 0)", lambda: line8b10b.encode_symbol(256, 0), ValueError,
     "Byte must be an integer in 0..255, not 256"),
    ("encode_symbol(True, 0)", lambda: line8b10b.encode_symbol(True, 0), TypeError,
     "Byte must be an integer in 0..255, not True"),
    ("encode_symbol(1, 2)", lambda: line8b10b.encode_symbol(1, 2), ValueError,
     "Running disparity must be one of 0, 1, not 2"),
    ("decode_symbol(1024, 0)", lambda: line8b10b.decode_symbol(1024, 0), ValueError,
     "Code group must be an integer in 0..1023, not 1024"),
    ("encode_rows([[256]])", lambda: line8b10b.encode_rows(np.array([[256]])), ValueError,
     "Byte rows must hold integers in 0..255, not 256"),
    ("encode_rows([1, 2])", lambda: line8b10b.encode_rows(np.array([1, 2])), ValueError,
     "Byte rows must be a 2-D array, not shape (2,)"),
    ("check_bits(zeros((2, 99)))", lambda: hamming.check_bits(np.zeros((2, 99), np.uint8)), ValueError,
     "BODY rows must be an (n, 100) array of bits, not shape (2, 99)"),
    ("syndrome(full((1, 107), 2))", lambda: hamming.syndrome(np.full((1, 107), 2)), ValueError,
     "Protected rows must be 0 or 1, not 2"),
    ("crc16_usb(5)", lambda: crc.crc16_usb(5), TypeError, "Data must be bytes-like, not 5"),
    ("crc16_usb('123')", lambda: crc.crc16_usb("123"), TypeError, "Data must be bytes-like, not '123'"),
    ("crc16_usb_rows([[300]])", lambda: crc.crc16_usb_rows([[300]]), ValueError,
     "Byte rows must hold integers in 0..255, not int64 values from np.int64(300) to np.int64(300)"),
    # loopback
    ("loopback.run(packets=0)", lambda: loopback.run(packets=0), ValueError,
     "Packet count must be a positive integer, not 0"),
    ("loopback.run(packets=2.0)", lambda: loopback.run(packets=2.0), TypeError,
     "Packet count must be a positive integer, not 2.0"),
    ("loopback.run(bit_rate=0)", lambda: loopback.run(bit_rate=0), ValueError,
     "Bit rate must be a positive integer, not 0"),
    ("loopback.run(offset=-1)", lambda: loopback.run(offset=-1), ValueError, OFFSET + "-1"),
    ("loopback.run(offset=nan)", lambda: loopback.run(offset=float("nan")), ValueError, OFFSET + "nan"),
    ("loopback.run(seed=-1)", lambda: loopback.run(seed=-1), ValueError, "Seed must be a non-negative integer, not -1"),
    ("loopback.run(jitter=-1)", lambda: loopback.run(jitter=-1), ValueError,
     "Jitter must be a number of samples in [0, 8), not -1"),
    ("loopback.run(ber=2)", lambda: loopback.run(ber=2), ValueError, "BER must be a probability in [0, 1], not 2"),
    ("loopback.run(progress=5)", lambda: loopback.run(packets=1, progress=5), TypeError,
     "Progress must be a callable(packets done) or None, not 5"),
]


@pytest.mark.parametrize("call, error, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_refused_with_the_documented_message(call, error, message):
    with pytest.raises(error, match=f"^{re.escape(message)}$"):
        call()


def test_each_case_is_in_the_inputs_table():
    from pathlib import Path

    table = (Path(__file__).resolve().parents[2] / "docs" / "testing.md").read_text()
    missing = [name for name, *_ in CASES if f"`{name}`" not in table]
    assert not missing
