"""Cycle models of :mod:`hdl.ground.uart` and the 8N1 frame codec.

The codec (:func:`frame_bits`, :func:`line_samples`, :func:`decode_line`)
says what an 8N1 line carries; the models (:class:`UARTReceiverModel`,
:class:`UARTTransmitterModel`) say what the gateware does in every clock
cycle, register for register, so a bench compares the two cycle for cycle.
"""

from math import gcd

from contract.checks import check_int, check_real

__all__ = ["MIN_CYCLES_PER_BIT", "check_uart_parameters", "frame_bits", "line_samples",
           "decode_line", "tolerance", "UARTReceiverModel", "UARTTransmitterModel"]

MIN_CYCLES_PER_BIT = 4


def check_uart_parameters(clk_hz, baud):
    """The checks of ``hdl.ground.uart.check_uart_parameters``, word for word;
    returns ``(increment, modulus)`` of the bit timer."""
    check_int(clk_hz, "Clock frequency", minimum=MIN_CYCLES_PER_BIT)
    check_int(baud, "Baud rate", minimum=1, maximum=clk_hz // MIN_CYCLES_PER_BIT)
    g = gcd(clk_hz, baud)
    return baud // g, clk_hz // g


def frame_bits(byte):
    """The 10 bits of one 8N1 frame in line order: start 0, data LSB first, stop 1."""
    check_int(byte, "Byte", minimum=0, maximum=255)
    return [0] + [(byte >> k) & 1 for k in range(8)] + [1]


def line_samples(data, clk_hz, baud, *, start=0.0, idle=20, gaps=None):
    """The line as the receiver's clock sees it: one sample per cycle.

    Parameters
    ----------
    data : bytes-like
    clk_hz, baud : float, Hz and bit/s (any real rate: a sender off the nominal)
    start : float, cycles
        Time of the first start edge (a fraction puts the edge inside a cycle).
    idle : int, cycles
        Idle (high) samples after the last frame.
    gaps : sequence of float, bits, optional
        Idle time after each frame.

    Returns
    -------
    list of int
        ``samples[c]`` is the line at the rising edge that ends cycle ``c``.
    """
    check_real(clk_hz, "Clock frequency", minimum=0, above=True)
    check_real(baud, "Baud rate", minimum=0, above=True)
    bit = clk_hz / baud                     # cycles per bit
    edges, t = [], float(start)
    for i, byte in enumerate(bytes(data)):
        for k, b in enumerate(frame_bits(byte)):
            edges.append((t + k * bit, b))
        t += 10 * bit + (gaps[i] * bit if gaps is not None else 0.0)
    n = int(t) + idle + 1
    out, j, level = [], 0, 1
    for c in range(n):
        # the edge that ends cycle c is at time c + 1
        while j < len(edges) and edges[j][0] < c + 1:
            level = edges[j][1]
            j += 1
        out.append(level)
    return out


def decode_line(bits_per_cycle, clk_hz, baud):
    """Bytes of an 8N1 line sampled once per cycle, read at the bit centres
    of an ideal receiver (the reference the models are held against)."""
    bit = clk_hz / baud
    out, c, n = [], 0, len(bits_per_cycle)
    while c < n:
        if bits_per_cycle[c] == 0:
            centre = [int(c + (k + 0.5) * bit) for k in range(10)]
            if centre[-1] >= n:
                break
            bits = [bits_per_cycle[x] for x in centre]
            if bits[0] == 0 and bits[9] == 1:
                out.append(sum(b << k for k, b in enumerate(bits[1:9])))
            c = centre[-1]
            while c < n and bits_per_cycle[c] == 0:
                c += 1
        else:
            c += 1
    return bytes(out)


def tolerance(clk_hz, baud):
    """The sender rate offsets ``(fast, slow)`` the receiver accepts, as fractions.

    Every sample point lies within one clock cycle of its bit centre, so
    the stop bit's sample (9.5 bits after the start edge) stays inside the
    stop bit while the drift is under half a bit less one cycle: a sender
    fast by less than ``(B/2 - 1) / (9.5 B + 1)`` or slow by less than
    ``(B/2 - 1) / (9.5 B - 1)`` (``B = clk_hz / baud`` cycles per bit).
    """
    b = clk_hz / baud
    return (0.5 * b - 1) / (9.5 * b + 1), (0.5 * b - 1) / (9.5 * b - 1)


class UARTReceiverModel:
    """:class:`hdl.ground.uart.UARTReceiver`, cycle for cycle.

    Call :meth:`step` once per clock cycle with the ``rx`` pin as the
    cycle's rising edge samples it; it returns the byte whose ``valid``
    the gateware raises in the next cycle, or ``None``.
    """

    def __init__(self, *, clk_hz, baud):
        self.increment, self.modulus = check_uart_parameters(clk_hz, baud)
        self.preload = self.modulus // 2 + self.increment
        self.sync = [1, 1]
        self.state, self.acc, self.index, self.shift = "IDLE", 0, 0, 0
        self.framing_errors = 0

    def step(self, rx):
        line = self.sync[1]                 # the synchronised line in this cycle
        self.sync = [int(rx), self.sync[0]]
        out = None
        if self.state == "IDLE":
            if not line:
                self.acc, self.index, self.state = self.preload, 0, "FRAME"
        elif self.state == "FRAME":
            step = self.acc + self.increment
            if step >= self.modulus:
                self.acc = step - self.modulus
                index, self.index = self.index, self.index + 1
                if index == 0:
                    if line:
                        self.state = "IDLE"
                elif index == 9:
                    if line:
                        out, self.state = self.shift, "IDLE"
                    else:
                        self.framing_errors = (self.framing_errors + 1) & 0xFFFF
                        self.state = "BREAK"
                else:
                    self.shift = (self.shift >> 1) | (line << 7)
            else:
                self.acc = step
        elif line:
            self.state = "IDLE"
        return out

    def run(self, samples):
        """``[(cycle, byte)]`` for a whole sampled line (cycle of ``valid``)."""
        return [(c + 1, b) for c, s in enumerate(samples) if (b := self.step(s)) is not None]


class UARTTransmitterModel:
    """:class:`hdl.ground.uart.UARTTransmitter`, cycle for cycle.

    Call :meth:`step` once per cycle with the byte offered in it (or
    ``None``); it returns ``(ready, tx)``: whether the byte is taken in
    this cycle, and the line in this cycle.
    """

    def __init__(self, *, clk_hz, baud):
        self.increment, self.modulus = check_uart_parameters(clk_hz, baud)
        self.acc, self.left, self.shift, self.busy, self.tx = 0, 0, 0, False, 1

    def step(self, byte=None):
        tx = self.tx
        step = self.acc + self.increment
        boundary = self.busy and step >= self.modulus
        ready = (not self.busy) or (boundary and self.left == 0)
        busy = self.busy
        if self.busy:
            if boundary:
                self.acc = step - self.modulus
                if self.left:
                    self.tx, self.shift, self.left = self.shift & 1, self.shift >> 1, self.left - 1
                else:
                    self.tx, self.busy = 1, False
            else:
                self.acc = step
        if byte is not None and ready:
            if not busy:
                self.acc = 0
            self.tx, self.shift, self.left, self.busy = 0, byte | 0x100, 9, True
        return ready, tx

    def send(self, data, cycles=None):
        """The line, one sample per cycle, for ``data`` offered from cycle 0
        back to back (then ``cycles`` in all, or until idle)."""
        data, out = list(bytes(data)), []
        while data or self.busy or (cycles is not None and len(out) < cycles):
            ready, tx = self.step(data[0] if data else None)
            out.append(tx)
            if ready and data:
                data.pop(0)
            if cycles is not None and len(out) >= cycles:
                break
        return out
