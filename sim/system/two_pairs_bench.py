"""cocotb bench: two systems in one room, one downlink channel (``sim/system/two_pairs.py``).

::

    controller A (SPI) -> ground_a --radio__tx--+--> CaptureChannel A --> platform_a (build identity IA)
    controller B (SPI) -> ground_b --radio__tx--+--> CaptureChannel B --> platform_b (build identity IB)
    platform_a --radio__tx--> Channel --> ground_a      platform_b --radio__tx--> Channel --> ground_b

Four designs on four crystals (``PPM``), format 2. Each ground's driver
(over its simulated UART) selects the SPI frame as the payload's source,
one packet per frame, and writes the ground's ``link_identity``
(``ground_identities``). Each controller sends one SPI frame per control
period on its own time base (pair B's slightly slower, so that the two
pairs' packets slide past each other over the run). Pair A commands motor
0 only, pair B motor 2 only, with a new amplitude in every frame: a DAC word
on the other pair's motor is a foreign command obeyed, and its amplitude
names the frame.

The downlink: both grounds transmit all the time, on one frequency; each
platform's receiver is captured by its own ground except for
``capture_other_us`` in every ``capture_period_us``, when the other's
carrier is the stronger (``sim/system/shared_channel.py``: FM capture; the
windows of the two platforms half a period apart). The uplinks are each
pair's own (a clean :class:`sim.system.channel.Channel`): the uplink has no
identity (its 64 bits are all used) and is not what this bench measures.

Expectations come from the host models only: ``host.link.receiver`` on the
line each platform received (the packets its link took, its link
counters), ``host.link.packet`` format 2 (which of them the platform's
identity passes: the rest its ``downlink_dropped`` must count),
``host.motion.commutator`` (the DAC words of each frame's amplitude).

Parameters (:func:`sim.harness.params`): ``bit_rate``, ``frames`` (per
pair), ``control_hz`` (8000), ``identities`` (the platforms' builds, for
the checks), ``ground_identities`` ([A, B], written into the grounds),
``capture_period_us`` (1000), ``capture_other_us`` (375), ``seed``,
``progress`` (a file: ``k frames`` every 10 frames of pair A), ``result``
(a JSON file for the figures).
"""

import json

import cocotb
import numpy as np
from cocotb.task import bridge
from cocotb.triggers import Timer
from cocotb.utils import get_sim_time

from contract.payload import DOWNLINK, MOTORS, pack
from firmware.platform import MOTOR_COUNTS_PER_PERIOD
from host.driver import Driver
from host.driver import spi as spiframe
from host.link.packet import PACKET_BITS, decode_packets, encode_packets
from host.link.receiver import COUNTERS, Receiver
from host.motion.commutator import CommutatorModel
from sim.driver.transport import CocotbTransport
from sim.firmware.common import Lanes, Pins, Recorder, figures, period_ps
from sim.ground.spi_master import SpiMaster
from sim.harness import Bench, params
from sim.motion.spi_devices import AD5754RPair, AD7476A
from sim.system.channel import Channel
from sim.system.shared_channel import CaptureChannel

P = params()
CLK_HZ = 24_756_000
BIT_RATE = int(P.get("bit_rate", 1_280_000))
FRAMES = int(P.get("frames", 40))
CONTROL_HZ = float(P.get("control_hz", 8000.0))
IDENTITIES = tuple(P.get("identities", (0x2C7, 0x13A)))
GROUND_IDENTITIES = tuple(P.get("ground_identities", IDENTITIES))
CAPTURE_PERIOD_PS = round(float(P.get("capture_period_us", 1000.0)) * 1e6)
CAPTURE_OTHER_PS = round(float(P.get("capture_other_us", 375.0)) * 1e6)
SEED = int(P.get("seed", 1))
#: The crystals (ppm): ground A, platform A, ground B, platform B.
PPM = (50.0, -50.0, -30.0, 30.0)
#: Each design's clock starts this long after the previous one's (ps, even).
PHASE_PS = 2 * 6_789
#: Pair B's controller: this much slower, and its first frame this far into A's period.
B_RATE = 1 - 7e-3
B_OFFSET = 0.37
#: SCLK of both controllers (docs/spi-frame.md: below f_clk / 4).
SCLK_HZ = 6.0e6
FRAME_BITS = 8 * spiframe.MIN_BYTES
#: The motor each pair commands (and the other must never see current on).
MOTOR = {"a": 0, "b": 2}
COUNTS = tuple(MOTOR_COUNTS_PER_PERIOD)
#: 57 V on the bus ADC (12 bits, 2.5 V, 1/30): inside the buffer's band.
NOMINAL_CODE = int(57.0 / (2.5 / 4096 * 30))
#: Both drivers configure their ground before this (both at once: 297 us).
FIRST_FRAME_PS = 400_000_000


