"""Helpers of the top-level design benches: lines driven and recorded per cycle,
downlink streams from the host link model, and the packets found on a line.

Cycle numbering is :mod:`sim.harness`'s: cycle 0 is the first out of reset;
a line array holds the value of each cycle (driven ``DRIVE_NS`` into it,
sampled by the edge that ends it); a recorded output's value in cycle ``c``
is the one it takes after the edge that begins ``c``.
"""

import json

import numpy as np
from cocotb.triggers import ReadOnly, Timer
from cocotb.utils import get_sim_time

from host.link import channel
from host.link.packet import PACKET_BITS, START_ARRAY, encode_packets
from host.link.receiver import Receiver
from host.link.transmitter import triggered

__all__ = ["CLK_HZ", "BIT_RATE", "PERIOD_PS", "cycles_per_bit", "drive", "Recorder",
           "downlink_line", "Link", "packet_starts", "cycle_of_ns", "Pins", "Lanes", "figures",
           "period_ps"]

#: The thesis' oscillator and bit rate (spec/system.md).
CLK_HZ = 24_756_000
BIT_RATE = 1_280_000
PERIOD_PS = round(1e12 / CLK_HZ)


def cycles_per_bit(clk_hz=CLK_HZ, bit_rate=BIT_RATE):
    return clk_hz / bit_rate


async def drive(bench, handle, line, first=0):
    """Drive ``line[k]`` into ``handle`` in cycle ``first + k`` (only its changes)."""
    line = np.asarray(line)
    prev = int(handle.value) if handle.value.is_resolvable else -1
    idx = np.nonzero(np.diff(np.concatenate([[prev], line])) != 0)[0]
    for k in idx:
        await bench.at_cycle(first + int(k))
        handle.value = int(line[k])


class Recorder:
    """Record every change of a 1-bit output as ``(cycle, value)``."""

    def __init__(self, bench, handle):
        self.bench, self.handle = bench, handle
        self.changes = [(0, int(handle.value))]

    async def run(self):
        while True:
            await self.handle.value_change
            await ReadOnly()
            self.changes.append((self.bench.now_cycle(), int(self.handle.value)))
            await Timer(1, unit="ps")     # out of the read-only phase

    def line(self, n):
        """The value in each of cycles ``0 .. n - 1``."""
        out = np.zeros(n, np.uint8)
        for (c, v), nxt in zip(self.changes, self.changes[1:] + [(n, None)]):
            out[max(0, c):max(0, min(n, nxt[0]))] = v
        return out


def cycle_of_ns(bench, t_ns):
    """The cycle in progress at simulator time ``t_ns`` (ns)."""
    return int((round(t_ns * 1000) - bench.t0) // bench.period_ps)


class Link:
    """A downlink line built from the host model: packets at chosen times.

    ``add(payload, at)`` places one packet whose first bit starts at cycle
    ``at`` (a float: the transmitter's bit boundaries need not fall on
    clock edges); ``add_bits`` places raw bits (garbage). The line idles
    low between packets, as a transceiver's data output with no carrier
    (a noise burst or the next START brings it back).
    """

    def __init__(self, n, clk_hz=CLK_HZ, bit_rate=BIT_RATE):
        self.n = n
        self.cps = clk_hz / (16 * bit_rate)
        self.bit = clk_hz / bit_rate
        self.line = np.zeros(n, np.uint8)
        self.packets = []        # (first cycle, end cycle as a float, payload)

    def add_bits(self, bits, at):
        part = channel.line_from_bits(np.asarray(bits, np.uint8), 16, self.n, cycles_per_sample=self.cps,
                                      t0=float(at))
        lo = int(np.ceil(at))
        hi = min(self.n, int(np.ceil(at + len(bits) * self.bit)))
        self.line[lo:hi] = part[lo:hi]
        return at + len(bits) * self.bit

    def add(self, payload, at):
        bits = encode_packets([payload])[0]
        end = self.add_bits(bits, at)
        self.packets.append((at, end, int(payload)))
        return end

    def burst(self, start, length, rng):
        self.line = channel.noise_burst(self.line, int(start), int(length), rng)


def packet_starts(line, payload, clk_hz=CLK_HZ, bit_rate=BIT_RATE, near=None, window=4000):
    """Cycles at which a packet of ``payload`` sent by the triggered
    transmitter (host model ``host.link.transmitter.triggered``) begins on
    ``line`` (its START bit 0 is on the line from that cycle): the line
    matches the model's packet there cycle for cycle, every bit of it.

    ``near``: look only within ``window`` cycles before each of these cycles.
    """
    n_pkt = int(np.ceil(PACKET_BITS * clk_hz / bit_rate)) + 2
    model = triggered(clk_hz, bit_rate, lambda c: payload, [0], n_pkt + 2).line[1:1 + n_pkt - 4]
    line = np.asarray(line, np.uint8)
    found = []
    head = 48                         # candidates from the first cycles, then every cycle checked
    ranges = [(0, line.size)] if near is None else [(max(0, c - window), c) for c in near]
    for lo, hi in ranges:
        seg = line[lo:min(line.size, hi + head)]
        if seg.size < head:
            continue
        views = np.lib.stride_tricks.sliding_window_view(seg, head)
        for h in np.nonzero((views == model[:head]).all(axis=1))[0]:
            s = lo + int(h)
            if s + model.size <= line.size and np.array_equal(line[s:s + model.size], model):
                found.append(s)
    return sorted(set(found))


def uplink_decode(line, clk_hz=CLK_HZ, bit_rate=BIT_RATE):
    """The host receiver model's decode of a recorded line (``RxTrace``)."""
    return Receiver(clk_hz, bit_rate, 1).run(np.asarray(line, np.uint8))


def start_bits():
    return START_ARRAY.copy()


class Pins:
    """A ``dut``-like object: a device model's pin names mapped to the top's handles."""

    def __init__(self, **handles):
        self.__dict__.update(handles)


class Lanes:
    """Several 1-bit handles read as one value (``handles[i]`` is bit ``i``):
    the two DACs' ``sdin`` lanes as the AD5754R models read them."""

    def __init__(self, *handles):
        self.handles = handles

    @property
    def value(self):
        return sum(int(h.value) << i for i, h in enumerate(self.handles))


def figures(dut, **values):
    """Log a test's figures on one line ``FIGURES {json}`` (the docs quote them)."""
    dut._log.info("FIGURES " + json.dumps(values, sort_keys=True))


def period_ps(clk_hz, ppm=0.0):
    """An even clock period in ps for a crystal of nominal ``clk_hz``, ``ppm`` fast
    (even: the UART and channel models change lines on odd picoseconds)."""
    p = 1e12 / (clk_hz * (1 + ppm * 1e-6))
    return 2 * int(round(p / 2))
