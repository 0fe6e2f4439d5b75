"""The closed loop, event by event: controller, two links, platform, plant.

Every time in the loop is known before it runs (the clocks are free-running
or locked to the controller); only the losses are random, drawn up front.
The run is then one pass over the merged, time-ordered events:

- ``UP_VALID``: an uplink packet arrives at the ground (kept unless lost);
- ``UP_LATCH``: the platform latches the encoder count into a packet;
- ``SAMPLE``: the controller reads the position, computes the PID;
- ``OUT``: its output is on its port (after the computation time, or with
  the SPI port as built, in the next sample's frame);
- ``DN_LATCH``: the ground latches that output into a downlink packet;
- ``DN_APPLY``: a received downlink value reaches the amplifier.

Wired (``bit_rate=None``), the controller reads the encoder and drives the
amplifier directly. Commutation at the controller (the thesis' test) sends
phase currents computed from the angle the controller read; local
commutation sends an amplitude, commutated on the platform from the fresh
count.

The synchronised link has two controller ports. ``port="ideal"`` (the
study's first assumption): the output is on the port ``COMPUTE_TIME`` after
the sample and the downlink latches it ``SYNC_GUARD`` later. ``port="spi"``
(the ground design as built, docs/spi-frame.md): one SPI frame per sample;
the frame's trigger takes the MISO snapshot (the sample: the newest uplink
positions) and starts the downlink packet, whose MOSI payload is latched 16
bit times later, so the output computed from frame ``k``'s positions goes out
in frame ``k + 1``, one sample later; the uplink is timed off each downlink
packet by the platform's packet timer (``uplink_timing="downlink"``), as
``host/control/spiloop.py`` (matched to the gateware) has it.

The per-sample delays and the error trace are arrays (:class:`LoopTrace`),
so that a gateware run can be compared sample by sample.
"""

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from contract.checks import check_bool, check_choice, check_int, check_real

from . import linktiming as lt
from .pid import DiscretePID
from .plant import PlantState

#: ASSUMED bit error rates per bit rate, both links. The thesis' BER (fig. 6.1)
#: and loss (fig. 6.5) measurements are figures only; these reproduce what its
#: text says: the BER rises with the rate, loss is "about 1 %" (spec) at
#: 1.28 Mbit/s with the thesis' exact START, and "large" at 1.536 Mbit/s.
ASSUMED_BER = {768_000: 1e-4, 1_024_000: 2e-4, 1_280_000: 5e-4, 1_536_000: 3e-3}
#: Thesis ch. 6.3: the controller (dSpace DS1103) at 8 kHz.
CONTROLLER_HZ = 8000.0
#: ASSUMED controller computation time from sample to output on its port, s
#: (PID and commutation on a DS1103 plus its DAC/IO update).
COMPUTE_TIME = 20e-6
#: ASSUMED oscillator offsets, ppm: the controller as reference, the ground
#: and platform FPGA boards +-10 ppm (within common crystal tolerances).
PPM_GROUND = 10.0
PPM_PLATFORM = -10.0
#: Arbitrary (fixed) power-up phases of the two FPGA boards, s.
PHASE_GROUND = 3.1e-6
PHASE_PLATFORM = 7.7e-6
#: Synchronised link, ideal port: the downlink latches this long after the output
#: is on the port; the uplink's packet is valid this long before the sample
#: (ASSUMED guards).
SYNC_GUARD = 1e-6
SYNC_MARGIN = 2e-6

UP_VALID, UP_LATCH, SAMPLE, OUT, DN_LATCH, DN_APPLY = range(6)


