"""The long-stroke scenario of thesis ch. 7.5.3 on the models.

The planar actuator carries the platform from x = 5 mm to x = 41.5 mm and back
(figs. 7.22, 7.29), so the secondary passes from primary 86 to its neighbour
and back: two hand-overs at 13 mm and 12 mm with a 30 ms dead time. Meanwhile
the manipulator beam moves continuously between three points; the first
hand-over falls on the beam's peak acceleration, the second on a constant-speed
stretch, as in the measurement (58 V -> 55 V and 58 V -> 57 V).

Every number the thesis does not give is an assumption listed in
:class:`Scenario` and in docs/cpt.md (beam stroke and speed, amplifier idle
power, coupling map, relay time). One is calibrated to the measurement: the
motor phase resistance makes the loads take, in the first hand-over's dead
window, the energy the measured 58 V -> 55 V drop on 10 mF implies, so that
drop is no independent check of the model (the second hand-over and the mean
load are).

The primary in use comes from the bit-exact selector model
(:class:`host.cpt.selector.PrimarySelector`) clocked once per bus sample; the
bus from :func:`host.cpt.bus.simulate_bus` with the prototype's
:class:`host.cpt.bus.Receiver`.
"""

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import brentq

from contract.checks import check_bool, check_int, check_real, is_real

from .buffer import BufferController
from .bus import buffer_switch, min_capacitance_constant_load, prototype_receiver, simulate_bus
from .circuit import check_coupling
from .selector import PrimarySelector, position_code, thesis_layout

__all__ = ["BeamMove", "Scenario", "ScenarioResult", "run", "default_receiver", "min_capacitance",
           "worst_case_capacitance", "motor_power", "coupling_map", "HANDOVER_X", "PITCH"]

#: Platform x (m) of the boundary between coil 86 and its right-hand neighbour (ch. 7.5.3).
HANDOVER_X = 12.5e-3
#: Coil grid pitch (m): the coils are 53.33 mm apart (ch. 7.2), 160 mm / 3.
PITCH = 160e-3 / 3
#: Shortest and longest bus sample (s): below 10 us a run takes minutes.
DT_RANGE = (10e-6, 1e-3)


@dataclass(frozen=True)
class BeamMove:
    """Point-to-point move with smooth acceleration and a constant-speed stretch.

    Acceleration ``a_peak sin(pi t / Ta)`` for ``Ta = pi v / (2 a_peak)``,
    coast at ``v``, then the mirror image: continuous acceleration, as the
    thesis' third-order references.

    Parameters
    ----------
    distance : float, m (signed)
    speed : float, m/s
    accel : float, m/s^2
    """

    distance: float
    speed: float
    accel: float

    def __post_init__(self):
        check_real(self.distance, "Move distance")
        check_real(self.speed, "Beam speed", minimum=0, above=True)
        check_real(self.accel, "Beam acceleration", minimum=0, above=True)
        need = self.speed * self.ramp
        if abs(self.distance) < need:
            raise ValueError(f"Move distance must be at least {need:.4g} m in size at "
                             f"{self.speed:g} m/s and {self.accel:g} m/s^2, not {self.distance!r}")

    @property
    def ramp(self):
        """Duration of each acceleration ramp, s."""
        return math.pi * self.speed / (2 * self.accel)

    @property
    def coast(self):
        """Duration of the constant-speed stretch, s."""
        return max(abs(self.distance) / self.speed - self.ramp, 0.0)

    @property
    def duration(self):
        return 2 * self.ramp + self.coast

    def at(self, t):
        """``(position, velocity, acceleration)`` at ``t`` s into the move."""
        t = check_real(t, "Time")
        s = 1.0 if self.distance >= 0 else -1.0
        ta, tc, a, v = self.ramp, self.coast, self.accel, self.speed
        w = math.pi / ta
        if t <= 0:
            return 0.0, 0.0, 0.0
        if t < ta:
            return s * a / w * (t - math.sin(w * t) / w), s * a / w * (1 - math.cos(w * t)), \
                s * a * math.sin(w * t)
        x_ramp = v * ta / 2
        if t < ta + tc:
            return s * (x_ramp + v * (t - ta)), s * v, 0.0
        if t < 2 * ta + tc:
            u = t - ta - tc
            return s * (x_ramp + v * tc + v * u - a / w * (u - math.sin(w * u) / w)), \
                s * (v - a / w * (1 - math.cos(w * u))), -s * a * math.sin(w * u)
        return self.distance, 0.0, 0.0


