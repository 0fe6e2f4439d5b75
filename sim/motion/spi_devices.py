"""cocotb models of the SPI parts, decoding frames the way their datasheets say.

``AD5754R``: 24-bit words framed by SYNC low, bits taken MSB first on the
falling edge of SCLK; DB23 R/W, DB22 zero, DB21..19 REG, DB18..16 A,
DB15..0 data; LDAC falling copies input to DAC registers. ``AD7476A``: CS
falling starts a conversion and puts the first of four leading zeros on
SDATA; each SCLK falling edge clocks out the next bit (second leading zero,
..., DB11 .. DB0); after the 16th falling edge SDATA is three-state. Both
record timing violations instead of raising inside the simulator.
"""

import cocotb
from cocotb.triggers import FallingEdge, First, RisingEdge, Timer
from cocotb.utils import get_sim_time


class AD5754R:
    """One AD5754R on ``sclk``, ``sync_n``, ``ldac_n`` and data bit ``lane`` of ``sdin``."""

    SCLK_MAX_HZ = 30e6

    def __init__(self, dut, lane, start=True):
        self.dut, self.lane = dut, lane
        self.input = [0] * 4
        self.dac = [0] * 4
        self.range = [None] * 4
        self.power = 0
        self.frames = []          # every 24-bit word received
        self.updates = []         # (time ns, DAC registers) at each LDAC fall
        self.errors = []
        if start:
            _start_bus(dut, [self])

    def _frame(self, bits):
        if len(bits) != 24:
            self.errors.append(f"frame of {len(bits)} bits")
            return
        word = int("".join(map(str, bits)), 2)
        self.frames.append(word)
        self._write(word)

    def _write(self, word):
        rw, zero = word >> 23, (word >> 22) & 1
        reg, addr, value = (word >> 19) & 7, (word >> 16) & 7, word & 0xFFFF
        if rw or zero:
            self.errors.append(f"not a write frame: {word:06x}")
            return
        chans = range(4) if addr == 4 else [addr] if addr < 4 else []
        if reg == 0:
            for c in chans:
                self.input[c] = value - (1 << 16) if value & 0x8000 else value
        elif reg == 1:
            for c in chans:
                self.range[c] = value & 7
        elif reg == 2:
            self.power = value & 0x1F



class AD5754RPair:
    """The AD5754Rs of one bus (shared SCLK, SYNC and LDAC; one ``sdin`` bit
    each), decoded by one coroutine: the same frames, words and updates as
    one :class:`AD5754R` per lane, at half the simulator wake-ups.

    ``chips``: the :class:`AD5754R` of each lane (``updates``, ``errors``, ...).
    """

    def __init__(self, dut, lanes=(0, 1)):
        self.dut = dut
        self.chips = [AD5754R(dut, lane, start=False) for lane in lanes]
        _start_bus(dut, self.chips)


def _start_bus(dut, chips):
    """Decode the bus's frames and LDAC for ``chips`` (one coroutine each, for all of them)."""
    cocotb.start_soon(_frames(dut, chips))
    cocotb.start_soon(_ldac(dut, chips))


async def _frames(dut, chips):
    """24-bit words framed by SYNC low, bits taken on SCLK falling, each chip its lane."""
    while True:
        await FallingEdge(dut.sync_n)
        words, last_fall = [], None
        while True:
            trig = await First(FallingEdge(dut.sclk), RisingEdge(dut.sync_n))
            if trig is not None and int(dut.sync_n.value) == 1:
                break
            now = get_sim_time("ns")
            if last_fall is not None and 1e9 / (now - last_fall) > AD5754R.SCLK_MAX_HZ * 1.0001:
                for chip in chips:
                    chip.errors.append(f"SCLK faster than 30 MHz at {now} ns")
            last_fall = now
            words.append(int(dut.sdin.value))
        for chip in chips:
            chip._frame([(w >> chip.lane) & 1 for w in words])


async def _ldac(dut, chips):
    """LDAC falling copies each chip's input registers to its DAC registers."""
    while True:
        await FallingEdge(dut.ldac_n)
        now = get_sim_time("ns")
        for chip in chips:
            chip.dac = list(chip.input)
            chip.updates.append((now, list(chip.dac)))


class AD7476A:
    """An AD7476A (12 bits; ``bits`` 10 or 8 for the AD7477A / AD7478A) on ``cs_n``, ``sclk``, ``sdata``.

    ``codes`` is called at each CS fall and returns ``(code, corrupt)``:
    ``corrupt`` is a 16-bit mask XORed onto the frame (a bad leading zero).
    """

    SCLK_MAX_HZ = 20e6
    T_QUIET_NS = 50
    T_ACCESS_NS = 25          # SCLK falling to SDATA valid (datasheet t4 is at most 40 ns at 3 V)

    def __init__(self, dut, codes, bits=12):
        self.dut, self.codes, self.bits = dut, codes, bits
        self.sent = []
        self.errors = []
        self.conversions = []     # CS fall times, ns
        dut.sdata.value = 1
        cocotb.start_soon(self._run())

    def frame(self, code):
        return code << (12 - self.bits)       # 4 leading zeros, data, trailing zeros

    async def _run(self):
        dut = self.dut
        last_rise = None
        while True:
            await FallingEdge(dut.cs_n)
            now = get_sim_time("ns")
            if last_rise is not None and now - last_rise < self.T_QUIET_NS:
                self.errors.append(f"t_quiet {now - last_rise} ns")
            self.conversions.append(now)
            code, corrupt = self.codes()
            word = self.frame(code) ^ corrupt
            self.sent.append((code, corrupt))
            dut.sdata.value = (word >> 15) & 1        # first leading zero, on CS falling
            falls, last_fall = 0, None
            while True:
                await First(FallingEdge(dut.sclk), RisingEdge(dut.cs_n))
                t = get_sim_time("ns")
                if int(dut.cs_n.value) == 1:
                    last_rise = t
                    break
                if last_fall is not None and 1e9 / (t - last_fall) > self.SCLK_MAX_HZ * 1.0001:
                    self.errors.append("SCLK faster than 20 MHz")
                last_fall = t
                falls += 1
                await Timer(self.T_ACCESS_NS, unit="ns")
                dut.sdata.value = (word >> (15 - falls)) & 1 if falls < 16 else 1  # 16th: three-state (pulled up)
            if falls != 16:
                self.errors.append(f"CS rose after {falls} SCLK falling edges (conversion aborted)")
