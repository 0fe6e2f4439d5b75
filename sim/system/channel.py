"""The radio between the two designs, live in cocotb: one :class:`Channel` per direction.

A transparent FSK transceiver pair (the thesis' ML2724) passes the data line
through with a delay. This model copies every change of the sending
design's ``radio__tx`` onto the other design's ``radio__rx`` after

- ``delay_ps`` (transceiver latency and flight), plus
- ``jitter_ps``: each edge moved by a uniform amount in +-jitter (order kept);

and corrupts it with

- bit errors: at random instants (a Poisson process of rate ``ber`` x bit
  rate) the line is inverted for one bit time, the way a demodulator
  decides one bit wrong;
- bursts (``burst=(mean_good_s, mean_bad_s, ber_bad)``): a two-state
  (Gilbert-Elliott) channel in continuous time, ``ber_bad`` in the bad state;
- faults scheduled by the bench: :meth:`stuck` (the line held at a level: a
  dead or jammed radio) and :meth:`garbage` (random bits at the bit rate).

Every change it makes is written at an odd picosecond: the benches' clock
edges fall on even ones, so no clock edge samples a race. Everything
injected is counted (:attr:`errors`, :attr:`faults`).
"""

import cocotb
import numpy as np
from cocotb.triggers import Timer
from cocotb.utils import get_sim_time

from contract.checks import check_int, check_real

__all__ = ["Channel"]


def _odd(t):
    t = int(t)
    return t if t % 2 else t + 1


class Channel:
    """One direction of the radio link.

    Parameters
    ----------
    tx, rx : cocotb handles
        The sender's ``radio__tx`` and the receiver's ``radio__rx``.
    bit_rate : int, bit/s
    delay_ps, jitter_ps : int, ps
    ber : float
        Bit error ratio in the good state (0: none).
    burst : tuple or None
        ``(mean_good_s, mean_bad_s, ber_bad)``.
    seed : int
    """

    def __init__(self, tx, rx, bit_rate, *, delay_ps=1_001, jitter_ps=0, ber=0.0, burst=None, seed=1):
        self.tx, self.rx = tx, rx
        self.bit_ps = round(1e12 / check_int(bit_rate, "Bit rate", minimum=1))
        self.delay_ps = check_int(delay_ps, "Channel delay", minimum=0)
        self.jitter_ps = check_int(jitter_ps, "Channel jitter", minimum=0)
        if self.jitter_ps > self.delay_ps:
            raise ValueError(f"Channel jitter must be at most the delay ({self.delay_ps} ps), "
                             f"not {jitter_ps!r}")
        self.ber = check_real(ber, "Bit error ratio", minimum=0, maximum=1)
        if burst is not None:
            good, bad, ber_bad = burst
            check_real(good, "Mean good time", minimum=0, above=True)
            check_real(bad, "Mean bad time", minimum=0, above=True)
            check_real(ber_bad, "Bit error ratio in a burst", minimum=0, maximum=1)
        self.burst = burst
        self.rng = np.random.default_rng(seed)
        self.level = 0          # the sent line, delayed
        self.inverted = 0       # a bit error in progress
        self.forced = None      # a fault's level, or None
        self.bad = False        # in a burst
        self.errors = 0         # bit-time inversions injected
        self.faults = []        # (kind, start ps, end ps)
        self._last = 0
        rx.value = 0

    def start(self):
        cocotb.start_soon(self._edges())
        if self.ber > 0 or self.burst is not None:
            cocotb.start_soon(self._errors())
        if self.burst is not None:
            cocotb.start_soon(self._states())
        return self

    def _out(self):
        v = self.forced if self.forced is not None else self.level ^ self.inverted
        self.rx.value = int(v)

    async def _edges(self):
        while True:
            await self.tx.value_change
            v = int(self.tx.value)
            now = get_sim_time("ps")
            d = self.delay_ps
            if self.jitter_ps:
                d += int(self.rng.integers(-self.jitter_ps, self.jitter_ps + 1))
            t = max(_odd(now + d), self._last + 2)
            self._last = t
            cocotb.start_soon(self._apply(t, v))

    async def _apply(self, t, v):
        await Timer(t - get_sim_time("ps"), unit="ps")
        self.level = v
        self._out()

    async def _errors(self):
        await Timer(1, unit="ps")
        while True:
            ber = self.burst[2] if self.bad else self.ber
            if ber <= 0:
                await Timer(_odd(self.bit_ps * 16), unit="ps")
                continue
            wait = self.rng.exponential(self.bit_ps / ber)
            if wait > 64 * self.bit_ps:
                # re-decide at most every 64 bits (the burst state may change)
                await Timer(_odd(64 * self.bit_ps), unit="ps")
                continue
            await Timer(_odd(wait) + 2, unit="ps")
            self.errors += 1
            self.inverted = 1
            self._out()
            await Timer(2 * (self.bit_ps // 2), unit="ps")
            self.inverted = 0
            self._out()

    async def _states(self):
        good, bad, _ = self.burst
        while True:
            mean = bad if self.bad else good
            await Timer(_odd(self.rng.exponential(mean) * 1e12) + 2, unit="ps")
            self.bad = not self.bad

    async def _hold(self, start_ps, length_ps, kind, level=None):
        await Timer(_odd(start_ps) - get_sim_time("ps"), unit="ps")
        t0 = get_sim_time("ps")
        end = t0 + 2 * (int(length_ps) // 2)
        if kind == "stuck":
            self.forced = int(level)
            self._out()
            await Timer(end - t0, unit="ps")
        else:
            while get_sim_time("ps") < end:
                self.forced = int(self.rng.integers(0, 2))
                self._out()
                await Timer(min(2 * (self.bit_ps // 2), end - get_sim_time("ps")), unit="ps")
        self.forced = None
        self._out()
        self.faults.append((kind, t0, end))

    def stuck(self, start_ps, length_ps, level=0):
        """Hold the received line at ``level`` from ``start_ps`` (absolute) for ``length_ps``."""
        cocotb.start_soon(self._hold(start_ps, length_ps, "stuck", level))

    def garbage(self, start_ps, length_ps):
        """Random bits at the bit rate from ``start_ps`` (absolute) for ``length_ps``."""
        cocotb.start_soon(self._hold(start_ps, length_ps, "garbage"))
