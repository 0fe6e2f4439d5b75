"""Proofs for all time (k-induction, Yosys ``sat -tempinduct``) of the CPT
cores' safety properties at the shipped configurations, and the mutants each
proof must reject (``sim/cpt/formal.py``, ``docs/cpt.md`` "Proofs").

A mutant is checked twice: at a small configuration, where the search from
reset must find a concrete counterexample to the one property it breaks
(so the mutant is really wrong, not merely unprovable), and at the shipped
configuration, where the proof must not go through.
"""

import gc
import warnings

import pytest
from amaranth.hdl import UnusedElaboratable

from hdl.cpt.buffer import BufferController
from hdl.cpt.cores import buffer_parameters, selector_parameters
from hdl.cpt.selector import PrimarySelector
from sim.cpt.formal import (BUFFER_MUTANTS, BUFFER_PROPERTIES, SELECTOR_MUTANTS,
                            SELECTOR_PROPERTIES, BufferProof, SelectorProof)
from sim.formal import component_ports, prove

# Small enough that every mutant's violation lies within a few cycles of reset.
SMALL_SELECTOR = dict(layout=((-5, 5, -5, 5), (5, 15, -5, 5), (-5, 5, 5, 15)), dead_zone=2,
                      dead_time=9, mode_lead=3, position_bits=6)
SMALL_BUFFER = dict(adc_bits=6, min_on=3, min_off=4, timeout=6, error_bits=2)
SEARCH_DEPTH = 20


def shipped_selector(cls=PrimarySelector):
    return cls(**selector_parameters())


def shipped_buffer(cls=BufferController):
    return cls(**buffer_parameters())


def test_the_shipped_parameters_are_the_thesis_times_at_24_756_mhz():
    # 30 ms, 5 ms, 10 us and 1 ms at 24.756 MHz, rounded to whole cycles.
    p = selector_parameters()
    assert (p["dead_time"], p["mode_lead"], p["dead_zone"]) == (742_680, 123_780, 1000)
    assert buffer_parameters() == dict(min_on=248, min_off=248, timeout=24_756)


def test_selector_properties_hold_for_all_time_at_the_shipped_configuration():
    core = shipped_selector()
    result = prove(SelectorProof(core), component_ports(core))
    assert result.proven, result.log
    assert result.steps == 1


def test_buffer_controller_properties_hold_for_all_time_at_the_shipped_configuration():
    core = shipped_buffer()
    result = prove(BufferProof(core), component_ports(core))
    assert result.proven, result.log
    assert result.steps == 1


def test_the_proofs_also_hold_at_the_small_configurations():
    for wrapper, core in ((SelectorProof, PrimarySelector(**SMALL_SELECTOR)),
                          (BufferProof, BufferController(**SMALL_BUFFER))):
        result = prove(wrapper(core), component_ports(core))
        assert result.proven, result.log


@pytest.mark.parametrize("name", sorted(SELECTOR_MUTANTS))
def test_selector_mutant_is_rejected(name):
    cls, prop = SELECTOR_MUTANTS[name]
    assert prop in SELECTOR_PROPERTIES
    small = cls(**SMALL_SELECTOR)
    found = prove(SelectorProof(small, properties=[prop], invariants=False),
                  component_ports(small), max_steps=SEARCH_DEPTH)
    assert found.status == "counterexample", found.log
    shipped = shipped_selector(cls)
    assert not prove(SelectorProof(shipped), component_ports(shipped)).proven


@pytest.mark.parametrize("name", sorted(BUFFER_MUTANTS))
def test_buffer_mutant_is_rejected(name):
    cls, prop = BUFFER_MUTANTS[name]
    assert prop in BUFFER_PROPERTIES
    small = cls(**SMALL_BUFFER)
    found = prove(BufferProof(small, properties=[prop], invariants=False),
                  component_ports(small), max_steps=SEARCH_DEPTH)
    assert found.status == "counterexample", found.log
    shipped = shipped_buffer(cls)
    assert not prove(BufferProof(shipped), component_ports(shipped)).proven


def test_a_hot_swap_within_one_cycle_is_a_dead_time_violation():
    # The earlier monitor counted from the cycle after a fall and so let an
    # enable rise in the very cycle another fell (001 -> 010).
    cls, _ = SELECTOR_MUTANTS["hot_swap"]
    small = cls(**SMALL_SELECTOR)
    found = prove(SelectorProof(small, properties=["dead_time"], invariants=False),
                  component_ports(small), max_steps=SEARCH_DEPTH)
    assert found.status == "counterexample"
    enable = found.trace("enable")
    swaps = [(a, b) for a, b in zip(enable, enable[1:]) if a and b and a != b]
    assert swaps and all(a & b == 0 for a, b in swaps), enable


@pytest.mark.parametrize("claim", [dict(dead_time=10), dict(mode_lead=4)])
def test_selector_claims_one_cycle_stronger_than_built_fail(claim):
    core = PrimarySelector(**SMALL_SELECTOR)
    props = ["dead_time"] if "dead_time" in claim else ["mode_lead", "mode_lag"]
    found = prove(SelectorProof(core, properties=props, invariants=False, **claim),
                  component_ports(core), max_steps=SEARCH_DEPTH)
    assert found.status == "counterexample"


@pytest.mark.parametrize("claim", [dict(min_on=4), dict(min_off=5)])
def test_buffer_claims_one_cycle_stronger_than_built_fail(claim):
    core = BufferController(**SMALL_BUFFER)
    found = prove(BufferProof(core, properties=list(claim), invariants=False, **claim),
                  component_ports(core), max_steps=SEARCH_DEPTH)
    assert found.status == "counterexample"


def test_unknown_property_names_are_refused():
    # The wrapper exists (unused) before its __init__ raises: collect it quietly.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnusedElaboratable)
        with pytest.raises(ValueError, match=r"Unknown selector properties \['dead_tme'\]"):
            SelectorProof(None, properties=["dead_tme"])
        gc.collect()
