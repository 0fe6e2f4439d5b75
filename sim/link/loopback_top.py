"""A simulation-only top: transmitter and receiver on their own clocks.

The line between them is left open (``tx`` out, ``rx`` in) so that the cocotb
channel can delay, jitter and corrupt it. Cores meet only in ``firmware/``;
this top exists for the loopback bench and is never put on a board.
"""

from amaranth import ClockDomain, ClockSignal, DomainRenamer, Module, ResetSignal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.link.receiver import BitSignature, PacketSignature, Receiver, stats_layout
from hdl.link.transmitter import Transmitter


class LinkLoopback(wiring.Component):
    def __init__(self, *, tx_clk_hz, rx_clk_hz, bit_rate, mode="free", start_tolerance=1):
        self._tx = Transmitter(clk_hz=tx_clk_hz, bit_rate=bit_rate, mode=mode)
        self._rx = Receiver(clk_hz=rx_clk_hz, bit_rate=bit_rate, start_tolerance=start_tolerance)
        super().__init__({
            "tx_clk": In(1), "tx_rst": In(1),
            "payload": In(64), "trigger": In(1), "tx": Out(1), "latch": Out(1),
            "rx": In(1), "packet": Out(PacketSignature), "bit": Out(BitSignature),
            "stats": Out(stats_layout(32)),
        })

    def elaborate(self, platform):
        m = Module()
        m.domains.tx = ClockDomain("tx", local=True)
        m.d.comb += [ClockSignal("tx").eq(self.tx_clk), ResetSignal("tx").eq(self.tx_rst)]
        m.submodules.transmitter = tx = DomainRenamer("tx")(self._tx)
        m.submodules.receiver = rx = self._rx
        m.d.comb += [
            self._tx.payload.eq(self.payload), self._tx.trigger.eq(self.trigger),
            self.tx.eq(self._tx.tx), self.latch.eq(self._tx.latch),
            self._rx.rx.eq(self.rx),
        ]
        wiring.connect(m, wiring.flipped(self.packet), self._rx.packet)
        wiring.connect(m, wiring.flipped(self.bit), self._rx.bit)
        m.d.comb += self.stats.eq(self._rx.stats)
        del tx, rx
        return m
