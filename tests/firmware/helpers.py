"""Run the top-level benches: each design emitted once per process and
compiled once per content (``mlcms.toolchain.compile_design``).

The Verilog is emitted in a fresh interpreter: Amaranth names some
internal ports by a process-wide counter (``port$3438$0``), so the same
design emitted after other designs in one pytest process gives different
text, and the compile cache (keyed by content) would build it again.
"""

import subprocess
import sys

from mlcms import ROOT
from mlcms.toolchain import compile_design, simulate

#: The thesis' oscillator (spec/system.md).
CLK_HZ = 24_756_000
#: Each design's options: the ground design as on the ULX3S (with the CPT primary selector).
OPTIONS = {"platform": {}, "ground": {"selector": True}}
_VERILOG = {}


def verilog(name):
    """The design's Verilog, emitted in a fresh interpreter (cached per process)."""
    if name not in _VERILOG:
        code = ("import sys; from firmware.designs import design; from mlcms.toolchain import emit; "
                f"sys.stdout.write(emit(design({name!r}, {CLK_HZ}, **{OPTIONS[name]!r}), {name!r}))")
        p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"emitting {name} failed:\n{p.stderr[-3000:]}")
        _VERILOG[name] = p.stdout
    return _VERILOG[name]


def run(name, testcase=None, **params):
    """Run ``sim/firmware/<name>_bench.py`` (one cocotb ``testcase`` or all) on the design
    ``name``; the steps of ``mlcms.toolchain.run_bench`` with the Verilog from :func:`verilog`."""
    build = compile_design(name, {f"{name}.v": verilog(name)}, name)
    return simulate(build, name, f"sim.firmware.{name}_bench", testcase=testcase, params=params)
