"""Pin-facing port groups of the designs; their member names are the
subsignal names of ``constraints/<board>.toml``."""

from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["RadioSignature", "EncoderSignature", "DACSignature", "ADCSignature", "SwitchSignature",
           "SPISignature", "PrimarySignature"]

#: A transparent FSK transceiver (as the thesis' ML2724): data to send, data
#: received, transmit and receive enables.
RadioSignature = wiring.Signature({"tx": Out(1), "rx": In(1), "tx_en": Out(1), "rx_en": Out(1)})
#: An incremental encoder's A, B and index lines.
EncoderSignature = wiring.Signature({"a": In(1), "b": In(1), "index": In(1)})
#: Two AD5754R DACs sharing SCLK, SYNC and LDAC.
DACSignature = wiring.Signature({"sclk": Out(1), "sync_n": Out(1), "ldac_n": Out(1),
                                 "sdin0": Out(1), "sdin1": Out(1)})
#: The DC-bus ADC (AD7476A).
ADCSignature = wiring.Signature({"cs_n": Out(1), "sclk": Out(1), "sdata": In(1)})
#: The CPT secondary's AC switch (high: secondary shorted).
SwitchSignature = wiring.Signature({"short": Out(1)})
#: The real-time controller's SPI port (the ground design is the slave).
SPISignature = wiring.Signature({"cs_n": In(1), "sclk": In(1), "copi": In(1), "cipo": Out(1)})


def PrimarySignature(coils=6):
    """The CPT primaries' source enables and mode relays."""
    return wiring.Signature({**{f"enable{i}": Out(1) for i in range(coils)},
                             **{f"mode{i}": Out(1) for i in range(coils)}})
