"""Run the link benches: each core built once per parameter set, through
:func:`mlcms.toolchain.run_bench`."""

from firmware.link_loopback import LinkLoopback
from hdl.link.params import THESIS_CLK_HZ
from hdl.link.receiver import Receiver
from hdl.link.transmitter import Transmitter
from mlcms.toolchain import run_bench


def run_tx(testcase, *, clk_hz, bit_rate, mode, **params):
    return run_bench("link_tx", lambda: Transmitter(clk_hz=clk_hz, bit_rate=bit_rate, mode=mode),
                     "sim.link.tx_bench", testcase=testcase, key=(clk_hz, bit_rate, mode),
                     params={"clk_hz": clk_hz, "bit_rate": bit_rate, **params})


def run_rx(testcase, *, clk_hz, bit_rate, start_tolerance=0, **params):
    params = {"clk_hz": clk_hz, "bit_rate": bit_rate, "start_tolerance": start_tolerance, **params}
    if clk_hz == THESIS_CLK_HZ and start_tolerance == 1:
        # The loopback's receiver is this one, under the same port names (rx,
        # packet__*, bit__*, stats, clk, rst); its transmitter's clock is never
        # started. One compile fewer for the suite.
        return run_bench("link_loopback", lambda: LinkLoopback(tx_clk_hz=clk_hz, rx_clk_hz=clk_hz,
                                                               bit_rate=bit_rate, start_tolerance=1),
                         "sim.link.rx_bench", testcase=testcase, key=(clk_hz, bit_rate, 1), params=params)
    return run_bench("link_rx", lambda: Receiver(clk_hz=clk_hz, bit_rate=bit_rate,
                                                 start_tolerance=start_tolerance),
                     "sim.link.rx_bench", testcase=testcase, key=(clk_hz, bit_rate, start_tolerance),
                     params=params)


def run_loopback(*, bit_rate, clk_hz=THESIS_CLK_HZ, start_tolerance=1, waves=None, **params):
    return run_bench("link_loopback",
                     lambda: LinkLoopback(tx_clk_hz=clk_hz, rx_clk_hz=clk_hz, bit_rate=bit_rate,
                                          start_tolerance=start_tolerance),
                     "sim.link.loopback_bench", key=(clk_hz, bit_rate, start_tolerance), waves=waves,
                     params={"tx_clk_hz": clk_hz, "rx_clk_hz": clk_hz, "bit_rate": bit_rate, **params})
