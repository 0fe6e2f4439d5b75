"""cocotb bench: the host driver (``host/driver``) against the ground FPGA design.

The design is ``GroundDesign(clk_hz=24_756_000, selector=True)`` inside the
system top (``sim/firmware/view.py``: its pins under their own names, the
platform design held in reset), the one compile of
``sim/firmware/ground_bench.py``, ``platform_bench.py`` and the system
bench. The driver is the blocking code a PC
runs; each test runs it in a thread (``cocotb.task.bridge``), its bytes
going through cocotbext-uart on ``uart__rx`` / ``uart__tx``
(``sim/driver/transport.py``). Uplink packets on ``radio__rx`` come from
the host link model (``host.link.channel`` via ``sim.firmware.common.Link``);
``radio__tx`` and ``radio__rx`` are recorded and decoded by the host
receiver model. Figures are logged as ``FIGURES {json}``.

- ``driver_against_the_ground_design``: the transport-independent checks
  of ``sim/driver/scenarios.py``, then a downlink packet by ``send`` and one
  by an SPI frame packed with ``host.driver.spi``, and the uplink block in
  one burst after an uplink packet.
- ``monitor_samples_the_ground_design``: what ``mlcms monitor --sim`` runs:
  a stream of uplink packets (some with a flipped bit, some broken) and
  the monitor's snapshots, one JSON line each, into ``params["result"]``.
"""

import json

import cocotb
import numpy as np
from cocotb.task import bridge, resume

from contract.payload import DOWNLINK, MOTORS, UPLINK, pack, unpack
from host.driver import Driver
from host.driver import spi as spiframe
from host.driver.monitor import Monitor
from host.link.packet import encode_packets
from host.link.receiver import Receiver
from sim.driver import scenarios
from sim.driver.transport import CocotbTransport
from sim.firmware.common import BIT_RATE, CLK_HZ, PERIOD_PS, Link, Pins, Recorder, drive, figures
from sim.firmware.view import view
from sim.ground.spi_master import SpiMaster
from sim.harness import Bench, params

P = params()
#: A packet (123 bits) in cycles, with a margin: 2379 + 221.
PACKET_CYCLES = 2600


class Ground:
    """The design's pins, clock, recorders and the driver's transport."""

    def __init__(self, dut):
        self.dut = dut
        dut.radio__rx.value = 0
        self.spi = SpiMaster(Pins(cs_n=dut.spi__cs_n, sclk=dut.spi__sclk, mosi=dut.spi__copi,
                                  miso=dut.spi__cipo), PERIOD_PS)
        self.transport = CocotbTransport(dut.uart__rx, dut.uart__tx)

    async def start(self):
        self.bench = Bench(self.dut, period_ps=PERIOD_PS)
        await self.bench.start()
        self.tx = Recorder(self.bench, self.dut.radio__tx)
        self.rx = Recorder(self.bench, self.dut.radio__rx)
        cocotb.start_soon(self.tx.run())
        cocotb.start_soon(self.rx.run())

    async def cycle(self):
        return self.bench.now_cycle()

    async def uplink_soon(self, payload, lead=100):
        """An uplink packet of ``payload`` on ``radio__rx``, starting ``lead`` cycles from now."""
        link = Link(PACKET_CYCLES + 10)
        link.add(payload, 0.3)
        cocotb.start_soon(drive(self.bench, self.dut.radio__rx, link.line, first=self.bench.now_cycle() + lead))

    def decoded(self, recorder):
        """The host receiver model's decode of a recorded line up to now."""
        return Receiver(CLK_HZ, BIT_RATE, 1).run(recorder.line(self.bench.now_cycle()))


