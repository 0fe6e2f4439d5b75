"""cocotb bench: the rotary arm's position loop closed over the simulated air.

::

    controller (this bench: host PID, 8 kHz, own time base)
        | SPI frame k: MOSI = amplitude of motor 2 from frame k-1's positions,
        |              MISO = the newest uplink positions (snapshot at the trigger)
        v
    ground design --downlink (sync: one packet per frame)--> platform design
        ^                                                      | commutator (motor 2)
        +------------ uplink (timed off the downlink) ---------+ DAC pins (motor 2 decoded)
                                                               | encoder 2 A/B <- arm
    arm (this bench): host.control.plant's rotary axis, integrated from
    the phase currents the DACs apply, its angle driving encoder 2 live

The same loop then runs on the host model (:mod:`host.control.spiloop`):
once on the times the host models predict (:func:`~host.control.spiloop.schedule`)
and once on the times measured here (a replay). The bench compares, per
controller sample, the two delays (sample -> current applied; position
latched -> read) and the error trace, and writes the figures to ``result``.

The arm: :class:`host.control.plant.PlantState` with an ideal amplifier (the
phase currents are the DAC setpoints, ``word * 15.3 / 32767`` A, the scale
of ``Plant.current_word``), torque ``K_t i_q`` with ``i_q`` the Park
transform of the two phase currents (and the third, their negative sum) at
the rotor's electrical angle ``2 pi count / (157080 / 9)``, the angle the
platform's commutator uses (offset 0). The encoder: count ``n =
floor(angle / 40 urad)`` as Gray state ``n & 3`` on A/B, each change 2 ns
into the platform cycle after the crossing, each state held at least
``HOLD_CYCLES`` (the decoder's filter takes a level after 4 equal samples).

Parameters (:func:`sim.harness.params`): ``bit_rate`` (the build's),
``frames``, ``control_hz``, ``ppm`` ([ground, platform]), ``move``
(``host.control.move.Move`` fields), ``progress`` (a file: a line ``k frames``
every 10 frames), ``result`` (a JSON file for the figures), ``raw`` (a JSON
file for the run's records, which :func:`compare` takes).
"""

import json
import math

import cocotb
import numpy as np
from cocotb.triggers import FallingEdge, First, Timer
from cocotb.utils import get_sim_time

from firmware.platform import MOTOR_COUNTS_PER_PERIOD, UPLINK_LEAD
from host.control import linktiming as lt, spiloop, study
from host.control.loop import LoopConfig
from host.control.move import Move
from host.control.pid import DiscretePID
from host.control.plant import FRICTION_SMOOTHING, Plant, PlantState
from host.driver import spi as spiframe
from host.link.packet import PACKET_BITS
from host.link.receiver import Receiver
from host.link.timer import packet_timer_strobes
from host.motion.commutator import CommutatorModel, MultiCommutatorModel
from host.motion.dac import REG_DAC, AD5754RInterfaceModel
from sim.driver.transport import CocotbTransport
from sim.firmware.common import Recorder, period_ps
from sim.harness import params
from sim.system import pins
from sim.system.channel import Channel