def amplitude(pair, k):
    """Pair ``pair``'s frame ``k`` amplitude: a new one each frame, never
    small (so its DAC words are never both zero), distinct between the pairs."""
    base = 6_000 if pair == "a" else 16_000
    return base + (k * 613) % 8_000


def command(pair, k):
    """The downlink fields of pair ``pair``'s frame ``k``: its motor only."""
    m = MOTOR[pair]
    amps = tuple(amplitude(pair, k) if i == m else 0 for i in range(MOTORS))
    enables = tuple(int(i == m) for i in range(MOTORS))
    return amps, enables


def sealed(low, identity):
    """The 64-bit payload the host model of format 2 sends for 52 data bits ``low``."""
    bits = encode_packets([low], version=2, identity=identity)
    payloads, status = decode_packets(bits)
    assert status[0] == 0
    return int(payloads[0])


def passes(word, identity):
    """Does a received 64-bit payload pass the format-2 check of ``identity`` (host model)?"""
    bits = encode_packets([int(word)])
    return int(decode_packets(bits, version=2, identity=identity)[1][0]) == 0


_WORDS = {}


def motor_words(i, amp):
    """Motor ``i``'s (u, v) DAC words at count 0 (the encoders do not move), enabled."""
    if (i, amp) not in _WORDS:
        _, u, v = CommutatorModel(COUNTS[i]).update(0, amp, 0, enable=True)
        _WORDS[(i, amp)] = (u, v)
    return _WORDS[(i, amp)]


