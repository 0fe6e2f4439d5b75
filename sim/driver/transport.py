"""The driver's transport to the simulated ground design, inside cocotb.

The driver is blocking code; a cocotb test runs it in a thread with
``cocotb.task.bridge`` and this transport turns each call into simulator
time with ``cocotb.task.resume``: ``write`` queues the bytes on
cocotbext-uart's ``UartSource`` on the top's ``uart__rx`` and returns when
they are on the line, ``read`` waits on its ``UartSink`` on ``uart__tx``,
``clock`` and ``sleep`` are simulated time. So the same driver code talks
to the Verilog that goes into the FPGA::

    transport = CocotbTransport(dut.uart__rx, dut.uart__tx)
    result = await bridge(my_blocking_test)(transport)   # Driver(transport) inside
"""

import logging

from cocotb.task import resume
from cocotb.triggers import Timer
from cocotb.utils import get_sim_time
from cocotbext.uart import UartSink, UartSource

from host.driver.transport import BAUD, Transport
from sim.ground.common import off_grid

__all__ = ["CocotbTransport"]


class CocotbTransport(Transport):
    """UART bytes through cocotbext-uart (8N1 at ``baud``) on simulated time.

    Parameters
    ----------
    rx, tx : cocotb handles
        The design's UART input (``uart__rx``: this drives it) and output (``uart__tx``).
    baud : int, Bd
    timeout : float, s (simulated)
        The driver's default reply timeout here: the design answers within
        microseconds, and a frame cut short gets its SHORT nack after the
        1 ms frame timeout, so 2 ms.
    """

    name = "simulated ground design"

    def __init__(self, rx, tx, baud=BAUD, timeout=2e-3):
        rx.value = 1
        self.source = UartSource(rx, baud=baud, bits=8, stop_bits=1)
        self.sink = UartSink(tx, baud=baud, bits=8, stop_bits=1)
        # one log line per byte would dominate the run's time
        for log in (self.source.log, self.sink.log):
            log.setLevel(logging.WARNING)
        self.default_timeout = timeout
        self.written = 0
        self._write, self._read = resume(self._awrite), resume(self._aread)
        self._clock, self._sleep = resume(self._aclock), resume(self._asleep)

    async def _awrite(self, data):
        await off_grid()
        await self.source.write(data)
        await self.source.wait()
        self.written += len(data)

    async def _aread(self, n, timeout):
        deadline = get_sim_time("ps") + round(timeout * 1e12)
        out = bytearray()
        while len(out) < n:
            if not self.sink.empty():
                out += self.sink.read_nowait(min(n - len(out), self.sink.count()))
                continue
            left = deadline - get_sim_time("ps")
            if left <= 0:
                break
            await self.sink.wait(left, "ps")
        return bytes(out)

    async def _aclock(self):
        return get_sim_time("ps") * 1e-12

    async def _asleep(self, seconds):
        ps = round(seconds * 1e12)
        if ps > 0:
            await Timer(ps, unit="ps")

    def write(self, data):
        self._write(bytes(data))

    def read(self, n, timeout):
        return self._read(n, timeout)

    def clock(self):
        return self._clock()

    def sleep(self, seconds):
        self._sleep(seconds)
