"""Build-and-run helpers for the link benches."""

from hdl.link.receiver import Receiver
from hdl.link.transmitter import Transmitter
from mlcms.hdltools import emit
from sim import runner


def build_tx(clk_hz, bit_rate, mode):
    v = emit(Transmitter(clk_hz=clk_hz, bit_rate=bit_rate, mode=mode), "link_tx")
    return runner.build(f"link_tx_{mode}_{bit_rate}", {"link_tx.v": v}, "link_tx")


def build_rx(clk_hz, bit_rate, start_tolerance=0):
    v = emit(Receiver(clk_hz=clk_hz, bit_rate=bit_rate, start_tolerance=start_tolerance), "link_rx")
    return runner.build(f"link_rx_{bit_rate}_{start_tolerance}", {"link_rx.v": v}, "link_rx")
