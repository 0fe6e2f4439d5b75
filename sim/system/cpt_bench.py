"""cocotb bench: the CPT levels together, the long-stroke scenario through both designs.

::

    platform x(t): the scenario's (host/cpt/scenario.py) or the 6-DOF simulation's
    (``trajectory``, sim/system/cpt_trajectory.py) --Driver.selector_position--> UART
        -> ground design: register map -> PrimarySelector -> cpt_primary enable*, mode*
                                                                   |  (pins, recorded)
    host bus model (LiveBus, sim/system/cpt_bus.py) <-- primary in use, coupling map
        |  V_bus  (one step per real 50 us sample, compressed)      ^ secondary short
        v                                                           |
    AD7476A (lean: sim/system/cpt_adc.py) -> platform design: ADC interface -> BufferController -> cpt_switch__short

The thesis' long-stroke move (ch. 7.5.3, ``docs/cpt.md``) lasts 2 s with a
30 ms dead time; the system simulates about 0.5 ms per wall second, so the
run is compressed ``compression`` (S) times: the trajectory, the selector's
dead time and relay time (the build's ``selector_times``), and the bus
capacitor and step (``C / S``, ``dt / S``: the same voltages,
``sim/system/cpt_bus.py``). The platform's buffer controller runs as
shipped (10 us holds, 1 ms ADC watchdog) with a conversion every
``adc_sample_period`` cycles of the build. The manipulator's loads are the
scenario's, or with ``manipulator`` those of the currents the platform
applies, commanded over the SPI port and the radio at the link's real rate
(``sim/system/cpt_manipulator.py``: a frame every 125 us of simulated time
is one every 12.5 ms of the scenario's at S = 100). The driver writes
positions back to back over the simulated UART as the platform moves.

Checks, against the host-only scenario (:func:`host.cpt.scenario.run`, run
here at its defaults) with times scaled back to real time:

- the primaries switched on and the times their enables fall and rise;
  a fall may lag the host's by the age of the position the selector holds
  (a write's sample time to its completion, plus the gap between writes),
  and lead it by at most two host samples; a rise is a dead time after the fall;
- at most one enable high at any time (every change of every enable pin is
  recorded, so every cycle is covered);
- the energy the loads take in each dead window (which the hysteresis phase
  does not move): the scenario's loads over the host's 30 ms window moved by
  the lag measured (to one 50 us sample);
- each hand-over's bus minimum within the range the host model allows for
  the two known differences: the hysteresis phase (a hand-over may begin
  anywhere in the 57.5-58.5 V band; the host's began at 58.06 V) and the lag
  (any up to the lag bound); the bus never below ``v_limit`` (53.1 V);
- each coil's mode leads its enable rising and lags it falling by the relay time;
- the driver reads back the dead time the build has (30 ms / S in cycles).

Parameters (:func:`sim.harness.params`): ``clk_hz``, ``compression``,
``selector_times`` (the build's, s), ``adc_sample_period`` (the build's,
cycles), ``baud`` (the build's), ``trajectory`` (a JSON file of
:func:`sim.system.cpt_trajectory.simulate`: the platform's x(t) from the
actuator's 6-DOF simulation, which the selector then follows; the host
checks run on it too, :func:`sim.system.cpt_trajectory.host_run`, and
each hand-over also reports the scenario's reference time), ``adc`` (``"full"``: ``sim.motion.spi_devices.AD7476A`` with its timing
checks at every SCLK edge; otherwise ``sim/system/cpt_adc.py``'s lean
responder, the same frames at half the wake-ups), ``manipulator`` (a dict
of :class:`sim.system.cpt_manipulator.BeamLink`'s config, ``{}`` for the
defaults: the beam's motors over the link, the bus load from the currents
the platform applies; unset: the scenario's loads), ``until_s`` (stop at this real time, s:
for trying things), ``progress`` (a file: a line per 5 % of the
run), ``result`` (a JSON file for the figures).
"""

import json
import time

import cocotb
import numpy as np
from cocotb.task import bridge
from cocotb.triggers import First, ReadOnly, Timer
from cocotb.utils import get_sim_time

from host.cpt.buffer import BufferController
from host.cpt.scenario import Scenario, default_receiver, run
from host.cpt.selector import position_code
from host.driver import Driver
from sim.driver.transport import CocotbTransport
from sim.firmware.common import Pins, figures
from sim.harness import Bench, params
from sim.motion.spi_devices import AD7476A
from sim.system import pins
from sim.system.cpt_adc import LeanAD7476A
from host.platform.watchdog import timeout_cycles
from sim.system.cpt_bus import LiveBus, ScenarioPlant
from sim.system.cpt_manipulator import BeamLink
from sim.system.cpt_trajectory import host_run, load as load_trajectory

