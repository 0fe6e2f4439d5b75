"""Model of :class:`hdl.motion.dac.AD5754RInterface`: the frames it sends, and their timing."""

from contract.checks import check_int

REG_DAC, REG_RANGE, REG_POWER = 0, 1, 2
ADDR_ALL = 4
RANGE_PM10V = 4
POWER_ON = 0x1F


def frame_word(reg, addr, value):
    """24-bit AD5754R write frame: ``R/W=0, 0, REG[2:0], A[2:0], D[15:0]``."""
    return (reg << 19) | (addr << 16) | (value & 0xFFFF)


class AD5754RInterfaceModel:
    """Frames and timing of the DAC interface.

    Parameters
    ----------
    sclk_half_period : int, clock cycles
    """

    FRAME_TICKS = 52
    LDAC_TICKS = 2

    def __init__(self, *, sclk_half_period=1):
        self.sclk_half_period = check_int(sclk_half_period, "SCLK half period", minimum=1)
        self.cycles_per_update = sclk_half_period * (3 * self.FRAME_TICKS + self.LDAC_TICKS)

    @staticmethod
    def startup_frames():
        """``[(word to DAC 0, word to DAC 1), ...]`` written once after reset."""
        rng = frame_word(REG_RANGE, ADDR_ALL, RANGE_PM10V)
        pwr = frame_word(REG_POWER, 0, POWER_ON)
        return [(rng, rng), (pwr, pwr)]

    @staticmethod
    def update_frames(setpoints):
        """Frames of one update from six signed setpoints, then ``LDAC``."""
        if len(setpoints) != 6:
            raise ValueError(f"Setpoints must be six values, not {len(setpoints)}")
        return [(frame_word(REG_DAC, ch, setpoints[ch]), frame_word(REG_DAC, ch, setpoints[3 + ch]))
                for ch in range(3)]

    def update_rate(self, clk_hz):
        """Updates of all six outputs per second, Hz."""
        return clk_hz / self.cycles_per_update
