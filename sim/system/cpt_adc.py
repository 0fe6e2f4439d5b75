"""A lean AD7476A for the CPT levels bench: the same frames at half the simulator wake-ups.

``sim.motion.spi_devices.AD7476A`` checks the interface's timing at every
SCLK edge (t_quiet, the SCLK rate, the access time as a 25 ns timer after
each falling edge): two wake-ups per bit, about 330 000 over the levels
bench's 9 900 conversions, its largest cost. The ADC interface's own bench
(``sim/motion/adc_bench.py``) runs that model; here the interface is the
shipped one and what matters is the code it reads. So this responder
wakes once per SCLK falling edge and puts the next bit on SDATA in that
wake-up (an access time of zero: the interface samples SDATA on a later
clock edge, so it reads the same bits), counts the falling edges and
reports a frame cut short when CS is high at the next SCLK falling edge.

Frame: SDATA low (the first leading zero) from CS falling, then after the
n-th SCLK falling edge bit ``15 - n`` of ``code << (12 - bits)``; after
the 16th the line floats (pulled up: 1).
"""

import cocotb
from cocotb.triggers import FallingEdge, RisingEdge
from cocotb.utils import get_sim_time

__all__ = ["LeanAD7476A"]


class LeanAD7476A:
    """``codes()`` is called at each CS fall and returns ``(code, corrupt)``
    (as :class:`sim.motion.spi_devices.AD7476A`); ``conversions``: CS fall
    times (ns); ``errors``: frames cut short."""

    def __init__(self, dut, codes, bits=12):
        self.dut, self.codes, self.bits = dut, codes, bits
        self.errors = []
        self.conversions = []
        dut.sdata.value = 1
        cocotb.start_soon(self._run())

    async def _run(self):
        dut = self.dut
        cs_fall, cs_rise, sclk_fall = FallingEdge(dut.cs_n), RisingEdge(dut.cs_n), FallingEdge(dut.sclk)
        while True:
            await cs_fall
            self.conversions.append(get_sim_time("ns"))
            code, corrupt = self.codes()
            word = (code << (12 - self.bits)) ^ corrupt
            dut.sdata.value = (word >> 15) & 1
            for falls in range(1, 17):
                await sclk_fall
                if int(dut.cs_n.value):
                    self.errors.append(f"CS rose after {falls - 1} SCLK falling edges")
                    break
                dut.sdata.value = (word >> (15 - falls)) & 1 if falls < 16 else 1
            else:
                await cs_rise
