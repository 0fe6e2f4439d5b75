"""The two links at packet level: when each packet latches, arrives, is applied.

Timing is the project's link (``docs/link.md``, ``host/link/timing.py``,
``host/link/transmitter.py``) on each board's own oscillator:

- free-running: the payload latches on bit strobe ``123 n + 16`` of the
  transmitter's phase accumulator (the late latch);
- triggered: a trigger reaches the transmitter through a 2-flop synchroniser
  (ASSUMED: the trigger is an asynchronous input, as every such input of the
  cores); the packet starts in the cycle after; the latch comes on the 16th
  bit strobe after that, and a trigger while a packet is on the line is
  ignored (``overruns``);
- latch to ``valid``: 106 bit times + 8 samples of the last bit + 8 receiver
  cycles (line register 1, synchroniser 2, DCR 1, decoding 4), as
  docs/link.md derives and measures (2067 cycles at 1.28 Mbit/s);
- on the platform, an amplitude goes through the commutator (a loop of 93
  cycles, latency 92) and the AD5754R interface (all six setpoints every 158
  cycles, LDAC at the end), both free-running (docs/motion.md).

Losses are independent per packet with a ratio from the BER model
(:func:`loss_ratio`, the project's decoder on random payloads).
"""

import math
from dataclasses import dataclass

import numpy as np

from contract.checks import check_int, check_real
from host.link.packet import PACKET_BITS, PROTECTED_BITS, START_ARRAY, START_BITS, decode_packets, encode_packets
from host.link.timing import nth_strobe, ratio

#: The thesis' oscillator, Hz.
CLK_HZ = 24_756_000
#: The thesis' bit rates, bit/s.
RATES = (768_000, 1_024_000, 1_280_000, 1_536_000)
#: Receiver cycles from the last bit's middle to ``valid`` (docs/link.md).
DECODE_CYCLES = 8
#: Transmitter synchroniser stages on the trigger input (assumed asynchronous).
TRIGGER_SYNC_CYCLES = 2
#: Commutator loop and latency, cycles (docs/motion.md, rotary ratio).
COMMUTATOR_LOOP_CYCLES = 93
COMMUTATOR_LATENCY_CYCLES = 92
#: AD5754R interface: cycles per update of all six setpoints (docs/motion.md).
DAC_UPDATE_CYCLES = 158
#: Quadrature decoder latency, cycles (sync 2 + filter 4, docs/motion.md).
ENCODER_LATENCY_CYCLES = 6


@dataclass(frozen=True)
class Clock:
    """A board's oscillator: nominal ``hz``, off by ``ppm``, cycle 0 at ``phase`` s."""

    hz: int = CLK_HZ
    ppm: float = 0.0
    phase: float = 0.0

    @property
    def actual_hz(self):
        return self.hz * (1 + self.ppm * 1e-6)

    def time(self, cycles):
        return self.phase + np.asarray(cycles, dtype=np.float64) / self.actual_hz

    def cycle_at_or_after(self, t):
        return np.ceil((np.asarray(t, dtype=np.float64) - self.phase) * self.actual_hz - 1e-9).astype(np.int64)


def latency(bit_rate, tx=Clock(), rx=Clock()):
    """Latch to ``valid``, s: 106.5 bit times on the transmitter's clock + 8 receiver cycles."""
    return 106.5 * tx.hz / bit_rate / tx.actual_hz + DECODE_CYCLES / rx.actual_hz


def packet_period(bit_rate, clock=Clock()):
    """Free-running packet period, s (123 bits on ``clock``'s strobe)."""
    inc, mod = ratio(clock.hz, bit_rate)
    return PACKET_BITS * mod / inc / clock.actual_hz


def free_running_latches(bit_rate, clock, duration):
    """Latch times (s) of the free-running packets that latch before ``duration``."""
    n = int(duration / packet_period(bit_rate, clock)) + 2
    k = np.arange(n, dtype=np.int64) * PACKET_BITS + START_BITS
    t = clock.time(nth_strobe(clock.hz, bit_rate, k))
    return t[t < duration]