P = params()
CLK_HZ = int(P.get("clk_hz", 24_756_000))
BIT_RATE = int(P.get("bit_rate", 1_280_000))
FRAMES = int(P.get("frames", 200))
CONTROL_HZ = float(P.get("control_hz", 8000.0))
PPM = P.get("ppm", [10.0, -10.0])
SCLK_HZ = float(P.get("sclk_hz", 6.0e6))
FRAME_BITS = 8 * spiframe.MIN_BYTES
#: The loop's motor: the rotary arm (firmware/platform.py).
MOTOR = 2
COUNTS = tuple(MOTOR_COUNTS_PER_PERIOD)
#: The commutator's round and the DAC interface's loop, cycles.
COMM_ROUND = MultiCommutatorModel(COUNTS).cycles_per_update
DAC_LOOP = AD5754RInterfaceModel().cycles_per_update
#: The decoder's filter (4) plus one cycle for the asynchronous sampling.
HOLD_CYCLES = 5
#: The decoder's latency (sync 2 + filter 4 edges, docs/motion.md).
ENCODER_CYCLES = lt.ENCODER_LATENCY_CYCLES
#: The channel's delay (sim/system/channel.py's default), s.
CHANNEL_DELAY = 1_001e-12
#: ASSUMED short move (the study's move lasts 0.8 s, too long to simulate):
#: 10 mrad out and back, 2 rad/s, 1000 rad/s^2, 1 ms dwells (18 ms). The
#: acceleration (0.9 A of 15.3) makes an error of about 250 counts to compare.
MOVE = Move(**P.get("move", {"stroke": 0.01, "speed": 2.0, "accel": 1000.0, "dwell": 1e-3}))
#: The plant: host/control's arm with an ideal amplifier (bandwidth far
#: above a clock cycle: the phase currents are the setpoints).
PLANT = Plant(amplifier_hz=1e12)
#: The arm at rest in the middle of count 0 (the decoder's count at reset).
THETA0 = 0.5 * PLANT.resolution
NOMINAL_CODE = int(57.0 / (2.5 / 4096 * 30))


def clock_of(period, t0_ps):
    """The :class:`linktiming.Clock` of a bench clock (its exact period and cycle 0)."""
    return lt.Clock(CLK_HZ, (1e12 / (period * CLK_HZ) - 1) * 1e6, t0_ps * 1e-12)


def reference(t):
    """The arm's reference (rad) at times ``t`` (s of simulation time)."""
    return THETA0 + MOVE.position(np.asarray(t, dtype=float) - FIRST_FRAME_S)


def signed20(x):
    return x - (1 << 20) if x & (1 << 19) else x


def controller_design():
    """The study's PID: tuned like the thesis' on the wired loop at 8 kHz."""
    return study.controller_for(LoopConfig(controller_hz=CONTROL_HZ), Plant())


class Motor2Dac:
    """Motor 2's phase setpoints (``u``, ``v``: DAC 1's channels B and C) as the
    AD5754R would take them off the pins: each frame's first 8 bits name its
    register and channel, and only DAC-register frames of B and C are read on.
    One lane, plain edge waits and channel A's frames cut after 8 bits: the
    run takes half the time it takes with the full two-chip model
    (``sim.motion.spi_devices.AD5754RPair``), whose SCLK edges were its
    largest cost. ``input``: the two input registers, signed."""

    def __init__(self, dut):
        self.dut = dut
        self.input = [0, 0]
        cocotb.start_soon(self._frames())

    async def _frames(self):
        dut = self.dut
        sdin = dut.platform__dac__sdin1
        sync_fall, sclk_fall = FallingEdge(dut.platform__dac__sync_n), FallingEdge(dut.platform__dac__sclk)
        while True:
            await sync_fall
            word = 0
            for _ in range(8):
                await sclk_fall
                word = word << 1 | int(sdin.value)
            reg, channel = (word >> 3) & 7, word & 7
            if reg != REG_DAC or channel not in (1, 2):
                continue
            for _ in range(16):
                await sclk_fall
                word = word << 1 | int(sdin.value)
            value = word & 0xFFFF
            self.input[channel - 1] = value - (1 << 16) if value & 0x8000 else value


#: The first frame, after the driver's configuration over the UART (about 200 us).
FIRST_FRAME_PS = 320_000_000
FIRST_FRAME_S = FIRST_FRAME_PS * 1e-12


