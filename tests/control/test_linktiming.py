"""Packet-level timing against the link's cycle models and the measured gateware."""

import math

import numpy as np
import pytest

from host.control import linktiming as lt
from host.link import transmitter

# docs/link.md, measured on the gateware (mlcms loopback --hdl): latch to valid, cycles
GATEWARE_LATENCY_CYCLES = {768_000: 3441, 1_024_000: 2583, 1_280_000: 2067, 1_536_000: 1724}
# thesis table 6.2, sample frequency d_r / n_p
THESIS_FS_KHZ = {768_000: 6.24, 1_024_000: 8.33, 1_280_000: 10.4, 1_536_000: 12.5}


@pytest.mark.parametrize("rate", lt.RATES)
def test_latency_is_the_gateware_measurement(rate):
    assert lt.latency(rate) * lt.CLK_HZ == pytest.approx(GATEWARE_LATENCY_CYCLES[rate], abs=1.5)


@pytest.mark.parametrize("rate", lt.RATES)
def test_packet_rate_is_thesis_table_6_2(rate):
    assert 1e-3 / lt.packet_period(rate) == pytest.approx(THESIS_FS_KHZ[rate], rel=0.005)


def test_free_running_latches_are_the_transmitter_models():
    clk, rate = lt.CLK_HZ, 1_280_000
    tx = transmitter.free_running(clk, rate, np.arange(6, dtype=np.uint64), 6 * 123 * 20)
    got = lt.free_running_latches(rate, lt.Clock(), 1.0)[:tx.latch_cycles.size] * clk
    assert np.allclose(got, tx.latch_cycles, atol=1e-6)


def test_triggered_latches_and_overruns_are_the_transmitter_models():
    clk, rate = lt.CLK_HZ, 1_024_000
    trig_cycles = [100, 1500, 2600, 5400, 5500, 9000]  # 1500, 2600, 5500 land while busy (123 bits = 2974 cycles)
    tx = transmitter.triggered(clk, rate, lambda c: 0, trig_cycles, 12000)
    # a trigger at time t is sampled through the synchroniser: feed times that map
    # to (cycle - 2) so that both see the same trigger cycle
    t = (np.array(trig_cycles) - lt.TRIGGER_SYNC_CYCLES) / clk
    lat, accepted = lt.triggered_latches(rate, lt.Clock(), t)
    assert np.allclose(lat * clk, tx.latch_cycles, atol=1e-6)
    assert np.count_nonzero(~accepted) == tx.overruns == 3


@pytest.mark.parametrize("ber,tol", [(1e-3, 0), (1e-3, 1), (3e-3, 0)])
def test_loss_ratio_of_the_decoder_is_near_the_binomial_bound(ber, tol):
    loss, undetected = lt.loss_ratio(ber, tol, packets=100_000)
    bound = lt.loss_ratio_analytic(ber, tol)
    # the bound counts every two-error pattern as lost; a few are not (START + body)
    assert bound * 0.85 < loss <= bound + 3 * math.sqrt(bound / 100_000)
    assert undetected == 0


def test_loss_at_1e3_is_the_link_docs_figure():
    # docs/link.md: BER 1e-3, exact START 2.10 %, one bit tolerated 0.54 %
    assert lt.loss_ratio(1e-3, 0, packets=200_000)[0] == pytest.approx(0.0210, abs=0.001)
    assert lt.loss_ratio(1e-3, 1, packets=200_000)[0] == pytest.approx(0.0054, abs=0.0005)
