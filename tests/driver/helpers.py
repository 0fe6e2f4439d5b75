"""A board on a pseudo-terminal: the register file's host model answers on
the slave end of a pty, so :class:`host.driver.SerialTransport` (pyserial)
and ``mlcms monitor --port`` run as on a board's USB serial port."""

import os
import select
import threading

from host.driver.fake import map_with_identity
from host.ground.regfile import RegisterFileModel


class PtyBoard:
    """``with PtyBoard() as board:`` ``board.port`` is a serial port with the
    ground design's register file behind it (frame timeout 1 ms)."""

    def __init__(self, design_id=None, version=None, silent=False):
        regmap = None if design_id is None and version is None else \
            map_with_identity(design_id=design_id, version=version)
        self.model = RegisterFileModel(regmap)
        self.silent = silent
        self._stop = threading.Event()

    def __enter__(self):
        self._master, self._slave = os.openpty()
        self.port = os.ttyname(self._slave)
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(2)
        os.close(self._master)
        os.close(self._slave)

    def _serve(self):
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 1e-3)
            if ready:
                try:
                    data = os.read(self._master, 4096)
                except OSError:
                    return
                replies = self.model.feed(data)
            else:
                replies = self.model.timeout()     # a quiet millisecond inside a frame
            if not self.silent:
                for r in replies:
                    os.write(self._master, r)
