"""The host CPT bus model (``host/cpt/bus.py``) stepped live inside a cocotb bench.

:func:`host.cpt.bus.simulate_bus` runs a whole trace in one loop from
callables; a bench needs the same physics one sample at a time, with the
primary in use and the secondary short read from the gateware's pins at each
sample. :class:`LiveBus` is that step: the energy balance of the buffer
capacitor with the powers held over a sample (zero-order hold),
``E += (P_rx - P_load) dt``, ``V = sqrt(2 E / C)``, ``P_rx`` from the
prototype's :class:`host.cpt.bus.Receiver` at the voltage at the start of
the sample.

Time compression: a bench runs the scenario ``compression`` (S) times faster
than real time. With ``t' = t / S`` and ``C' = C / S`` the balance
``C' V dV/dt' = P_rx - P_load`` is the real one, so with the step
``dt' = dt / S`` every sample's energy update, in joules of the compressed
capacitor, is the real one divided by S, and the voltages are the same
numbers (to rounding). :class:`ScenarioPlant` gives what the scenario knows
at a real time: the platform's x, the loads, the coupling of a primary.
"""

import math

import numpy as np

from contract.checks import check_real
from host.cpt.scenario import coupling_map
from host.cpt.selector import thesis_layout

__all__ = ["LiveBus", "ScenarioPlant"]


class ScenarioPlant:
    """The scenario's platform x, loads and couplings at a real time.

    Parameters
    ----------
    result : host.cpt.scenario.ScenarioResult
        The host-only run: its trajectory (``x``) and loads (``bus.p_load``)
        sampled every ``scenario.dt``, looked up as :func:`host.cpt.scenario.run` does.
    """

    def __init__(self, result):
        self.scenario = s = result.scenario
        self.dt = s.dt
        self.x = np.asarray(result.x, float)
        self.loads = np.asarray(result.bus.p_load, float)
        self.n = len(self.x)
        self.duration = self.n * self.dt
        self.centres = [((r[0] + r[1]) / 2 * s.lsb, (r[2] + r[3]) / 2 * s.lsb)
                        for r in thesis_layout(lsb=s.lsb)]

    def index(self, t):
        """The sample that holds real time ``t`` (s)."""
        return min(max(int(round(t / self.dt)), 0), self.n - 1)

    def position(self, t):
        """Platform x at real time ``t``, m (linear between samples; y is 0)."""
        return float(np.interp(t, np.arange(self.n) * self.dt, self.x))

    def load(self, i):
        """Power the loads take in sample ``i``, W."""
        return float(self.loads[min(i, self.n - 1)])

    def coupling(self, i, primary):
        """Coupling of primary ``primary`` to the secondary in sample ``i``."""
        cx, cy = self.centres[primary]
        return coupling_map(self.scenario, float(self.x[min(i, self.n - 1)]) - cx, 0.0 - cy)


class LiveBus:
    """The buffer capacitor of ``host/cpt/bus.py``, one sample per :meth:`step`.

    Parameters
    ----------
    receiver : callable
        ``receiver(v, k, shorted) -> (p_rx, p_drawn)`` (:class:`host.cpt.bus.Receiver`).
    capacitance : float, F (real)
    dt : float, s (real sample)
    v0 : float, V
    compression : float
        S: the capacitor is ``capacitance / S`` and the step ``dt / S``.

    Attributes
    ----------
    v : float, V
        Bus voltage at the end of the last sample (the ADC reads it).
    trace : dict of lists
        Per sample: ``v``, ``short``, ``active``, ``p_rx``, ``p_load``.
    """

    def __init__(self, receiver, capacitance, dt, v0, compression=1.0):
        if not callable(receiver):
            raise TypeError(f"Receiver must be a callable, not {receiver!r}")
        self.receiver = receiver
        self.compression = check_real(compression, "Compression", minimum=1)
        self.capacitance = check_real(capacitance, "Capacitance", minimum=0, above=True) / self.compression
        self.dt = check_real(dt, "Time step", minimum=0, above=True) / self.compression
        self.v = check_real(v0, "Start voltage", minimum=0)
        self.energy = 0.5 * self.capacitance * self.v * self.v
        self.trace = {k: [] for k in ("v", "short", "active", "p_rx", "p_load")}

    def step(self, active, coupling, shorted, p_load):
        """One sample: ``active`` primary (-1: none) at ``coupling``, the
        secondary ``shorted`` or not, the loads taking ``p_load`` W. Returns the
        voltage at the end of the sample."""
        if active >= 0:
            p_rx, _ = self.receiver(self.v, coupling, bool(shorted))
        else:
            p_rx = 0.0
        self.energy = max(0.0, self.energy + (p_rx - p_load) * self.dt)
        self.v = math.sqrt(2.0 * self.energy / self.capacitance)
        t = self.trace
        t["v"].append(self.v)
        t["short"].append(bool(shorted))
        t["active"].append(int(active))
        t["p_rx"].append(p_rx)
        t["p_load"].append(p_load)
        return self.v
