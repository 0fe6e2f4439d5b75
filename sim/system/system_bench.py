"""cocotb bench: the whole system in one simulation (``firmware/system.py``).

::

    controller (SPI frames, this bench)  PC (host.driver over the UART)
              |                             |
              v                             v
       ground design (clk_ground) --radio__tx--> Channel --> platform__radio__rx
              ^                                                  |
              +-- ground__radio__rx <-- Channel <-- radio__tx -- platform design (clk_platform)
                                                                  |  DACs (2 x AD5754R model)
                                                                  |  encoders (motion -> A/B lines)
                                                                  |  bus ADC (AD7476A model)

Both designs run on their own crystal (``ppm`` each, a phase between
them), joined by the channel model (``sim/system/channel.py``) in both
directions. The driver configures the ground design over the simulated
UART, as a PC does; the real-time controller is an SPI master that sends
one frame per control period with its own time base, as the thesis'
dSpace did, reading back in each frame the newest uplink payload and its
age.

Expectations come from the host models only: ``host.link.receiver`` on the
lines as each design received them (the packets each side took, the
counters each side must show), ``host.motion.commutator`` (the DAC words of
each amplitude at each position), ``host.platform.watchdog`` (when the motors
must be off), ``contract.payload`` (the fields).

What each run measures (``docs/system.md``):

- ``dac_delay``: the end of a frame's setpoints (the SCLK edge that samples
  MOSI bit 63) to the first DAC update (LDAC falling) with that frame's
  currents;
- ``encoder_delay``: an encoder edge (motor 0's count changing) to the
  first uplink packet the ground takes that carries the new count;
- ``loop_delay``: the same frame end to the moment the positions sampled in
  answer to it are readable at the ground port: the ground receiver's valid
  cycle, read from the pins (a later frame's MISO: its trigger cycle less the
  age it reports) and held to the host receiver model's valid cycle on the
  recorded line;
- losses, undetected errors (a packet taken that nobody sent), DAC updates
  with a motor on that no valid packet commanded (``garbage_enables``), the
  watchdog's reaction time after the last good packet.

Parameters (:func:`sim.harness.params`): ``bit_rate`` (the build's), ``mode``
(``sync`` or ``free``), ``frames``, ``control_hz``, ``ber``, ``burst``,
``jitter_ps``, ``ppm`` ([ground, platform]), ``uart_sends`` (0: packets the driver commands over the UART after the
frames), ``settle_frames`` (4), ``progress`` (a file: a line ``k frames`` every 10 frames), ``faults`` (list of
``{"kind": "stuck"|"garbage", "direction": "down"|"up", "frame": k,
"frames": n}`` or ``{"kind": "restart", "frame": k, "at_us": t}``: the ground design
reset ``t`` after frame ``k`` starts, mid-packet for t of 20-90 us), ``seed``, ``result`` (a JSON file for the figures).
"""

import json
import math

import cocotb
import numpy as np
from cocotb.task import bridge
from cocotb.triggers import Timer
from cocotb.utils import get_sim_time

from contract.link import UPLINK_LEAD
from contract.payload import DOWNLINK, MOTORS, UPLINK, pack, unpack
from firmware.platform import MOTOR_COUNTS_PER_PERIOD
from hdl.link.receiver import COUNTERS as PORT_COUNTERS
from host.driver import Driver
from host.driver import spi as spiframe
from host.ground import spi_frame as spiframe_timing
from host.link.packet import PACKET_BITS
from host.link.receiver import COUNTERS as LINK_COUNTERS, Receiver
from host.motion.commutator import CommutatorModel, MultiCommutatorModel
from host.platform.watchdog import timeout_cycles
from sim.driver.transport import CocotbTransport
from sim.firmware.common import Lanes, Pins, Recorder, drive, figures, period_ps
from sim.harness import params
from sim.motion.encoder import lines
from sim.motion.spi_devices import AD5754RPair
from sim.system import pins
from sim.system.channel import Channel

