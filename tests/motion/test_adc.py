# amaranth: UnusedElaboratable=no
"""ADC interface: parameters, and the AD7476A bench on the Verilog."""

import pytest

from hdl.motion.adc import AD7476AInterface
from host.motion.adc import AD7476AInterfaceModel

from .helpers import run


@pytest.mark.parametrize("cls", [AD7476AInterface, AD7476AInterfaceModel])
@pytest.mark.parametrize("kwargs, exc, message", [
    ({"sample_period": 10}, ValueError, "Sample period must be an integer >= 36, not 10"),
    ({"sample_period": 100.0}, TypeError, "Sample period must be an integer >= 36, not 100.0"),
    ({"sample_period": 100, "adc_bits": 16}, ValueError, "ADC resolution must be one of 12, 10, 8, not 16"),
    ({"sample_period": 100, "adc_bits": 12.0}, TypeError, "ADC resolution must be an integer, not 12.0"),
    ({"sample_period": 100, "adc_bits": True}, TypeError, "ADC resolution must be an integer, not True"),
    ({"sample_period": 100, "sclk_half_period": 0}, ValueError,
     "SCLK half period must be a positive integer, not 0"),
])
def test_bad_parameters_are_rejected_with_exact_messages(cls, kwargs, exc, message):
    with pytest.raises(exc) as info:
        cls(**kwargs)
    assert str(info.value) == message


def test_sample_stream_connects_to_the_cpt_buffer_controller():
    """The contract between the two subsystems: ``wiring.connect`` accepts it."""
    from amaranth import Module
    from amaranth.lib import wiring

    from hdl.cpt.buffer import BufferController
    from mlcms.toolchain import emit

    class Top(wiring.Component):
        def __init__(self):
            super().__init__({"sdata": wiring.In(1), "shorted": wiring.Out(1)})

        def elaborate(self, platform):
            m = Module()
            m.submodules.adc = adc = AD7476AInterface(sample_period=250)
            m.submodules.buffer = buffer = BufferController()
            wiring.connect(m, adc.sample, buffer.adc)
            m.d.comb += [adc.sdata.eq(self.sdata), self.shorted.eq(buffer.shorted)]
            return m

    assert AD7476AInterface(sample_period=250).signature.members["sample"].signature.always_ready
    assert "module top" in emit(Top(), "top")


@pytest.mark.parametrize("half, bits, period", [(1, 12, 60), (2, 10, 100)])
def test_frames_decoded_as_the_datasheet_says(sim_name, half, bits, period):
    core = {"sample_period": period, "sclk_half_period": half, "adc_bits": bits}
    run("adc", core, **core)
