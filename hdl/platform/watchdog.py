"""Downlink watchdog: the motor command actually applied, zero unless fed."""

from amaranth import Module, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from contract.checks import check_int
from contract.payload import DOWNLINK, MOTORS

from ..link.format import PACKET_BITS
from ..link.params import check_bit_rate, check_clk_hz
from ..link.receiver import PacketSignature

__all__ = ["DEFAULT_PACKETS", "timeout_cycles", "Watchdog"]

#: Default timeout, in packet periods (issue 11).
DEFAULT_PACKETS = 8


def timeout_cycles(clk_hz, bit_rate, packets=DEFAULT_PACKETS):
    """``packets`` packet periods (123 bits each) in clock cycles, rounded up.

    Parameters
    ----------
    clk_hz : int, Hz
    bit_rate : int, bit/s
    packets : int
        Packet periods.

    Returns
    -------
    int, cycles
        ``ceil(packets * 123 * clk_hz / bit_rate)``: never shorter than the
        packet periods it stands for.
    """
    check_clk_hz(clk_hz)
    check_bit_rate(bit_rate, clk_hz)
    check_int(packets, "Timeout packet count", minimum=1)
    return -(-packets * PACKET_BITS * clk_hz // bit_rate)


class Watchdog(wiring.Component):
    """Apply the downlink's motor command only while valid packets keep coming.

    Tripped after power-up and reset, when no valid packet has arrived for
    ``timeout`` cycles, and while ``safe`` is high: every enable low, every
    amplitude zero. A valid packet (``packet.valid``, with ``safe`` low)
    clears the trip and applies its command from the next cycle; a motor is
    enabled only by a packet with its enable bit set, and a disabled motor's
    amplitude is zero. ``packet.payload`` outside ``valid`` is ignored.

    A valid packet in cycle ``s`` (the last one) keeps its enables at most
    up to cycle ``s + timeout``: from cycle ``s + timeout + 1`` the outputs
    are zero (``docs/watchdog.md``; proven in ``sim/platform/formal.py``).

    Parameters
    ----------
    timeout : int, cycles
        Cycles without a valid packet after which the watchdog trips
        (:func:`timeout_cycles`: 8 packet periods by default).
    counter_width : int, bits
        Width of ``trips``.

    Attributes
    ----------
    packet : In(stream.Signature(PacketLayout, always_ready=True))
        The downlink receiver's packets; ``payload.data`` laid out as
        ``contract.payload.DOWNLINK``.
    safe : In(1)
        Force the safe state (a CPT fault): tripped while high, and until
        the next valid packet after it.
    amplitude : Out(ArrayLayout(signed(16), 3))
        Applied current amplitude per motor (zero when not enabled; the
        setpoint register ANDed with the enable).
    enable : Out(3)
        Applied enable per motor.
    tripped : Out(1)
        The watchdog holds every motor off (uplink bit ``watchdog``).
    trips : Out(counter_width)
        Trips by timeout or ``safe`` (not power-up or reset); wraps.
    """

    def __init__(self, *, timeout, counter_width=16):
        self.timeout = check_int(timeout, "Watchdog timeout", minimum=1, maximum=(1 << 32) - 1)
        self.counter_width = check_int(counter_width, "Counter width", minimum=1, maximum=64)
        # Cycles since the last valid packet, 1..timeout while not tripped.
        self.since = Signal(range(self.timeout + 1))
        super().__init__({
            "packet": In(PacketSignature),
            "safe": In(1),
            "amplitude": Out(data.ArrayLayout(signed(16), MOTORS)),
            "enable": Out(MOTORS),
            "tripped": Out(1, init=1),
            "trips": Out(counter_width),
        })

    def trip(self, m):
        """Statements of the trip (a method, so that the proofs' mutants can change it)."""
        m.d.sync += [self.tripped.eq(1), self.enable.eq(0)]
        with m.If(~self.tripped):
            m.d.sync += self.trips.eq(self.trips + 1)

    def applied(self, i, setpoint):
        """Motor ``i``'s amplitude output: its setpoint, zero unless enabled."""
        return setpoint & self.enable[i].replicate(16)

    def elaborate(self, platform):
        m = Module()
        word = self.packet.payload.data
        # The setpoints need no reset: an output is zero while its enable is
        # low, and every enable is reset. (Resettable setpoint registers
        # also make YoWASP's ABC9 abort in synth_ice40.)
        setpoints = [Signal(16, reset_less=True, name=f"setpoint{i}") for i in range(MOTORS)]
        for i in range(MOTORS):
            m.d.comb += self.amplitude[i].eq(self.applied(i, setpoints[i]))
        with m.If(self.safe):
            self.trip(m)
        with m.Elif(self.packet.valid):
            m.d.sync += [self.tripped.eq(0), self.since.eq(1)]
            for i in range(MOTORS):
                amp, en = DOWNLINK[f"amplitude{i}"], DOWNLINK[f"enable{i}"]
                bit = word[en.offset]
                m.d.sync += [self.enable[i].eq(bit),
                             setpoints[i].eq(word[amp.offset:amp.offset + amp.width])]
        with m.Elif(~self.tripped):
            with m.If(self.since == self.timeout):
                self.trip(m)
            with m.Else():
                m.d.sync += self.since.eq(self.since + 1)
        return m
