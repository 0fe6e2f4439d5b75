"""Model of :class:`hdl.motion.adc.AD7476AInterface`: frames, their checks, timing."""

from contract.checks import check_choice, check_int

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
        self.sclk_half_period = check_int(sclk_half_period, "SCLK half period", minimum=1)
        check_int(adc_bits, "ADC resolution")
        self.adc_bits = check_choice(adc_bits, "ADC resolution", tuple(PARTS))
        self.sync_stages = check_int(sync_stages, "Synchroniser stages", minimum=2)
        self.frame_cycles = sclk_half_period * 33 + 1
        self.sample_period = check_int(sample_period, "Sample period", minimum=self.frame_cycles + 2)
        self.frame_errors = 0

    def frame(self, code):
        """The 16 bits the part sends for ``code``, first bit as bit 15."""
        return code << (12 - self.adc_bits)

    def decode(self, word):
        """The code of a 16-bit frame, or ``None`` for a frame error."""
        zeros = 12 - self.adc_bits
        if word >> 12 or word & ((1 << zeros) - 1):
            return None
        return (word >> zeros) & ((1 << self.adc_bits) - 1)

    def receive(self, word):
        """One frame into the stream: its code, or ``None`` (a counted frame error)."""
        code = self.decode(word)
        if code is None:
            self.frame_errors = min(self.frame_errors + 1, 0xFFFF)
        return code

    def sample_rate(self, clk_hz):
        """Conversions per second, Hz."""
        return clk_hz / self.sample_period
