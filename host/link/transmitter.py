"""Cycle-level model of the link transmitter (``hdl/link/transmitter.py``).

The line is registered: a bit put on the line by a strobe in cycle ``c`` is
seen from cycle ``c + 1``. Cycle 0 is the first cycle out of reset.
"""

from dataclasses import dataclass

import numpy as np

from contract.checks import check_int, is_int

from .packet import PACKET_BITS, START_BITS, encode_packets
from .timing import check_link_clock, nth_strobe, ratio


@dataclass
class TxTrace:
    """What the transmitter did: the line per cycle and when it latched."""

    line: np.ndarray          # uint8, one value per cycle
    latch_cycles: np.ndarray  # cycle of each payload latch, in packet order
    start_cycles: np.ndarray  # first cycle each packet's START bit 0 is on the line
    payloads: np.ndarray      # uint64 payload of each packet that was latched
    overruns: int = 0


def free_running(clk_hz, bit_rate, payloads, n_cycles):
    """Back-to-back packets. ``payloads[i]`` is what is latched for packet ``i``."""
    check_link_clock(clk_hz, bit_rate)
    n_cycles = check_int(n_cycles, "Cycle count", minimum=0)
    bits = encode_packets(payloads).reshape(-1)
    payloads = np.asarray(payloads, dtype=np.uint64)
    strobes = nth_strobe(clk_hz, bit_rate, np.arange(bits.size))
    line = np.zeros(n_cycles, dtype=np.uint8)
    # strobe k puts bit k on the line from strobes[k] + 1 until strobes[k+1]
    starts = strobes + 1
    ends = np.append(strobes[1:] + 1, np.iinfo(np.int64).max)
    keep = starts < n_cycles
    for s, e, b in zip(starts[keep], ends[keep], bits[keep]):
        if b:
            line[s:min(e, n_cycles)] = 1
    k = np.arange(payloads.size) * PACKET_BITS
    latch = strobes[k + START_BITS]
    first = starts[k]
    done = latch < n_cycles
    return TxTrace(line, latch[done], first[first < n_cycles], payloads[done])


def triggered(clk_hz, bit_rate, payload_at, triggers, n_cycles):
    """Packets started by trigger strobes; alternating idle bits between them.

    Parameters
    ----------
    payload_at : callable(cycle) -> int
        The value on the ``payload`` input in a cycle.
    triggers : iterable of int
        Cycles in which ``trigger`` is high.
    """
    check_link_clock(clk_hz, bit_rate)
    n_cycles = check_int(n_cycles, "Cycle count", minimum=0)
    if not callable(payload_at):
        raise TypeError(f"Payload source must be a callable(cycle) -> int, not {payload_at!r}")
    inc, mod = ratio(clk_hz, bit_rate)
    triggers = list(np.asarray(triggers).ravel().tolist()) if isinstance(triggers, np.ndarray) \
        else list(triggers)
    for t in triggers:
        if not is_int(t) or t < 0:
            raise ValueError(f"Trigger cycles must be non-negative integers, not {t!r}")
    trig = set(int(t) for t in triggers)
    line = np.zeros(n_cycles, dtype=np.uint8)
    acc, tx, idle, index = 0, 0, True, PACKET_BITS - 1
    bits = None
    latches, starts, sent, overruns = [], [], [], 0
    for c in range(n_cycles):
        line[c] = tx
        strobe = acc + inc >= mod
        start = c in trig and idle
        if c in trig and not idle:
            overruns += 1
        acc = 0 if start else (acc + inc - mod if strobe else acc + inc)
        if start:
            idle, index = False, 0
            tx = 1  # START bit 0
            starts.append(c + 1)
            bits = None
        elif idle and strobe:
            tx ^= 1
        elif strobe:
            nxt = index + 1
            if nxt == START_BITS:
                p = int(payload_at(c))
                latches.append(c)
                sent.append(p)
                bits = encode_packets([p])[0]
            if nxt == PACKET_BITS:
                idle = True
                tx ^= 1
            else:
                index = nxt
                tx = int(bits[nxt]) if bits is not None else (0xAAFE >> (15 - nxt)) & 1
    return TxTrace(line, np.array(latches, dtype=np.int64), np.array(starts, dtype=np.int64),
                   np.array(sent, dtype=np.uint64), overruns)
