"""CRC-16/USB, table driven and vectorised over numpy arrays.

Parameters (RevEng catalogue "CRC-16/USB"): width 16, poly 0x8005, init
0xFFFF, refin and refout true, xorout 0xFFFF, check 0xB4C8 over the ASCII
bytes ``123456789``. The same algorithm is ``amaranth.lib.crc.catalog.CRC16_USB``
(the tests hold this table against it and against the check value).
"""

import numpy as np

POLY = 0x8005
INIT = 0xFFFF
XOROUT = 0xFFFF
CHECK = 0xB4C8


def _reflect(value, width):
    return int(f"{value:0{width}b}"[::-1], 2)


def _table():
    rpoly = _reflect(POLY, 16)
    table = np.zeros(256, dtype=np.uint16)
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ rpoly if c & 1 else c >> 1
        table[n] = c
    return table


TABLE = _table()


def crc16_usb(data):
    """CRC-16/USB of a bytes-like object, as an int."""
    crc = INIT
    for b in bytes(data):
        crc = (crc >> 8) ^ int(TABLE[(crc ^ b) & 0xFF])
    return crc ^ XOROUT


def crc16_usb_rows(byte_rows):
    """CRC-16/USB of every row of a ``(n, k)`` uint8 array, as uint16 ``(n,)``."""
    byte_rows = np.asarray(byte_rows, dtype=np.uint8)
    crc = np.full(byte_rows.shape[0], INIT, dtype=np.uint16)
    for i in range(byte_rows.shape[1]):
        crc = (crc >> 8) ^ TABLE[(crc ^ byte_rows[:, i]) & 0xFF]
    return crc ^ np.uint16(XOROUT)
