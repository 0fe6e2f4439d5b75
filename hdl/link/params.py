"""Parameter checks shared by the link cores (exact messages, pinned by tests)."""

from contract.checks import check_int

#: The thesis' bit rates, bit/s.
THESIS_BIT_RATES = (768_000, 1_024_000, 1_280_000, 1_536_000)
#: The thesis' oscillator, Hz.
THESIS_CLK_HZ = 24_756_000
OVERSAMPLING = 16


def check_clk_hz(clk_hz):
    return check_int(clk_hz, "Clock frequency", minimum=1)


def check_bit_rate(bit_rate, clk_hz, oversampling=1):
    check_int(bit_rate, "Bit rate", minimum=1)
    if bit_rate * oversampling > clk_hz:
        if oversampling == 1:
            raise ValueError(f"Bit rate {bit_rate} bit/s is higher than the clock frequency "
                             f"{clk_hz} Hz")
        raise ValueError(f"Bit rate {bit_rate} bit/s needs a {oversampling}x sample tick of "
                         f"{bit_rate * oversampling} Hz, above the clock frequency {clk_hz} Hz")
    return bit_rate