P = params()
CLK_HZ = int(P.get("clk_hz", 24_756_000))
BIT_RATE = int(P.get("bit_rate", 1_280_000))
MODE = P.get("mode", "sync")
FRAMES = int(P.get("frames", 40))
CONTROL_HZ = float(P.get("control_hz", 8000.0))
BER = float(P.get("ber", 0.0))
BURST = P.get("burst")
JITTER_PS = int(P.get("jitter_ps", 0))
#: The radio's latency each way (transceivers and flight), ps.
DELAY_PS = int(P.get("delay_ps", 1_001))
PPM = P.get("ppm", [50.0, -50.0])
FAULTS = P.get("faults", [])
#: After the frames: this many downlink packets commanded by the driver over
#: the UART (``Driver.send``, the register map as the payload's source), as a
#: PC without a real-time controller would, one every :data:`UART_SEND_PS`.
UART_SENDS = int(P.get("uart_sends", 0))
UART_SEND_PS = 250_000_000
SEED = int(P.get("seed", 1))
#: Frames after the start (and after a fault) that the delay figures leave out.
SETTLE = int(P.get("settle_frames", 4))
#: SCLK of the controller: below f_clk / 4 (docs/spi-frame.md).
#: Default 6 MHz, or faster where the frame's 64 bits would not be in before
#: the latch (f_clk / 4 at most: at 1.536 Mbit/s exactly that).
SCLK_HZ = float(P.get("sclk_hz", min(spiframe_timing.max_sclk_hz(CLK_HZ),
                                     max(6.0e6, spiframe_timing.required_sclk_hz(CLK_HZ, BIT_RATE)))))
#: The frame length: the downlink payload and the uplink age (96 bits).
FRAME_BITS = 8 * spiframe.MIN_BYTES
#: The watchdog's default (docs/watchdog.md): 8 packet periods.
WATCHDOG_PACKETS = 8
COUNTS = tuple(MOTOR_COUNTS_PER_PERIOD)
#: DAC loop at SCLK = f_clk / 2 (docs/motion.md) and the commutator's round.
DAC_LOOP = 3 * 52 + 2
COMM_ROUND = MultiCommutatorModel(COUNTS).cycles_per_update
#: 57 V on the bus ADC (12 bits, 2.5 V, 1/30): inside the buffer's band.
NOMINAL_CODE = int(57.0 / (2.5 / 4096 * 30))


#: The payload the ground design sends before the controller's first frame
#: (free-running: the SPI frame's payload register out of reset): all zero.
IDLE = -1


def pattern(k):
    """Frame ``k``'s enables: 1..7, different in any 7 frames in a row (the
    uplink carries the applied enables back, so it names the frame it answers);
    :data:`IDLE`: none."""
    return 0 if k == IDLE else k % 7 + 1


def amplitudes(k):
    """Frame ``k``'s three current amplitudes (each frame's differ from the last)."""
    if k == IDLE:
        return (0,) * MOTORS
    return tuple(int(((k * 7919 + 3001 * i) % 50_000) - 25_000) or 1 for i in range(MOTORS))


