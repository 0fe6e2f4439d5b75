# amaranth: UnusedElaboratable=no
"""ADC interface: parameters, and the AD7476A bench on the Verilog."""

import pytest

from hdl.motion.adc import AD7476AInterface
from host.motion.adc import AD7476AInterfaceModel

from .helpers import run


@pytest.mark.parametrize("cls", [AD7476AInterface, AD7476AInterfaceModel])
@pytest.mark.parametrize("kwargs, exc, message", [
    ({"sample_period": 10}, ValueError, "Sample period must be an integer of at least 36, not 10"),
    ({"sample_period": 100.0}, TypeError, "Sample period must be an integer of at least 36, not 100.0"),
    ({"sample_period": 100, "adc_bits": 16}, ValueError, "ADC resolution must be 12, 10 or 8 bits, not 16"),
    ({"sample_period": 100, "sclk_half_period": 0}, ValueError,
     "SCLK half period must be a positive integer, not 0"),
])
def test_bad_parameters_are_rejected_with_exact_messages(cls, kwargs, exc, message):
    with pytest.raises(exc) as info:
        cls(**kwargs)
    assert str(info.value) == message


def test_stream_port_is_the_cpt_contract():
    from amaranth import unsigned
    from amaranth.lib import stream
    from mlcms.hdltools import emit
    core = AD7476AInterface(sample_period=250)
    emit(core, "adc")                                  # an elaboratable must be used
    members = core.signature.members
    assert members["sample"].flow.name == "Out"
    assert members["sample"].signature == stream.Signature(unsigned(12))
    assert members["frame_errors"].flow.name == "Out" and members["overruns"].flow.name == "Out"


@pytest.mark.parametrize("half, bits, period", [(1, 12, 60), (2, 10, 100)])
def test_frames_decoded_as_the_datasheet_says(sim_name, half, bits, period):
    run("adc", "test_adc", {"sample_period": period, "sclk_half_period": half, "adc_bits": bits},
        env={"SAMPLE_PERIOD": period, "HALF": half, "BITS": bits})
