"""Clock-cycle timing shared by the link models: the fractional strobe.

Model of a phase accumulator that adds ``rate / g`` per clock modulo
``clk / g`` and strobes when it wraps (``g = gcd(clk, rate)``), phase zero at
cycle 0. The gateware's ``FractionalStrobe`` is held against this.
"""

from math import gcd

import numpy as np


def ratio(clk_hz, rate_hz):
    if not isinstance(clk_hz, int) or isinstance(clk_hz, bool) or clk_hz <= 0:
        raise TypeError(f"Clock frequency must be a positive integer, not {clk_hz!r}")
    if not isinstance(rate_hz, int) or isinstance(rate_hz, bool) or rate_hz <= 0:
        raise TypeError(f"Rate must be a positive integer, not {rate_hz!r}")
    if rate_hz > clk_hz:
        raise ValueError(f"Rate {rate_hz} Hz is higher than the clock frequency {clk_hz} Hz")
    g = gcd(clk_hz, rate_hz)
    return rate_hz // g, clk_hz // g


def strobe_cycles(clk_hz, rate_hz, n_cycles, phase_zero=0):
    """Cycles in ``[phase_zero, n_cycles)`` at which the strobe is high."""
    inc, mod = ratio(clk_hz, rate_hz)
    c = np.arange(max(0, n_cycles - phase_zero), dtype=np.int64)
    hit = ((c + 1) * inc // mod) > (c * inc // mod)
    return np.nonzero(hit)[0] + phase_zero


def nth_strobe(clk_hz, rate_hz, k):
    """Cycle (phase zero at 0) of the ``k``-th strobe, counting from 0; ``k`` may be an array."""
    inc, mod = ratio(clk_hz, rate_hz)
    k = np.asarray(k, dtype=np.int64)
    # smallest c with floor((c + 1) inc / mod) >= k + 1
    return -(-((k + 1) * mod) // inc) - 1
