"""Gateware layouts of the link payloads, derived from ``contract/payload.py``."""

from amaranth import signed, unsigned
from amaranth.lib import data

from contract.payload import DOWNLINK, UPLINK, fields

__all__ = ["DownlinkLayout", "UplinkLayout", "layout"]


def layout(table):
    """A ``data.StructLayout`` whose fields sit at the contract's bit offsets."""
    members = {}
    at = 0
    for name, offset, width, is_signed in fields(table):
        assert offset == at, f"field {name} at {offset}, expected {at}: fields must be contiguous"
        members[name] = signed(width) if is_signed else unsigned(width)
        at += width
    out = data.StructLayout(members)
    assert out.size == 64
    return out


DownlinkLayout = layout(DOWNLINK)
UplinkLayout = layout(UPLINK)
