"""The loop as a controller runs it over the ground design's SPI port (sync mode).

One SPI frame per controller sample (``docs/spi-frame.md``): the frame's MISO
is a snapshot, taken in its trigger cycle, of the newest uplink positions;
its MOSI carries the current amplitude the controller computed from the
*previous* frame's positions, so a controller output goes out one sample
after the position it answers (a controller cannot compute within the frame
that reads). The frame's trigger also starts the downlink packet (sync
mode), and the platform times its uplink packet off that downlink packet
(``firmware/platform.py``: lead of ``uplink_lead`` bits), so both links
follow the controller.

This module is the host model of that loop, for the gateware comparison
(``sim/system/control_bench.py``):

- :func:`schedule` predicts every time of the loop from the controller's
  frame times and the two boards' clocks, from the host link model
  (:mod:`.linktiming`), the packet timer's rule (``host.link.timer``), the
  watchdog's one register, the time-shared commutator's schedule
  (``host.motion.commutator.MultiCommutatorModel``) and the AD5754R
  interface's loop (``host.motion.dac``);
- :func:`run` runs the plant and the PID on a given :class:`Timings`
  (predicted, or measured on the gateware) and returns a trace of per-sample
  arrays comparable with the gateware's.

The study (:mod:`.study`) does not use it; :mod:`.loop` is unchanged.
"""

import math
from dataclasses import dataclass

import numpy as np

from contract.checks import check_int, check_real
from host.link.packet import PROTECTED_BITS, START_BITS
from host.motion.commutator import MultiCommutatorModel
from host.motion.dac import AD5754RInterfaceModel

from . import linktiming as lt
from .pid import DiscretePID
from .plant import PlantState

__all__ = ["Timings", "SpiTrace", "schedule", "run", "TRIGGER_CYCLES", "DAC_FIRST_LATCH",
           "DAC_LATCH_TO_LDAC", "WATCHDOG_CYCLES", "RECOVERY_CYCLES"]

#: docs/spi-frame.md: the trigger is high in the second cycle after the one in
#: which CS_n falls (2-stage synchroniser).
TRIGGER_CYCLES = 2
#: hdl/link/timer.py via hdl/link/receiver.py: a recovered bit is decided 8
#: samples (half a bit) into it and its ``bit.valid`` comes this many cycles
#: later (line register, 2-stage synchroniser, DCR: docs/link.md); the timer
#: strobes in the cycle after it and the strobe is the transmitter's trigger.
RECOVERY_CYCLES = 4 + 1
#: hdl/platform/watchdog.py: a packet's setpoints are registered (one cycle).
WATCHDOG_CYCLES = 1
#: hdl/motion/dac.py with ``sclk_half_period=1``: two start-up frames of 52
#: cycles from reset, then a loop of 158 cycles whose first cycle latches the
#: six setpoints; LDAC falls with the edge that ends the loop's cycle 156.
DAC_FIRST_LATCH = 2 * AD5754RInterfaceModel.FRAME_TICKS
DAC_LATCH_TO_LDAC = 3 * AD5754RInterfaceModel.FRAME_TICKS + 1


