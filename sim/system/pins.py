"""The system top's pins as the system benches drive them (``firmware/system.py``)."""

from cocotb.task import bridge

from contract.payload import MOTORS
from host.driver import Driver
from sim.firmware.common import Pins
from sim.ground.spi_master import SpiMaster

__all__ = ["rest", "controller", "configure"]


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


async def configure(transport, free_running):
    """The driver's configuration of the link over the simulated UART, as a PC
    does it: downlink payload from the SPI frame, synchronised or free-running.
    Returns the configuration read back (``Driver.config``)."""

    def run(t):
        d = Driver(t)
        d.configure(free_running=free_running, source="spi")
        return d.config()

    return await bridge(run)(transport)