class Arm:
    """The rotary axis, integrated from the DAC's phase currents; drives encoder 2."""

    def __init__(self, dut, bench, dac):
        self.dut, self.bench, self.dac = dut, bench, dac
        self.st = PlantState(PLANT, theta=THETA0)
        self.n = 0
        self.uv = (0, 0)
        self.iq = 0.0
        self.scale = PLANT.peak_current / 32767
        self.cpp = float(COUNTS[MOTOR])
        self.a = getattr(dut, f"platform__encoder{MOTOR}__a")
        self.b = getattr(dut, f"platform__encoder{MOTOR}__b")
        self.last_change = -10 ** 9          # cycle
        self.changes = [(0, 0)]              # (cycle from which the lines show n, n)
        self.ldac = []                       # (ps, u, v)
        self.held = 0                        # changes the hold delayed
        self.skips = 0

    def torque_current(self):
        """``i_q`` of the phase currents at the rotor's electrical angle (A)."""
        th = 2 * math.pi * (self.st.theta / PLANT.resolution) / self.cpp
        iu, iv = self.uv[0] * self.scale, self.uv[1] * self.scale
        iw = -iu - iv
        return 2 / 3 * (iu * math.sin(th) + iv * math.sin(th - 2 * math.pi / 3)
                        + iw * math.sin(th + 2 * math.pi / 3))

    def crossing(self):
        """Seconds until the angle leaves count ``n`` (constant acceleration), or ``None``."""
        p, st = PLANT, self.st
        res = p.resolution
        w = st.omega
        acc = (p.motor_constant * self.iq - p.coulomb * math.tanh(w / FRICTION_SMOOTHING)
               - p.viscous * w) / p.inertia
        x = st.theta / res - self.n
        v, a = w / res, acc / res
        best = None
        for target in (1.0, 0.0):
            # x + v t + a t^2 / 2 = target
            c = x - target
            if abs(a) < 1e-30:
                roots = [-c / v] if v != 0 else []
            else:
                disc = v * v - 2 * a * c
                if disc < 0:
                    continue
                s = math.sqrt(disc)
                roots = [(-v - s) / a, (-v + s) / a]
            for r in roots:
                if r > 0 and (best is None or r < best):
                    best = r
        return best

    def set_lines(self, n, cycle):
        q = n & 3
        self.a.value = int(q in (1, 2))
        self.b.value = int(q in (2, 3))
        self.n = n
        self.last_change = cycle
        self.changes.append((cycle, n))

    async def run(self):
        pb = self.bench
        ldac_n = self.dut.platform__dac__ldac_n
        dac = self.dac
        horizon_ps = 200 * pb.period_ps
        while True:
            now = get_sim_time("ps")
            cyc = pb.now_cycle()
            want = math.floor(self.st.theta / PLANT.resolution)
            if want != self.n:
                if cyc - self.last_change >= HOLD_CYCLES:
                    if abs(want - self.n) > 1:
                        self.skips += 1
                    self.set_lines(self.n + (1 if want > self.n else -1), cyc)
                    continue
                self.held += 1
                wake = pb.t0 + (self.last_change + HOLD_CYCLES) * pb.period_ps + 2000
            else:
                t = self.crossing()
                wake = now + (horizon_ps if t is None else min(horizon_ps, int(t * 1e12) + 1))
                # 2 ns into the cycle after the crossing
                c = -(-(wake - pb.t0 - 2000) // pb.period_ps)
                wake = pb.t0 + c * pb.period_ps + 2000
            edge = FallingEdge(ldac_n)
            fired = await First(edge, Timer(max(1, wake - now), unit="ps"))
            now = get_sim_time("ps")
            self.st.advance(now * 1e-12, self.iq)
            if fired is edge:
                self.uv = tuple(dac.input)
                self.ldac.append((now, self.uv[0], self.uv[1]))
            self.iq = self.torque_current()


class Loop:
    """The DUT, its device models, the channel, the arm and the controller."""

    def __init__(self, dut):
        self.dut = dut
        self.pg, self.pp = period_ps(CLK_HZ, PPM[0]), period_ps(CLK_HZ, PPM[1])
        self.control_ps = round(1e12 / CONTROL_HZ)
        pins.rest(dut)
        self.spi = pins.controller(dut, self.pg)
        self.transport = CocotbTransport(dut.ground__uart__rx, dut.ground__uart__tx)
        self.dac = Motor2Dac(dut)
        self.adc = pins.bus_adc(dut, lambda: (NOMINAL_CODE, 0))
        self.frames = []
        self.design = controller_design()

    async def start(self):
        dut = self.dut
        self.gb, self.pb = await pins.start_clocks(dut, self.pg, self.pp)
        self.arm = Arm(dut, self.pb, self.dac)
        cocotb.start_soon(self.arm.run())
        self.rec = {"platform_rx": Recorder(self.pb, dut.platform__radio__rx),
                    "ground_rx": Recorder(self.gb, dut.ground__radio__rx)}
        for r in self.rec.values():
            cocotb.start_soon(r.run())
        self.down = Channel(dut.ground__radio__tx, dut.platform__radio__rx, BIT_RATE, seed=1).start()
        self.up = Channel(dut.platform__radio__tx, dut.ground__radio__rx, BIT_RATE, seed=2).start()

    async def controller(self):
        """One frame per sample: send the last output, read the position, compute the next."""
        progress = open(P["progress"], "a", buffering=1) if P.get("progress") else None
        pid = DiscretePID(self.design, CONTROL_HZ, PLANT.peak_current)
        word = 0
        for k in range(FRAMES):
            if progress is not None and k % 10 == 0:
                progress.write(f"{k} {FRAMES}\n")
            wait = FIRST_FRAME_PS + k * self.control_ps - get_sim_time("ps")
            if wait > 0:
                await Timer(wait, unit="ps")
            mosi = spiframe.mosi_bytes(amplitudes=(0, 0, word), enables=(0, 0, 1), nbytes=spiframe.MIN_BYTES)
            r = await self.spi.frame(int.from_bytes(mosi, "big"), FRAME_BITS, SCLK_HZ)
            f = spiframe.parse(r["miso"].to_bytes(spiframe.MIN_BYTES, "big"), clk_hz=CLK_HZ)
            trig = int((r["cs_fall"] - self.gb.t0) // self.pg) + spiloop.TRIGGER_CYCLES
            t_sample = (self.gb.t0 + trig * self.pg) * 1e-12
            count = signed20(f["positions"][MOTOR])
            ref = float(reference(t_sample))
            self.frames.append({"k": k, "cs_fall": r["cs_fall"], "trig": trig, "sent": word,
                                "age": f["age_cycles"], "count": count, "ref": ref,
                                "watchdog": f["watchdog"]})
            word = PLANT.current_word(pid.step(ref - count * PLANT.resolution))
            self.frames[-1]["word"] = word
        if progress is not None:
            progress.write(f"{FRAMES} {FRAMES}\n")
            progress.close()


_WORDS = {}


def motor_words(amplitude, count):
    """Motor 2's (u, v) from the host commutator model at a signed ``count`` (a
    fresh model tracks the one wrap below 0 from its count 0)."""
    key = (amplitude, count)
    if key not in _WORDS:
        _, u, v = CommutatorModel(COUNTS[MOTOR]).update(count % (1 << 20), amplitude, 0)
        _WORDS[key] = (u, v)
    return _WORDS[key]


def measured_timings(raw):
    """The gateware's :class:`spiloop.Timings`: samples (trigger cycles), the
    uplink packets read (``valid`` = trigger - age, from the MISO; latch =
    valid - the link's latch-to-valid time), and the DAC update at which
    motor 2's words first show each frame's amplitude (``nan`` when the words
    cannot tell it from the previous one's)."""
    ground = clock_of(raw["pg"], raw["t0_ground"])
    platform = clock_of(raw["pp"], raw["t0_platform"])
    frames = raw["frames"]
    sample = ground.time([f["trig"] for f in frames])
    valid_c = sorted({f["trig"] - f["age"] for f in frames if f["age"] is not None})
    up_valid = ground.time(valid_c)
    up_latch = up_valid - lt.latency(BIT_RATE, platform, ground) - CHANNEL_DELAY
    # motor 2's words at each DAC update, and the counts the encoder showed before it
    ldac = raw["ldac"]
    t_l = np.array([x[0] for x in ldac], dtype=np.int64)
    ch_c = np.array([c for c, _ in raw["changes"]])
    ch_n = np.array([n for _, n in raw["changes"]])
    # a word's inputs are at most a commutator round, a DAC loop and the decoder old
    window = COMM_ROUND + DAC_LOOP + ENCODER_CYCLES + 8

    def counts_before(t_ps):
        c = int((t_ps - raw["t0_platform"]) // raw["pp"])
        lo, hi = np.searchsorted(ch_c, [c - window, c], side="right") - 1
        return set(ch_n[max(lo, 0):hi + 1].tolist())

    def matches(words, amplitude, counts):
        return any(motor_words(amplitude, n) == words for n in counts)

    apply = np.full(len(frames), np.nan)
    unidentified = 0
    for k, f in enumerate(frames):
        prev = frames[k - 1]["sent"] if k else None
        j = int(np.searchsorted(t_l, f["cs_fall"]))
        seen_both = False
        while j < len(ldac):
            t, u, v = ldac[j]
            counts = counts_before(t)
            new = matches((u, v), f["sent"], counts)
            old = prev is not None and matches((u, v), prev, counts)
            if new and not old:
                if not seen_both:
                    apply[k] = t * 1e-12
                break
            if new and old:
                seen_both = True
            if k + 1 < len(frames) and t > frames[k + 1]["cs_fall"] + 20 * DAC_LOOP * raw["pp"]:
                break
            j += 1
        if not math.isfinite(apply[k]):
            unidentified += 1
    return spiloop.Timings(sample=sample, up_latch=up_latch, up_valid=up_valid, apply=apply), unidentified


def line_of(changes, n):
    """A recorded line's value per cycle (``sim.firmware.common.Recorder``'s changes)."""
    out = np.zeros(n, np.uint8)
    for (c, v), nxt in zip(changes, changes[1:] + [(n, None)]):
        out[max(0, c):max(0, min(n, nxt[0]))] = v
    return out


def start_frame():
    """The first frame of the delay comparison: the end of the move's first dwell."""
    return int(math.ceil(MOVE.dwell * CONTROL_HZ))


def compare(raw, schedule=spiloop.schedule):
    """The figures: gateware against the host model (predicted and replayed times).

    ``schedule``: the host model's prediction (:func:`spiloop.schedule`, or a
    mutant of it, :data:`MUTANTS`)."""
    ground = clock_of(raw["pg"], raw["t0_ground"])
    platform = clock_of(raw["pp"], raw["t0_platform"])
    frames = raw["frames"]
    res = PLANT.resolution
    design = controller_design()
    gw, unidentified = measured_timings(raw)
    cs = np.array([f["cs_fall"] for f in frames]) * 1e-12
    pred = schedule(cs, ground, platform, BIT_RATE, uplink_lead=UPLINK_LEAD, counts_per_period=COUNTS,
                    motor=MOTOR, channel_delay=CHANNEL_DELAY)
    enc = ENCODER_CYCLES / platform.actual_hz
    host = spiloop.run(PLANT, design, CONTROL_HZ, reference, pred, theta0=THETA0, encoder_latency=enc)
    # the replay: the measured times, predicted where the words could not tell
    rep_t = spiloop.Timings(gw.sample, gw.up_latch, gw.up_valid,
                            np.where(np.isfinite(gw.apply), gw.apply, pred.apply))
    replay = spiloop.run(PLANT, design, CONTROL_HZ, reference, rep_t, theta0=THETA0, encoder_latency=enc)
    count = np.array([f["count"] for f in frames])
    err_gw = np.array([f["ref"] for f in frames]) - count * res
    # delays per sample, in platform (down) and ground (up) cycles
    d_gw, u_gw = gw.delays()
    # the host's latch taken as the gateware's is (ground valid less the link's
    # latch-to-valid time), so that both sides round to the same ground cycles
    pred_read = spiloop.Timings(pred.sample, pred.up_valid - lt.latency(BIT_RATE, platform, ground)
                                - CHANNEL_DELAY, pred.up_valid, pred.apply)
    d_h, u_h = pred_read.delays()
    # the first dwell holds the platform's start-up (watchdog tripped until the
    # first downlink packet, uplink back to back: not modelled); delays are
    # compared from the end of the dwell
    skip = np.arange(len(frames)) >= start_frame()
    up_ok = np.isfinite(u_gw) & np.isfinite(u_h) & skip
    down_ok = np.isfinite(d_gw) & np.isfinite(d_h) & skip
    dd = (d_gw - d_h)[down_ok] * platform.actual_hz
    du = (u_gw - u_h)[up_ok] * ground.actual_hz

    def st(x, scale=1.0):
        x = np.asarray(x, dtype=float)
        return {"mean": round(float(x.mean()) * scale, 3), "min": round(float(x.min()) * scale, 3),
                "max": round(float(x.max()) * scale, 3), "n": int(x.size)}

    # diagnosis: the host's packet-level link times against the link's cycle
    # models (receiver, packet timer) on the lines as recorded
    down_rx = Receiver(CLK_HZ, BIT_RATE, 1).run(line_of(raw["platform_rx"], raw["n_platform"]))
    up_rx = Receiver(CLK_HZ, BIT_RATE, 1).run(line_of(raw["ground_rx"], raw["n_ground"]))
    strobes = down_rx.bit_cycles[packet_timer_strobes(down_rx.bits, lead=UPLINK_LEAD)] + 1
    late = pred.sample >= pred.sample[start_frame()]

    def nearest(pred_cycles, model_cycles):
        model_cycles = np.sort(np.asarray(model_cycles, dtype=np.int64))
        j = np.clip(np.searchsorted(model_cycles, pred_cycles), 1, model_cycles.size - 1)
        lo, hi = model_cycles[j - 1], model_cycles[j]
        return np.where(pred_cycles - lo <= hi - pred_cycles, pred_cycles - lo, pred_cycles - hi)

    dn_valid_c = platform.cycle_at_or_after(pred.down_valid[late])
    up_trig_c = platform.cycle_at_or_after(pred.up_trigger[pred.up_trigger >= pred.sample[start_frame()]])
    up_valid_c = ground.cycle_at_or_after(gw.up_valid[gw.up_valid >= pred.sample[start_frame()]])
    diagnosis = {
        "down_valid_host_minus_receiver_model": st(nearest(dn_valid_c, down_rx.packet_cycles)),
        "up_trigger_host_minus_timer_model": st(nearest(up_trig_c, strobes)),
        "up_valid_miso_minus_receiver_model": st(nearest(up_valid_c, up_rx.packet_cycles)),
    }
    ediff_h = (err_gw - host.error) / res
    ediff_r = (err_gw - replay.error) / res
    peak = float(np.abs(err_gw).max())
    return {
        "frames": len(frames), "bit_rate": BIT_RATE, "control_hz": CONTROL_HZ, "ppm": PPM,
        "move": {"stroke": MOVE.stroke, "speed": MOVE.speed, "accel": MOVE.accel, "dwell": MOVE.dwell},
        "delay_sample_to_applied_us": {"gateware": st(d_gw[down_ok], 1e6), "host": st(d_h[down_ok], 1e6)},
        "delay_latched_to_read_us": {"gateware": st(u_gw[up_ok], 1e6), "host": st(u_h[up_ok], 1e6)},
        "delay_sample_to_applied_diff_cycles": st(dd),
        "delay_latched_to_read_diff_cycles": st(du),
        "delays_from_frame": start_frame(),
        "delay_sample_to_applied_exact": int(np.count_nonzero(np.abs(dd) < 0.5)),
        "delay_latched_to_read_exact": int(np.count_nonzero(np.abs(du) < 0.5)),
        "apply_unidentified": unidentified,
        "peak_error_counts": round(peak / res, 2), "peak_error_mrad": round(peak * 1e3, 4),
        "host_peak_error_counts": round(float(np.abs(host.error).max()) / res, 2),
        "error_diff_counts": {"max": round(float(np.abs(ediff_h).max()), 2),
                              "rms": round(float(np.sqrt(np.mean(ediff_h ** 2))), 3),
                              "counts_read_equal": int(np.count_nonzero(count == host.counts_read))},
        "error_diff_counts_replay": {"max": round(float(np.abs(ediff_r).max()), 2),
                                     "rms": round(float(np.sqrt(np.mean(ediff_r ** 2))), 3),
                                     "counts_read_equal": int(np.count_nonzero(count == replay.counts_read))},
        "words_diff_max": int(np.abs(np.array([f["word"] for f in frames]) - host.word).max()),
        "encoder_holds": raw["held"], "encoder_skips": raw["skips"],
        "watchdog_frames": sum(1 for f in frames if f["watchdog"]),
        "dac_updates": len(raw["ldac"]),
        "diagnosis_cycles": diagnosis,
        "error_trace_counts": {"gateware": (err_gw / res).round(2).tolist(),
                               "host": (host.error / res).round(2).tolist()},
    }


def _lead_16(*args, **kw):
    """The platform's uplink lead taken as 16 bits (it is 15)."""
    return spiloop.schedule(*args, **{**kw, "uplink_lead": 16})


def _output_in_reading_frame(*args, **kw):
    """Each output sent in the frame that read its position (impossible: it is a sample later)."""
    t = spiloop.schedule(*args, **kw)
    return spiloop.Timings(t.sample, t.up_latch, t.up_valid, np.concatenate([[np.nan], t.apply[:-1]]),
                           t.down_valid, t.up_trigger)


#: Wrong host models that the comparison must tell from the gateware.
MUTANTS = {"lead_16": _lead_16, "output_in_reading_frame": _output_in_reading_frame}
MUTANT_KEYS = ("delay_sample_to_applied_diff_cycles", "delay_latched_to_read_diff_cycles",
               "error_diff_counts")


@cocotb.test()
async def control_loop(dut):
    """The loop over the gateware, then the host model's comparison, to ``result``."""
    s = Loop(dut)
    await s.start()

    await pins.configure(s.transport, free_running=False)
    assert get_sim_time("ps") < FIRST_FRAME_PS, "the driver's configuration ran into the first frame"
    await s.controller()
    await Timer(2 * PACKET_BITS * round(1e12 / BIT_RATE), unit="ps")
    raw = {"pg": s.pg, "pp": s.pp, "t0_ground": s.gb.t0, "t0_platform": s.pb.t0, "frames": s.frames,
           "ldac": s.arm.ldac, "changes": s.arm.changes, "held": s.arm.held, "skips": s.arm.skips,
           "platform_rx": s.rec["platform_rx"].changes, "ground_rx": s.rec["ground_rx"].changes,
           "n_platform": s.pb.now_cycle(), "n_ground": s.gb.now_cycle()}
    if P.get("raw"):
        with open(P["raw"], "w") as fh:
            json.dump(raw, fh)
    result = compare(raw)
    result["mutants"] = {}
    for name, schedule in MUTANTS.items():
        m = compare(raw, schedule)
        result["mutants"][name] = {k: m[k] for k in MUTANT_KEYS}
    dut._log.info("FIGURES " + json.dumps({k: v for k, v in result.items() if k != "error_trace_counts"},
                                          sort_keys=True))
    if P.get("result"):
        with open(P["result"], "w") as fh:
            json.dump(result, fh, indent=1, sort_keys=True)
