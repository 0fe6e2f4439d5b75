"""Incremental encoder (quadrature) decoder with glitch filter and index homing."""

from amaranth import Cat, Module, Signal, unsigned
from amaranth.lib import stream, wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.wiring import In, Out

from contract.checks import check_int


class QuadratureDecoder(wiring.Component):
    """4x quadrature decoder into a wrapping position counter.

    Each of ``a``, ``b`` and ``index`` passes a :class:`~amaranth.lib.cdc.FFSynchronizer`
    (``sync_stages`` flip-flops) and then a glitch filter: a filtered line takes a
    new level only after the synchronised line has held that level for
    ``filter_length`` consecutive clock cycles, so a pulse shorter than
    ``filter_length`` cycles is never seen. The filtered (A, B) pair is decoded
    in Gray order ``00 -> 10 -> 11 -> 01 -> 00`` (A leads B: counting up). A
    transition in which A and B change in the same cycle skips a state: its
    direction is unknown, so it is counted in ``errors`` and the counter holds.

    Homing: a one-cycle pulse on ``arm`` sets ``armed`` and clears ``homed``; the
    next rising edge of the filtered index then zeroes the counter (that edge
    defines position 0; a count step in the same cycle is absorbed), clears
    ``armed`` and sets ``homed``. ``arm`` in the same cycle as an index edge
    wins (it re-arms).

    After reset the decoder ignores the first ``sync_stages + filter_length + 1``
    cycles, so the encoder's state at power-up is position 0, not a move.

    ``position`` changes ``sync_stages + filter_length`` clock edges after the
    first edge that samples a line's new level.
    The highest count rate decoded without error, for an ideal encoder sampled
    at ``f_clk``, is ``f_clk / max(1, filter_length / 2)`` counts/s (each line
    holds a level for two counts, which must cover ``filter_length`` samples,
    and A and B edges must fall in different cycles). With one cycle of margin
    for the asynchronous sampling of each edge, ``f_clk / max(2, (filter_length + 1) / 2)``
    (:meth:`max_count_rate`).

    Parameters
    ----------
    filter_length : int, clock cycles
        Samples a new level must persist before it is accepted (1: no filtering).
    counter_bits : int
        Width of the wrapping position counter (20: the uplink position word).
    error_bits : int
        Width of the saturating error counter.
    sync_stages : int
        Flip-flops in each input synchroniser (at least 2).

    Attributes
    ----------
    a, b, index : In(1)
        Encoder lines, asynchronous to the clock.
    arm : In(1)
        One-cycle pulse: home on the next index edge.
    position : Out(stream.Signature(unsigned(counter_bits), always_valid=True))
        Position, counts, modulo ``2**counter_bits``; always valid, so a
        consumer (a commutator, the uplink) samples it whenever it likes.
    errors : Out(error_bits)
        Skipped-state transitions seen, saturating at ``2**error_bits - 1``.
    armed, homed : Out(1)
        Homing state.

    Raises
    ------
    TypeError, ValueError
        On a parameter that is not an integer in range.
    """

    def __init__(self, *, filter_length=4, counter_bits=20, error_bits=16, sync_stages=2):
        self.filter_length = check_int(filter_length, "Filter length", minimum=1)
        self.counter_bits = check_int(counter_bits, "Counter width", minimum=1)
        self.error_bits = check_int(error_bits, "Error counter width", minimum=1)
        self.sync_stages = check_int(sync_stages, "Synchroniser stages", minimum=2)
        self.settle_cycles = self.sync_stages + self.filter_length + 1
        super().__init__({
            "a": In(1), "b": In(1), "index": In(1),
            "arm": In(1),
            "position": Out(stream.Signature(unsigned(counter_bits), always_valid=True)),
            "errors": Out(error_bits),
            "armed": Out(1),
            "homed": Out(1),
        })

    @staticmethod
    def max_count_rate(clk_hz, filter_length, margin=True):
        """Highest count rate decoded without error, counts/s (see class doc)."""
        if margin:
            return clk_hz / max(2.0, (filter_length + 1) / 2)
        return clk_hz / max(1.0, filter_length / 2)

    def _filter(self, m, pin, name):
        synced = Signal(name=f"{name}_sync")
        m.submodules[f"{name}_sync"] = FFSynchronizer(pin, synced, stages=self.sync_stages)
        level = Signal(name=f"{name}_filt")
        run = Signal(range(max(2, self.filter_length)), name=f"{name}_run")
        with m.If(synced == level):
            m.d.sync += run.eq(0)
        with m.Elif(run == self.filter_length - 1):
            m.d.sync += [level.eq(synced), run.eq(0)]
        with m.Else():
            m.d.sync += run.eq(run + 1)
        return level

    def elaborate(self, platform):
        m = Module()
        fa = self._filter(m, self.a, "a")
        fb = self._filter(m, self.b, "b")
        fi = self._filter(m, self.index, "index")

        qa, qb, qi = Signal(), Signal(), Signal()
        m.d.sync += [qa.eq(fa), qb.eq(fb), qi.eq(fi)]

        # Gray state to its position modulo 4: 00->0, 10->1, 11->2, 01->3.
        new = Cat(fa ^ fb, fb)
        old = Cat(qa ^ qb, qb)
        step = Signal(2)
        m.d.comb += step.eq(new - old)

        # The filters start at level 0 whatever the encoder shows: the first
        # filtered state after reset is where the count starts, not a move.
        settle = Signal(range(self.settle_cycles + 1), init=self.settle_cycles)
        with m.If(settle != 0):
            m.d.sync += settle.eq(settle - 1)
            m.d.comb += step.eq(0)

        with m.If(step == 2):
            with m.If(self.errors != 2 ** self.error_bits - 1):
                m.d.sync += self.errors.eq(self.errors + 1)

        index_edge = fi & ~qi
        with m.If(self.armed & index_edge):
            m.d.sync += [self.position.payload.eq(0), self.armed.eq(0), self.homed.eq(1)]
        with m.Elif(step == 1):
            m.d.sync += self.position.payload.eq(self.position.payload + 1)
        with m.Elif(step == 3):
            m.d.sync += self.position.payload.eq(self.position.payload - 1)

        with m.If(self.arm):
            m.d.sync += [self.armed.eq(1), self.homed.eq(0)]
        return m