@dataclass
class Timings:
    """The times of one run (s, one simulation time base).

    Attributes
    ----------
    sample : (n,) array
        Frame ``k``'s trigger: the MISO snapshot, the controller's sample ``k``.
    up_latch, up_valid : (m,) arrays
        Every uplink packet: its latch on the platform (the positions it
        carries are the decoder's then) and its ``valid`` at the ground.
    apply : (n,) array
        The DAC update (LDAC falling) from which motor ``motor`` carries frame
        ``k``'s amplitude (``nan``: never, or not identified).
    """

    sample: np.ndarray
    up_latch: np.ndarray
    up_valid: np.ndarray
    apply: np.ndarray
    #: predicted only (:func:`schedule`), for diagnosis: each frame's downlink
    #: ``valid`` on the platform and each uplink packet's trigger there (s)
    down_valid: np.ndarray = None
    up_trigger: np.ndarray = None

    def read_index(self):
        """Per frame, the uplink packet its MISO carries (-1: none yet): the
        last whose ``valid`` is before the trigger cycle."""
        return np.searchsorted(self.up_valid, self.sample, side="left") - 1

    def delays(self):
        """``(sample_to_applied, latched_to_read)`` per sample (s).

        ``sample_to_applied[k]``: sample ``k`` to the DAC update with the
        amplitude computed from it (sent in frame ``k + 1``); ``nan`` for the
        last sample. ``latched_to_read[k]``: latch of the uplink packet
        frame ``k`` reads to the sample.
        """
        down = np.full(self.sample.size, np.nan)
        down[:-1] = self.apply[1:] - self.sample[:-1]
        i = self.read_index()
        up = np.where(i >= 0, self.sample - self.up_latch[np.clip(i, 0, None)], np.nan)
        return down, up