class Pair:
    """One ground + platform pair's pins, device models, controller and records."""

    def __init__(self, dut, name, gperiod, pperiod):
        self.dut, self.name = dut, name
        g, p = f"ground_{name}", f"platform_{name}"
        self.g, self.p = g, p
        self.pg, self.pp = gperiod, pperiod
        h = lambda s: getattr(dut, s)  # noqa: E731
        h(f"{g}__radio__rx").value = 0
        h(f"{p}__radio__rx").value = 0
        for i in range(MOTORS):
            for pin in ("a", "b", "index"):
                h(f"{p}__encoder{i}__{pin}").value = 0
        self.spi_pins = Pins(cs_n=h(f"{g}__spi__cs_n"), sclk=h(f"{g}__spi__sclk"),
                             mosi=h(f"{g}__spi__copi"), miso=h(f"{g}__spi__cipo"))
        h(f"{g}__spi__cs_n").value = 1
        h(f"{g}__spi__sclk").value = 0
        h(f"{g}__spi__copi").value = 0
        self.transport = CocotbTransport(h(f"{g}__uart__rx"), h(f"{g}__uart__tx"))
        dac = Pins(sync_n=h(f"{p}__dac__sync_n"), sclk=h(f"{p}__dac__sclk"), ldac_n=h(f"{p}__dac__ldac_n"),
                   sdin=Lanes(h(f"{p}__dac__sdin0"), h(f"{p}__dac__sdin1")))
        self.dacs = AD5754RPair(dac).chips
        self.adc = AD7476A(Pins(cs_n=h(f"{p}__adc__cs_n"), sclk=h(f"{p}__adc__sclk"),
                                sdata=h(f"{p}__adc__sdata")), lambda: (NOMINAL_CODE, 0))
        self.frames = []

    async def controller(self, control_ps, first_ps, progress=None):
        spi = SpiMaster(self.spi_pins, self.pg)
        for k in range(FRAMES):
            if progress is not None and k % 10 == 0:
                progress.write(f"{k} {FRAMES}\n")
            wait = first_ps + round(k * control_ps) - get_sim_time("ps")
            if wait > 0:
                await Timer(2 * (wait // 2), unit="ps")
            amps, enables = command(self.name, k)
            mosi = spiframe.mosi_bytes(amplitudes=amps, enables=enables, nbytes=spiframe.MIN_BYTES)
            await spi.frame(int.from_bytes(mosi, "big"), FRAME_BITS, SCLK_HZ)
            self.frames.append(k)
        if progress is not None:
            progress.write(f"{FRAMES} {FRAMES}\n")


async def configure(transport, identity):
    """The driver's configuration over the UART: the SPI frame as the source,
    one packet per frame, the link identity; returns ``link_format`` read back."""

    def job(t):
        d = Driver(t)
        d.configure(free_running=False, source="spi")
        d.write_fields("link_identity", identity=identity)
        assert d.read_fields("link_identity")["identity"] == identity
        return d.read_fields("link_format")["version"]

    return await bridge(job)(transport)


def analyse(dut, pair, other, bench, rec, identity):
    """Platform ``pair``'s figures: the packets its link took (host model on its
    line), whose they were, which its identity passes, its counters, and the
    DAC's evidence of what it obeyed."""
    n = bench.now_cycle()
    down = Receiver(CLK_HZ, BIT_RATE, 1).run(rec.line(n))
    raw = int(getattr(dut, f"{pair.p}__link").value)
    counters = {k: (raw >> (32 * j)) & 0xFFFFFFFF for j, k in enumerate(COUNTERS)}
    assert counters == {k: down.stats[k] for k in COUNTERS}, \
        f"{pair.p} link counters {counters}, host model {down.stats}"
    gid = dict(zip(("a", "b"), GROUND_IDENTITIES))
    sent = {}
    for who in (pair, other):
        for k in who.frames:
            amps, enables = command(who.name, k)
            low = pack(DOWNLINK, **{f"amplitude{i}": amps[i] for i in range(MOTORS)},
                       **{f"enable{i}": enables[i] for i in range(MOTORS)})
            sent[sealed(low, gid[who.name])] = (who.name, k)
    taken = {"own": 0, "foreign": 0, "undetected": 0}
    passed = {"own": 0, "foreign": 0, "undetected": 0}
    for w in down.payloads.tolist():
        origin = sent.get(int(w))
        kind = "undetected" if origin is None else ("own" if origin[0] == pair.name else "foreign")
        taken[kind] += 1
        passed[kind] += passes(w, identity)
    dropped = int(getattr(dut, f"{pair.p}__downlink_dropped").value)
    expected = sum(taken.values()) - sum(passed.values())
    assert dropped == expected % (1 << 16), \
        f"{pair.p}: downlink_dropped {dropped}, the host model's format-2 check drops {expected}"
    # the DACs: which frames' currents each motor showed (host commutator model)
    a, b = pair.dacs
    assert not (a.errors + b.errors + pair.adc.errors), a.errors + b.errors + pair.adc.errors
    shown = {"own": set(), "foreign": set()}
    foreign_updates = 0
    unexplained = 0
    for (_, da), (_, db) in zip(a.updates, b.updates):
        words = tuple(da[:3] + db[:3])
        for who, kind in ((pair, "own"), (other, "foreign")):
            m = MOTOR[who.name]
            uv = words[2 * m:2 * m + 2]
            if uv == (0, 0):
                continue
            if kind == "foreign":
                foreign_updates += 1
            ks = [k for k in who.frames if motor_words(m, amplitude(who.name, k)) == uv]
            if ks:
                shown[kind].update(ks)
            else:
                unexplained += 1
        # the one motor neither pair commands never moves
        assert words[2:4] == (0, 0), f"{pair.p}: motor 1 has current {words[2:4]}"
    assert not unexplained, f"{pair.p}: {unexplained} DAC word pairs no frame's amplitude explains"
    return {
        "frames_own": len(pair.frames), "frames_foreign": len(other.frames),
        "taken_own": taken["own"], "taken_foreign": taken["foreign"], "undetected": taken["undetected"],
        "passed_own": passed["own"], "passed_foreign": passed["foreign"],
        "passed_undetected": passed["undetected"],
        "downlink_dropped": dropped, "dropped_expected": expected,
        "link_counters": counters,
        "dac_updates": len(a.updates), "foreign_dac_updates": foreign_updates,
        "own_frames_on_dac": len(shown["own"]), "foreign_frames_on_dac": len(shown["foreign"]),
        "unexplained_dac_words": unexplained,
    }


@cocotb.test()
async def two_pairs(dut):
    """Both pairs run; per platform, every check of :func:`analyse`; figures to ``result``."""
    names = ("ground_a", "platform_a", "ground_b", "platform_b")
    periods = [period_ps(CLK_HZ, ppm) for ppm in PPM]
    A = Pair(dut, "a", periods[0], periods[1])
    B = Pair(dut, "b", periods[2], periods[3])
    benches = {}
    for name, per in zip(names, periods):
        benches[name] = Bench(dut, clk=f"clk_{name}", rst=f"rst_{name}", period_ps=per)
    for name in names:
        await benches[name].start()
        await Timer(PHASE_PS, unit="ps")
    rec = {x: Recorder(benches[f"platform_{x}"], getattr(dut, f"platform_{x}__radio__rx")) for x in "ab"}
    for r in rec.values():
        cocotb.start_soon(r.run())
    half = CAPTURE_PERIOD_PS // 2
    air = {}
    for x, y, phase in (("a", "b", FIRST_FRAME_PS), ("b", "a", FIRST_FRAME_PS + half)):
        air[x] = CaptureChannel(getattr(dut, f"ground_{x}__radio__tx"), getattr(dut, f"ground_{y}__radio__tx"),
                                getattr(dut, f"platform_{x}__radio__rx"), period_ps=CAPTURE_PERIOD_PS,
                                other_ps=CAPTURE_OTHER_PS, phase_ps=phase).start()
        Channel(getattr(dut, f"platform_{x}__radio__tx"), getattr(dut, f"ground_{x}__radio__rx"), BIT_RATE,
                seed=SEED + (x == "b")).start()
    # both drivers at once, each on its own ground's UART
    jobs = [cocotb.start_soon(configure(p.transport, i)) for p, i in ((A, GROUND_IDENTITIES[0]),
                                                                       (B, GROUND_IDENTITIES[1]))]
    formats = [await j for j in jobs]
    assert formats == [2, 2], f"link_format read {formats}"
    dut._log.info(f"both grounds configured at {get_sim_time('ps') / 1e6:.0f} us")
    assert get_sim_time("ps") < FIRST_FRAME_PS, "the drivers' configuration ran into the first frame"
    control_ps = 1e12 / CONTROL_HZ
    progress = open(P["progress"], "a", buffering=1) if P.get("progress") else None
    ta = cocotb.start_soon(A.controller(control_ps, FIRST_FRAME_PS, progress))
    tb = cocotb.start_soon(B.controller(control_ps / B_RATE, FIRST_FRAME_PS + round(B_OFFSET * control_ps)))
    await ta
    await tb
    if progress is not None:
        progress.close()
    await Timer(4 * PACKET_BITS * round(1e12 / BIT_RATE), unit="ps")
    result = {"bit_rate": BIT_RATE, "frames": FRAMES, "control_hz": CONTROL_HZ, "identities": list(IDENTITIES),
              "ground_identities": list(GROUND_IDENTITIES), "capture_period_us": CAPTURE_PERIOD_PS / 1e6,
              "capture_other_us": CAPTURE_OTHER_PS / 1e6, "ppm": list(PPM)}
    for pair, other, x in ((A, B, "a"), (B, A, "b")):
        r = analyse(dut, pair, other, benches[f"platform_{x}"], rec[x], IDENTITIES["ab".index(x)])
        r["capture_windows"] = len(air[x].windows)
        result[f"platform_{x}"] = r
    figures(dut, **result)
    if P.get("result"):
        with open(P["result"], "w") as fh:
            json.dump(result, fh, indent=1, sort_keys=True)
