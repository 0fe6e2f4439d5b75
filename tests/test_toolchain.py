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


def test_a_bench_run_with_waves_dumps_the_inner_signals_too_and_prints_the_path(sim_name, capfd):
    # Only the ports are public to VPI (write_public_ports); the dump must
    # still hold the design's inner signals, what a failing bench is read by.
    import re
    from pathlib import Path

    from hdl.motion.dac import AD5754RInterface
    from mlcms.toolchain import emit, run_bench

    run_bench("dac", lambda: AD5754RInterface(sclk_half_period=1), "sim.motion.dac_bench",
              params={"half": 1}, key=("waves", 1), waves=True)
    printed = re.findall(r"^waveform: (.+)$", capfd.readouterr().err, re.MULTILINE)
    assert len(printed) == 1 and Path(printed[0]).is_file(), printed
    dump = Path(printed[0])
    ports = set(top_ports({"dac.v": emit(AD5754RInterface(sclk_half_period=1), "dac")}, "dac"))
    if dump.suffix == ".vcd":
        names = set(re.findall(r"\$var \S+ \d+ \S+ (\S+)", dump.read_text()))
        assert ports <= names, ports - names
        assert len(names - ports) >= 5, names
    else:
        assert dump.suffix == ".fst" and dump.stat().st_size > 0


def test_the_shared_verilator_runtime_holds_no_object_built_against_a_design(sim_name):
    # cocotb's main includes the design's Vtop.h: a copy of it in another
    # design's build corrupts the heap. Whatever the cache holds must depend
    # only on installed files (absolute paths), never on a build folder's.
    if sim_name != "verilator":
        pytest.skip("the runtime cache is Verilator's")
    from hdl.motion.dac import AD5754RInterface
    from mlcms.toolchain import BUILD, run_bench

    run_bench("dac", lambda: AD5754RInterface(sclk_half_period=1), "sim.motion.dac_bench",
              params={"half": 1}, key=(("sclk_half_period", 1),))
    caches = [c for c in (BUILD / "sim" / "verilator").glob("_runtime-*")
              if c.is_dir() and (c / ".complete").exists()]
    assert caches
    for cache in caches:
        objects = sorted(cache.glob("*.o"))
        assert objects and not (cache / "verilator.o").exists(), objects
        for obj in objects:
            words = obj.with_suffix(".d").read_text().replace("\\\n", " ").split()
            local = [w for w in words if not w.endswith(":") and not w.startswith("/")]
            assert not local, (obj.name, local)
