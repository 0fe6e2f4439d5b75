"""Transmitter and receiver on their own clocks, the line between them open.

``tx`` out and ``rx`` in are left unconnected so that a channel outside the
design (the cocotb channel of ``sim/link/loopback_bench.py``, or a Pmod
jumper on a board) can delay, jitter and corrupt it. ``mlcms loopback --hdl``
simulates it; the board self-test design builds on it.
"""

from amaranth import ClockDomain, ClockSignal, DomainRenamer, Module, ResetSignal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.link.receiver import BitSignature, PacketSignature, Receiver, stats_layout
from hdl.link.transmitter import PayloadSignature, Transmitter


class LinkLoopback(wiring.Component):
    """Link transmitter (``tx`` domain, clock ``tx_clk``) and receiver (``sync``).

    Parameters
    ----------
    tx_clk_hz, rx_clk_hz : int, Hz
    bit_rate : int, bit/s
    mode : ``"free"`` or ``"triggered"``
        Transmitter mode.
    start_tolerance : 0 or 1
        Receiver START tolerance.

    Attributes
    ----------
    tx_clk, tx_rst : In(1)
        Transmitter clock and reset.
    data : In(stream.Signature(64, always_valid=True))
        Payload to send; ``data.ready`` is the latch.
    trigger : In(1)
    tx : Out(1)
    rx : In(1)
    packet, bit, stats
        The receiver's ports.
    """

    def __init__(self, *, tx_clk_hz, rx_clk_hz, bit_rate, mode="free", start_tolerance=1):
        self._tx = Transmitter(clk_hz=tx_clk_hz, bit_rate=bit_rate, mode=mode)
        self._rx = Receiver(clk_hz=rx_clk_hz, bit_rate=bit_rate, start_tolerance=start_tolerance)
        super().__init__({
            "tx_clk": In(1), "tx_rst": In(1),
            "data": In(PayloadSignature), "trigger": In(1), "tx": Out(1),
            "rx": In(1), "packet": Out(PacketSignature), "bit": Out(BitSignature),
            "stats": Out(stats_layout(32)),
        })

    def elaborate(self, platform):
        m = Module()
        m.domains.tx = ClockDomain("tx", local=True)
        m.d.comb += [ClockSignal("tx").eq(self.tx_clk), ResetSignal("tx").eq(self.tx_rst)]
        m.submodules.transmitter = DomainRenamer("tx")(self._tx)
        m.submodules.receiver = self._rx
        wiring.connect(m, wiring.flipped(self.data), self._tx.data)
        wiring.connect(m, wiring.flipped(self.packet), self._rx.packet)
        wiring.connect(m, wiring.flipped(self.bit), self._rx.bit)
        m.d.comb += [
            self._tx.trigger.eq(self.trigger), self.tx.eq(self._tx.tx),
            self._rx.rx.eq(self.rx), self.stats.eq(self._rx.stats),
        ]
        return m
