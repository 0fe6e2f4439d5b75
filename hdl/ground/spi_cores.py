"""The real-time port's core at the prototype's numbers, for ``mlcms build``.

``CORES()`` yields ``(name, factory)`` pairs, as ``hdl/<subsystem>/cores.py``
do; the ground design's list merges this one. The core counts clock cycles
only: it is the same at any clock and bit rate (the thesis' 24.756 MHz and
1.28 Mbit/s give its SCLK budget, ``docs/spi-frame.md``).
"""

from .spi_frame import SpiFrame

__all__ = ["CORES"]


def CORES():
    """``(name, factory)`` of the SPI frame core."""
    yield "ground_spi_frame", lambda: SpiFrame()
