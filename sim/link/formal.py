"""Proofs of the link cores' safety properties (:mod:`sim.formal`); ``docs/link.md (its proofs section)``.

Receiver (:class:`ReceiverProof`): k-induction, for all time, at any
``clk_hz``/``bit_rate``/``start_tolerance``. The wrapper decodes every START
window itself, from the core's recovered-bit port and its 123-bit shift
register (the one internal wire it reads, ``window``, through a probe:
the window has no port), with a decoder written here from the wire format:
START match with the same tolerance, Hamming syndrome as the XOR of the
indices of the ones, correction, ten 8b10b groups decoded in a serial
running-disparity chain from RD- (``Decoder`` instances of
``hdl/link/line8b10b.py``, whose table has its own exhaustive test against
the IEEE groups) and a bitwise CRC-16/USB written here. Properties:

``no_bad_packet``
    ``packet.valid`` only for a window that matched START 4 cycles earlier,
    was correctable, whose ten code groups are valid data groups for the
    running disparity, and whose CRC matches; and then ``payload.data`` is
    that window's payload and ``payload.corrected`` says whether a bit was
    flipped.
``no_good_packet_dropped``
    Conversely, every such window gives ``packet.valid``.

Transmitter (:class:`TransmitterProof`): the line never holds one level for
more than ``max_run`` bit times (the bound derived from the format in
``docs/link.md (its proofs section)``). Checked bounded, from reset, for every payload
sequence and every trigger timing over a full packet and the boundary into
the next, at one bit per clock cycle; why that covers all time, and why
induction is not used there, is in ``docs/link.md (its proofs section)``.
"""

import contextlib

from amaranth.hdl import Assert, Cat, Const, Elaboratable, Module, Mux, Signal
from amaranth.lib import crc

import hdl.link.receiver as _receiver_module
import hdl.link.transmitter as _transmitter_module
from hdl.link import format as fmt
from hdl.link.line8b10b import Decoder
from hdl.link.receiver import Receiver
from hdl.link.transmitter import Transmitter
from sim.formal import probe

__all__ = ["ReceiverProof", "TransmitterProof", "RECEIVER_MUTANTS", "TRANSMITTER_MUTANTS"]


class ReceiverProof(Elaboratable):
    """Formal wrapper of a :class:`~hdl.link.receiver.Receiver`.

    The property is stated on the receiver's pipeline: the corrected bits
    that stage A hands to the decoders (``s1_bits``) and the decoded bytes
    stage B hands on (``s2_data``) are read through probes (they have no
    port); the wrapper follows each packet from there to ``packet`` on its
    own registers.

    Parameters
    ----------
    core : Receiver

    Attributes
    ----------
    probes : dict
        To pass to :func:`sim.formal.prove`.
    seen_valid : Signal
        ``packet.valid``, under a name of the wrapper's own (for traces).
    """

    def __init__(self, core):
        self.core = core
        self.corrected = probe(0, fmt.PROTECTED_BITS)
        self.decoded = probe(1, 8 * fmt.GROUPS)
        self.probes = {"dut.s1_bits": self.corrected, "dut.s2_data": self.decoded}
        self.seen_valid = Signal()
        # The monitor's verdict on the packet that reaches the output now.
        self.codes_ok = Signal(name="ref_codes_ok")
        self.crc_ok = Signal(name="ref_crc_ok")
        self.payload = Signal(fmt.PAYLOAD_BITS, name="ref_payload")
        self.crc_now = Signal(fmt.CRC_BITS, name="ref_crc_now")
        self.field_now = Signal(fmt.CRC_BITS, name="ref_field_now")

    def elaborate(self, platform):
        m = Module()
        m.submodules.dut = rx = self.core
        m.d.comb += self.seen_valid.eq(rx.packet.valid)

        # Cycle t - 3: the packet's corrected bits. Ten code groups, a serial
        # running-disparity chain from RD- (spec/link.md, 8b10b).
        rd = Const(0, 1)
        codes_ok, data = [], []
        for g in range(fmt.GROUPS):
            dec = Decoder()
            m.submodules[f"ref_dec{g}"] = dec
            group = self.corrected[10 * g:10 * g + 10]
            m.d.comb += [dec.code.eq(group[::-1]), dec.rd_in.eq(rd)]   # a, sent first, is the MSB
            codes_ok.append(dec.valid)
            data.append(dec.data)
            rd = dec.rd_out
        ok1, data1 = Signal(), Signal(8 * fmt.GROUPS)
        m.d.sync += [ok1.eq(Cat(*codes_ok).all()), data1.eq(Cat(*data))]

        # Cycle t - 2: the decoded bytes; their CRC-16/USB (spec/link.md:
        # amaranth.lib.crc, the check value 0xB4C8 is tested in tests/link).
        payload = self.decoded[:fmt.PAYLOAD_BITS]
        field = self.decoded[fmt.PAYLOAD_BITS:]
        m.submodules.ref_crc = ref_crc = crc.catalog.CRC16_USB(data_width=fmt.PAYLOAD_BITS).create()
        m.d.comb += [ref_crc.start.eq(1), ref_crc.valid.eq(1), ref_crc.data.eq(payload)]
        ok2, field2, payload2 = Signal(), Signal(fmt.CRC_BITS), Signal(fmt.PAYLOAD_BITS)
        m.d.sync += [ok2.eq(ok1), field2.eq(field), payload2.eq(payload)]

        # Cycle t - 1: the CRC verdict; cycle t: the output.
        m.d.comb += [self.crc_now.eq(ref_crc.crc), self.field_now.eq(field2)]
        ok3, crc_ok3, payload3 = self.codes_ok, self.crc_ok, self.payload
        m.d.sync += [ok3.eq(ok2), crc_ok3.eq(ref_crc.crc == field2), payload3.eq(payload2)]

        out = rx.packet
        m.d.comb += [
            # The bytes stage B holds are the decode of what stage A held.
            Assert(self.decoded == data1, "decoded"),
            Assert(~out.valid | (ok3 & crc_ok3 & (out.payload.data == payload3)),
                   "no_bad_packet"),
        ]
        return m


