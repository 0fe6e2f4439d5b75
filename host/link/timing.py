"""Clock-cycle timing shared by the link models: the fractional strobe.

Model of a phase accumulator that adds ``rate / g`` per clock modulo
``clk / g`` and strobes when it wraps (``g = gcd(clk, rate)``), phase zero at
cycle 0. The gateware's ``FractionalStrobe`` is held against this.
"""

from math import gcd

import numpy as np

from contract.checks import check_int, is_int

#: Receiver samples per bit (the DCR's 16x tick).
OVERSAMPLING = 16


def ratio(clk_hz, rate_hz):
    """``(inc, mod)`` of the phase accumulator for ``rate_hz`` on ``clk_hz``.

    Raises
    ------
    TypeError, ValueError
        Either is not a positive integer, or the rate is above the clock.
    """
    clk_hz = check_int(clk_hz, "Clock frequency", minimum=1)
    rate_hz = check_int(rate_hz, "Rate", minimum=1)
    if rate_hz > clk_hz:
        raise ValueError(f"Rate {rate_hz} Hz is higher than the clock frequency {clk_hz} Hz")
    g = gcd(clk_hz, rate_hz)
    return rate_hz // g, clk_hz // g


def check_link_clock(clk_hz, bit_rate, oversampling=1):
    """Check a link's clock and bit rate; return them as ints.

    ``oversampling=16`` for a receiver, whose 16x sample tick must fit the
    clock; the message then names that tick, not the bit rate.
    """
    clk_hz = check_int(clk_hz, "Clock frequency", minimum=1)
    bit_rate = check_int(bit_rate, "Bit rate", minimum=1)
    if bit_rate * oversampling > clk_hz:
        if oversampling == 1:
            raise ValueError(f"Bit rate {bit_rate} bit/s is higher than the clock frequency "
                             f"{clk_hz} Hz")
        raise ValueError(f"Bit rate {bit_rate} bit/s needs a {oversampling}x sample tick of "
                         f"{bit_rate * oversampling} Hz, above the clock frequency {clk_hz} Hz "
                         f"(at most {clk_hz // oversampling} bit/s)")
    return clk_hz, bit_rate


def strobe_cycles(clk_hz, rate_hz, n_cycles, phase_zero=0):
    """Cycles in ``[phase_zero, n_cycles)`` at which the strobe is high."""
    inc, mod = ratio(clk_hz, rate_hz)
    check_int(n_cycles, "Cycle count", minimum=0)
    check_int(phase_zero, "Phase-zero cycle", minimum=0)
    c = np.arange(max(0, n_cycles - phase_zero), dtype=np.int64)
    hit = ((c + 1) * inc // mod) > (c * inc // mod)
    return np.nonzero(hit)[0] + phase_zero


def nth_strobe(clk_hz, rate_hz, k):
    """Cycle (phase zero at 0) of the ``k``-th strobe, counting from 0; ``k`` may be an array."""
    inc, mod = ratio(clk_hz, rate_hz)
    if is_int(k):
        check_int(k, "Strobe index", minimum=0)
    k = np.asarray(k)
    if k.size and (k.dtype.kind not in "iu" or k.min() < 0):
        raise ValueError(f"Strobe indices must be non-negative integers, not {k!r}")
    k = k.astype(np.int64)
    # smallest c with floor((c + 1) inc / mod) >= k + 1
    return -(-((k + 1) * mod) // inc) - 1
