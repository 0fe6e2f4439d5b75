"""The ground cores at the prototype's numbers, for ``mlcms build``.

``CORES()`` yields ``(name, factory)`` pairs (the hook ``mlcms.build.cores``
looks for), on the thesis' 24.756 MHz clock with the register map's UART at
3 Mbaud (the iCEBreaker's FT2232H reaches 3 Mbaud: 12 MHz / 4).
"""

from .regfile import RegisterFile
from .uart import UARTReceiver, UARTTransmitter

__all__ = ["CLOCK_HZ", "BAUD", "CORES"]

#: The thesis' oscillator (spec/system.md).
CLOCK_HZ = 24_756_000
#: The register map's UART rate, bit/s.
BAUD = 3_000_000


def CORES():
    """``(name, factory)`` of each ground core at the thesis' numbers."""
    yield "ground_uart_rx", lambda: UARTReceiver(clk_hz=CLOCK_HZ, baud=BAUD)
    yield "ground_uart_tx", lambda: UARTTransmitter(clk_hz=CLOCK_HZ, baud=BAUD)
    yield "ground_regfile", lambda: RegisterFile(clk_hz=CLOCK_HZ, baud=BAUD)
