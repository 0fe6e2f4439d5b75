"""How the driver's bytes reach the ground design: the transport interface
and the real serial port.

A transport has four methods and two attributes; the driver needs no more,
so the same driver code runs on a serial port (:class:`SerialTransport`),
on the simulated design in cocotb (``sim/driver/transport.py``) and on the
host model of the register file (:class:`host.driver.fake.FakeTransport`):

- ``write(data)``: send bytes;
- ``read(n, timeout)``: up to ``n`` bytes, returning as soon as ``n`` are
  in or ``timeout`` seconds have passed (``b""``: nothing came);
- ``clock()``: seconds, monotonic, on the transport's own time base (the
  wall clock, simulated time, or a fake clock);
- ``sleep(seconds)``: wait on that time base;
- ``name``: where it goes, for error messages (``"serial port '/dev/ttyUSB1'"``);
- ``default_timeout``: seconds a reply may take on this transport.
"""

import errno
import os
import time

from contract.checks import check_int, check_real

from .errors import PortError

__all__ = ["BAUD", "Transport", "SerialTransport", "serial_ports"]

#: The ground design's UART rate (docs/regmap.md: the FT2232H's 12 MHz / 4), 8N1.
BAUD = 3_000_000


class Transport:
    """The interface (see the module docstring); a base to derive from."""

    name = "transport"
    default_timeout = 0.1

    def write(self, data):
        raise NotImplementedError

    def read(self, n, timeout):
        raise NotImplementedError

    def clock(self):
        return time.monotonic()

    def sleep(self, seconds):
        time.sleep(seconds)

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def serial_ports():
    """The serial ports pyserial finds here (device names), sorted."""
    from serial.tools import list_ports

    return sorted(p.device for p in list_ports.comports())


def _ports_here():
    ports = serial_ports()
    return f"serial ports here: {', '.join(ports)}" if ports else "no serial ports found"


def check_port(port):
    """Raise :class:`PortError` if ``port`` is a path that does not exist
    (a ``COM3`` or a pyserial URL is left to pyserial)."""
    if not isinstance(port, str) or not port:
        raise TypeError(f"Serial port must be a device name, not {port!r}")
    if os.sep in port and "://" not in port and not os.path.exists(port):
        raise PortError(f"serial port {port!r} does not exist ({_ports_here()})")
    return port


class SerialTransport(Transport):
    """The board's USB serial port, with pyserial: ``baud`` 8N1, no flow control.

    Parameters
    ----------
    port : str
        Device name (``/dev/ttyUSB1``, ``COM5``) or a pyserial URL.
    baud : int, Bd
    timeout : float, s
        The driver's default reply timeout on this port (a USB bridge
        holds bytes back up to its latency timer, 16 ms on an FTDI chip).

    Raises
    ------
    PortError
        The port does not exist, or cannot be opened (busy, no permission).
    """

    default_timeout = 0.1

    def __init__(self, port, baud=BAUD, timeout=0.1):
        import serial

        check_port(port)
        self.baud = check_int(baud, "Baud rate", minimum=1)
        self.default_timeout = check_real(timeout, "Timeout", minimum=0, above=True)
        self.port = port
        self.name = f"serial port {port!r}"
        try:
            self._serial = serial.serial_for_url(port, baudrate=self.baud, bytesize=8, parity="N",
                                                 stopbits=1, timeout=self.default_timeout,
                                                 xonxoff=False, rtscts=False, dsrdtr=False)
        except serial.SerialException as e:
            code = getattr(e, "errno", None)
            if code == errno.ENOENT:
                raise PortError(f"serial port {port!r} does not exist ({_ports_here()})") from None
            if code in (errno.EACCES, errno.EPERM):
                raise PortError(f"cannot open serial port {port!r}: permission denied "
                                "(is your user in the dialout group?)") from None
            raise PortError(f"cannot open serial port {port!r}: {e}") from None
        self._serial.reset_input_buffer()

    def write(self, data):
        self._serial.write(bytes(data))
        self._serial.flush()

    def read(self, n, timeout):
        self._serial.timeout = max(0.0, timeout)
        return bytes(self._serial.read(n))

    def close(self):
        self._serial.close()
