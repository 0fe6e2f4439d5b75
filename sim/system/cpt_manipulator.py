"""The manipulator's beam over the link, inside the CPT levels bench.

::

    controller (SPI master, 8 kHz of simulated time): motors 0 and 1's current
        from the scenario's beam acceleration at the frame's (real) time
      -> ground design -> downlink Channel -> platform design -> watchdog
      -> commutator -> DAC pins (motors 0 and 1's v phase decoded, sparsely)
      -> the currents the platform applies -> the bus load (the scenario's
         power formula fed with them) -> LiveBus

The current of each linear motor is the scenario's ``F / (2 K)``
(``F = m_beam a``, ``K`` = 8.1 N/A), sent as the signed word of
``host.control.plant.Plant.current_word`` (15.3 A full scale: the
documented scale of the platform's current words; an assumption for the
linear motors, whose amplifiers the thesis does not give). Both motors are
enabled in every frame; the third (the rotary arm) gets 0, disabled.

The linear motors' encoders stand still (count 0: the beam is not moved in
this bench), so the commutator's u phase is 0 and its v phase is
``-A sin(120 deg)`` in DAC words: only the v words are decoded (motor 0: DAC 0
channel B, lane ``sdin0``; motor 1: DAC 1 channel A, lane ``sdin1``). The
decoder reads the 8-bit header of a frame, the 16 data bits only of those
two channels, and after each DAC update it sleeps ``gap_ps`` (the applied
currents are known to that, plus a DAC loop); an update's words are the
applied ones from its LDAC falling edge.

The load of a bus sample is ``electronics + motor_power(v_beam, a_applied)``
with ``a_applied = K (I0 + I1) / m_beam`` and the beam speed of the scenario
(the beam itself is not simulated), plus ``1.5 R (I0^2 + I1^2 - (I0 + I1)^2 / 2)``
when the two motors' currents differ (0 when they agree, as
:func:`host.cpt.scenario.motor_power` assumes). A watchdog trip (zero
currents) leaves the amplifiers' idle power and the electronics.

Time: the link runs at its real rate in simulated time, while the CPT world
is compressed S times: a frame every 125 us of simulated time is one every
12.5 ms of the scenario's time at S = 100.
"""

import math

import cocotb
import numpy as np
from cocotb.triggers import FallingEdge, Timer
from cocotb.utils import get_sim_time

from host.control.plant import Plant
from host.cpt.scenario import motor_power
from host.driver import spi as spiframe
from host.motion.commutator import CommutatorModel
from host.motion.dac import REG_DAC, AD5754RInterfaceModel
from sim.firmware.common import Pins
from sim.ground.spi_master import SpiMaster
from sim.system.channel import Channel

__all__ = ["beam_speed", "BeamLink", "applied_load"]

#: The current words' scale (host/control: 15.3 A full scale at 32767).
PLANT = Plant()
SIN120 = math.sin(2 * math.pi / 3)
#: The platform's DAC loop, cycles (docs/motion.md: one update of six channels).
DAC_LOOP = AD5754RInterfaceModel().cycles_per_update


def beam_speed(result):
    """The beam's speed (m/s) at each sample of a host scenario run, from its
    acceleration (trapezoid rule; the beam is at rest at t = 0, in a dwell)."""
    a = np.asarray(result.beam_accel, float)
    dt = result.scenario.dt
    return np.concatenate([[0.0], np.cumsum((a[1:] + a[:-1]) * 0.5 * dt)])


def applied_load(s, v, i0, i1):
    """Power (W) the loads take with the linear motors at ``i0``, ``i1`` A
    (signed amplitudes) and the beam at ``v`` m/s: the scenario's formula."""
    a = s.motor_constant * (i0 + i1) / s.beam_mass
    imbalance = 1.5 * s.phase_resistance * (i0 * i0 + i1 * i1 - 0.5 * (i0 + i1) ** 2)
    return s.electronics + motor_power(s, float(v), float(a)) + imbalance


