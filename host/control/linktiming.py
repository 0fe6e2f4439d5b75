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
- on the platform, a received packet's setpoints are registered by the
  watchdog (one cycle); an amplitude then waits for the time-shared
  commutator's next sample of its motor (the platform's
  ``MultiCommutator``: each motor once every 330 cycles, motor 2's sample
  220 cycles into the round, its phases 110 cycles later; the numbers are
  ``host.motion.commutator.MultiCommutatorModel``'s for the platform's
  motors) and for the AD5754R interface's next latch (every 158 cycles from
  cycle 104, LDAC 157 cycles after it: ``host.motion.dac``), all
  free-running from the platform's reset, as ``host/control/spiloop.py``
  predicts them and the system bench measured.

Losses are independent per packet with a ratio from the BER model
(:func:`loss_ratio`, the project's decoder on random payloads).
"""

import math
from dataclasses import dataclass

import numpy as np

from fractions import Fraction

from contract.checks import check_int, check_real
from contract.link import UPLINK_LEAD
from host.link.packet import PACKET_BITS, PROTECTED_BITS, START_ARRAY, START_BITS, decode_packets, encode_packets
from host.link.timing import nth_strobe, ratio
from host.motion.commutator import MultiCommutatorModel
from host.motion.dac import AD5754RInterfaceModel

from .plant import COUNTS_PER_REV, POLE_PAIRS

#: The thesis' oscillator, Hz.
CLK_HZ = 24_756_000
#: The thesis' bit rates, bit/s.
RATES = (768_000, 1_024_000, 1_280_000, 1_536_000)
#: Receiver cycles from the last bit's middle to ``valid`` (docs/link.md).
DECODE_CYCLES = 8
#: Transmitter synchroniser stages on the trigger input (assumed asynchronous).
TRIGGER_SYNC_CYCLES = 2
#: The platform's motors (``firmware.platform.MOTOR_COUNTS_PER_PERIOD``,
#: which host/ may not import; a test holds them equal), counts per
#: electrical period: two linear motors (30 mm period, 1 um counts: assumed
#: in docs/motion.md), then the rotary arm (the plant's encoder and pole pairs).
PLATFORM_COUNTS_PER_PERIOD = (30_000, 30_000, Fraction(COUNTS_PER_REV, POLE_PAIRS))
#: The loop's motor: the rotary arm is the platform's motor 2.
MOTOR = 2
#: The platform's time-shared commutator: one update of each motor every
#: ``cycles_per_update`` cycles, motor ``MOTOR`` sampled at ``sample_offsets[MOTOR]``
#: into the round, its phases out ``loop_cycles[MOTOR]`` cycles after its sample.
COMMUTATOR = MultiCommutatorModel(PLATFORM_COUNTS_PER_PERIOD)
COMMUTATOR_ROUND_CYCLES = COMMUTATOR.cycles_per_update
COMMUTATOR_OFFSET_CYCLES = COMMUTATOR.sample_offsets[MOTOR]
COMMUTATOR_RESULT_CYCLES = COMMUTATOR.loop_cycles[MOTOR]
#: A packet's setpoints are registered by the platform's watchdog (one cycle,
#: hdl/platform/watchdog.py).
WATCHDOG_CYCLES = 1
#: AD5754R interface (``hdl/motion/dac.py``, ``sclk_half_period=1``): two
#: start-up frames, then a loop of ``cycles_per_update`` (158) cycles whose
#: first cycle latches the six setpoints; LDAC falls 3 frames + 1 cycle
#: after the latch.
DAC_UPDATE_CYCLES = AD5754RInterfaceModel().cycles_per_update
DAC_FIRST_LATCH_CYCLES = 2 * AD5754RInterfaceModel.FRAME_TICKS
DAC_LATCH_TO_LDAC_CYCLES = 3 * AD5754RInterfaceModel.FRAME_TICKS + 1
#: Quadrature decoder latency, cycles (sync 2 + filter 4, docs/motion.md).
ENCODER_LATENCY_CYCLES = 6
#: A recovered bit's ``valid`` comes this many cycles after the middle of
#: the bit (line register, 2-stage synchroniser, DCR), the packet timer's
#: strobe one cycle after it (``hdl/link/timer.py``; ``spiloop.RECOVERY_CYCLES``).
RECOVERY_CYCLES = 4 + 1
#: SPI port (docs/spi-frame.md): the trigger (the MISO snapshot and the
#: downlink packet's start) is high in the second cycle after the one in
#: which CS_n falls.
SPI_TRIGGER_CYCLES = 2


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
    return clock.time(_next_cycle(clock.cycle_at_or_after(t), period_cycles, offset_cycles))


def _next_cycle(c, period_cycles, offset_cycles):
    """First cycle >= ``c`` of the grid ``offset + k period`` (``k >= 0``)."""
    k = np.maximum(0, -(-(np.asarray(c) - offset_cycles) // period_cycles))
    return offset_cycles + k * period_cycles


def apply_times(valid, clock, local_commutation):
    """When a received downlink value reaches the amplifier (s): the LDAC
    fall of the DAC update that carries it.

    ``clock`` is the platform's (its cycle 0: the first out of reset). The
    watchdog registers the packet; with local commutation the amplitude
    waits for the commutator's next sample of :data:`MOTOR` and its result;
    without, the two phase words go to the DAC directly. Then the DAC's next
    latch, and its LDAC.
    """
    c = clock.cycle_at_or_after(np.asarray(valid, dtype=np.float64)) + WATCHDOG_CYCLES
    if local_commutation:
        c = _next_cycle(c, COMMUTATOR_ROUND_CYCLES, COMMUTATOR_OFFSET_CYCLES) + COMMUTATOR_RESULT_CYCLES
    return clock.time(_next_cycle(c, DAC_UPDATE_CYCLES, DAC_FIRST_LATCH_CYCLES) + DAC_LATCH_TO_LDAC_CYCLES)


def uplink_triggers(downlink_latches, bit_rate, ground, platform, lead=UPLINK_LEAD):
    """When the platform's packet timer starts an uplink packet (s), one per
    downlink packet latched at ``downlink_latches`` (s).

    The timer strobes after recovered bit ``START_BITS - 1 + 107 - lead`` of
    the packet (``host.link.timer``): the latch is at the start of bit
    ``START_BITS``, a bit is decided half a bit after it begins (on the
    ground's bit clock), then :data:`RECOVERY_CYCLES` of the platform's.
    """
    check_int(lead, "Uplink lead", minimum=0, maximum=PROTECTED_BITS)
    bit = ground.hz / bit_rate / ground.actual_hz
    decided = np.asarray(downlink_latches, dtype=np.float64) + (PROTECTED_BITS - lead - 1 + 0.5) * bit
    return platform.time(platform.cycle_at_or_after(decided) + RECOVERY_CYCLES)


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
