"""Cycle model of the downlink watchdog (``hdl/platform/watchdog.py``).

Cycle ``c``'s outputs are the state after the edges ending cycles
``0 .. c - 1``; :meth:`WatchdogModel.step` takes the inputs of one cycle
(as sampled by the edge that ends it) and moves to the next. Cycle 0 is
the first cycle out of reset.
"""

from contract.checks import check_int
from contract.payload import DOWNLINK, MOTORS

__all__ = ["PACKET_BITS", "timeout_cycles", "worst_case_cycles", "WatchdogModel"]

#: Bits of one link packet (docs/link.md): the packet period is this many bit times.
PACKET_BITS = 123


def timeout_cycles(clk_hz, bit_rate, packets=8):
    """``ceil(packets * 123 * clk_hz / bit_rate)`` cycles: ``packets`` packet periods."""
    clk_hz = check_int(clk_hz, "Clock frequency", minimum=1)
    bit_rate = check_int(bit_rate, "Bit rate", minimum=1)
    if bit_rate > clk_hz:
        raise ValueError(f"Bit rate {bit_rate} bit/s is higher than the clock frequency {clk_hz} Hz")
    packets = check_int(packets, "Timeout packet count", minimum=1)
    return -(-packets * PACKET_BITS * clk_hz // bit_rate)


def worst_case_cycles(timeout):
    """Cycles from the ``packet.valid`` cycle of the last valid packet to the
    first cycle with every output zero: ``timeout + 1``."""
    return check_int(timeout, "Watchdog timeout", minimum=1, maximum=(1 << 32) - 1) + 1


def _signed16(v):
    return v - (1 << 16) if v >> 15 else v


class WatchdogModel:
    """The watchdog, cycle by cycle.

    Parameters
    ----------
    timeout : int, cycles
    counter_width : int, bits

    Attributes
    ----------
    amplitude : list of int
        Applied amplitudes (signed).
    enable : int
        Applied enables, bit ``i`` for motor ``i``.
    tripped : bool
    trips : int
    """

    def __init__(self, *, timeout, counter_width=16):
        self.timeout = check_int(timeout, "Watchdog timeout", minimum=1, maximum=(1 << 32) - 1)
        self.counter_width = check_int(counter_width, "Counter width", minimum=1, maximum=64)
        self.reset()

    def reset(self):
        """The state after a reset (``trips`` is reset too, as in the gateware)."""
        self.amplitude = [0] * MOTORS
        self.enable = 0
        self.tripped = True
        self.since = 0
        self.trips = 0

    def outputs(self):
        """``(amplitudes tuple, enable, tripped, trips)`` of the current cycle."""
        return (tuple(self.amplitude), self.enable, self.tripped, self.trips)

    def _trip(self):
        if not self.tripped:
            self.trips = (self.trips + 1) % (1 << self.counter_width)
        self.tripped = True
        self.enable = 0
        self.amplitude = [0] * MOTORS

    def step(self, valid=False, data=0, safe=False):
        """One cycle: ``valid`` and ``data`` of the packet stream, ``safe``.

        ``data`` is the 64-bit payload; it is read only when ``valid``.
        """
        if safe:
            self._trip()
        elif valid:
            word = int(data)
            if not 0 <= word < 1 << 64:
                raise ValueError(f"Payload must be an integer in 0..2**64 - 1, not {data!r}")
            self.tripped = False
            self.since = 1
            self.enable = 0
            for i in range(MOTORS):
                en, amp = DOWNLINK[f"enable{i}"], DOWNLINK[f"amplitude{i}"]
                bit = word >> en.offset & 1
                self.enable |= bit << i
                self.amplitude[i] = _signed16(word >> amp.offset & 0xFFFF) if bit else 0
        elif not self.tripped:
            if self.since == self.timeout:
                self._trip()
            else:
                self.since += 1

    def idle(self, n):
        """``n`` cycles without a packet and with ``safe`` low (fast)."""
        n = check_int(n, "Cycle count", minimum=0)
        if n == 0 or self.tripped:
            return
        left = self.timeout - self.since    # cycles that only count
        if n <= left:
            self.since += n
        else:
            self.since = self.timeout
            self._trip()