@cocotb.test()
async def driver_against_the_ground_design(dut):
    """Identity, round trips, refusals and a retry after garbage (the checks
    every transport passes); ``send`` puts one packet with the written
    fields on ``radio__tx``; an SPI frame packed by the driver's helper puts
    its own; an uplink packet on ``radio__rx`` reads back in one burst, with
    its age, and in the SPI frame's MISO."""
    dut = view(dut, "ground")
    g = Ground(dut)
    await g.start()
    amps, enables = (-12345, 23456, 32767), (1, 0, 1)
    spi_amps, spi_enables = (-1, 2, -3), (0, 1, 1)
    uplink = pack(UPLINK, position0=123_456, position1=(1 << 20) - 7000, position2=777, enabled0=1,
                  enabled2=1, watchdog=0)
    cycle, uplink_soon = resume(g.cycle), resume(g.uplink_soon)
    spi_frame = resume(g.spi.frame)

    def run(transport):
        out = {}
        d = Driver(transport)
        for check in scenarios.ALL:
            check(d)
        d.configure(source="registers", free_running=False)
        out["send"] = cycle()
        d.send(amplitudes=amps, enables=enables, homing=True)
        out["sent"] = cycle()
        uplink_soon(uplink)
        transport.sleep((PACKET_CYCLES + 200) / CLK_HZ)
        out["before"] = cycle()
        out["uplink"] = d.uplink()
        out["after"] = cycle()
        out["counters"] = d.link_counters()
        d.configure(source="spi")
        mosi = spiframe.mosi_bytes(amplitudes=spi_amps, enables=spi_enables)
        out["spi"] = cycle()
        r = spi_frame(int.from_bytes(mosi, "big"), 128, CLK_HZ / 4, css_ps=4 * PERIOD_PS + 300)
        out["miso"] = spiframe.parse(r["miso"].to_bytes(16, "big"))
        transport.sleep((PACKET_CYCLES + 200) / CLK_HZ)
        out["stats"] = dict(d.stats)
        return out

    out = await bridge(run)(g.transport)

    # the packets on radio__tx: the registers' by `send`, then the SPI frame's
    tx = g.decoded(g.tx)
    payloads = [int(p) for p in tx.payloads]
    want = pack(DOWNLINK, **{f"amplitude{i}": amps[i] for i in range(MOTORS)},
                **{f"enable{i}": enables[i] for i in range(MOTORS)}, homing=1)
    want_spi = pack(DOWNLINK, **{f"amplitude{i}": spi_amps[i] for i in range(MOTORS)},
                    **{f"enable{i}": spi_enables[i] for i in range(MOTORS)})
    assert payloads == [want, want_spi], [hex(p) for p in payloads]
    got = unpack(DOWNLINK, payloads[0])
    assert [got[f"amplitude{i}"] for i in range(MOTORS)] == list(amps) and got["homing"] == 1
    sent_at = int(tx.packet_cycles[0])
    assert out["send"] < sent_at < out["sent"] + PACKET_CYCLES, (out["send"], sent_at, out["sent"])

    # the uplink block, against the packet driven and the receiver model's cycle
    rx = g.decoded(g.rx)
    assert [int(p) for p in rx.payloads] == [uplink]
    valid = int(rx.packet_cycles[0])
    up, fields = out["uplink"], unpack(UPLINK, uplink)
    assert list(up.positions) == [fields[f"position{i}"] for i in range(MOTORS)], up
    assert list(up.enabled) == [bool(fields[f"enabled{i}"]) for i in range(MOTORS)], up
    assert up.watchdog is False and up.lost is False
    assert out["before"] - valid <= up.age_cycles <= out["after"] - valid, (up.age_cycles, out, valid)
    counters = {k: out["counters"][f"rx_{k}"] for k in ("start_seen", "ok", "corrected", "ecc", "code", "crc")}
    assert counters == {k: rx.stats[k] for k in counters}, (counters, rx.stats)
    assert counters["ok"] == 1 and out["counters"]["tx_overruns"] == 0

    # the SPI frame's MISO: the same uplink, as of the frame's start
    miso = out["miso"]
    assert miso["positions"] == list(up.positions) and miso["enabled"] == list(up.enabled), miso
    # age = the trigger cycle (2 after the cycle CS_n falls in, docs/spi-frame.md) - valid
    assert out["spi"] - valid <= miso["age_cycles"] <= out["spi"] - valid + 20, (miso, out["spi"], valid)
    assert miso["uplink_lost"] is False and miso["slow"] == 0 and miso["cut_short"] == 0
    assert out["stats"]["retries"] == 1, out["stats"]      # the garbage check's one retry
    figures(dut, test="driver", send_to_packet_valid_cycles=sent_at - out["send"],
            uplink_age_cycles=up.age_cycles, miso_age_cycles=miso["age_cycles"], driver=out["stats"],
            sim_cycles=g.bench.now_cycle())


