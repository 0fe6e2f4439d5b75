"""Clock, reset and parameter passing shared by the CPT benches.

Cycle discipline: inputs are driven 2 ns after a rising edge, outputs are read
1 ns after the next one, and the host model is stepped once per edge with the
inputs that edge sampled, so the comparison is cycle for cycle.
"""

import json
import os

from cocotb.clock import Clock
from cocotb.triggers import RisingEdge, Timer

PERIOD_NS = 10


def params():
    """The core's parameters, passed by the pytest side as JSON in ``CPT_PARAMS``."""
    return json.loads(os.environ["CPT_PARAMS"])


def env_int(name, default):
    return int(os.environ.get(name, default))


async def start(dut):
    """Start the clock and hold the synchronous reset for three edges.

    Returns with inputs sampled by the next edge: the first edge after
    reset, which the model's first ``step`` stands for.
    """
    Clock(dut.clk, PERIOD_NS, unit="ns").start()
    dut.rst.value = 1
    for _ in range(3):
        await RisingEdge(dut.clk)
    await Timer(2, unit="ns")
    dut.rst.value = 0


async def edge(dut):
    """Wait for the next rising edge and until its outputs have settled."""
    await RisingEdge(dut.clk)
    await Timer(1, unit="ns")


async def after_drive(dut):
    """From 1 ns after an edge to the 2 ns point where inputs are driven."""
    await Timer(1, unit="ns")