def schedule(cs_fall, ground, platform, bit_rate, *, uplink_lead, counts_per_period, motor=2,
             channel_delay=0.0):
    """The loop's times as the host models predict them (:class:`Timings`).

    Parameters
    ----------
    cs_fall : array, s
        Each frame's CS_n fall (the controller's time base).
    ground, platform : linktiming.Clock
        Each board's clock: nominal rate, offset, and the time of its
        cycle 0 (the first cycle out of reset).
    bit_rate : int, bit/s
    uplink_lead : int, bits
        The platform's packet timer lead (``firmware.platform.UPLINK_LEAD``).
    counts_per_period : tuple
        The platform's commutator ratios (``firmware.platform.MOTOR_COUNTS_PER_PERIOD``).
    motor : int
        The motor of the loop.
    channel_delay : float, s
        The air's delay, each way.

    Only the uplink packets that downlink packets time are predicted: the
    platform sends back to back while its watchdog is tripped (before the
    first downlink packet), and those are not modelled.
    """
    check_int(bit_rate, "Bit rate", minimum=1)
    check_int(uplink_lead, "Uplink lead", minimum=0, maximum=PROTECTED_BITS)
    check_real(channel_delay, "Channel delay", minimum=0)
    cs_fall = np.asarray(cs_fall, dtype=np.float64)
    fg = ground.actual_hz
    # the cycle in which CS_n falls, then the trigger's cycle and the latch
    trig = (np.floor((cs_fall - ground.phase) * fg + 1e-9) + TRIGGER_CYCLES).astype(np.int64)
    sample = ground.time(trig)
    dn_lat, acc = lt.triggered_latches(bit_rate, ground, sample, sync_cycles=0)
    if not acc.all():
        raise ValueError("A frame came while the downlink transmitter was busy (not modelled)")
    bit_g = ground.hz / bit_rate / fg
    dn_valid = dn_lat + lt.latency(bit_rate, ground, platform) + channel_delay
    # platform: watchdog register, the commutator's next sample of this motor,
    # its result, the DAC's next latch, its LDAC
    comm = MultiCommutatorModel(tuple(counts_per_period))
    loop = comm.cycles_per_update
    first = comm.sample_offsets[motor]
    v = platform.cycle_at_or_after(dn_valid) + WATCHDOG_CYCLES
    s = first + np.maximum(0, -(-(v - first) // loop)) * loop
    ready = s + comm.loop_cycles[motor]
    dac = AD5754RInterfaceModel().cycles_per_update
    d = DAC_FIRST_LATCH + np.maximum(0, -(-(ready - DAC_FIRST_LATCH) // dac)) * dac
    apply = platform.time(d + DAC_LATCH_TO_LDAC)
    # uplink: the timer strobes after recovered bit START_BITS - 1 + 107 - lead
    # of the downlink packet (the latch is at the start of bit START_BITS)
    bit_index = START_BITS - 1 + PROTECTED_BITS - uplink_lead
    decided = dn_lat + (bit_index - START_BITS + 0.5) * bit_g + channel_delay
    up_trig = platform.time(platform.cycle_at_or_after(decided) + RECOVERY_CYCLES)
    up_lat, acc = lt.triggered_latches(bit_rate, platform, up_trig, sync_cycles=0)
    up_valid = up_lat + lt.latency(bit_rate, platform, ground) + channel_delay
    # the ground's receiver: valid in a ground cycle
    up_valid = ground.time(ground.cycle_at_or_after(up_valid))
    return Timings(sample=sample, up_latch=up_lat, up_valid=up_valid, apply=apply,
                   down_valid=platform.time(v - WATCHDOG_CYCLES), up_trigger=up_trig)


@dataclass
class SpiTrace:
    """Per controller sample (arrays of equal length): what the run did.

    Attributes
    ----------
    t : s, the samples (frame triggers)
    reference, position_read : rad
    error : rad, ``reference - position_read`` (what the controller used)
    word : the amplitude word computed at the sample (sent in the next frame)
    counts_read : the encoder count read
    """

    t: np.ndarray
    reference: np.ndarray
    position_read: np.ndarray
    error: np.ndarray
    word: np.ndarray
    counts_read: np.ndarray


def run(plant, design, fs, reference, timings, *, theta0, encoder_latency):
    """Run the plant and the PID on ``timings``.

    Parameters
    ----------
    plant : Plant
    design : PIDDesign
        Discretised at ``fs``.
    fs : float, Hz
        The controller's sample rate.
    reference : callable(t) -> rad
        Reference at the sample times (s).
    timings : Timings
    theta0 : float, rad
        The arm's angle at rest before the run (the decoder's count 0 is
        ``floor(theta0 / resolution) == 0``).
    encoder_latency : float, s
        The quadrature decoder's latency: an uplink latch carries the count
        of this long before.

    The amplifier takes frame ``k``'s amplitude at ``timings.apply[k]``;
    frame 0 carries zero (nothing computed yet). The torque is the
    amplitude's (commutation on the platform from the fresh count; the
    commutation angle's staleness is neglected, ``cos`` of 1e-4 rad).
    """
    n = timings.sample.size
    res = plant.resolution
    st = PlantState(plant, theta=theta0)
    pid = DiscretePID(design, fs, plant.peak_current)
    ref = np.asarray(reference(timings.sample), dtype=float)
    word_out = [0] * (n + 1)            # word_out[k]: the amplitude frame k carries
    # at one time: a latch, then the sample (it reads what was valid before its
    # trigger cycle), then a packet's valid, then a DAC update
    UP_LATCH, SAMPLE, UP_VALID, APPLY = range(4)
    events = [(t, UP_LATCH, j) for j, t in enumerate(timings.up_latch.tolist())]
    events += [(t, UP_VALID, j) for j, t in enumerate(timings.up_valid.tolist())]
    events += [(t, SAMPLE, k) for k, t in enumerate(timings.sample.tolist())]
    events += [(t, APPLY, k) for k, t in enumerate(timings.apply.tolist()) if math.isfinite(t)]
    events.sort()
    payload = [0] * timings.up_latch.size
    reg = math.floor(theta0 / res)
    amp = 0.0
    counts = np.zeros(n, dtype=np.int64)
    words = np.zeros(n, dtype=np.int64)
    for t, kind, k in events:
        if t > st.t:
            st.advance(t, amp)
        if kind == UP_LATCH:
            payload[k] = math.floor((st.theta - st.omega * encoder_latency) / res)
        elif kind == UP_VALID:
            reg = payload[k]
        elif kind == SAMPLE:
            counts[k] = reg
            w = plant.current_word(pid.step(float(ref[k]) - reg * res))
            words[k] = w
            word_out[k + 1] = w
        else:
            amp = plant.word_current(word_out[k])
    y = counts * res
    return SpiTrace(t=timings.sample, reference=ref, position_read=y, error=ref - y, word=words,
                    counts_read=counts)
