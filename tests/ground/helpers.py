"""Build and run the ground benches: each design emitted and compiled once
per parameter set, through :func:`mlcms.toolchain.run_bench`."""

from mlcms.toolchain import run_bench

#: The thesis' clock and the register map's baud rate.
CLK_HZ = 24_756_000
BAUD = 3_000_000


def uart_pair(clk_hz=CLK_HZ, baud=BAUD):
    """A receiver and a transmitter side by side, for ``sim/ground/uart_bench.py``."""
    from amaranth import Module
    from amaranth.lib import stream, wiring
    from amaranth.lib.wiring import In, Out

    from hdl.ground.uart import UARTReceiver, UARTTransmitter

    class UARTPair(wiring.Component):
        rx: In(1, init=1)
        data: Out(stream.Signature(8, always_ready=True))
        framing_errors: Out(16)
        tx_data: In(stream.Signature(8))
        tx: Out(1, init=1)
        tx_busy: Out(1)

        def elaborate(self, platform):
            m = Module()
            m.submodules.rx = rx = UARTReceiver(clk_hz=clk_hz, baud=baud)
            m.submodules.tx = tx = UARTTransmitter(clk_hz=clk_hz, baud=baud)
            m.d.comb += [rx.rx.eq(self.rx), self.framing_errors.eq(rx.framing_errors),
                         self.tx.eq(tx.tx), self.tx_busy.eq(tx.busy)]
            wiring.connect(m, rx.data, wiring.flipped(self.data))
            wiring.connect(m, wiring.flipped(self.tx_data), tx.data)
            return m

    return UARTPair()


def run_uart(testcase=None, clk_hz=CLK_HZ, baud=BAUD, **params):
    """Run ``sim/ground/uart_bench.py`` (one ``testcase`` or all)."""
    return run_bench("ground_uart", lambda: uart_pair(clk_hz, baud), "sim.ground.uart_bench",
                     testcase=testcase, params={"clk_hz": clk_hz, "baud": baud, **params},
                     key=(clk_hz, baud))


#: The frame timeout of the benched register file, cycles (short: the bench waits it out).
BENCH_TIMEOUT = 1000


def run_regfile(testcase=None, clk_hz=CLK_HZ, baud=BAUD, timeout=BENCH_TIMEOUT, **params):
    """Run ``sim/ground/regfile_bench.py`` (one ``testcase`` or all)."""
    from hdl.ground.regfile import RegisterFile

    return run_bench("ground_regfile", lambda: RegisterFile(clk_hz=clk_hz, baud=baud, timeout=timeout),
                     "sim.ground.regfile_bench", testcase=testcase,
                     params={"clk_hz": clk_hz, "baud": baud, "timeout": timeout, **params},
                     key=(clk_hz, baud, timeout))
