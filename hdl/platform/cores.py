"""The platform's own cores at the prototype's numbers, for ``mlcms build``.

``CORES()`` yields ``(name, factory)`` pairs on the thesis' 24.756 MHz clock
at its default 1.28 Mbit/s.
"""

from ..link.params import THESIS_CLK_HZ
from .watchdog import Watchdog, timeout_cycles

__all__ = ["BIT_RATE", "CORES", "watchdog"]

#: The thesis' default bit rate, bit/s.
BIT_RATE = 1_280_000


def watchdog(clk_hz=THESIS_CLK_HZ, bit_rate=BIT_RATE):
    """The watchdog with the default timeout: 8 packet periods (19 032 cycles)."""
    return Watchdog(timeout=timeout_cycles(clk_hz, bit_rate))


def CORES():
    """``(name, factory)`` of each platform core at the thesis' numbers."""
    yield "platform_watchdog", watchdog
