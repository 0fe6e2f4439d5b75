"""The bench build's own pieces: which signals a Verilator build makes public."""

import pytest

from mlcms.toolchain import write_public_ports, top_ports

VERILOG = """
module inner(clk, q);
  input clk;
  output q;
endmodule

(* top = 1 *)
module top(clk, rst,
    packet__payload, \\odd.name );
  input clk;
endmodule
"""


def test_only_the_top_modules_ports_are_made_public(tmp_path):
    assert top_ports({"a.v": VERILOG}, "top") == ["clk", "rst", "packet__payload", "\\odd.name"]
    text = write_public_ports(tmp_path / "p.vlt", {"a.v": VERILOG}, "top").read_text().splitlines()
    assert text[0] == "`verilator_config"
    assert text[1:] == [f'public_flat_rw -module "top" -var "{p}"'
                        for p in ("clk", "rst", "packet__payload", "odd.name")]
    assert top_ports({"a.v": VERILOG}, "inner") == ["clk", "q"]


def test_a_top_that_is_not_in_the_sources_is_a_clear_error():
    with pytest.raises(ValueError, match="no module 'missing' with a port list in the sources"):
        top_ports({"a.v": VERILOG}, "missing")