def triggered_latches(bit_rate, clock, triggers, sync_cycles=TRIGGER_SYNC_CYCLES):
    """Latch times (s) of the packets that the trigger times (s) start.

    ``sync_cycles``: the trigger's synchroniser (0 for a trigger from the
    transmitter's own clock domain). Returns ``(latches, accepted)``:
    ``accepted[i]`` says whether trigger ``i`` started a packet (a trigger
    while busy is ignored, as the core does).
    """
    inc, mod = ratio(clock.hz, bit_rate)
    to_latch = -(-(START_BITS * mod) // inc)   # m-th strobe after the start: ceil(m mod / inc)
    to_idle = -(-(PACKET_BITS * mod) // inc)
    cyc = clock.cycle_at_or_after(triggers) + sync_cycles
    latches, accepted = [], np.zeros(cyc.size, dtype=bool)
    busy_until = -1
    for i, c in enumerate(cyc):
        if c > busy_until:
            accepted[i] = True
            latches.append(c + to_latch)
            busy_until = c + to_idle
    return clock.time(np.array(latches, dtype=np.int64)), accepted


def next_on_grid(t, clock, period_cycles, offset_cycles=0):
    """First cycle time >= ``t`` on a free-running grid of ``period_cycles`` (s)."""
    c = clock.cycle_at_or_after(t) - offset_cycles
    c = -(-c // period_cycles) * period_cycles + offset_cycles
    return clock.time(c)


def apply_times(valid, clock, local_commutation):
    """When a received downlink value reaches the amplifier (s).

    With local commutation the amplitude waits for the commutator's next
    loop, takes its latency, then the DAC's next update; without, the two
    phase words go straight to the DAC.
    """
    t = np.asarray(valid, dtype=np.float64)
    if local_commutation:
        t = next_on_grid(t, clock, COMMUTATOR_LOOP_CYCLES, 17) + COMMUTATOR_LATENCY_CYCLES / clock.actual_hz
    return next_on_grid(t, clock, DAC_UPDATE_CYCLES, 41) + DAC_UPDATE_CYCLES / clock.actual_hz


def loss_ratio(ber, start_tolerance=0, packets=100_000, seed=11):
    """Packet loss ratio at an independent bit error rate, from the link's decoder.

    A packet is lost when its START has more than ``start_tolerance`` wrong
    bits or the decoder drops it (ecc, code, crc). Monte Carlo over random
    payloads; for small ratios the tail is exact enough (counted events).

    Returns ``(loss, undetected)`` as ratios.
    """
    check_real(ber, "BER", minimum=0, maximum=1)
    check_int(start_tolerance, "START tolerance", minimum=0, maximum=16)
    check_int(packets, "Packet count", minimum=1)
    if ber == 0:
        return 0.0, 0.0
    rng = np.random.default_rng(seed)
    lost = undetected = 0
    done = 0
    while done < packets:
        n = min(50_000, packets - done)
        p = rng.integers(0, 2**64, size=n, dtype=np.uint64, endpoint=False)
        flips = rng.random((n, PACKET_BITS)) < ber
        # a packet without a flipped bit is received: decode only the others
        hit = flips.any(axis=1)
        done += n
        if not hit.any():
            continue
        p = p[hit]
        bits = encode_packets(p) ^ flips[hit].astype(np.uint8)
        start_err = np.count_nonzero(bits[:, :START_BITS] != START_ARRAY, axis=1)
        got, status = decode_packets(bits[:, START_BITS:])
        ok = (start_err <= start_tolerance) & (status <= 1)
        lost += int(np.count_nonzero(~ok))
        undetected += int(np.count_nonzero(ok & (got != p)))
    return lost / packets, undetected / packets


def loss_ratio_analytic(ber, start_tolerance=0):
    """Independent-error estimate: lost unless START has <= tolerance errors
    and the 107 protected bits at most one (which the Hamming code corrects).
    An upper bound on the decoder's loss (a few two-error patterns survive)."""
    def at_most(n, k, p):
        return sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in range(k + 1))
    return 1 - at_most(START_BITS, start_tolerance, ber) * at_most(PACKET_BITS - START_BITS, 1, ber)
