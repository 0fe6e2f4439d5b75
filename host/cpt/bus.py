"""The platform's DC bus: buffer capacitor, hysteresis, shorting switch, loads.

Energy balance of the buffer capacitor (thesis ch. 3.4, 7.5):
``d(C V^2 / 2)/dt = P_received - P_load``. The bus is sampled every ``dt``
like the buffer controller samples it; powers are held over a sample (zero
order hold), so each step's energy update ``E += (P_rx - P_load) dt`` is the
exact integral of the held powers, and ``V = sqrt(2 E / C)``. The tests hold
the result against the closed form ``V(t) = sqrt(V0^2 - 2 P t / C)``.

What the secondary delivers comes from the circuit, not from a constant: a
diode bridge into the stiff bus loads the tuned secondary with
``RL = 8 / pi^2 * V_bus / I_dc``, so
the received and drawn powers follow from eqs. 3.2-3.5 for the bus voltage,
the coupling and the source voltage (:class:`Receiver`). Shorting the
secondary sets ``RL = 0``: nothing reaches the bus, and the source still draws
the small power the shorted secondary and the primary dissipate.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from contract.checks import check_bool, check_choice, check_real

from .buffer import BufferController
from .circuit import Coil, SeriesSeries, check_coupling

__all__ = ["operating_point", "Receiver", "prototype_receiver", "BusResult", "simulate_bus",
           "buffer_switch", "bus_after_dead_time",
           "min_capacitance_constant_load"]

_FUND = 2 * math.sqrt(2) / math.pi   # RMS fundamental of a unit square / mean of a rectified unit sine


def operating_point(circuit, supply_rms, bus_voltage, coupling):
    """``(P_received, P_drawn)`` (W) of a CPT charging a stiff bus through a bridge.

    Solves ``|I2(RL)| RL = (2 sqrt(2) / pi) V_bus`` for the rectifier's
    equivalent load ``RL`` (the fundamental of the bridge's square input
    voltage), with ``I2`` from the full phasor solution at the drive frequency.

    Parameters
    ----------
    circuit : SeriesSeries
        Its ``coupling`` and ``load`` are ignored.
    supply_rms : float, V
        RMS fundamental of the square-wave source.
    bus_voltage : float, V
    coupling : float
    """
    if not isinstance(circuit, SeriesSeries):
        raise TypeError(f"Circuit must be a SeriesSeries, not {circuit!r}")
    supply_rms = check_real(supply_rms, "Supply voltage", minimum=0)
    bus_voltage = check_real(bus_voltage, "Bus voltage")
    c = circuit.with_(coupling=check_coupling(coupling))
    target = _FUND * bus_voltage

    def g(rl):
        _, i2 = c.solve(supply_rms, rl)
        return abs(i2) * rl - target

    hi = 1e6
    if bus_voltage <= 0:
        return 0.0, c.with_(load=0.0).powers(supply_rms)[0]
    if g(hi) <= 0:
        # The bus is above what the secondary can drive: the bridge blocks.
        return 0.0, c.with_(load=hi).powers(supply_rms)[0]
    rl = brentq(g, 1e-9, hi, xtol=1e-12, rtol=1e-12)
    p_in, p_out = c.with_(load=rl).powers(supply_rms)
    return p_out, p_in


def _grid(values, what):
    rule = f"{what} must be a 1-D increasing array of at least 2 finite numbers, not {values!r}"
    try:
        g = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(rule) from None
    if g.ndim != 1 or len(g) < 2 or not np.isfinite(g).all() or not (np.diff(g) > 0).all():
        raise ValueError(rule)
    return g


class Receiver:
    """Received and drawn power of a CPT feeding a rectifier and a stiff bus.

    Parameters
    ----------
    circuit : SeriesSeries
        Primary, secondary and drive frequency (its ``coupling`` and ``load``
        are ignored).
    supply_rms : float, V
        RMS fundamental of the square-wave source.
    v_grid : array-like, V
        Bus voltages to tabulate over.
    k_grid : array-like
        Couplings to tabulate over.
    """

    def __init__(self, circuit, supply_rms, v_grid=None, k_grid=None):
        if not isinstance(circuit, SeriesSeries):
            raise TypeError(f"Circuit must be a SeriesSeries, not {circuit!r}")
        self.circuit = circuit
        self.supply_rms = check_real(supply_rms, "Supply voltage", minimum=0)
        self.v_grid = _grid(np.linspace(30.0, 66.0, 73) if v_grid is None else v_grid, "Voltage grid")
        self.k_grid = _grid(np.linspace(0.10, 0.34, 49) if k_grid is None else k_grid, "Coupling grid")
        if not (self.k_grid[0] >= 0 and self.k_grid[-1] < 1):
            raise ValueError(f"Coupling grid must lie in [0, 1), not {k_grid!r}")
        rx = np.empty((len(self.k_grid), len(self.v_grid)))
        dr = np.empty_like(rx)
        for i, k in enumerate(self.k_grid):
            for j, v in enumerate(self.v_grid):
                rx[i, j], dr[i, j] = self.exact(v, k)
        self._rx, self._dr = rx, dr
        self._idle = np.array([self.shorted(k) for k in self.k_grid])

    def exact(self, bus_voltage, coupling):
        """``(P_received, P_drawn)`` (W) solving the rectifier load exactly."""
        return operating_point(self.circuit, self.supply_rms, bus_voltage, coupling)

    def shorted(self, coupling):
        """Power drawn (W) with the secondary shorted."""
        return self.circuit.with_(coupling=coupling, load=0.0).powers(self.supply_rms)[0]

    def _lerp2(self, table, v, k):
        kg, vg = self.k_grid, self.v_grid
        i = min(max(np.searchsorted(kg, k) - 1, 0), len(kg) - 2)
        j = min(max(np.searchsorted(vg, v) - 1, 0), len(vg) - 2)
        fk = min(max((k - kg[i]) / (kg[i + 1] - kg[i]), 0.0), 1.0)
        fv = min(max((v - vg[j]) / (vg[j + 1] - vg[j]), 0.0), 1.0)
        a = table[i, j] + (table[i, j + 1] - table[i, j]) * fv
        b = table[i + 1, j] + (table[i + 1, j + 1] - table[i + 1, j]) * fv
        return a + (b - a) * fk

    def __call__(self, bus_voltage, coupling, shorted=False):
        """Tabulated ``(P_received, P_drawn)`` (W), bilinear in ``V`` and ``k``.

        Outside the grids the nearest edge is held (no extrapolation).
        """
        if not (type(bus_voltage) is float and math.isfinite(bus_voltage)     # fast path:
                and type(coupling) is float and 0 <= coupling < 1              # once per bus
                and (shorted is True or shorted is False)):                    # sample
            bus_voltage = check_real(bus_voltage, "Bus voltage")
            coupling = check_coupling(coupling)
            check_bool(shorted, "Shorted")
        if shorted:
            return 0.0, float(np.interp(coupling, self.k_grid, self._idle))
        return (float(self._lerp2(self._rx, bus_voltage, coupling)),
                float(self._lerp2(self._dr, bus_voltage, coupling)))


def prototype_receiver(drawn_power=140.0, coupling=0.20, bus_voltage=58.0):
    """The prototype's CPT (ch. 7.1.4, 7.5.1) with a source sized for ``drawn_power``.

    Primary: the 1.0 mH / 1.0 ohm litz coil plus the 7 ohm of its 5 m cable,
    tuned to 158 kHz. Secondary: 49 uH / 0.3 ohm, tuned to 158 kHz (assumed:
    the thesis lists only the test setup's secondary, table 3.3). The source is
    set so that charging a ``bus_voltage`` bus at ``coupling`` draws
    ``drawn_power`` (140 W: the peak input power measured in ch. 7.5.3).

    The 49 uH / 0.3 ohm secondary is table 3.3's, the ch. 3.3 test setup's
    (table 3.2 geometry, 130 mm wide). Ch. 4.4 replaced that geometry for the
    final prototype (115 mm wide, bundle 27.5 mm, r1 2.5 mm, r2 30 mm) and the
    thesis gives no inductance or resistance for the replacement, so the old
    coil stands in for it.

    Raises
    ------
    ValueError
        A bad parameter, or no source voltage up to 2 kV RMS draws
        ``drawn_power``.
    """
    drawn_power = check_real(drawn_power, "Drawn power", minimum=0, above=True)
    coupling = check_coupling(coupling, positive=True)
    bus_voltage = check_real(bus_voltage, "Bus voltage", minimum=0, above=True)
    f0 = 158e3
    circuit = SeriesSeries(Coil.tuned(1.0e-3, 1.0 + 7.0, f0), Coil.tuned(49e-6, 0.3, f0),
                           coupling, 10.0, f0)

    def excess(v1):
        return operating_point(circuit, v1, bus_voltage, coupling)[1] - drawn_power

    if excess(1.0) > 0 or excess(2000.0) < 0:
        raise ValueError(f"Drawn power must be reachable with a 1 V..2 kV RMS source at coupling "
                         f"{coupling!r} and {bus_voltage!r} V, not {drawn_power!r}")
    v1 = brentq(excess, 1.0, 2000.0, xtol=1e-6)
    return Receiver(circuit, v1)


@dataclass
class BusResult:
    """Trace of :func:`simulate_bus` (one entry per sample).

    Attributes
    ----------
    t : ndarray, s
    v : ndarray, V
        Bus voltage at the end of each sample.
    short : ndarray of bool
        Secondary shorted during the sample.
    active : ndarray of int
        Primary enabled during the sample (-1: none).
    p_rx, p_drawn, p_load : ndarray, W
        Received by the bus, drawn from the ground supply, taken by the loads.
    """

    t: np.ndarray
    v: np.ndarray
    short: np.ndarray
    active: np.ndarray
    p_rx: np.ndarray
    p_drawn: np.ndarray
    p_load: np.ndarray

    @property
    def dt(self):
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 0.0

    def energy(self, which):
        """Energy of ``"p_rx"``, ``"p_drawn"`` or ``"p_load"`` over the run, J."""
        check_choice(which, "Trace", ("p_rx", "p_drawn", "p_load"))
        return float(np.sum(getattr(self, which)) * self.dt)


def simulate_bus(duration, dt, load, capacitance=10e-3, v0=58.0, v_low=57.5, v_high=58.5,
                 receiver=None, primary=None, coupling=None, shorted0=False, switch=None):
    """Run the bus for ``duration`` with a sampled hysteresis on the switch.

    Parameters
    ----------
    duration, dt : float, s
    load : float or callable
        Power taken from the bus, W, constant or ``load(t)`` (electronics plus
        motor drives).
    capacitance : float, F
    v0 : float, V
    v_low, v_high : float, V
        Release / short thresholds.
    receiver : callable or None
        ``receiver(v, k, shorted) -> (p_rx, p_drawn)``; ``None``: nothing is
        ever received (a hand-over that lasts the whole run).
    primary : callable or None
        ``primary(n, t) -> index or -1``: the primary enabled during sample
        ``n`` (the selector's output); ``None``: always primary 0.
    coupling : callable or None
        ``coupling(t, index) -> k``; ``None``: 0.2.
    shorted0 : bool
        Switch state at the start (ideal comparator only).
    switch : callable or None
        ``switch(v) -> shorted``, called once per sample with the bus voltage:
        the switch logic in the loop (for instance the buffer controller's
        model fed with ADC codes). ``None``: an ideal comparator at
        ``v_high`` / ``v_low``.

    Returns
    -------
    BusResult
    """
    dt = check_real(dt, "Time step", minimum=0, above=True)
    duration = check_real(duration, "Duration", minimum=dt)
    capacitance = check_real(capacitance, "Capacitance", minimum=0, above=True)
    v0 = check_real(v0, "Start voltage", minimum=0)
    v_low = check_real(v_low, "Lower threshold", minimum=0)
    v_high = check_real(v_high, "Upper threshold", minimum=v_low, above=True)
    if not callable(load):
        load = check_real(load, "Load", minimum=0)
    for name, f in (("Receiver", receiver), ("Primary", primary), ("Coupling", coupling),
                    ("Switch", switch)):
        if f is not None and not callable(f):
            raise TypeError(f"{name} must be a callable or None, not {f!r}")
    check_bool(shorted0, "Initial switch state")
    n = int(round(duration / dt))
    load_of = load if callable(load) else (lambda t, _p=load: _p)
    primary_of = primary or (lambda i, t: 0)
    k_of = coupling or (lambda t, idx: 0.2)
    energy = 0.5 * capacitance * v0 * v0
    v = v0
    shorted = bool(shorted0)
    t_out = np.arange(1, n + 1) * dt
    vs = np.empty(n)
    sh = np.empty(n, dtype=bool)
    act = np.empty(n, dtype=int)
    prx = np.zeros(n)
    pdr = np.zeros(n)
    pld = np.empty(n)
    for i in range(n):
        t = i * dt
        # Decide from the voltage at the start of the sample.
        if switch is not None:
            shorted = bool(switch(v))
        elif v >= v_high:
            shorted = True
        elif v <= v_low:
            shorted = False
        idx = primary_of(i, t)
        p_load = load_of(t)
        if idx >= 0 and receiver is not None:
            p_rx, p_dr = receiver(v, k_of(t, idx), shorted)
        else:
            p_rx = p_dr = 0.0
        energy = max(0.0, energy + (p_rx - p_load) * dt)
        v = math.sqrt(2.0 * energy / capacitance)
        vs[i], sh[i], act[i], prx[i], pdr[i], pld[i] = v, shorted, idx, p_rx, p_dr, p_load
    return BusResult(t_out, vs, sh, act, prx, pdr, pld)


def buffer_switch(controller):
    """``switch(v)`` for :func:`simulate_bus` from a buffer controller model.

    Each bus sample is one controller clock with one ADC word
    (``controller.code(v)``); returns the controller's ``shorted`` output.

    Parameters
    ----------
    controller : host.cpt.buffer.BufferController
    """
    if not isinstance(controller, BufferController):
        raise TypeError(f"Controller must be a BufferController, not {controller!r}")

    def switch(v):
        return controller.step(True, controller.code(v)).shorted
    return switch


def bus_after_dead_time(power, dead_time, capacitance=10e-3, v0=58.0, dt=10e-6):
    """Bus voltage at the end of a hand-over with nothing received, V.

    Simulated with :func:`simulate_bus` (no receiver) for ``dead_time`` seconds
    at a constant ``power`` (W). The bus cannot go below 0 V.

    Parameters
    ----------
    power : float, W
    dead_time : float, s (at least one ``dt``)
    capacitance : float, F
    v0 : float, V
    dt : float, s
    """
    power = check_real(power, "Power", minimum=0)
    dt = check_real(dt, "Time step", minimum=0, above=True)
    dead_time = check_real(dead_time, "Dead time", minimum=dt)
    r = simulate_bus(dead_time, dt, power, capacitance=capacitance, v0=v0, receiver=None)
    return float(r.v[-1])


def min_capacitance_constant_load(power, dead_time, v_start, v_limit):
    """Smallest capacitor (F) that keeps the bus above ``v_limit`` through a
    dead time of ``dead_time`` (s) at ``power`` (W), starting at ``v_start`` (V):
    ``C = 2 P t / (v_start^2 - v_limit^2)``.
    """
    power = check_real(power, "Power", minimum=0)
    dead_time = check_real(dead_time, "Dead time", minimum=0)
    v_limit = check_real(v_limit, "Voltage limit", minimum=0)
    v_start = check_real(v_start, "Start voltage", minimum=v_limit, above=True)
    return 2.0 * power * dead_time / (v_start ** 2 - v_limit ** 2)