@dataclass(frozen=True)
class LoopConfig:
    """One configuration of the loop.

    Parameters
    ----------
    bit_rate : int or None, bit/s
        ``None``: wired.
    synchronised : bool
        Links triggered by the controller (downlink right after its output,
        uplink valid just before its next sample) instead of free-running.
    local_commutation : bool
        Commutation on the platform FPGA (send the amplitude), else at the controller.
    controller_hz : float or "packet", Hz
        ``"packet"``: the packet rate (one packet per sample, 124 bit times:
        one bit of slack so that a trigger never meets a busy transmitter).
    ber : float or None
        Bit error rate of each link; ``None``: :data:`ASSUMED_BER` of the rate.
    start_tolerance : int
        START bits the receiver tolerates (0: the thesis' receiver).
    uplink_timing : "sample" or "downlink"
        Synchronised uplink: ``"sample"`` (a platform timer locked to the
        controller puts the packet's ``valid`` just before the next sample),
        or ``"downlink"`` (as ``firmware/platform.py`` does: the packet
        starts when the downlink packet has ``contract.link.UPLINK_LEAD``
        (15) bits to go, so that it latches the positions as the new
        setpoints take effect).
    port : "ideal" or "spi"
        Synchronised link: the controller's port (module docstring).
        ``"spi"`` is the ground design as built and needs
        ``uplink_timing="downlink"`` (the platform has no timer locked to
        the controller).
    """

    bit_rate: object = None
    synchronised: bool = False
    local_commutation: bool = False
    controller_hz: object = CONTROLLER_HZ
    ber: object = None
    start_tolerance: int = 0
    uplink_timing: str = "sample"
    port: str = "ideal"
    compute_time: float = COMPUTE_TIME
    ppm_ground: float = PPM_GROUND
    ppm_platform: float = PPM_PLATFORM
    clk_hz: int = lt.CLK_HZ

    def __post_init__(self):
        if self.bit_rate is not None:
            check_int(self.bit_rate, "Bit rate", minimum=1)
        check_bool(self.synchronised, "Synchronised")
        check_bool(self.local_commutation, "Local commutation")
        if self.controller_hz != "packet":
            check_real(self.controller_hz, "Controller rate", minimum=0, above=True)
        if self.ber is not None:
            check_real(self.ber, "BER", minimum=0, maximum=1)
        check_int(self.start_tolerance, "START tolerance", minimum=0, maximum=16)
        check_choice(self.uplink_timing, "Uplink timing", ("sample", "downlink"))
        check_choice(self.port, "Port", ("ideal", "spi"))
        if self.port == "spi" and not self.synchronised:
            raise ValueError(f"Port must be 'ideal' with a free-running or no link, not {self.port!r}")
        if self.port == "spi" and self.uplink_timing != "downlink":
            raise ValueError(f"Uplink timing must be 'downlink' with the SPI port, not {self.uplink_timing!r}")
        check_real(self.compute_time, "Computation time", minimum=0)

    def with_(self, **kw):
        return replace(self, **kw)

    @property
    def wired(self):
        return self.bit_rate is None

    @property
    def fs(self):
        """Controller sample rate, Hz."""
        if self.controller_hz == "packet":
            if self.wired:
                raise ValueError("Controller rate 'packet' needs a bit rate")
            return self.bit_rate / (lt.PACKET_BITS + 1)
        return float(self.controller_hz)

    @property
    def bit_error_rate(self):
        if self.wired:
            return 0.0
        if self.ber is not None:
            return float(self.ber)
        return ASSUMED_BER.get(self.bit_rate, 5e-4)


@lru_cache(maxsize=64)
def packet_loss(ber, start_tolerance):
    """Loss ratio of one link (cached): the link decoder at this BER."""
    return lt.loss_ratio(ber, start_tolerance)[0]


@dataclass
class LoopTrace:
    """What one run did, per controller sample (arrays of equal length).

    Attributes
    ----------
    t : s, sample times
    reference, position_read, position : rad (read: what the controller saw)
    error : rad, reference - position_read (the thesis' error signal)
    true_error : rad, reference - position at the sample
    command : A, controller output including any injection
    delay, delay_up, delay_down : s, added closed-loop delay per sample
        (sensor-to-actuator time minus the wired loop's), with losses
    delay_clean : s, the same as if no packet were lost
    """

    config: LoopConfig
    fs: float
    t: np.ndarray
    reference: np.ndarray
    position_read: np.ndarray
    position: np.ndarray
    error: np.ndarray
    true_error: np.ndarray
    command: np.ndarray
    delay: np.ndarray
    delay_up: np.ndarray
    delay_down: np.ndarray
    delay_clean: np.ndarray
    packets: dict = field(default_factory=dict)

    @property
    def delays(self):
        """The loss-free added delays of the samples that have one (s): the first
        samples precede the first packet, the last outputs follow the last."""
        d = self.delay_clean
        return d[np.isfinite(d)]

    def after(self, t0):
        """The samples from ``t0`` on (drop the start-up)."""
        k = self.t >= t0
        kw = {n: getattr(self, n)[k] for n in ("t", "reference", "position_read", "position", "error",
                                                "true_error", "command", "delay", "delay_up",
                                                "delay_down", "delay_clean")}
        return LoopTrace(self.config, self.fs, packets=self.packets, **kw)


def clocks(cfg):
    """The ground and platform FPGA boards' oscillators."""
    return (lt.Clock(cfg.clk_hz, cfg.ppm_ground, PHASE_GROUND),
            lt.Clock(cfg.clk_hz, cfg.ppm_platform, PHASE_PLATFORM))


