"""Build each motion core's Verilog once per parameter set and run a cocotb module."""

import functools

from mlcms.hdltools import emit
from sim import runner


@functools.cache
def built(kind, **params):
    """Build directory of core ``kind`` with ``params`` (cached per process; runner caches by content)."""
    core, top = make(kind, **params)
    verilog = emit(core, top)
    return runner.build(top, {f"{top}.v": verilog}, top), top


def make(kind, **params):
    if kind == "quadrature":
        from hdl.motion.quadrature import QuadratureDecoder
        return QuadratureDecoder(**params), "quadrature"
    if kind == "commutator":
        from hdl.motion.commutator import Commutator
        return Commutator(**params), "commutator"
    if kind == "dac":
        from hdl.motion.dac import AD5754RInterface
        return AD5754RInterface(**params), "dac"
    if kind == "adc":
        from hdl.motion.adc import AD7476AInterface
        return AD7476AInterface(**params), "adc"
    raise ValueError(kind)


def run(kind, module, params=None, env=None, testcase=None):
    build_dir, top = built(kind, **(params or {}))
    return runner.run(build_dir, top, f"sim.motion.{module}", testcase=testcase, env=env or {})