class BeamLink:
    """The controller, the radio both ways and the beam's DAC words.

    Parameters
    ----------
    lv : sim.system.cpt_bench.Levels
        The bench (its DUT, clocks, scenario and ``real`` time), started.
    clk_hz : int, Hz
    compression : float
        S (the bench's).
    config : dict
        ``control_hz`` (8000), ``sclk_hz`` (6e6), ``bit_rate`` (the build's),
        ``ber`` (0), ``first_frame_us`` (200: after the driver's
        configuration), ``gap_us`` (25), ``faults`` (list of ``{"kind":
        "stuck", "frame": k, "frames": n}``: the downlink held low).
    """

    def __init__(self, lv, config, clk_hz, compression):
        self.lv = lv
        self.clk_hz, self.compression = clk_hz, compression
        dut = lv.dut
        c = dict(config)
        self.control_ps = round(1e12 / float(c.get("control_hz", 8000.0)))
        self.sclk_hz = float(c.get("sclk_hz", 6.0e6))
        self.bit_rate = int(c.get("bit_rate", 1_280_000))
        self.ber = float(c.get("ber", 0.0))
        self.first_ps = round(float(c.get("first_frame_us", 200.0)) * 1e6)
        self.gap_ps = round(float(c.get("gap_us", 25.0)) * 1e6)
        self.faults = list(c.get("faults", []))
        self.spi = SpiMaster(Pins(cs_n=dut.ground__spi__cs_n, sclk=dut.ground__spi__sclk,
                                  mosi=dut.ground__spi__copi, miso=dut.ground__spi__cipo),
                             lv.gb.period_ps)
        self.s = lv.scenario
        self.accel = np.asarray(lv.host.beam_accel, float)
        self.speed = beam_speed(lv.host)
        self.frames = []           # per frame: k, cs_fall ps, end ps, real s, word, watchdog seen
        self.updates = []          # (ps, v0 word, v1 word) at each decoded LDAC
        self.currents = (0.0, 0.0)
        self.words = (0, 0)
        self._v = {}

    def start(self):
        dut, lv = self.lv.dut, self.lv
        self.down = Channel(dut.ground__radio__tx, dut.platform__radio__rx, self.bit_rate,
                            ber=self.ber, seed=1).start()
        self.up = Channel(dut.platform__radio__tx, dut.ground__radio__rx, self.bit_rate,
                          ber=self.ber, seed=2).start()
        for f in self.faults:
            self.down.stuck(lv.t0 + self.first_ps + f["frame"] * self.control_ps,
                            f["frames"] * self.control_ps)
        cocotb.start_soon(self._dac())
        cocotb.start_soon(self._controller())

    # -- the controller
    def command(self, t_real):
        """Each linear motor's current (A) and word for the beam at real time ``t_real``."""
        a = float(np.interp(t_real, np.arange(len(self.accel)) * self.s.dt, self.accel))
        current = self.s.beam_mass * a / (self.s.motors * self.s.motor_constant)
        return current, PLANT.current_word(current)

    async def _controller(self):
        lv = self.lv
        k = 0
        while True:
            t = lv.t0 + self.first_ps + k * self.control_ps
            if lv.real(t) >= lv.duration:
                return
            wait = t - get_sim_time("ps")
            if wait > 0:
                await Timer(wait, unit="ps")
            current, word = self.command(lv.real(get_sim_time("ps")))
            mosi = spiframe.mosi_bytes(amplitudes=(word, word, 0), enables=(1, 1, 0),
                                       nbytes=spiframe.MIN_BYTES)
            r = await self.spi.frame(int.from_bytes(mosi, "big"), 8 * spiframe.MIN_BYTES, self.sclk_hz)
            f = spiframe.parse(r["miso"].to_bytes(spiframe.MIN_BYTES, "big"), clk_hz=self.clk_hz)
            self.frames.append({"k": k, "cs_fall": r["cs_fall"], "end": r["rises"][63],
                                "real_s": lv.real(r["cs_fall"]), "current_a": current, "word": word,
                                "watchdog": bool(f["watchdog"])})
            k += 1

    # -- the DAC pins
    async def _dac(self):
        dut = self.lv.dut
        sync_fall, sclk_fall = FallingEdge(dut.platform__dac__sync_n), FallingEdge(dut.platform__dac__sclk)
        ldac_fall = FallingEdge(dut.platform__dac__ldac_n)
        lanes = (dut.platform__dac__sdin0, dut.platform__dac__sdin1)
        while True:
            got = {}
            while len(got) < 2:
                await sync_fall
                h0 = 0
                for _ in range(8):             # both lanes carry the same channel's frame
                    await sclk_fall
                    h0 = h0 << 1 | int(lanes[0].value)
                reg, channel = (h0 >> 3) & 7, h0 & 7
                if reg != REG_DAC or channel not in (0, 1) or (channel == 1 and 0 not in got):
                    got = {}
                    continue
                # channel A: motor 1's v on lane 1; channel B: motor 0's v on lane 0
                lane = lanes[1] if channel == 0 else lanes[0]
                word = 0
                for _ in range(16):
                    await sclk_fall
                    word = word << 1 | int(lane.value)
                got[channel] = word - (1 << 16) if word & 0x8000 else word
            await ldac_fall
            self.words = (got[1], got[0])
            self.currents = tuple(-w / SIN120 * PLANT.peak_current / 32767 for w in self.words)
            self.updates.append((get_sim_time("ps"), *self.words))
            await Timer(self.gap_ps, unit="ps")

    def predicted(self, n, delay_ps):
        """The host's loads (W) of bus samples ``0..n-1``: frame k's commanded
        current (its word's) from its end plus ``delay_ps`` to the next's."""
        lv = self.lv
        starts = np.array([lv.real(f["end"] + delay_ps) for f in self.frames])
        t = np.arange(n) * self.s.dt
        k = np.searchsorted(starts, t, side="right") - 1
        words = np.array([f["word"] for f in self.frames] or [0])
        amps = np.where(k >= 0, words[np.maximum(k, 0)], 0) * PLANT.peak_current / 32767
        return np.array([applied_load(self.s, self.speed[min(i, len(self.speed) - 1)], a, a)
                         for i, a in enumerate(amps)])

    def load(self, i):
        """The loads' power (W) in bus sample ``i``, from the applied currents."""
        return applied_load(self.s, self.speed[min(i, len(self.speed) - 1)], *self.currents)

    # -- the host side of the check
    def v_word(self, word):
        """Motor 0/1's v DAC word for amplitude ``word`` at count 0 (the host commutator)."""
        if word not in self._v:
            from firmware.platform import MOTOR_COUNTS_PER_PERIOD
            self._v[word] = CommutatorModel(MOTOR_COUNTS_PER_PERIOD[0]).update(0, word, 0)[2]
        return self._v[word]

    def analyse(self, check, timeout_ps):
        """The beam's checks: every applied word one a recent frame commanded
        (or zero after the watchdog's timeout), and the figures."""
        lv = self.lv
        frames = self.frames
        # a frame's words reach the DACs within a packet, the platform's
        # processing, a commutator round and two DAC loops of its end: 125 us
        # (one control period) bounds that here; the decoder's gap adds to it
        window = self.control_ps + self.gap_ps
        ends = np.array([f["end"] for f in frames], np.int64)
        # with packets lost (bit errors, a stuck line) a word may be as old as
        # the watchdog lets it be; on a clean channel it is the newest frame's
        lossy = self.ber > 0 or self.faults
        reach = timeout_ps + window if lossy else window
        faults = [(lv.t0 + self.first_ps + f["frame"] * self.control_ps,
                   lv.t0 + self.first_ps + (f["frame"] + f["frames"]) * self.control_ps)
                  for f in self.faults]
        unexplained, off = [], []
        for t, w0, w1 in self.updates:
            j = int(np.searchsorted(ends, t - reach))           # frames ending before t - reach
            cands = [frames[m] for m in range(max(0, j - 1), int(np.searchsorted(ends, t)))]
            # motors off: before the first frame took effect, or the watchdog
            # after a stretch of the downlink lost (a frame may command 0 too)
            early = not frames or t < frames[0]["end"] + window
            tripped = any(a + timeout_ps - window <= t <= b + reach for a, b in faults)
            if w0 == w1 == 0 and (early or tripped):
                off.append(t)
                continue
            # each motor on its own: the time-shared commutator updates one at a time
            vs = {self.v_word(f["word"]) for f in cands}
            if w0 in vs and w1 in vs:
                continue
            if {w0, w1} <= vs | {0} and self.ber > 0:
                # bit errors alone: a run of lost packets may trip the watchdog
                off.append(t)
                continue
            unexplained.append((t, w0, w1, [f["word"] for f in cands]))
        # the watchdog: each fault's last good packet (its start) to the first zero words
        cut = []
        for a, b in faults:
            z = next((t for t in off if t > a), None)
            cut.append(None if z is None else (z - a) * 1e-6)
            check(z is not None and z - a <= timeout_ps + window,
                  f"the beam's motors not off within the watchdog's {timeout_ps * 1e-6:.1f} us "
                  f"(and {window * 1e-6:.1f} us) of the downlink lost at {a} ps: {cut[-1]} us")
        check(not unexplained, f"{len(unexplained)} DAC updates of the beam no frame explains, "
                               f"first {unexplained[:3]}")
        p = np.array(lv.bus.trace["p_load"])
        host = lv.plant.loads[:len(p)]
        # frame end -> the first decoded update that shows its words on both motors
        delays = []
        changed = 0
        ui = 0
        for prev, f in zip(frames, frames[1:]):
            if f["word"] == prev["word"]:
                continue
            changed += 1
            v = self.v_word(f["word"])
            while ui < len(self.updates) and self.updates[ui][0] <= f["end"]:
                ui += 1
            hit = next((u for u in self.updates[ui:ui + 40] if u[1] == u[2] == v), None)
            if hit is not None:
                delays.append(hit[0] - f["end"])
        # the host's side: each frame's commanded current from its end plus a
        # delay until the next one's, through the same power formula; the
        # energy of each dead window over the delays measured
        act = np.array(lv.bus.trace["active"])
        windows = []
        for i in np.nonzero((act[:-1] >= 0) & (act[1:] < 0))[0]:
            on = np.nonzero(act[i + 1:] >= 0)[0]
            windows.append((int(i + 1), int(i + 1 + on[0]) if len(on) else len(act)))
        spans = []
        if delays and not self.faults and self.ber == 0:
            # each frame's delay anywhere from the shortest measured (less a DAC
            # loop: one motor may show it an update before the other) to the longest
            early = self.predicted(len(p), min(delays) - DAC_LOOP * lv.pb.period_ps)
            late = self.predicted(len(p), max(delays))
            lo_p, hi_p = np.minimum(early, late), np.maximum(early, late)
            for w, (a, b) in enumerate(windows):
                eb = float(np.sum(p[a:b]) * self.s.dt)
                lo, hi = float(np.sum(lo_p[a:b]) * self.s.dt), float(np.sum(hi_p[a:b]) * self.s.dt)
                spans.append({"energy_j": eb, "predicted_j": [lo, hi]})
                # the decoded current is the v word's, rounded: 1e-3 of the energy
                check(lo * (1 - 1e-3) - 1e-6 <= eb <= hi * (1 + 1e-3) + 1e-6,
                      f"the beam's loads took {eb:.4f} J in dead window {w}, the commanded "
                      f"currents at the measured delays {lo:.4f}..{hi:.4f} J")
        return {
            "frames": len(frames), "dac_updates_decoded": len(self.updates),
            "unexplained_updates": len(unexplained),
            "watchdog_frames": sum(f["watchdog"] for f in frames),
            "frame_real_ms": self.control_ps * 1e-9 * self.compression,
            "load_w": {"max": float(p.max()), "mean": float(p.mean())},
            "host_load_w": {"max": float(host.max()), "mean": float(host.mean())},
            "load_minus_host_w": {"max": float(np.max(p - host)), "min": float(np.min(p - host)),
                                  "rms": float(np.sqrt(np.mean((p - host) ** 2)))},
            "energy_j": float(np.sum(p) * self.s.dt), "host_energy_j": float(np.sum(host) * self.s.dt),
            "dac_delay_us": {"min": min(delays) * 1e-6, "max": max(delays) * 1e-6,
                             "mean": float(np.mean(delays)) * 1e-6} if delays else None,
            "deadtime_energy_predicted": spans,
            # frames with a new word whose words never showed on both motors (lost packets)
            "new_words": changed, "new_words_not_applied": changed - len(delays),
            "peak_word": max(abs(f["word"]) for f in frames) if frames else 0,
            "faults": [list(x) for x in self.down.faults], "errors_injected": self.down.errors,
            "fault_to_zero_us": cut, "zero_updates": len(off),
            "fault_to_zero_real_ms": [None if c is None else c * 1e-3 * self.compression for c in cut],
            # real s, load W: every applied update (for a figure)
            "updates": [(round(lv.real(t), 6), w0, w1) for t, w0, w1 in self.updates[::4]],
        }