class System:
    """The DUT, its device models, the channel, the controller and the records."""

    def __init__(self, dut):
        self.dut = dut
        self.pg, self.pp = period_ps(CLK_HZ, PPM[0]), period_ps(CLK_HZ, PPM[1])
        control_ps = round(1e12 / CONTROL_HZ)
        self.control_ps = control_ps
        #: after the driver's configuration over the UART (about 200 us)
        self.first_frame_ps = 320_000_000
        total_ps = self.first_frame_ps + (FRAMES + 6) * control_ps + (UART_SENDS + 2) * UART_SEND_PS
        self.n_ground = total_ps // self.pg + 10
        self.n_platform = total_ps // self.pp + 10
        self.timeout = timeout_cycles(CLK_HZ, BIT_RATE, WATCHDOG_PACKETS)
        pins.rest(dut)
        self.spi = pins.controller(dut, self.pg)
        self.transport = CocotbTransport(dut.ground__uart__rx, dut.ground__uart__tx)
        dac = Pins(sync_n=dut.platform__dac__sync_n, sclk=dut.platform__dac__sclk,
                   ldac_n=dut.platform__dac__ldac_n,
                   sdin=Lanes(dut.platform__dac__sdin0, dut.platform__dac__sdin1))
        self.dacs = AD5754RPair(dac).chips
        self.adc = pins.bus_adc(dut, lambda: (NOMINAL_CODE, 0))
        # the motors: a slow move each (counts per platform cycle), true positions per cycle
        c = np.arange(self.n_platform)
        speeds = (0.004, -0.003, 0.002)
        self.x = np.array([0.5 + s * np.clip(c - 2000, 0, None) for s in speeds])
        self.frames = []

    async def start(self):
        dut = self.dut
        self.gb, self.pb = await pins.start_clocks(dut, self.pg, self.pp)
        rng = np.random.default_rng(SEED)
        for i in range(MOTORS):
            a, b = lines(self.x[i], rng, skew=SKEW, noise=0.0)
            cocotb.start_soon(drive(self.pb, getattr(dut, f"platform__encoder{i}__a"), a))
            cocotb.start_soon(drive(self.pb, getattr(dut, f"platform__encoder{i}__b"), b))
        self.rec = {
            "platform_rx": Recorder(self.pb, dut.platform__radio__rx),
            "ground_rx": Recorder(self.gb, dut.ground__radio__rx),
        }
        for r in self.rec.values():
            cocotb.start_soon(r.run())
        kw = dict(delay_ps=DELAY_PS, jitter_ps=JITTER_PS, ber=BER, burst=tuple(BURST) if BURST else None)
        self.down = Channel(dut.ground__radio__tx, dut.platform__radio__rx, BIT_RATE, seed=SEED, **kw).start()
        self.up = Channel(dut.platform__radio__tx, dut.ground__radio__rx, BIT_RATE, seed=SEED + 1,
                          **kw).start()
        self.restarts = []      # ground cycles: the first out of each restart's reset
        for f in FAULTS:
            start = self.first_frame_ps + f["frame"] * self.control_ps
            if f["kind"] == "restart":
                cocotb.start_soon(self._restart(start + round(f.get("at_us", 0) * 1e6)))
                continue
            ch = self.down if f["direction"] == "down" else self.up
            length = f["frames"] * self.control_ps
            (ch.stuck if f["kind"] == "stuck" else ch.garbage)(start, length)

    async def _restart(self, t_ps):
        """Reset the ground design (its transmitter mid-packet, its counters,
        its registers) from ``t_ps`` for 3 cycles, as the harness resets."""
        c = ground_cycle(self, t_ps) + 1
        await self.gb.at_cycle(c)
        self.dut.rst_ground.value = 1
        await self.gb.at_cycle(c + 3, offset_ns=0.001)
        self.dut.rst_ground.value = 0
        self.restarts.append(c + 3)

    async def controller(self):
        """One SPI frame per control period, on the controller's own time base."""
        progress = open(P["progress"], "a", buffering=1) if P.get("progress") else None
        for k in range(FRAMES):
            if progress is not None and k % 10 == 0:
                progress.write(f"{k} {FRAMES}\n")
            t = self.first_frame_ps + k * self.control_ps + 2 * int(k * 1237 % 5000)
            wait = t - get_sim_time("ps")
            if wait > 0:
                await Timer(wait, unit="ps")
            mosi = spiframe.mosi_bytes(amplitudes=amplitudes(k), enables=_bits(pattern(k)),
                                       nbytes=spiframe.MIN_BYTES)
            r = await self.spi.frame(int.from_bytes(mosi, "big"), FRAME_BITS, SCLK_HZ)
            r["k"] = k
            r["parsed"] = spiframe.parse(r["miso"].to_bytes(spiframe.MIN_BYTES, "big"), clk_hz=CLK_HZ)
            self.frames.append(r)
        if progress is not None:
            progress.write(f"{FRAMES} {FRAMES}\n")
            progress.close()


def _bits(p):
    return tuple((p >> i) & 1 for i in range(MOTORS))


