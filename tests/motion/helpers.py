"""Run the motion benches: each core built once per parameter set, through
:func:`mlcms.toolchain.run_bench`."""

from mlcms.toolchain import run_bench


def make(kind, **core):
    """The motion core ``kind`` with parameters ``core``, and its top-level name."""
    if kind == "quadrature":
        from hdl.motion.quadrature import QuadratureDecoder
        return QuadratureDecoder(**core), "quadrature"
    if kind == "commutator":
        from hdl.motion.commutator import Commutator
        return Commutator(**core), "commutator"
    if kind == "dac":
        from hdl.motion.dac import AD5754RInterface
        return AD5754RInterface(**core), "dac"
    if kind == "adc":
        from hdl.motion.adc import AD7476AInterface
        return AD7476AInterface(**core), "adc"
    raise ValueError(f"no motion core {kind!r}")


def run(kind, core, testcase=None, **params):
    """Run ``sim/motion/<kind>_bench.py`` (one ``testcase`` or all) on core
    ``kind`` built with parameters ``core``; ``params`` reach the bench."""
    return run_bench(kind, lambda: make(kind, **core)[0], f"sim.motion.{kind}_bench",
                     testcase=testcase, params=params, key=tuple(sorted(core.items())))