def monitor_line(n, period, stop, rng):
    """Uplink packets every ``period`` cycles until ``stop``: motor 0 moving
    up, motor 1 down; every 4th packet with one flipped bit (corrected),
    every 7th with a run of 12 flipped bits (dropped)."""
    link = Link(n)
    k, at = 0, 500.3
    while at + PACKET_CYCLES < stop:
        payload = pack(UPLINK, position0=(1000 + 40 * k) % (1 << 20), position1=(5000 - 25 * k) % (1 << 20),
                       position2=777, enabled0=1, enabled1=1)
        bits = encode_packets([payload])[0].copy()
        if k % 7 == 6:
            j = int(rng.integers(30, 100))
            bits[j:j + 12] ^= 1
        elif k % 4 == 3:
            bits[int(rng.integers(16, bits.size))] ^= 1
        link.add_bits(bits, at)
        k += 1
        at += period
    return link


@cocotb.test()
async def monitor_samples_the_ground_design(dut):
    """The monitor's snapshots while uplink packets come in and then stop:
    one JSON line per refresh; the last refresh's counters equal the host
    receiver model's on the line driven, and the link is reported lost."""
    dut = view(dut, "ground")
    m = P.get("monitor", {})
    count, interval = int(m.get("count", 4)), float(m.get("interval", 0.5e-3))
    result = m.get("result")
    g = Ground(dut)
    cycles = int((count - 1) * interval * CLK_HZ) + 40_000
    # packets for the first part of the run, then none: the age grows past uplink_timeout
    stop = max(PACKET_CYCLES + 600, cycles - 30_000)
    link = monitor_line(cycles, 2723, stop, np.random.default_rng(12))
    await g.start()
    cocotb.start_soon(drive(g.bench, dut.radio__rx, link.line))

    def run(transport):
        d = Driver(transport)
        mon = Monitor(d)
        snaps = []
        out = open(result, "w") if result else None
        try:
            for k in range(count):
                if k == count - 1:
                    # the last refresh after the stream has stopped and the link timed out
                    left = (cycles - 5_000) / CLK_HZ - transport.clock() + g.bench.t0 * 1e-12
                    if left > 0:
                        transport.sleep(left)
                t = transport.clock()
                s = mon.snapshot()
                snaps.append(s)
                if out:
                    out.write(json.dumps(s, sort_keys=True) + "\n")
                    out.flush()
                if k < count - 1:
                    transport.sleep(max(0.0, interval - (transport.clock() - t)))
        finally:
            if out:
                out.close()
        return snaps

    snaps = await bridge(run)(g.transport)
    model = Receiver(CLK_HZ, BIT_RATE, 1).run(link.line)
    last = snaps[-1]
    counters = {k: last["counters"][f"rx_{k}"] for k in ("start_seen", "ok", "corrected", "ecc", "code", "crc")}
    assert counters == {k: model.stats[k] for k in counters}, (counters, model.stats)
    assert last["total"]["received"] == model.payloads.size and last["total"]["corrected"] >= 1
    assert last["uplink"]["lost"] is True and last["uplink"]["received_ever"] is True
    assert last["motors"][0]["position"] == unpack(UPLINK, int(model.payloads[-1]))["position0"]
    assert [s["refresh"] for s in snaps] == list(range(1, count + 1))
    figures(dut, test="monitor", refreshes=count, counters=counters, sim_cycles=g.bench.now_cycle())