@dataclass(frozen=True)
class Scenario:
    """Parameters of the long-stroke study; defaults follow ch. 7.5.3.

    Attributes (thesis value, "assumed" or "calibrated")
    ----------------------------------------------------
    capacitance : 10 mF.  v_low, v_high : 57.5 V, 58.5 V.  v_start : 58 V.
    electronics : 5 W constant.  dead_time : 30 ms (3 bus samples up to half
    a stroke).  dead_zone : 1 mm.
    x_start, x_end : 5 mm, 41.5 mm.  platform_time : 0.6 s per stroke (assumed).
    beam_mass : 1.5 kg.  beam_accel : 10 m/s^2.  motor_constant : 8.1 N/A
    (two linear motors share the force).  beam_points : 0, 0.15, 0.30 m
    (assumed).  beam_speed : 0.5 m/s (assumed).  beam_dwell : 0.05 s (assumed).
    phase_resistance : 22.6 ohm (calibrated: the loads then take 1.695 J in
    the first hand-over's 30 ms, C (58^2 - 55^2) / 2 on 10 mF, the energy of
    the measured 58 V -> 55 V drop; 12 ohm, the earlier assumption, gave
    1.171 J, a 2.06 V drop).  amplifier_idle : 10 W for the three
    drives (assumed; the thesis' 20 W continuous output less the 5 W
    electronics and the motion).  regen : 0 (assumed: braking energy is burnt
    in the drives, "decelerations require less power").
    k_centre : 0.22, k_variation : 0.12: :func:`coupling_map`, 0.22 with the
    coil centres aligned falling by 12 % (0.194) at the workspace corner
    (assumed; ch. 4.4 gives 0.22 as the highest coupling obtainable at the
    corner, ch. 8.2 under 12 % variation and a mean above 0.2).
    relay_time : 5 ms (assumed), the selector's mode lead (clipped to just under
    half the dead time, the most the selector allows).
    drawn_power : 140 W (ch. 7.5.3 peak input) sizes the source.
    v_limit : 53.1 V, the motor amplifiers' limit (assumed: ch. 3.4's
    "ca. 10 %" below 59 V); below ``v_low``.
    dt : 50 us bus sample (10 us..1 ms, at most a third of the dead time).
    buffer_model : False: an ideal comparator switches the secondary; True:
    the buffer controller's bit-exact model does, fed one 12-bit ADC word per
    bus sample (default divider and reference, minimum on/off one sample).
    """

    capacitance: float = 10e-3
    v_low: float = 57.5
    v_high: float = 58.5
    v_start: float = 58.0
    electronics: float = 5.0
    dead_time: float = 30e-3
    dead_zone: float = 1e-3
    relay_time: float = 5e-3
    x_start: float = 5e-3
    x_end: float = 41.5e-3
    platform_time: float = 0.6
    beam_mass: float = 1.5
    beam_accel: float = 10.0
    beam_speed: float = 0.5
    beam_points: tuple = (0.0, 0.15, 0.30)
    beam_dwell: float = 0.05
    motor_constant: float = 8.1
    motors: int = 2
    phase_resistance: float = 22.6
    amplifier_idle: float = 10.0
    regen: float = 0.0
    k_centre: float = 0.22
    k_variation: float = 0.12
    drawn_power: float = 140.0
    v_limit: float = 53.1
    dt: float = 50e-6
    lsb: float = 1e-6
    buffer_model: bool = False

    def __post_init__(self):
        pos = dict(minimum=0, above=True)
        nonneg = dict(minimum=0)
        check_real(self.capacitance, "Capacitance", **pos)
        check_real(self.v_low, "Lower threshold", **pos)
        check_real(self.v_high, "Upper threshold", minimum=self.v_low, above=True)
        check_real(self.v_limit, "Amplifier voltage limit", minimum=0)
        if not self.v_limit < self.v_low:
            raise ValueError(f"Amplifier voltage limit must be below the lower threshold "
                             f"{self.v_low:g} V, not {self.v_limit!r}")
        check_real(self.v_start, "Start voltage", minimum=self.v_limit, above=True)
        check_real(self.electronics, "Electronics power", **nonneg)
        check_real(self.dt, "Bus sample", minimum=DT_RANGE[0], maximum=DT_RANGE[1])
        check_real(self.dead_time, "Dead time", minimum=0, above=True)
        if not self.dead_time >= 3 * self.dt:
            raise ValueError(f"Dead time must be at least 3 bus samples ({3 * self.dt:g} s at "
                             f"{self.dt:g} s), not {self.dead_time!r}")
        check_real(self.dead_zone, "Dead zone", **nonneg)
        check_real(self.relay_time, "Relay time", **nonneg)
        check_real(self.x_start, "Stroke start")
        check_real(self.x_end, "Stroke end")
        if not self.x_start < HANDOVER_X - self.dead_zone / 2 <= HANDOVER_X + self.dead_zone / 2 \
                < self.x_end:
            raise ValueError(f"The stroke must cross the hand-over at 12.5 mm +- half the dead zone, "
                             f"not {self.x_start!r} m to {self.x_end!r} m")
        check_real(self.platform_time, "Platform stroke time", **pos)
        if not self.dead_time <= self.platform_time / 2:
            # Longer, and a dead window runs into the next hand-over or past
            # the end of the run: the scenario no longer measures one hand-over.
            raise ValueError(f"Dead time must be at most half a platform stroke "
                             f"({self.platform_time / 2:g} s), not {self.dead_time!r}")
        check_real(self.beam_mass, "Beam mass", **pos)
        check_real(self.beam_dwell, "Beam dwell", **nonneg)
        if not isinstance(self.beam_points, tuple) or len(self.beam_points) < 2 \
                or not all(is_real(x) for x in self.beam_points):
            raise TypeError(f"Beam points must be a tuple of at least 2 numbers, "
                            f"not {self.beam_points!r}")
        for a, b in zip(self.beam_points, self.beam_points[1:]):
            BeamMove(b - a, self.beam_speed, self.beam_accel)
        check_real(self.motor_constant, "Motor constant", **pos)
        check_int(self.motors, "Motors", minimum=1)
        check_real(self.phase_resistance, "Phase resistance", **nonneg)
        check_real(self.amplifier_idle, "Amplifier idle power", **nonneg)
        check_real(self.regen, "Regeneration", minimum=0, maximum=1)
        check_coupling(self.k_centre, "Coupling at the centre", positive=True)
        check_coupling(self.k_variation, "Coupling variation")
        check_real(self.drawn_power, "Drawn power", **pos)
        check_real(self.lsb, "Position LSB", **pos)
        check_bool(self.buffer_model, "Buffer model")
        if self.buffer_model:
            # Its thresholds must fall on distinct ADC codes: check them now, not mid-run.
            _buffer_controller(self)

    def with_(self, **changes):
        """A copy with some fields changed (checked again)."""
        return replace(self, **changes)

    @property
    def dead_cycles(self):
        """Dead time in bus samples (the selector's ``dead_time``)."""
        return int(round(self.dead_time / self.dt))

    @property
    def mode_lead(self):
        """Relay time in bus samples, at least 1 and at most ``(dead_cycles - 1) // 2``."""
        return max(1, min(int(round(self.relay_time / self.dt)), (self.dead_cycles - 1) // 2))


def _buffer_controller(s):
    return BufferController(v_low=s.v_low, v_high=s.v_high, min_on=1, min_off=1, timeout=1 << 20)


def coupling_map(scenario, dx, dy):
    """Coupling between the secondary and the primary whose centre is ``(dx, dy)`` m away.

    ``k = k_centre (1 - k_variation (r / r_corner)^2)`` with ``r_corner``
    the distance to the corner of the workspace, half a coil pitch along both
    axes (26.7 mm; ch. 4.4's diagonal runs to 27 mm): ``k_centre`` with the
    centres aligned, ``k_centre (1 - k_variation)`` at the corner and beyond.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"Scenario must be a Scenario, not {scenario!r}")
    return _coupling(scenario, check_real(dx, "Offset x"), check_real(dy, "Offset y"))


def _coupling(scenario, dx, dy):
    q = min(math.hypot(dx, dy) / math.hypot(PITCH / 2, PITCH / 2), 1.0)
    return scenario.k_centre * (1 - scenario.k_variation * q * q)


@dataclass
class ScenarioResult:
    """Traces and summary of :func:`run`."""

    scenario: Scenario
    t: np.ndarray
    x: np.ndarray
    beam_accel: np.ndarray
    bus: object
    handovers: list = field(default_factory=list)
    dead_windows: list = field(default_factory=list)

    def deadtime_energy(self):
        """Energy (J) the loads take during each hand-over (nothing received)."""
        b = self.bus
        return [float(np.sum(b.p_load[i:j]) * b.dt) for i, j in self.dead_windows]

    def min_capacitance(self):
        """Smallest capacitor (F) for which every hand-over of this trajectory,
        even one that begins at the lower threshold (the worst phase of the
        hysteresis), ends above ``v_limit``: ``2 E / (v_low^2 - v_limit^2)``
        with ``E`` the largest :meth:`deadtime_energy`. The loads do not
        depend on the capacitor, so this needs no search."""
        s = self.scenario
        energy = max(self.deadtime_energy(), default=0.0)
        return 2.0 * energy / (s.v_low ** 2 - s.v_limit ** 2)

    def summary(self):
        """Energy drawn, efficiency, minimum bus voltage and the hand-over drops."""
        b, s = self.bus, self.scenario
        e_drawn = b.energy("p_drawn")
        e_rx = b.energy("p_rx")
        e_load = b.energy("p_load")
        stored = 0.5 * s.capacitance * (b.v[-1] ** 2 - s.v_start ** 2)
        return {
            "duration_s": float(self.t[-1]),
            "energy_drawn_j": e_drawn,
            "energy_received_j": e_rx,
            "energy_used_j": e_load,
            "efficiency": (e_load + stored) / e_drawn if e_drawn else 0.0,
            "transfer_efficiency": e_rx / e_drawn if e_drawn else 0.0,
            "mean_drawn_w": e_drawn / self.t[-1],
            "peak_drawn_w": float(np.max(b.p_drawn)),
            "mean_load_w": e_load / self.t[-1],
            "peak_load_w": float(np.max(b.p_load)),
            "min_bus_v": float(np.min(b.v)),
            "handover_drops_v": [(round(v0, 3), round(v1, 3)) for v0, v1 in self.handovers],
        }


def _beam_schedule(s):
    """``(start, move)`` list cycling 0 -> 1 -> 2 -> 1 -> 0 ... through the points."""
    pts = list(s.beam_points)
    order = pts + pts[-2:0:-1]
    moves = []
    for a, b in zip(order, order[1:] + order[:1]):
        if b != a:
            moves.append((a, BeamMove(b - a, s.beam_speed, s.beam_accel)))
    return moves


class _Beam:
    def __init__(self, s, offset):
        self.moves = _beam_schedule(s)
        self.cycle = sum(m.duration + s.beam_dwell for _, m in self.moves)
        self.dwell = s.beam_dwell
        self.offset = offset
        self.durations = [m.duration for _, m in self.moves]

    def at(self, t):
        u = (t - self.offset) % self.cycle
        for (x0, m), duration in zip(self.moves, self.durations):
            if u < duration:
                x, v, a = m.at(u)
                return x0 + x, v, a
            u -= duration
            if u < self.dwell:
                return x0 + m.distance, 0.0, 0.0
            u -= self.dwell
        x0, m = self.moves[-1]
        return x0 + m.distance, 0.0, 0.0

    def first_move(self):
        return self.moves[0][1]


def motor_power(s, v, a):
    """Power the motor drives take from the bus at beam speed ``v``, accel. ``a``, W."""
    if not isinstance(s, Scenario):
        raise TypeError(f"Scenario must be a Scenario, not {s!r}")
    return _motor_power(s, check_real(v, "Beam speed"), check_real(a, "Beam acceleration"))


def _motor_power(s, v, a):
    force = s.beam_mass * a
    current = abs(force) / (s.motors * s.motor_constant)     # amplitude per motor
    copper = s.motors * 1.5 * s.phase_resistance * current ** 2
    mech = force * v
    return s.amplifier_idle + copper + (mech if mech >= 0 else s.regen * mech)


def _platform(s, t0, x0, x1):
    d, tm = x1 - x0, s.platform_time

    def x(t):
        u = min(max((t - t0) / tm, 0.0), 1.0)
        return x0 + d * (u - math.sin(2 * math.pi * u) / (2 * math.pi))
    return x


def run(scenario=None, receiver=None):
    """Run the long-stroke scenario; returns :class:`ScenarioResult`.

    Parameters
    ----------
    scenario : Scenario or None
        ``None``: the defaults.
    receiver : callable or None
        ``receiver(v, k, shorted) -> (p_rx, p_drawn)``, as
        :class:`host.cpt.bus.Receiver`; ``None``: :func:`default_receiver`.
    """
    s = _scenario(scenario)
    if receiver is not None and not callable(receiver):
        raise TypeError(f"Receiver must be a callable or None, not {receiver!r}")
    receiver = receiver or default_receiver(s)
    layout = thesis_layout(lsb=s.lsb)
    zone = 2 * int(round(s.dead_zone / s.lsb / 2))
    selector = PrimarySelector(layout, zone, s.dead_cycles, s.mode_lead)

    # Timing: the first crossing (13 mm going right) on the beam's peak
    # acceleration, the second (12 mm going left) mid-way through a coast.
    settle = 0.3                                   # bus and selector settle first
    right = _platform(s, 0.0, s.x_start, s.x_end)
    t_cross1 = brentq(lambda t: right(t) - (HANDOVER_X + s.dead_zone / 2), 0.0, s.platform_time)
    first = _beam_schedule(s)[0][1]
    beam_offset = settle + 0.2 - first.ramp / 2    # beam peak acceleration at settle + 0.2 s
    t_move1 = settle + 0.2 - t_cross1
    beam = _Beam(s, beam_offset)
    # Second stroke: its crossing goes to the middle of the first constant-speed
    # stretch of the beam that starts 0.3 s or more after the first stroke ends.
    moves = beam.moves
    t = beam_offset
    starts = []
    for _, m in moves * 3:
        starts.append((t, m))
        t += m.duration + beam.dwell
    coast_mid = [st + m.ramp + m.coast / 2 for st, m in starts if m.coast > 0.05]
    t_target = next((c for c in coast_mid if c > t_move1 + s.platform_time + 0.3), None)
    if t_target is None:
        raise ValueError("The beam schedule must have a constant-speed stretch of over 50 ms "
                         f"for the second hand-over, not {s.beam_points!r} at {s.beam_speed!r} m/s")
    left = _platform(s, 0.0, s.x_end, s.x_start)
    t_cross2 = brentq(lambda t: left(t) - (HANDOVER_X - s.dead_zone / 2), 0.0, s.platform_time)
    t_move2 = t_target - t_cross2
    duration = t_move2 + s.platform_time + 0.3
    fwd = _platform(s, t_move1, s.x_start, s.x_end)
    back = _platform(s, t_move2, s.x_end, s.x_start)

    def x_of(t):
        return fwd(t) if t < t_move2 else back(t)

    n = int(round(duration / s.dt))
    ts = np.arange(n) * s.dt
    xs = np.array([x_of(t) for t in ts])
    beam_state = np.array([beam.at(t) for t in ts])
    loads = s.electronics + np.array([_motor_power(s, v, a) for _, v, a in beam_state])
    codes = [position_code(x, s.lsb) for x in xs]
    active = np.full(n, -1, dtype=int)
    for i in range(n):
        en, _ = selector.step(True, codes[i], 0)
        active[i] = en.bit_length() - 1 if en else -1

    centres = [((r[0] + r[1]) / 2 * s.lsb, (r[2] + r[3]) / 2 * s.lsb) for r in layout]

    def coupling(t, idx):
        i = min(int(round(t / s.dt)), n - 1)
        cx, cy = centres[idx]
        return _coupling(s, xs[i] - cx, 0.0 - cy)

    switch = buffer_switch(_buffer_controller(s)) if s.buffer_model else None
    bus = simulate_bus(duration, s.dt, lambda t: loads[min(int(round(t / s.dt)), n - 1)],
                       capacitance=s.capacitance, v0=s.v_start, v_low=s.v_low, v_high=s.v_high,
                       receiver=receiver, primary=lambda i, t: int(active[min(i, n - 1)]),
                       coupling=coupling, switch=switch)
    handovers = []
    windows = []
    off = np.nonzero((active[:-1] >= 0) & (active[1:] < 0))[0]
    for i in off:
        on = np.nonzero(active[i + 1:] >= 0)[0]
        j = i + 1 + (on[0] if len(on) else n - i - 2)
        handovers.append((float(bus.v[i]), float(np.min(bus.v[i:j + 1]))))
        windows.append((int(i + 1), int(j)))
    return ScenarioResult(s, bus.t, xs, beam_state[:, 2], bus, handovers, windows)


def _scenario(scenario):
    if scenario is None:
        return Scenario()
    if not isinstance(scenario, Scenario):
        raise TypeError(f"Scenario must be a Scenario or None, not {scenario!r}")
    return scenario


def default_receiver(scenario=None):
    """The prototype receiver sized as :func:`run` sizes it for ``scenario``."""
    s = _scenario(scenario)
    return prototype_receiver(s.drawn_power, s.k_centre, s.v_start)


def min_capacitance(scenario=None, receiver=None, rel_tol=0.01, lo=1e-4, hi=0.2):
    """Smallest buffer capacitor (F) keeping the simulated bus above ``v_limit``.

    Geometric bisection over full scenario runs. The bus voltage at which a
    hand-over begins depends on where the hysteresis cycle happens to be, which
    shifts with the capacitor, so this is the answer for the simulated phase;
    :meth:`ScenarioResult.min_capacitance` is the bound for the worst phase.

    Parameters
    ----------
    rel_tol : float
        Stop when ``hi / lo <= 1 + rel_tol``.
    lo, hi : float, F
        Search interval; ``inf`` if even ``hi`` fails, ``lo`` if it passes.
    """
    s = _scenario(scenario)
    rel_tol = check_real(rel_tol, "Relative tolerance", minimum=0, above=True)
    lo = check_real(lo, "Lowest capacitor", minimum=0, above=True)
    hi = check_real(hi, "Highest capacitor", minimum=lo, above=True)
    receiver = receiver or default_receiver(s)

    def ok(c):
        return run(s.with_(capacitance=c), receiver).summary()["min_bus_v"] >= s.v_limit

    if not ok(hi):
        return math.inf
    if ok(lo):
        return lo
    while hi / lo > 1 + rel_tol:
        mid = math.sqrt(lo * hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def worst_case_capacitance(scenario=None):
    """Closed-form bound: the scenario's peak load held through a whole dead
    time that starts at the lower threshold, F."""
    s = _scenario(scenario)
    peak = s.electronics + motor_power(s, s.beam_speed, s.beam_accel)
    return min_capacitance_constant_load(peak, s.dead_time, s.v_low, s.v_limit)