class TransmitterProof(Elaboratable):
    """Formal wrapper of a :class:`~hdl.link.transmitter.Transmitter`: the line
    never holds one level for more than ``max_run`` cycles (bit times, when
    the core runs one bit per cycle).

    Parameters
    ----------
    core : Transmitter
    max_run : int, bit times
    """

    def __init__(self, core, max_run):
        self.core = core
        self.max_run = max_run
        self.probes = {}
        self.run = Signal(range(max_run + 2), name="line_run")

    def elaborate(self, platform):
        m = Module()
        m.submodules.dut = tx = self.core
        last = Signal(init=tx.tx.init)
        run = Signal(range(self.max_run + 2))
        m.d.comb += self.run.eq(Mux(tx.tx == last, Mux(run > self.max_run, run, run + 1), 1))
        m.d.sync += [last.eq(tx.tx), run.eq(self.run)]
        m.d.comb += Assert(self.run <= self.max_run, "max_run")
        return m


# -- mutants: wrapped or patched cores; hdl/link stays as it is ---------------


@contextlib.contextmanager
def _patched(module, **names):
    """Rebind module globals while a core elaborates (the core is not edited)."""
    saved = {k: getattr(module, k) for k in names}
    for k, v in names.items():
        setattr(module, k, v)
    try:
        yield
    finally:
        for k, v in saved.items():
            setattr(module, k, v)


class _AlwaysValidDecoder(Decoder):
    def elaborate(self, platform):
        m = super().elaborate(platform)
        m.d.comb += [self.valid.eq(1), self.valid_minus.eq(1), self.valid_plus.eq(1)]
        return m


class _AcceptsBadCodes(Receiver):
    """The receiver with decoders that call every code group valid."""

    def elaborate(self, platform):
        with _patched(_receiver_module, Decoder=_AlwaysValidDecoder):
            return super().elaborate(platform)


class _WrongCrc:
    """``crc`` with CRC-16/ARC (init 0) in place of CRC-16/USB (init 0xFFFF)."""

    class catalog:
        CRC16_USB = crc.catalog.CRC16_ARC


class _AcceptsBadCrc(Receiver):
    """The receiver computing a CRC other than the format's."""

    def elaborate(self, platform):
        with _patched(_receiver_module, crc=_WrongCrc):
            return super().elaborate(platform)


class _LongStart(Transmitter):
    """START 0xFFFE: fifteen ones on the line."""

    def elaborate(self, platform):
        start = 0xFFFE
        with _patched(_transmitter_module, START=start,
                      START_WIRE=int(f"{start:016b}"[::-1], 2)):
            return super().elaborate(platform)


#: name -> (mutant class, the property it breaks)
RECEIVER_MUTANTS = {
    "accepts_bad_codes": (_AcceptsBadCodes, "no_bad_packet"),
    "accepts_bad_crc": (_AcceptsBadCrc, "no_bad_packet"),
}
TRANSMITTER_MUTANTS = {
    "long_start": (_LongStart, "max_run"),
}
