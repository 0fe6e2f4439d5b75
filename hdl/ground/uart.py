"""8N1 UART receiver and transmitter with a fractional bit timer.

The bit timer is a phase accumulator: each clock cycle adds ``baud / g``
modulo ``clk_hz / g`` (``g`` their gcd), and a bit boundary (or a sample
point) falls in the cycle it wraps. So 3 Mbaud on the thesis' 24.756 MHz
clock (8.252 cycles per bit) keeps the exact long-run rate, every bit
lasting 8 or 9 cycles. The cycle models are ``host/ground/uart.py``.

Receiver tolerance (derived in ``docs/regmap.md``, measured on the model in
``tests/ground/test_uart.py``): every sample point lies within one clock
cycle of the bit centre, so a frame is read correctly while the sender's
rate is faster than ``baud`` by less than ``(B/2 - 1) / (9.5 B + 1)`` or slower
by less than ``(B/2 - 1) / (9.5 B - 1)`` (``B = clk_hz / baud`` cycles per
bit): +3.9 % / -4.0 % at 3 Mbaud on 24.756 MHz.
"""

from math import gcd

from amaranth import Cat, Const, Module, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.wiring import In, Out

from contract.checks import check_int

from ..link.strobe import FractionalStrobe

__all__ = ["UARTReceiver", "UARTTransmitter", "check_uart_parameters", "MIN_CYCLES_PER_BIT"]

#: The bit timer needs at least this many clock cycles per bit.
MIN_CYCLES_PER_BIT = 4


def check_uart_parameters(clk_hz, baud):
    """Check ``clk_hz`` and ``baud``; return ``(increment, modulus)`` of the bit timer."""
    check_int(clk_hz, "Clock frequency", minimum=MIN_CYCLES_PER_BIT)
    check_int(baud, "Baud rate", minimum=1, maximum=clk_hz // MIN_CYCLES_PER_BIT)
    g = gcd(clk_hz, baud)
    return baud // g, clk_hz // g


class UARTReceiver(wiring.Component):
    """8N1 receiver: start bit, 8 data bits LSB first, one stop bit.

    The line goes through a 2-stage ``FFSynchronizer``; a falling edge
    starts a frame, whose bits are sampled once each near their centre. A
    start bit that is high at its centre is a glitch (ignored); a stop bit
    that is low is a framing error: the byte is dropped, counted, and the
    receiver waits for the line to go high before it looks for a start bit
    again (a held-low line counts once).

    Parameters
    ----------
    clk_hz : int, Hz
    baud : int, bit/s
        At most ``clk_hz / 4``.

    Attributes
    ----------
    rx : In(1)
        The line, asynchronous; idle high.
    data : Out(stream.Signature(8, always_ready=True))
        One ``valid`` cycle per byte, 2 cycles after the stop bit's sample;
        ``payload`` holds the byte until the next.
    framing_errors : Out(16)
        Frames with a low stop bit (wraps).
    """

    rx: In(1, init=1)
    data: Out(stream.Signature(8, always_ready=True))
    framing_errors: Out(16)

    def __init__(self, *, clk_hz, baud):
        self.increment, self.modulus = check_uart_parameters(clk_hz, baud)
        self.clk_hz, self.baud = clk_hz, baud
        super().__init__()

    @property
    def preload(self):
        """Bit timer phase loaded on the start edge: the first sample lands half a
        bit after the edge, the synchroniser's latency and the edge's phase included."""
        return self.modulus // 2 + self.increment

    def elaborate(self, platform):
        m = Module()
        line = Signal(init=1)
        m.submodules.sync = FFSynchronizer(self.rx, line, stages=2, init=1)
        inc, mod = self.increment, self.modulus
        acc = Signal(range(mod))
        step = Signal(range(mod + inc))
        index = Signal(range(10))   # 0 start, 1..8 data, 9 stop
        shift = Signal(8)
        m.d.comb += step.eq(acc + inc)
        m.d.sync += self.data.valid.eq(0)

        with m.FSM():
            with m.State("IDLE"):
                with m.If(~line):
                    m.d.sync += [acc.eq(self.preload), index.eq(0)]
                    m.next = "FRAME"
            with m.State("FRAME"):
                with m.If(step >= mod):
                    m.d.sync += [acc.eq(step - mod), index.eq(index + 1)]
                    with m.If(index == 0):
                        with m.If(line):
                            m.next = "IDLE"
                    with m.Elif(index == 9):
                        with m.If(line):
                            m.d.sync += [self.data.valid.eq(1), self.data.payload.eq(shift)]
                            m.next = "IDLE"
                        with m.Else():
                            m.d.sync += self.framing_errors.eq(self.framing_errors + 1)
                            m.next = "BREAK"
                    with m.Else():
                        m.d.sync += shift.eq(Cat(shift[1:], line))
                with m.Else():
                    m.d.sync += acc.eq(step)
            with m.State("BREAK"):
                with m.If(line):
                    m.next = "IDLE"
        return m


class UARTTransmitter(wiring.Component):
    """8N1 transmitter.

    A byte is taken in a cycle with ``data.valid`` and ``data.ready``; its
    start bit goes on the line in the next cycle. ``ready`` is high when
    idle and in the last cycle of a stop bit, so bytes offered back to back
    follow each other with no gap and the line keeps the exact rate.

    Parameters
    ----------
    clk_hz : int, Hz
    baud : int, bit/s
        At most ``clk_hz / 4``.

    Attributes
    ----------
    data : In(stream.Signature(8))
    tx : Out(1)
        The line (registered), idle high.
    busy : Out(1)
        A frame is on the line.
    """

    data: In(stream.Signature(8))
    tx: Out(1, init=1)
    busy: Out(1)

    def __init__(self, *, clk_hz, baud):
        self.increment, self.modulus = check_uart_parameters(clk_hz, baud)
        self.clk_hz, self.baud = clk_hz, baud
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        left = Signal(range(10))   # bits still to go after the one on the line
        shift = Signal(9)          # data bits then stop, LSB next
        # The bit timer: the link's rate generator (its strobe a flip-flop,
        # so ``ready``, which the register file's reply logic and CRC wait
        # on, is not behind an adder and a comparator), restarted as a byte
        # leaves idle; a byte that follows a stop bit keeps its phase (the
        # exact rate). While idle it runs on unheeded.
        m.submodules.timer = timer = FractionalStrobe(self.clk_hz, self.baud)
        accept = Signal()
        boundary = Signal()
        m.d.comb += [boundary.eq(self.busy & timer.strobe),
                     self.data.ready.eq(~self.busy | (boundary & (left == 0))),
                     accept.eq(self.data.valid & self.data.ready),
                     timer.restart.eq(accept & ~self.busy)]

        with m.If(boundary):
            with m.If(left != 0):
                m.d.sync += [self.tx.eq(shift[0]), shift.eq(shift >> 1), left.eq(left - 1)]
            with m.Else():
                m.d.sync += [self.tx.eq(1), self.busy.eq(0)]
        with m.If(accept):
            m.d.sync += [self.tx.eq(0), shift.eq(Cat(self.data.payload, Const(1, 1))),
                         left.eq(9), self.busy.eq(1)]
        return m
