"""Parameter checks shared by the link cores (exact messages, pinned by tests)."""

#: The thesis' bit rates, bit/s.
THESIS_BIT_RATES = (768_000, 1_024_000, 1_280_000, 1_536_000)
#: The thesis' oscillator, Hz.
THESIS_CLK_HZ = 24_756_000
OVERSAMPLING = 16


def check_clk_hz(clk_hz):
    if not isinstance(clk_hz, int) or isinstance(clk_hz, bool) or clk_hz <= 0:
        raise TypeError(f"Clock frequency must be a positive integer, not {clk_hz!r}")


def check_bit_rate(bit_rate, clk_hz, oversampling=1):
    if not isinstance(bit_rate, int) or isinstance(bit_rate, bool) or bit_rate <= 0:
        raise TypeError(f"Bit rate must be a positive integer, not {bit_rate!r}")
    if bit_rate * oversampling > clk_hz:
        if oversampling == 1:
            raise ValueError(f"Bit rate {bit_rate} bit/s is higher than the clock frequency "
                             f"{clk_hz} Hz")
        raise ValueError(f"Bit rate {bit_rate} bit/s needs a {oversampling}x sample tick of "
                         f"{bit_rate * oversampling} Hz, above the clock frequency {clk_hz} Hz")
