"""Model of :class:`hdl.link.timer.PacketTimer`: where its strobes fall.

Written from the packet structure, not from the core's counter: a START
ending at recovered bit ``e`` puts the packet's last bit at ``e + 107``, so
the strobe ``lead`` bits before that end is after bit ``e + 107 - lead``,
unless a later START comes first.
"""

import numpy as np

from contract.checks import check_int

from .packet import PROTECTED_BITS, START_ARRAY, START_BITS

__all__ = ["packet_timer_strobes"]


def packet_timer_strobes(bits, lead=START_BITS, start_tolerance=1):
    """Indices ``k`` of the recovered bits after which the timer strobes.

    The gateware raises ``strobe`` in the cycle after the ``bit.valid`` of
    recovered bit ``k``.
    """
    check_int(lead, "Lead", minimum=0, maximum=PROTECTED_BITS)
    check_int(start_tolerance, "START tolerance", minimum=0, maximum=1)
    bits = np.asarray(bits, dtype=np.uint8)
    if bits.size < START_BITS:
        return []
    windows = np.lib.stride_tricks.sliding_window_view(bits, START_BITS)
    ends = np.nonzero((windows != START_ARRAY).sum(axis=1) <= start_tolerance)[0] + START_BITS - 1
    out = []
    for i, e in enumerate(ends):
        at = e + PROTECTED_BITS - lead
        nxt = ends[i + 1] if i + 1 < len(ends) else None
        if at < bits.size and (nxt is None or at < nxt or (at == nxt and lead == PROTECTED_BITS)):
            out.append(int(at))
    return out
