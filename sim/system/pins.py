"""The system top's pins as the system benches drive them (``firmware/system.py``)."""

from contract.payload import MOTORS
from sim.firmware.common import Pins
from sim.ground.spi_master import SpiMaster

__all__ = ["rest", "controller"]


def rest(dut):
    """Every input a bench drives later, at rest: both radio lines low (no
    carrier), the encoders at 0, the controller's SPI idle."""
    dut.ground__radio__rx.value = 0
    dut.platform__radio__rx.value = 0
    for i in range(MOTORS):
        for pin in ("a", "b", "index"):
            getattr(dut, f"platform__encoder{i}__{pin}").value = 0
    dut.ground__spi__cs_n.value = 1
    dut.ground__spi__sclk.value = 0
    dut.ground__spi__copi.value = 0


def controller(dut, ground_period_ps):
    """The real-time controller's SPI master on the ground design's port."""
    return SpiMaster(Pins(cs_n=dut.ground__spi__cs_n, sclk=dut.ground__spi__sclk,
                          mosi=dut.ground__spi__copi, miso=dut.ground__spi__cipo), ground_period_ps)