P = params()
CLK_HZ = int(P.get("clk_hz", 24_756_000))
S = float(P.get("compression", 100.0))
DEAD_TIME, RELAY_TIME = (float(v) for v in P.get("selector_times", (30e-3 / S, 5e-3 / S)))
ADC_PERIOD = int(P.get("adc_sample_period", 248))
#: The UART's rate (the build's): it is the one time base the run cannot compress.
BAUD = int(P.get("baud", 3_000_000))
#: Stop the run at this real time, s (the whole scenario by default).
UNTIL = P.get("until_s")
#: The manipulator's beam over the link (sim/system/cpt_manipulator.py), or None.
MANIPULATOR = P.get("manipulator")
COILS = 6
PERIOD_PS = 2 * int(round(1e12 / CLK_HZ / 2))
#: The ADC transfer the buffer controller assumes (12 bits, 2.5 V, 1/30), its defaults as shipped.
ADC = BufferController()


class Levels:
    """The DUT, the host scenario, the live bus, the ADC and the records."""

    def __init__(self, dut):
        self.dut = dut
        self.scenario = s = Scenario()
        self.receiver = default_receiver(s)
        #: the host-only scenario on its reference profile (docs/cpt.md)
        self.reference = run(s, self.receiver)
        if P.get("trajectory"):
            # the 6-DOF simulation's x(t): the host models run on it too
            t, x = load_trajectory(P["trajectory"])
            self.host = host_run(s, self.receiver, t, x, reference=self.reference)
        else:
            self.host = self.reference
        self.plant = ScenarioPlant(self.host)
        self.bus = LiveBus(self.receiver, s.capacitance, s.dt, s.v_start, S)
        self.step_ps = round(s.dt / S * 1e12)
        self.samples = self.plant.n if UNTIL is None else min(self.plant.n, int(round(UNTIL / s.dt)))
        self.duration = self.samples * s.dt
        pins.rest(dut)
        self.transport = CocotbTransport(dut.ground__uart__rx, dut.ground__uart__tx, baud=BAUD)
        self.adc = (AD7476A if P.get("adc") == "full" else LeanAD7476A)(Pins(cs_n=dut.platform__adc__cs_n, sclk=dut.platform__adc__sclk,
                                sdata=dut.platform__adc__sdata), self.code)
        self.enable = [getattr(dut, f"ground__cpt_primary__enable{i}") for i in range(COILS)]
        self.mode = [getattr(dut, f"ground__cpt_primary__mode{i}") for i in range(COILS)]
        self.short = dut.platform__cpt_switch__short
        self.events = []        # (time ps, enable mask, mode mask, short) at every change
        self.overlaps = []      # times with two enables high
        self.codes = []

    def code(self):
        c = ADC.code(self.bus.v)
        self.codes.append(c)
        return c, 0

    def real(self, t_ps):
        """Real (uncompressed) time, s, of simulator time ``t_ps``."""
        return (t_ps - self.t0) * 1e-12 * S

    async def start(self):
        dut = self.dut
        self.gb = Bench(dut, clk="clk_ground", rst="rst_ground", period_ps=PERIOD_PS)
        self.pb = Bench(dut, clk="clk_platform", rst="rst_platform", period_ps=PERIOD_PS + 2)
        cocotb.start_soon(self.pb.start())
        await self.gb.start()
        # the scenario's t = 0: the ground design (its selector) out of reset
        self.t0 = self.gb.t0
        self.beam = None
        if MANIPULATOR is not None:
            self.beam = BeamLink(self, MANIPULATOR, CLK_HZ, S)
            self.beam.start()
        cocotb.start_soon(self.watch())

    def masks(self):
        en = sum(int(h.value) << i for i, h in enumerate(self.enable))
        mode = sum(int(h.value) << i for i, h in enumerate(self.mode))
        return en, mode, int(self.short.value)

    async def watch(self):
        """Every change of an enable, mode or short pin, read once settled."""
        pins = self.enable + self.mode + [self.short]
        await ReadOnly()
        self.events.append((get_sim_time("ps"), *self.masks()))
        await Timer(1, unit="ps")
        while True:
            await First(*[p.value_change for p in pins])
            await ReadOnly()
            t = get_sim_time("ps")
            en, mode, short = self.masks()
            self.events.append((t, en, mode, short))
            if en & (en - 1):
                self.overlaps.append(t)
            await Timer(1, unit="ps")

    async def integrate(self):
        """The bus, one real sample per step: primary and short from the pins."""
        progress = open(P["progress"], "a", buffering=1) if P.get("progress") else None
        plant, bus = self.plant, self.bus
        tick = max(1, self.samples // 20)
        for i in range(self.samples):
            wait = self.t0 + i * self.step_ps + 1 - get_sim_time("ps")
            if wait > 0:
                await Timer(wait, unit="ps")
            en = sum(int(h.value) << c for c, h in enumerate(self.enable))
            active = en.bit_length() - 1 if en else -1
            k = plant.coupling(i, active) if active >= 0 else 0.0
            load = plant.load(i) if self.beam is None else self.beam.load(i)
            bus.step(active, k, int(self.short.value), load)
            if progress is not None and i % tick == 0:
                progress.write(f"{i} {self.samples}\n")
        if progress is not None:
            progress.write(f"{self.samples} {self.samples}\n")
            progress.close()


def transitions(times, active):
    """``(time, from, to)`` at each change of the primary in use (-1: none)."""
    out = []
    for t, a, b in zip(times[1:], active[:-1], active[1:]):
        if a != b:
            out.append((float(t), int(a), int(b)))
    return out


def dead_windows(active, v):
    """``(v at the start, minimum)`` over each stretch with no primary after one was on."""
    out = []
    a = np.asarray(active)
    off = np.nonzero((a[:-1] >= 0) & (a[1:] < 0))[0]
    for i in off:
        on = np.nonzero(a[i + 1:] >= 0)[0]
        j = i + 1 + (on[0] if len(on) else len(a) - i - 2)
        out.append((float(v[i]), float(np.min(v[i:j + 1]))))
    return out


class Checks:
    """Every check of a run: the failed ones' messages, all reported at once."""

    def __init__(self):
        self.failed = []

    def __call__(self, ok, message):
        if not ok:
            self.failed.append(message)
        return ok


def analyse(lv, writes, config, check):
    """Every check of the run (failures to ``check``); returns the figures."""
    s, host = lv.scenario, lv.host
    dt = s.dt
    dead_cycles = int(round(DEAD_TIME * CLK_HZ))
    # --- the primaries, from the recorded pins (real time, s)
    ev = lv.events
    pin_changes = []
    prev = ev[0][1]
    for t, en, _, _ in ev[1:]:
        if en != prev:
            a = prev.bit_length() - 1 if prev else -1
            b = en.bit_length() - 1 if en else -1
            pin_changes.append((lv.real(t), a, b))
            prev = en
    # the host's: the primary of sample i is on from its start, i dt
    n = lv.samples
    host_v, host_active = host.bus.v[:n], host.bus.active[:n]
    host_changes = transitions(host.bus.t[:n] - dt, host_active)
    ref_changes = transitions(lv.reference.bus.t[:n] - dt, lv.reference.bus.active[:n])
    check([(a, b) for _, a, b in pin_changes] == [(a, b) for _, a, b in host_changes],
          f"primaries switched {pin_changes}, host scenario {host_changes}")
    # --- how old the selector's position can be: each write samples the
    # trajectory at its start and takes effect at its end
    w = np.array(writes)                     # (t sampled, t done) real s, code
    age = float(np.max(w[1:, 1] - w[:-1, 0]))        # a write's sample to the next one's end
    lag_bound = age + 2 * dt
    handovers = []
    for (tb, a, b), (th, _, _), (tr, _, _) in zip(pin_changes, host_changes, ref_changes):
        kind = "off" if b < 0 else "on"
        delta = tb - th
        # host_s: the host models on the bench's trajectory; reference_s: on
        # the scenario's profile (the same unless ``trajectory`` is given)
        handovers.append({"kind": kind, "from": a, "to": b, "host_s": th, "bench_s": tb,
                          "delta_ms": delta * 1e3, "reference_s": tr,
                          "host_lag_ms": (th - tr) * 1e3, "delta_reference_ms": (tb - tr) * 1e3})
    for h_prev, h in zip(handovers, handovers[1:]):
        if h["kind"] == "off":
            check(-2 * dt <= h["delta_ms"] * 1e-3 <= lag_bound,
                  f"hand-over off at {h['bench_s']:.5f} s, host {h['host_s']:.5f} s "
                  f"(lag bound {lag_bound * 1e3:.2f} ms)")
        else:
            gap = h["bench_s"] - h_prev["bench_s"]
            check(abs(gap - s.dead_time) <= 2 * S / CLK_HZ + 1e-9,
                  f"primary {h['to']} on {gap * 1e3:.4f} ms after the last off, "
                  f"dead time {s.dead_time * 1e3} ms")
            h["dead_time_ms"] = gap * 1e3
    # --- the relays: a coil's mode leads its enable rising and lags it falling by the relay time
    relay = []
    cycle = PERIOD_PS * 1e-12 * S                     # one ground cycle in real time
    for k in range(1, len(ev)):
        t, en, _, _ = ev[k]
        en0 = ev[k - 1][1]
        if en == en0:
            continue
        rising = en & ~en0
        bit = rising or (en0 & ~en)
        if rising:                                    # the mode has been high since ev[j]
            j = k
            while j > 0 and ev[j - 1][2] & bit:
                j -= 1
            lead = lv.real(t) - lv.real(ev[j][0])
        else:                                         # and goes low at ev[j]
            j = k
            while j < len(ev) and ev[j][2] & bit:
                j += 1
            if not check(j < len(ev), f"mode {bit:#x} still high at the end of the run"):
                continue
            lead = lv.real(ev[j][0]) - lv.real(t)
        relay.append(lead * 1e3)
        check(abs(lead - s.relay_time) <= 2 * cycle,
              f"coil mask {bit:#x}: mode {'leads' if rising else 'lags'} its enable by "
              f"{lead * 1e3:.4f} ms, relay time {s.relay_time * 1e3} ms")
    first = handovers[0]
    check(first["kind"] == "on" and abs(first["delta_ms"]) <= 2 * dt * 1e3,
          f"start-up: {first}")
    # --- the bus
    v = np.array(lv.bus.trace["v"])
    act = np.array(lv.bus.trace["active"])
    drops = dead_windows(act, v)
    host_drops = dead_windows(host_active, host_v)
    v_min, host_min = float(v.min()), float(host_v.min())
    check(not lv.overlaps, f"two primaries enabled at once at {lv.overlaps[:5]} ps")
    check(v_min >= s.v_limit, f"bus at {v_min:.3f} V, below the {s.v_limit} V limit")
    check(config["dead_time"] == dead_cycles,
          f"the driver reads a dead time of {config['dead_time']} cycles, the build's {dead_cycles}")
    check(not lv.adc.errors, f"ADC timing: {lv.adc.errors[:3]}")
    # The energy the loads take in a dead window is the scenario's loads
    # summed over it: over the host's 30 ms window moved by the lag measured
    # above (the bench reads the pins on the 50 us grid: the shift rounded
    # either way, one sample more or not). The hysteresis phase does not move
    # it. The minimum also depends on where in the band the hand-over began:
    # its range is that of a start anywhere in the band with any lag up to
    # lag_bound.
    # with the manipulator over the link, the loads the platform's currents made
    loads = lv.plant.loads if lv.beam is None else np.array(lv.bus.trace["p_load"])
    window = int(round(s.dead_time / dt))
    energy = [0.5 * s.capacitance * (a * a - b * b) for a, b in drops]
    host_energy = [0.5 * s.capacitance * (a * a - b * b) for a, b in host_drops]
    check(len(drops) == len(host_drops), f"dead windows {drops}, host scenario {host_drops}")
    offs = [h for h in handovers if h["kind"] == "off"]
    spans = []
    for (i0, _), (_, b_min), e_bench, h in zip(host.dead_windows, drops, energy, offs):
        shifts = range(i0 - 2, min(n - window, i0 + int(np.ceil(lag_bound / dt))) + 1)
        if not shifts:                                # a run cut short (``until_s``)
            continue
        e = [float(np.sum(loads[j:j + window]) * dt) for j in shifts]
        v_lo = float(np.sqrt(s.v_low ** 2 - 2 * max(e) / s.capacitance))
        v_hi = float(np.sqrt(s.v_high ** 2 - 2 * min(e) / s.capacitance))
        lag = h["delta_ms"] * 1e-3 / dt
        at = [float(np.sum(loads[i0 + j:i0 + j + w]) * dt)
              for j in {int(np.floor(lag)), int(np.ceil(lag))} for w in (window, window + 1)]
        spans.append({"energy_at_lag_j": [min(at), max(at)], "energy_any_lag_j": [min(e), max(e)],
                      "min_v": [v_lo, v_hi]})
        check(min(at) - 1e-9 <= e_bench <= max(at) + 1e-9,
              f"the loads took {e_bench:.4f} J in a dead window, the same loads "
              f"{min(at):.4f}..{max(at):.4f} J over the host's window moved by the lag")
        check(v_lo <= b_min <= v_hi,
              f"hand-over minimum {b_min:.3f} V, the host model's range {v_lo:.3f}..{v_hi:.3f} V")
    short = np.array(lv.bus.trace["short"], int)
    runs = np.diff(np.nonzero(np.diff(short))[0]) * dt
    return {
        "handovers": handovers,
        "relay_lead_ms": relay,
        "position_age_max_ms": age * 1e3,
        "lag_bound_ms": lag_bound * 1e3,
        "writes": len(writes),
        "write_interval_ms": {"mean": float(np.mean(np.diff(w[:, 1]))) * 1e3,
                              "max": float(np.max(np.diff(w[:, 1]))) * 1e3},
        "min_bus_v": v_min, "host_min_bus_v": host_min,
        "reference_min_bus_v": float(np.min(lv.reference.bus.v[:n])),
        "reference_handover_drops_v": [(round(a, 3), round(b, 3))
                                       for a, b in dead_windows(lv.reference.bus.active[:n],
                                                                lv.reference.bus.v[:n])],
        "handover_ranges": spans,
        "handover_drops_v": [(round(a, 3), round(b, 3)) for a, b in drops],
        "host_handover_drops_v": [(round(a, 3), round(b, 3)) for a, b in host_drops],
        "deadtime_energy_j": energy, "host_deadtime_energy_j": host_energy,
        "overlaps": len(lv.overlaps), "pin_events": len(ev),
        "switch_changes": int(np.count_nonzero(np.diff(short))),
        "host_switch_changes": int(np.count_nonzero(np.diff(host.bus.short.astype(int)))),
        "shortest_switch_interval_ms": float(runs.min()) * 1e3 if len(runs) else None,
        "conversions": len(lv.codes),
        "dead_time_cycles": config["dead_time"],
        # every 20th sample (1 ms), for a figure: real time s, bench and host bus V, primary
        "trace": {"t_s": [round(i * dt, 6) for i in range(0, n, 20)],
                  "v": [round(float(x), 4) for x in v[::20]],
                  "host_v": [round(float(x), 4) for x in host_v[::20]],
                  "active": [int(x) for x in act[::20]],
                  "host_active": [int(x) for x in host_active[::20]]},
    }


@cocotb.test()
async def levels(dut):
    """The long-stroke scenario, compressed: every check of :func:`analyse`, figures to ``result``."""
    wall = time.monotonic()
    lv = Levels(dut)
    await lv.start()
    duration = lv.duration

    def move(transport):
        """The driver, as a PC would: the platform position, written as it moves."""
        d = Driver(transport)
        config = d.config()
        if lv.beam is not None:
            # the SPI frame's payload, one downlink packet per frame
            d.configure(free_running=False, source="spi")
            config["configured_us"] = (transport.clock() * 1e12 - lv.t0) * 1e-6
        writes = []
        while True:
            t = lv.real(transport.clock() * 1e12)
            if t >= duration:
                break
            d.selector_position(position_code(lv.plant.position(t), lv.scenario.lsb), 0)
            writes.append((t, lv.real(transport.clock() * 1e12)))
        return config, writes

    integrate = cocotb.start_soon(lv.integrate())
    config, writes = await bridge(move)(lv.transport)
    await integrate
    check = Checks()
    r = analyse(lv, writes, config, check)
    if lv.beam is not None:
        first = lv.beam.first_ps * 1e-6
        check(config["configured_us"] < first,
              f"the driver configured the link at {config['configured_us']:.1f} us, "
              f"after the first frame at {first:.1f} us")
        r["manipulator"] = lv.beam.analyse(
            check, timeout_cycles(CLK_HZ, lv.beam.bit_rate, 8) * lv.pb.period_ps)
        r["configured_us"] = config["configured_us"]
    result = {"compression": S, "clk_hz": CLK_HZ,
              "selector_times_s": [DEAD_TIME, RELAY_TIME],
              "adc_sample_period": ADC_PERIOD, "baud": BAUD, "adc_sample_real_us": ADC_PERIOD / CLK_HZ * S * 1e6,
              "duration_s": duration, "sim_ms": (get_sim_time("ps") - lv.t0) * 1e-9,
              "v_limit": lv.scenario.v_limit, "trajectory": P.get("trajectory"),
              "wall_s": time.monotonic() - wall, **r, "failed": check.failed}
    figures(dut, **result)
    if P.get("result"):
        with open(P["result"], "w") as fh:
            json.dump(result, fh, indent=1, sort_keys=True)
    assert not check.failed, "\n".join(check.failed)