def ground_cycle(sysm, t_ps):
    return int((t_ps - sysm.gb.t0) // sysm.pg)


def platform_cycle(sysm, t_ps):
    return int((t_ps - sysm.pb.t0) // sysm.pp)


_WORDS = {}


def motor_words(i, amplitude, enable, count):
    """Motor ``i``'s two DAC words (u, v) of the host commutator model at ``count``."""
    key = (i, amplitude, enable, count)
    if key not in _WORDS:
        _, u, v = CommutatorModel(COUNTS[i]).update(int(count) % (1 << 20), amplitude, 0,
                                                     enable=bool(enable))
        _WORDS[key] = (u, v)
    return _WORDS[key]


#: The encoder lines' thresholds (``sim.motion.encoder.lines`` skew): the
#: decoder's count lies between floor(x - 0.1) and floor(x + 0.15).
SKEW = (0.15, -0.1)


def count_range(x):
    """The counts a decoder may hold having seen true positions ``x`` (the lines' skew)."""
    return range(int(np.floor(x.min() + min(SKEW))), int(np.floor(x.max() + max(SKEW))) + 1)


class Packets:
    """Packets a receiver took: ``packet_cycles``, ``payloads`` (as ``RxTrace``)."""

    def __init__(self, cycles, payloads):
        self.packet_cycles, self.payloads = np.asarray(cycles, np.int64), np.asarray(payloads, np.uint64)


def ground_uplink(sysm, n):
    """The host receiver model on the ground's line up to cycle ``n``, started
    again after each restart of the ground design (its receiver is reset with it)."""
    line = sysm.rec["ground_rx"].line(n)
    bounds = [0] + sysm.restarts + [n]
    cycles, payloads = [], []
    for lo, hi in zip(bounds, bounds[1:]):
        # a restart's reset began 3 cycles before its first cycle out of reset
        end = hi - 3 if hi != n else n
        tr = Receiver(CLK_HZ, BIT_RATE, 1).run(line[lo:end])
        cycles += [lo + int(c) for c in tr.packet_cycles]
        payloads += [int(p) for p in tr.payloads]
    return Packets(cycles, payloads)


def analyse(sysm):
    """Every check of the run, and its figures."""
    dut = sysm.dut
    pg, pp = sysm.pg, sysm.pp
    n_p = sysm.pb.now_cycle()
    n_g = sysm.gb.now_cycle()
    frames = sysm.frames
    sent = {pack(DOWNLINK, **{f"amplitude{i}": amplitudes(f["k"])[i] for i in range(MOTORS)},
                 **{f"enable{i}": _bits(pattern(f["k"]))[i] for i in range(MOTORS)}): f["k"]
            for f in frames + [{"k": IDLE}] + [{"k": FRAMES + j} for j in range(UART_SENDS)]}
    # --- downlink as the platform took it (host receiver model on its line)
    down = Receiver(CLK_HZ, BIT_RATE, 1).run(sysm.rec["platform_rx"].line(n_p))
    down_t = [sysm.pb.t0 + int(c) * pp for c in down.packet_cycles]
    down_k = []
    undetected = 0
    for p in down.payloads.tolist():
        if int(p) in sent:
            down_k.append(sent[int(p)])
        else:
            down_k.append(None)
            undetected += 1
            dut._log.info(f"downlink payload nobody sent: {unpack(DOWNLINK, int(p))}")
    raw = int(dut.platform__link.value)
    plat_stats = {k: (raw >> (32 * j)) & 0xFFFFFFFF for j, k in enumerate(PORT_COUNTERS)}   # the port's layout
    assert plat_stats == {k: down.stats[k] for k in plat_stats}, \
        f"platform link counters {plat_stats}, host model {down.stats}"

    # --- DAC updates against the host models
    a, b = sysm.dacs
    assert not (a.errors + b.errors + sysm.adc.errors), a.errors + b.errors + sysm.adc.errors
    updates = [(round(ta * 1000), tuple(da[:3] + db[:3])) for (ta, da), (_, db) in zip(a.updates, b.updates)]
    # cycles: a DAC word's inputs are at most this old at LDAC (the platform
    # bench's bound: a commutator round and two DAC loops), and a margin
    window = 1 + COMM_ROUND + 2 * DAC_LOOP + 8
    zero = (0,) * 6
    garbage_enables = 0
    unexplained = []
    applied = []                                # (update time, frame k whose currents all three motors show, or "off")
    di = 0
    for t, words in updates:
        c = platform_cycle(sysm, t)
        lo_t = t - window * pp
        # payloads in effect during [lo_t, t]: the last valid before lo_t and every valid in the window
        cands = []
        while di < len(down_t) and down_t[di] <= lo_t:
            di += 1
        if di > 0:
            cands.append(down_k[di - 1])
        j = di
        while j < len(down_t) and down_t[j] <= t:
            cands.append(down_k[j])
            j += 1
        cands = [k for k in cands if k is not None]
        counts = [count_range(sysm.x[i][max(0, c - window):c + 1]) for i in range(MOTORS)]
        # each motor on its own (the time-shared commutator moves one motor at a time)
        per_motor = []
        for i in range(MOTORS):
            uv = words[2 * i:2 * i + 2]
            ks = set()
            for k in cands:
                amp, en = amplitudes(k)[i], _bits(pattern(k))[i]
                if any(motor_words(i, amp, en, n) == uv for n in counts[i]):
                    ks.add(k)
            per_motor.append(ks)
            if not ks and uv != (0, 0):
                garbage_enables += 1
            if not ks:
                # zero: the watchdog's safe state (no packet yet, or none for the
                # timeout); anything else is unexplained
                last = down_t[di - 1] if di > 0 else None
                off_ok = uv == (0, 0) and (last is None or t - last >= (sysm.timeout - window) * pp)
                if not off_ok:
                    unexplained.append((c, i, words, sorted(cands), [round(sysm.x[m][c], 2) for m in range(MOTORS)]))
        full = set.intersection(*per_motor)
        applied.append((t, "off" if words == zero and not full else (max(full) if full else None)))
    dut._log.info(f"downlink taken (platform cycle, frame): {[(platform_cycle(sysm, t), k) for t, k in zip(down_t, down_k)]}")
    dut._log.info(f"frames (ground cycle of cs fall, end): {[(ground_cycle(sysm, f['cs_fall']), ground_cycle(sysm, f['rises'][63])) for f in frames]}")
    if unexplained:
        dut._log.info(f"downlink taken (platform cycle, frame): "
                      f"{[(platform_cycle(sysm, t), k) for t, k in zip(down_t, down_k)][:60]}")
        dut._log.info(f"frames (ground cycle of cs fall): {[ground_cycle(sysm, f['cs_fall']) for f in frames]}")
    assert not unexplained, f"{len(unexplained)} DAC updates no host model explains, first {unexplained[:3]}"

    # watchdog: motors off within the documented time after the last good packet
    watchdog_us = []
    valid_c = np.array([int(c) for c in down.packet_cycles])
    for idx in range(len(valid_c)):
        nxt = valid_c[idx + 1] if idx + 1 < len(valid_c) else n_p
        if nxt - valid_c[idx] > sysm.timeout + window:
            t_last = down_t[idx]
            # the watchdog's zero: the first all-zero update once the timeout has run
            # (a frame moving the only enable to another motor makes one earlier)
            t_trip = t_last + (sysm.timeout - 1) * pp
            off = next((t for t, m in applied if t >= t_trip and m == "off"), None)
            assert off is not None, f"motors not off after the last good packet at {t_last} ps"
            watchdog_us.append((off - t_last) / 1e6)
            limit_us = (sysm.timeout + window) * pp / 1e6
            assert watchdog_us[-1] <= limit_us, f"motors off {watchdog_us[-1]} us after, limit {limit_us}"

    # --- dac delay per frame
    dac_delay = {}
    ui = 0
    for f in frames:
        t_end = f["rises"][63]
        while ui < len(applied) and applied[ui][0] <= t_end:
            ui += 1
        for t, m in applied[ui:]:
            if t - t_end > 4 * PACKET_BITS * 1e12 / BIT_RATE + sysm.control_ps:
                break
            if m == f["k"]:
                dac_delay[f["k"]] = (t - t_end) / 1e6
                break

    # --- uplink as the ground took it, and read at the ground port
    up = ground_uplink(sysm, n_g)
    up_c = {int(c): unpack(UPLINK, int(p)) for c, p in zip(up.packet_cycles.tolist(), up.payloads.tolist())}
    readable = {}                               # ground valid cycle -> uplink fields
    for f in frames:
        pf = f["parsed"]
        if pf["age_cycles"] is None:
            continue
        trig = ground_cycle(sysm, f["cs_fall"]) + 2
        valid = trig - pf["age_cycles"]
        assert valid in up_c, \
            f"frame {f['k']}: the uplink read (valid in cycle {valid}) is not one the host model took " \
            f"({sorted(up_c, key=lambda u: abs(u - valid))[:2]})"
        # and what the frame read is that packet's payload
        m = up_c[valid]
        assert (pf["positions"], pf["enabled"], pf["watchdog"]) == \
            ([m[f"position{i}"] for i in range(MOTORS)], [bool(m[f"enabled{i}"]) for i in range(MOTORS)],
             bool(m["watchdog"])), f"frame {f['k']} read {pf}, the host model took {m}"
        readable[valid] = pf
    # every uplink packet the model took carries the encoder positions of its latch
    bit_ps = 1e12 / BIT_RATE
    for c, p in zip(up.packet_cycles.tolist(), up.payloads.tolist()):
        fields = unpack(UPLINK, int(p))
        t_valid = sysm.gb.t0 + int(c) * pg
        lo = int(platform_cycle(sysm, t_valid - (PACKET_BITS - 16 + 3) * bit_ps))
        hi = int(platform_cycle(sysm, t_valid - (PACKET_BITS - 16 - 1) * bit_ps))
        for i in range(MOTORS):
            seg = sysm.x[i][max(0, lo - 8):max(1, hi)]
            got = fields[f"position{i}"]
            ok = any(n % (1 << 20) == got for n in count_range(seg))
            assert ok, f"uplink at ground cycle {c}: position{i} {got}, encoder {seg.min():.2f}..{seg.max():.2f}"
    # The loop delay: to the ground receiver's valid cycle of the first uplink
    # packet that carries this frame's enables back (the positions latched as
    # its currents took effect). Every one of those a frame read is held to
    # the pins above; free-running, some are overwritten before a frame
    # reads them, so the host model's valid cycle on the recorded line is
    # the time (the two are the same cycle wherever a frame read it).
    loop = {}
    read_loop = {}
    ups = [(int(c), unpack(UPLINK, int(p))) for c, p in zip(up.packet_cycles.tolist(), up.payloads.tolist())]
    for f in frames:
        t_end = f["rises"][63]
        want = _bits(pattern(f["k"]))
        for c, fields in ups:
            t_r = sysm.gb.t0 + c * pg
            if t_r <= t_end:
                continue
            if t_r - t_end > 4 * PACKET_BITS * bit_ps + sysm.control_ps:
                break
            if tuple(fields[f"enabled{i}"] for i in range(MOTORS)) == want and not fields["watchdog"]:
                loop[f["k"]] = (t_r - t_end) / 1e6
                if any(abs(v - c) <= 1 for v in readable):
                    read_loop[f["k"]] = loop[f["k"]]
                break
    # Frames with no answer by design: the platform drops the uplink trigger
    # of a downlink packet that comes while a filler (a back-to-back packet
    # of the motors-off state, latched with the watchdog bit set) is on the
    # line (firmware/platform.py), so the first frame after the start-up or
    # an outage is applied but not answered. Such a frame's packet was taken
    # by the platform, and the uplink packet on the air at its trigger
    # (UPLINK_LEAD bits before its end) is one the ground took with the
    # watchdog bit set.
    no_answer = {}
    for t_d, k in zip(down_t, down_k):
        if k is None or k in loop or k in no_answer or not 0 <= k < FRAMES:
            continue
        t_strobe = t_d - UPLINK_LEAD * bit_ps
        # the uplink packet's air time (its 123 bits, then the receiver's
        # latency and the radio's delay), a bit either side
        on_air = [fields for c, fields in ups
                  if sysm.gb.t0 + c * pg - (PACKET_BITS + 1) * bit_ps <= t_strobe <= sysm.gb.t0 + c * pg + bit_ps]
        if on_air and all(fields["watchdog"] for fields in on_air):
            no_answer[k] = "filler"
    # --- encoder edge to the position readable at the ground port (motor 0,
    # moving up): the decoder's count reaches k where x crosses k - 0.15 (k
    # odd: the A line) or k + 0.1 (k even: the B line), SKEW; the first uplink
    # packet the ground takes with that count or more
    encoder = []
    x0 = sysm.x[0]
    t_first = sysm.first_frame_ps
    t_last = frames[-1]["rises"][63] if frames else t_first
    up_pos = [(sysm.gb.t0 + c * pg, fields["position0"]) for c, fields in ups]
    j = 0
    for k in range(int(np.ceil(x0[0])), int(np.floor(x0[-1])) - 1):
        threshold = k - SKEW[0] if k % 2 else k - SKEW[1]
        c = int(np.searchsorted(x0, threshold))          # the first cycle the line has it
        t_edge = sysm.pb.t0 + c * pp
        if not t_first <= t_edge <= t_last:
            continue
        while j < len(up_pos) and up_pos[j][0] <= t_edge:
            j += 1
        seen = next((t for t, p in up_pos[j:] if p >= k), None)
        if seen is not None and seen - t_edge < 4 * PACKET_BITS * bit_ps + sysm.control_ps:
            encoder.append((seen - t_edge) / 1e6)
    return dict(down=down, up=up, dac_delay=dac_delay, loop=loop, read_loop=read_loop, undetected=undetected,
                no_answer=no_answer,
                applied=applied,
                encoder=encoder,
                garbage_enables=garbage_enables, watchdog_us=watchdog_us, updates=len(updates),
                plat_stats=plat_stats)


def uart_sends(transport):
    """The driver commands :data:`UART_SENDS` packets over the UART: pseudo-frames
    ``FRAMES + j``, their amplitudes and enables as a frame's would be."""
    d = Driver(transport)
    d.configure(source="registers", free_running=False)
    for j in range(UART_SENDS):
        k = FRAMES + j
        t0 = transport.clock()
        d.send(amplitudes=amplitudes(k), enables=_bits(pattern(k)))
        transport.sleep(max(0.0, UART_SEND_PS * 1e-12 - (transport.clock() - t0)))


def check_faults(sysm, r):
    """Each fault: the ground side reports it while it lasts, and the link comes
    back by itself (the frames after it reach the DAC and are answered).
    Returns, per fault, the first frame after it whose currents reached the DAC."""
    frames = {f["k"]: f for f in sysm.frames}
    steady = steady_frames()
    out = []
    timeout_us = WATCHDOG_PACKETS * PACKET_BITS * 1e6 / BIT_RATE
    for f in FAULTS:
        k0 = f["frame"]
        k1 = k0 + f.get("frames", 1)
        during = [frames[k]["parsed"] for k in range(k0, k1) if k in frames]
        if f["kind"] != "restart" and f["frames"] * 1e6 / CONTROL_HZ > 2 * timeout_us:
            if f["direction"] == "down":
                # the platform's watchdog trips; its uplink says so
                assert any(p["watchdog"] for p in during), f"{f}: no frame read the watchdog bit"
            else:
                # no uplink: its age grows past the ground's timeout
                assert any(p["age_us"] is not None and p["age_us"] > timeout_us for p in during), \
                    f"{f}: the uplink's age never passed {timeout_us:.0f} us: {[p['age_us'] for p in during]}"
        back = [k for k in range(k1, FRAMES) if k in r["dac_delay"] and k in r["loop"]]
        # on a noisy channel a frame may be lost to bit errors as any other
        noisy = bool(BER > 0 or BURST)
        assert back and back[0] <= k1 + SETTLE + 3 * noisy, f"{f}: the link did not come back (frames {back[:3]})"
        after = [k for k in range(k1 + SETTLE, FRAMES) if k in steady]   # not in another fault
        lost = [k for k in after if k not in r["dac_delay"] or k not in r["loop"]]
        assert noisy or not lost, f"{f}: frames after it lost: {lost}"
        out.append(back[0])
    return out


def steady_frames():
    """The frames the delay figures count: not the first :data:`SETTLE`, nor
    those from the one before a fault to :data:`SETTLE` frames after its end. (With
    the motors off, the platform sends back to back; the first downlink
    packet's uplink then waits for the line, up to a packet, and the next
    few catch up: a start-up transient, reported apart.)"""
    out = set(range(SETTLE, FRAMES))
    for f in FAULTS:
        # from the frame before it (its answer may be in flight) to SETTLE after
        out -= set(range(f["frame"] - 1, f["frame"] + f.get("frames", 1) + SETTLE + 1))
    return out


def stats(values):
    v = list(values)
    if not v:
        return None
    return {"mean": float(np.mean(v)), "min": float(min(v)), "max": float(max(v)), "n": len(v)}


@cocotb.test()
async def system(dut):
    """The run the parameters describe: every check of :func:`analyse`, figures to ``result``."""
    s = System(dut)
    await s.start()

    config = await pins.configure(s.transport, free_running=(MODE == "free"))
    assert get_sim_time("ps") < s.first_frame_ps, "the driver's configuration ran into the first frame"
    await s.controller()
    await Timer(4 * PACKET_BITS * round(1e12 / BIT_RATE), unit="ps")
    if UART_SENDS:
        await bridge(uart_sends)(s.transport)
        await Timer(4 * PACKET_BITS * round(1e12 / BIT_RATE), unit="ps")

    def counters(transport):
        return Driver(transport).link_counters()

    read_from = s.gb.now_cycle()
    ground_counters = await bridge(counters)(s.transport)
    read_to = s.gb.now_cycle()
    r = analyse(s)
    steady = steady_frames()
    # the counters as the driver read them over the UART: the host model's on
    # the line up to the read (packets still arrive while it runs, free-running)
    names = LINK_COUNTERS
    got = {k: ground_counters[f"rx_{k}"] for k in names}
    since = max(s.restarts, default=0)        # the counters start again at a restart
    lo, hi = (Receiver(CLK_HZ, BIT_RATE, 1).run(s.rec["ground_rx"].line(c)[since:]).stats
              for c in (read_from, read_to))
    assert all(lo[k] <= got[k] <= hi[k] for k in names), \
        f"ground link counters {got}, host model {lo} .. {hi} during the read"
    up = r["up"]
    recovered = check_faults(s, r)
    # every packet the driver sent over the UART reached the DACs with its currents
    by_uart = sorted({m for _, m in r["applied"] if isinstance(m, int) and m >= FRAMES})
    if UART_SENDS and not (BER > 0 or BURST):
        assert by_uart == list(range(FRAMES, FRAMES + UART_SENDS)), \
            f"UART sends whose currents reached the DACs: {by_uart} of {UART_SENDS}"
    if not (BER > 0 or BURST or FAULTS):
        # a clean channel: every frame after the start-up reaches the DAC and is answered
        lost = sorted(k for k in steady if k not in r["dac_delay"] or k not in r["loop"])
        assert not lost, f"clean channel, frames not applied or not answered: {lost} (SCLK {SCLK_HZ:.0f} Hz)"
        # and every frame of the start-up too, but the one whose trigger fell in a filler
        unanswered = sorted(set(range(FRAMES)) - set(r["loop"]) - set(r["no_answer"]))
        assert not unanswered, f"clean channel, frames not answered for no known reason: {unanswered}"
        assert set(r["no_answer"]) <= set(r["dac_delay"]), \
            f"clean channel, frames with no answer by design not applied: {sorted(r['no_answer'])}"
    result = {
        "mode": MODE, "bit_rate": BIT_RATE, "frames": FRAMES, "control_hz": CONTROL_HZ, "ber": BER,
        "ppm": PPM, "settle_frames": SETTLE, "steady_frames": len(steady),
        "dac_delay_us": stats(v for k, v in r["dac_delay"].items() if k in steady),
        "loop_delay_us": stats(v for k, v in r["loop"].items() if k in steady),
        "loop_delay_read_us": stats(v for k, v in r["read_loop"].items() if k in steady),
        "loop_delay_transient_us": stats(v for k, v in r["loop"].items() if k not in steady),
        "encoder_delay_us": stats(r["encoder"]),
        "loop_delay_by_frame_us": {str(k): round(v, 3) for k, v in sorted(r["loop"].items())},
        "dac_delay_by_frame_us": {str(k): round(v, 3) for k, v in sorted(r["dac_delay"].items())},
        "packets": FRAMES, "down_taken": len(r["down"].payloads), "up_taken": len(up.payloads),
        "answered": len(r["loop"]), "answers_read": len(r["read_loop"]),
        "unanswered_by_design": sorted(r["no_answer"]), "undetected": r["undetected"], "garbage_enables": r["garbage_enables"],
        "watchdog_us_max": max(r["watchdog_us"], default=None), "dac_updates": r["updates"],
        "errors_injected": [s.down.errors, s.up.errors], "uart_sends": UART_SENDS,
        "uart_sends_applied": len(by_uart), "faults": FAULTS, "recovered": recovered, "config": str(config),
        "platform_counters": r["plat_stats"], "ground_counters": got,
    }
    figures(dut, **result)
    if P.get("result"):
        with open(P["result"], "w") as fh:
            json.dump(result, fh, indent=1, sort_keys=True)
