# amaranth: UnusedElaboratable=no
"""DAC interface: parameters, rate, and the AD5754R bench on the Verilog."""

import pytest

from hdl.motion.dac import AD5754RInterface
from host.motion.dac import AD5754RInterfaceModel

from .helpers import run


@pytest.mark.parametrize("cls", [AD5754RInterface, AD5754RInterfaceModel])
@pytest.mark.parametrize("value, exc", [(0, ValueError), (1.0, TypeError)])
def test_bad_sclk_half_period_is_rejected(cls, value, exc):
    with pytest.raises(exc) as info:
        cls(sclk_half_period=value)
    assert str(info.value) == f"SCLK half period must be a positive integer, not {value!r}"


def test_update_rate_is_at_least_20_khz_for_all_six_at_the_thesis_clock():
    # 24.756 MHz with SCLK = 12.4 MHz (half period 1): within the AD5754R's 30 MHz
    assert AD5754RInterfaceModel(sclk_half_period=1).update_rate(24.756e6) >= 20e3
    assert AD5754RInterfaceModel(sclk_half_period=4).update_rate(24.756e6) >= 20e3


@pytest.mark.parametrize("half", [1, 2])
def test_frames_decoded_as_the_datasheet_says_carry_the_setpoints(sim_name, half):
    run("dac", {"sclk_half_period": half}, half=half)
