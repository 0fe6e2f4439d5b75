"""Build-and-run helpers for the link benches."""

import functools

import numpy as np

from hdl.link.receiver import Receiver
from hdl.link.transmitter import Transmitter
from host.link import encode_packets
from mlcms.hdltools import emit
from sim import runner




def build_tx(clk_hz, bit_rate, mode):
    v = emit(Transmitter(clk_hz=clk_hz, bit_rate=bit_rate, mode=mode), "link_tx")
    return runner.build(f"link_tx_{mode}_{bit_rate}", {"link_tx.v": v}, "link_tx")


def build_rx(clk_hz, bit_rate, start_tolerance=0):
    v = emit(Receiver(clk_hz=clk_hz, bit_rate=bit_rate, start_tolerance=start_tolerance), "link_rx")
    return runner.build(f"link_rx_{bit_rate}_{start_tolerance}", {"link_rx.v": v}, "link_rx")


def longest_run(bits):
    bits = np.asarray(bits)
    change = np.nonzero(np.diff(bits) != 0)[0]
    edges = np.concatenate([[-1], change, [bits.size - 1]])
    return int(np.diff(edges).max())


@functools.lru_cache(maxsize=1)
def long_run_payloads(n=4, search=200_000, seed=7):
    """Payloads whose packet, followed by the next START, holds the longest
    runs of equal bits the format allows (around the raw CHECK bits)."""
    rng = np.random.default_rng(seed)
    p = rng.integers(0, 2**63, size=search, dtype=np.uint64) * np.uint64(2) + np.uint64(1)
    bits = encode_packets(p)
    tail = np.concatenate([bits[:, 90:], np.tile(bits[0, :8], (p.size, 1))], axis=1)
    runs = np.zeros(p.size, dtype=np.int64)
    cur = np.ones(p.size, dtype=np.int64)
    for k in range(1, tail.shape[1]):
        cur = np.where(tail[:, k] == tail[:, k - 1], cur + 1, 1)
        runs = np.maximum(runs, cur)
    best = np.argsort(runs)[::-1][:n]
    return [int(x) for x in p[best]], int(runs[best[0]])
