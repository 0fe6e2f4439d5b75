"""The system top's pins as the system benches drive them (``firmware/system.py``)."""

from cocotb.task import bridge
from cocotb.triggers import Timer

from contract.payload import MOTORS
from host.driver import Driver
from sim.firmware.common import Pins
from sim.ground.spi_master import SpiMaster
from sim.harness import Bench

__all__ = ["rest", "controller", "configure", "start_clocks", "PHASE_PS", "bus_adc"]

#: The two crystals' phase: the platform's clock starts this long after the ground's.
PHASE_PS = 2 * 6_789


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


async def start_clocks(dut, ground_period_ps, platform_period_ps):
    """Both crystals started and both designs out of reset, the platform's
    :data:`PHASE_PS` later; returns the two :class:`sim.harness.Bench` (ground, platform)."""
    gb = Bench(dut, clk="clk_ground", rst="rst_ground", period_ps=ground_period_ps)
    pb = Bench(dut, clk="clk_platform", rst="rst_platform", period_ps=platform_period_ps)
    await gb.start()
    await Timer(PHASE_PS, unit="ps")
    await pb.start()
    return gb, pb


def bus_adc(dut, codes):
    """The platform's bus ADC (an AD7476A model) answering ``codes()``."""
    from sim.motion.spi_devices import AD7476A

    return AD7476A(Pins(cs_n=dut.platform__adc__cs_n, sclk=dut.platform__adc__sclk,
                        sdata=dut.platform__adc__sdata), codes)
