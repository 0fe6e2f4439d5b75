"""``sim/firmware/view.py`` without a simulator: a stand-in for the system top's
cocotb handle, with the pins of its signature (``firmware/system.py``)."""

import logging

import pytest

from sim.firmware.view import ports, view

#: The platform design's inputs, written out from firmware/signatures.py
#: (radio, three encoders, the bus ADC's data line).
PLATFORM_INPUTS = {"radio__rx", "adc__sdata", *(f"encoder{m}__{p}" for m in range(3) for p in ("a", "b", "index"))}
GROUND_INPUTS = {"radio__rx", "spi__cs_n", "spi__sclk", "spi__copi", "uart__rx"}


class Handle:
    def __init__(self, name):
        self.name, self.value = name, "untouched"


class Top:
    """Like a cocotb top: a missing child raises AttributeError."""

    def __init__(self, names):
        self._name = "system"
        self._log = logging.getLogger("test_view")
        for n in names:
            setattr(self, n, Handle(n))


def system_names():
    names = ["clk_ground", "rst_ground", "clk_platform", "rst_platform"]
    for design, pins in ports().items():
        names += [f"{design}__{p}" for p in pins]
    return names


def test_the_inputs_are_the_designs_inputs():
    assert {p for p, i in ports()["platform"].items() if i} == PLATFORM_INPUTS
    assert {p for p, i in ports()["ground"].items() if i} == GROUND_INPUTS
    assert "cpt_primary__enable5" in ports()["ground"] and "link" in ports()["platform"]


def test_a_view_maps_the_pins_and_holds_the_other_design_in_reset():
    top = Top(system_names())
    g = view(top, "ground")
    assert g.radio__tx is top.ground__radio__tx and g.spi__cipo is top.ground__spi__cipo
    assert g.clk is top.clk_ground and g.rst is top.rst_ground and g._log is top._log
    assert top.rst_platform.value == 1 and top.clk_platform.value == 0
    for pin, is_input in ports()["platform"].items():
        assert getattr(top, f"platform__{pin}").value == (0 if is_input else "untouched"), pin
    # its own pins, clock and reset untouched: the bench drives them
    assert top.clk_ground.value == top.rst_ground.value == top.ground__uart__rx.value == "untouched"
    p = view(top, "platform")
    assert p.dac__sclk is top.platform__dac__sclk and p.link is top.platform__link
    assert top.rst_ground.value == 1 and top.ground__uart__rx.value == 0


def test_a_wrong_name_fails_loudly():
    top = Top(system_names() + ["ground__internal"])
    g = view(top, "ground")
    with pytest.raises(AttributeError, match="the ground design has no pin 'dac__sclk'"):
        g.dac__sclk                                     # a platform pin
    with pytest.raises(AttributeError, match="the ground design has no pin 'internal'"):
        g.internal                                      # in the top, but not a pin
    with pytest.raises(AttributeError, match="cannot set 'radio__rx'"):
        g.radio__rx = 1                                 # would create nothing on the DUT
    with pytest.raises(ValueError, match="Design must be one of 'ground', 'platform', not 'selftest'"):
        view(top, "selftest")


def test_a_top_without_a_pin_fails_at_the_view():
    top = Top([n for n in system_names() if n != "platform__encoder2__index"])
    with pytest.raises(AttributeError, match="no port 'platform__encoder2__index'"):
        view(top, "platform")
    with pytest.raises(AttributeError, match="no port 'platform__encoder2__index'"):
        view(top, "ground")                             # holding the other design's inputs at 0
