"""Every motion core's Verilog passes ``verilator --lint-only -Wall`` (project waivers only)."""

from fractions import Fraction

import pytest

from mlcms.hdltools import emit, verilator_lint

from .helpers import make

CASES = [
    ("quadrature", {"filter_length": 1}),
    ("quadrature", {"filter_length": 4}),
    ("commutator", {"counts_per_period": Fraction(157080, 9)}),
    ("commutator", {"counts_per_period": 30000}),
    ("dac", {"sclk_half_period": 1}),
    ("dac", {"sclk_half_period": 2}),
    ("adc", {"sample_period": 60}),
    ("adc", {"sample_period": 100, "sclk_half_period": 2, "adc_bits": 8}),
]


@pytest.mark.parametrize("kind, params", CASES, ids=[f"{k}-{'-'.join(map(str, p.values()))}" for k, p in CASES])
def test_verilog_is_lint_clean(sim_name, kind, params):
    core, top = make(kind, **params)
    ok, log = verilator_lint(emit(core, top), top)
    assert ok, log
