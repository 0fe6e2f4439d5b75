"""Packet timer: a strobe a set number of bits before the end of each received packet."""

from amaranth import Const, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from contract.checks import check_int

from .format import PROTECTED_BITS, START_BITS, START_WIRE
from .receiver import BitSignature

__all__ = ["PacketTimer"]


class PacketTimer(wiring.Component):
    """Watch the recovered bit stream and strobe ``lead`` bits before a packet ends.

    A packet's position is known from its START: when the last 16 recovered
    bits are START (with at most ``start_tolerance`` wrong bits, as the
    receiver accepts), the packet's 107 protected bits follow. ``strobe`` is
    high for one cycle at the recovered bit that leaves ``lead`` bits of the
    packet to come: the platform design starts its uplink there, so that
    the uplink's START (16 bits, no data) is on the line while the downlink
    ends, and its late latch falls as the downlink's setpoints take effect.
    A START seen while counting restarts the count (a false START costs at
    most one early uplink, which the transmitter counts as an overrun if one
    is still on the line).

    Parameters
    ----------
    lead : int, bits
        Bits of the packet still to come at the strobe (0 .. 107).
    start_tolerance : int
        0 or 1, as the receiver's.

    Attributes
    ----------
    bit : In(stream.Signature(1, always_ready=True))
        The receiver's recovered bits (``Receiver.bit``).
    strobe : Out(1)
    """

    def __init__(self, *, lead=START_BITS, start_tolerance=1):
        self.lead = check_int(lead, "Lead", minimum=0, maximum=PROTECTED_BITS)
        self.start_tolerance = check_int(start_tolerance, "START tolerance", minimum=0, maximum=1)
        super().__init__({"bit": In(BitSignature), "strobe": Out(1)})

    def elaborate(self, platform):
        m = Module()
        head = Signal(START_BITS)            # head[k]: the k-th of the last 16 bits, in wire order
        upcoming = Signal(START_BITS)
        m.d.comb += upcoming.eq(head[1:] | (self.bit.payload << (START_BITS - 1)))
        count = Signal(range(PROTECTED_BITS + 1))   # protected bits still to come; 0: idle
        diff = upcoming ^ Const(START_WIRE, START_BITS)
        ones = Signal(range(START_BITS + 1))
        m.d.comb += ones.eq(sum(diff[i] for i in range(START_BITS)))
        m.d.sync += self.strobe.eq(0)
        with m.If(self.bit.valid):
            m.d.sync += head.eq(upcoming)
            with m.If(ones <= self.start_tolerance):
                m.d.sync += count.eq(PROTECTED_BITS)
                if self.lead == PROTECTED_BITS:
                    m.d.sync += self.strobe.eq(1)
            with m.Elif(count != 0):
                m.d.sync += count.eq(count - 1)
                with m.If(count - 1 == self.lead):
                    m.d.sync += self.strobe.eq(1)
        return m
