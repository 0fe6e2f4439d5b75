"""Run the top-level benches on the system top (``firmware/system.py``):
the ground, platform and driver benches and the system bench share one
emit per process and one compile (``sim/firmware/view.py``: each bench sees
its design's pins through a view, the other design held in reset).

:func:`system_top` and :func:`system_key` (``sim/firmware/view.py``) are
the one definition of that top; every suite that runs a bench on it calls
:func:`run_system`, or ``run_bench(SYSTEM_NAME, lambda: system_top(bit_rate),
..., key=system_key(bit_rate))``, so that all share the emit and the compile.
"""

import subprocess
import sys

from mlcms import ROOT
from mlcms.toolchain import run_bench
from sim.firmware.view import SYSTEM_KEY, SYSTEM_NAME, system_key, system_top

__all__ = ["CLK_HZ", "OPTIONS", "SYSTEM_KEY", "SYSTEM_NAME", "system_key", "system_top", "run_system", "run",
           "verilog"]

#: The thesis' oscillator (spec/system.md).
CLK_HZ = 24_756_000
#: Each design's options: the ground design as on the ULX3S (with the CPT primary selector).
OPTIONS = {"platform": {}, "ground": {"selector": True}}


def run_system(module, testcase=None, **params):
    """Run the cocotb ``module`` (one ``testcase`` or all) on the system top's one compile."""
    return run_bench(SYSTEM_NAME, system_top, module, testcase=testcase, params=params, key=SYSTEM_KEY)


def run(name, testcase=None, **params):
    """Run ``sim/firmware/<name>_bench.py`` (one cocotb ``testcase`` or all) on the system top."""
    return run_system(f"sim.firmware.{name}_bench", testcase, **params)


def verilog(name):
    """One design's own Verilog, emitted in a fresh interpreter (the compile-time
    script of docs/firmware.md; the suite runs the benches on the system top)."""
    code = ("import sys; from firmware.designs import design; from mlcms.toolchain import emit; "
            f"sys.stdout.write(emit(design({name!r}, {CLK_HZ}, **{OPTIONS[name]!r}), {name!r}))")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"emitting {name} failed:\n{p.stderr[-3000:]}")
    return p.stdout
