"""Model of :class:`hdl.motion.adc.AD7476AInterface`: frames, their checks, timing."""

from .params import check_int

PARTS = {12: "AD7476A", 10: "AD7477A", 8: "AD7478A"}


class AD7476AInterfaceModel:
    """What the ADC interface makes of each 16-bit frame it reads.

    Parameters
    ----------
    sample_period : int, clock cycles
    sclk_half_period : int, clock cycles
    adc_bits : int
        12, 10 or 8.
    """

    def __init__(self, *, sample_period, sclk_half_period=1, adc_bits=12, sync_stages=2):
        self.sclk_half_period = check_int(sclk_half_period, "SCLK half period")
        if not isinstance(adc_bits, int) or isinstance(adc_bits, bool) or adc_bits not in PARTS:
            raise ValueError(f"ADC resolution must be 12, 10 or 8 bits, not {adc_bits!r}")
        self.adc_bits = adc_bits
        self.sync_stages = check_int(sync_stages, "Synchroniser stages", minimum=2)
        self.frame_cycles = sclk_half_period * 33 + 1
        self.sample_period = check_int(sample_period, "Sample period", minimum=self.frame_cycles + 2)
        self.frame_errors = 0
        self.overruns = 0
        self.pending = None

    def frame(self, code):
        """The 16 bits the part sends for ``code``, first bit as bit 15."""
        return code << (12 - self.adc_bits)

    def decode(self, word):
        """The code of a 16-bit frame, or ``None`` for a frame error."""
        zeros = 12 - self.adc_bits
        if word >> 12 or word & ((1 << zeros) - 1):
            return None
        return (word >> zeros) & ((1 << self.adc_bits) - 1)

    def receive(self, word, consumed=True):
        """One frame into the stream; ``consumed`` tells whether the previous code was taken."""
        code = self.decode(word)
        if consumed:
            self.pending = None
        if code is None:
            self.frame_errors = min(self.frame_errors + 1, 0xFFFF)
            return None
        if self.pending is not None:
            self.overruns = min(self.overruns + 1, 0xFFFF)
        self.pending = code
        return code

    def sample_rate(self, clk_hz):
        """Conversions per second, Hz."""
        return clk_hz / self.sample_period