def spi_samples(frame_starts, ground):
    """The SPI port's sample times (s): each frame's trigger cycle, the
    second ground cycle after the one in which CS_n falls (``frame_starts``)."""
    c = np.floor((np.asarray(frame_starts, dtype=np.float64) - ground.phase) * ground.actual_hz + 1e-9)
    return ground.time(c.astype(np.int64) + lt.SPI_TRIGGER_CYCLES)


def _link_schedule(cfg, t_sample, t_out, duration, rng):
    """Latch, valid/apply times and loss flags of both links."""
    rate = cfg.bit_rate
    ground, platform = clocks(cfg)
    inc, mod = lt.ratio(cfg.clk_hz, rate)
    to_latch = lt.TRIGGER_SYNC_CYCLES + -(-(lt.START_BITS * mod) // inc)
    info = {}
    if cfg.synchronised:
        if cfg.port == "spi":
            # each frame's trigger starts the downlink packet (same clock domain)
            dn_lat, acc = lt.triggered_latches(rate, ground, t_sample, sync_cycles=0)
            acc |= t_sample < ground.phase      # frames before the ground board's reset are no overruns
        else:
            dn_lat, acc = lt.triggered_latches(rate, ground, t_out + SYNC_GUARD - to_latch / ground.actual_hz)
        info["downlink_overruns"] = int(np.count_nonzero(~acc))
        if cfg.uplink_timing == "sample":
            lat_up = lt.latency(rate, platform, ground)
            trig_up = t_sample[1:] - SYNC_MARGIN - lat_up - (to_latch + 1) / platform.actual_hz
            up_lat, acc = lt.triggered_latches(rate, platform, trig_up[trig_up > 0])
        else:
            # the platform's packet timer, off each downlink packet (same clock domain)
            up_lat, acc = lt.triggered_latches(rate, platform, lt.uplink_triggers(dn_lat, rate, ground, platform),
                                               sync_cycles=0)
        info["uplink_overruns"] = int(np.count_nonzero(~acc))
    else:
        dn_lat = lt.free_running_latches(rate, ground, duration)
        up_lat = lt.free_running_latches(rate, platform, duration)
    dn_valid = dn_lat + lt.latency(rate, ground, platform)
    dn_apply = lt.apply_times(dn_valid, platform, cfg.local_commutation)
    up_valid = up_lat + lt.latency(rate, platform, ground)
    p = packet_loss(cfg.bit_error_rate, cfg.start_tolerance)
    dn_lost = rng.random(dn_lat.size) < p
    up_lost = rng.random(up_lat.size) < p
    info.update(loss_ratio=p, downlink_packets=int(dn_lat.size), uplink_packets=int(up_lat.size),
                downlink_lost=int(dn_lost.sum()), uplink_lost=int(up_lost.sum()),
                encoder_latency=lt.ENCODER_LATENCY_CYCLES / platform.actual_hz,
                commutator_lag=(lt.COMMUTATOR_RESULT_CYCLES + lt.COMMUTATOR_ROUND_CYCLES / 2
                                + lt.ENCODER_LATENCY_CYCLES) / platform.actual_hz)
    return dn_lat, dn_apply, dn_lost, up_lat, up_valid, up_lost, info


def _delays(t_sample, t_out, t_wired, dn_lat, dn_apply, dn_ok, up_lat, up_valid, up_ok, enc_latency):
    """Added delay per sample: age of the position read + time from the wired
    loop's output (``t_wired``) to the amplifier, of the first packet that
    latches at or after the output is on the port (``t_out``)."""
    # uplink: latest packet (kept) whose valid is at or before the sample
    uv, ul = up_valid[up_ok], up_lat[up_ok]
    i = np.searchsorted(uv, t_sample, side="right") - 1
    d_up = np.where(i >= 0, t_sample - ul[np.clip(i, 0, None)] + enc_latency, np.nan)
    # downlink: first packet (kept) that latches at or after the output
    dl, da = dn_lat[dn_ok], dn_apply[dn_ok]
    j = np.searchsorted(dl, t_out, side="left")
    d_dn = np.where(j < dl.size, da[np.clip(j, None, dl.size - 1)] - t_wired, np.nan)
    return d_up, d_dn


def run(cfg, plant, controller, reference, duration, *, injection=None, seed=1):
    """Simulate ``duration`` s of the loop.

    Parameters
    ----------
    cfg : LoopConfig
    plant : Plant
    controller : PIDDesign
        Discretised at the configuration's sample rate.
    reference : object with ``position(t)``
    injection : callable(k) -> array or None
        Added to the controller output at sample ``k`` (A): the FRF's excitation.
    """
    check_real(duration, "Duration", minimum=0, above=True)
    rng = np.random.default_rng(seed)
    fs = cfg.fs
    n = int(duration * fs)
    t_sample = np.arange(n) / fs
    if cfg.port == "spi":
        # frame k starts at k / fs; its trigger is the sample; frame k + 1 carries the output
        t_sample = spi_samples(t_sample, clocks(cfg)[0])
        t_out = np.append(t_sample[1:], t_sample[-1] + 1 / fs)
    else:
        t_out = t_sample + cfg.compute_time
    t_wired = t_sample + cfg.compute_time
    ref = reference.position(t_sample)
    inj = np.zeros(n) if injection is None else np.asarray(injection(np.arange(n)), dtype=float)

    kinds, times, index = [np.full(n, SAMPLE), np.full(n, OUT)], [t_sample, t_out], [np.arange(n)] * 2
    info = {}
    comm_lag = 0.0
    if not cfg.wired:
        dn_lat, dn_apply, dn_lost, up_lat, up_valid, up_lost, info = _link_schedule(
            cfg, t_sample, t_out, duration, rng)
        for kind, tt in ((DN_LATCH, dn_lat), (DN_APPLY, dn_apply), (UP_LATCH, up_lat), (UP_VALID, up_valid)):
            kinds.append(np.full(tt.size, kind))
            times.append(tt)
            index.append(np.arange(tt.size))
        dn_lost_l, up_lost_l = dn_lost.tolist(), up_lost.tolist()
        dn_payload = [None] * dn_lat.size
        up_payload = [0] * up_lat.size
        enc_lat = info["encoder_latency"]
        comm_lag = info["commutator_lag"]
    kinds, times, index = np.concatenate(kinds), np.concatenate(times), np.concatenate(index)
    order = np.lexsort((kinds, times))
    keep = times[order] < duration
    order = order[keep]

    pid = DiscretePID(controller, fs, plant.peak_current)
    st = PlantState(plant, theta=float(ref[0]))
    res = plant.resolution
    pp = plant.pole_pairs
    reg_up = plant.count(st.theta)
    out_reg = (0.0, st.theta)           # (current A, commutation angle)
    amp = (0.0, st.theta)
    outputs = [None] * n                # per sample, until its OUT puts it on the port
    local = cfg.local_commutation
    y_read = np.zeros(n)
    pos = np.zeros(n)
    cmd = np.zeros(n)
    ref_l, inj_l = ref.tolist(), inj.tolist()
    wired = cfg.wired
    count = plant.count
    word = plant.current_word
    back = plant.word_current

    for ti, kind, k in zip(times[order].tolist(), kinds[order].tolist(), index[order].tolist()):
        # advance the plant to this event with the amplifier's present input
        if ti > st.t:
            if local:
                st.advance(ti, amp[0], math.cos(pp * st.omega * comm_lag))
            else:
                st.advance(ti, amp[0], theta_c=amp[1])
        if kind == SAMPLE:
            c = count(st.theta) if wired else reg_up
            y = c * res
            y_read[k] = y
            pos[k] = st.theta
            u = pid.step(ref_l[k] - y) + inj_l[k]
            u = back(word(u))
            cmd[k] = u
            outputs[k] = (u, y)
        elif kind == OUT:
            out_reg = outputs[k]
            if wired:
                amp = out_reg
        elif kind == DN_LATCH:
            dn_payload[k] = out_reg
        elif kind == DN_APPLY:
            if not dn_lost_l[k]:
                amp = dn_payload[k]
        elif kind == UP_LATCH:
            up_payload[k] = count(st.theta - st.omega * enc_lat)
        else:  # UP_VALID
            if not up_lost_l[k]:
                reg_up = up_payload[k]

    if wired:
        d_up = d_dn = d_clean = np.zeros(n)
    else:
        ones_dn, ones_up = np.ones(dn_lat.size, bool), np.ones(up_lat.size, bool)
        d_up, d_dn = _delays(t_sample, t_out, t_wired, dn_lat, dn_apply, ~dn_lost, up_lat, up_valid, ~up_lost,
                             enc_lat)
        cu, cd = _delays(t_sample, t_out, t_wired, dn_lat, dn_apply, ones_dn, up_lat, up_valid, ones_up, enc_lat)
        d_clean = cu + cd
    return LoopTrace(cfg, fs, t_sample, ref, y_read, pos, ref - y_read, ref - pos, cmd,
                     d_up + d_dn, d_up, d_dn, d_clean, info)
