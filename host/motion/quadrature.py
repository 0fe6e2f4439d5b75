"""Cycle-exact model of :class:`hdl.motion.quadrature.QuadratureDecoder`."""

import numpy as np

from contract.checks import check_int


class QuadratureDecoderModel:
    """Cycle-by-cycle model of the quadrature decoder.

    :meth:`step` takes the pin levels that the clock edge samples and returns
    the outputs after that edge, exactly as the gateware does (same
    synchroniser delay, glitch filter, Gray decoding, error and homing rules).

    Parameters
    ----------
    filter_length : int, clock cycles
    counter_bits : int
    error_bits : int
    sync_stages : int
    """

    def __init__(self, *, filter_length=4, counter_bits=20, error_bits=16, sync_stages=2):
        self.filter_length = check_int(filter_length, "Filter length", minimum=1)
        self.counter_bits = check_int(counter_bits, "Counter width", minimum=1)
        self.error_bits = check_int(error_bits, "Error counter width", minimum=1)
        self.sync_stages = check_int(sync_stages, "Synchroniser stages", minimum=2)
        self.reset()

    def reset(self):
        self.sync = [[0] * self.sync_stages for _ in range(3)]
        self.level = [0, 0, 0]
        self.run = [0, 0, 0]
        self.prev = [0, 0, 0]
        self.count = 0
        self.errors = 0
        self.armed = 0
        self.homed = 0
        self.settle = self.sync_stages + self.filter_length + 1

    @staticmethod
    def _position(a, b):
        return (a ^ b) | (b << 1)

    def outputs(self):
        """``(count, errors, armed, homed)`` as the ports show them now."""
        return self.count, self.errors, self.armed, self.homed

    def step(self, a, b, index, arm=0):
        """Advance one clock edge with these pin levels; return :meth:`outputs`."""
        fa, fb, fi = self.level
        qa, qb, qi = self.prev
        step = (self._position(fa, fb) - self._position(qa, qb)) & 3
        if self.settle:
            self.settle -= 1
            step = 0
        if step == 2 and self.errors != (1 << self.error_bits) - 1:
            self.errors += 1
        mask = (1 << self.counter_bits) - 1
        if self.armed and fi and not qi:
            self.count, self.armed, self.homed = 0, 0, 1
        elif step == 1:
            self.count = (self.count + 1) & mask
        elif step == 3:
            self.count = (self.count - 1) & mask
        if arm:
            self.armed, self.homed = 1, 0
        self.prev = [fa, fb, fi]
        # glitch filters read the synchroniser outputs before this edge
        for ch in range(3):
            synced = self.sync[ch][-1]
            if synced == self.level[ch]:
                self.run[ch] = 0
            elif self.run[ch] == self.filter_length - 1:
                self.level[ch], self.run[ch] = synced, 0
            else:
                self.run[ch] += 1
        for ch, pin in enumerate((a, b, index)):
            self.sync[ch] = [int(pin)] + self.sync[ch][:-1]
        return self.outputs()

    def run_arrays(self, a, b, index, arm=None):
        """Run whole sample arrays; return ``(count, errors, armed, homed)`` arrays."""
        n = len(a)
        arm = np.zeros(n, dtype=np.uint8) if arm is None else arm
        out = np.zeros((n, 4), dtype=np.int64)
        for k in range(n):
            out[k] = self.step(int(a[k]), int(b[k]), int(index[k]), int(arm[k]))
        return out.T


def encoder_lines(position):
    """Quadrature levels ``(a, b)`` of integer encoder positions (counts).

    Position ``n`` modulo 4: 0 -> (0, 0), 1 -> (1, 0), 2 -> (1, 1), 3 -> (0, 1).
    """
    q = np.asarray(position) & 3
    a = ((q == 1) | (q == 2)).astype(np.uint8)
    b = ((q == 2) | (q == 3)).astype(np.uint8)
    return a, b
