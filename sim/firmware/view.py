"""One design inside the system top (``firmware/system.py``), seen as if it were the DUT.

The ground, platform and driver benches run on the same compile as the
system bench: ``SystemTop`` with both designs, every pin a port
``<design>__<pin>``, each design on its own clock. :func:`view` gives a
bench the handles of one design under their own names::

    dut = view(dut, "ground")      # dut.radio__tx is the top's ground__radio__tx
    bench = Bench(dut, period_ps=PERIOD_PS)   # clk, rst: clk_ground, rst_ground

The other design's clock is never started: it stays in reset (its reset
held high, its clock low, its inputs at 0), so it does nothing and costs
little simulation time.

:func:`system_top` and :func:`system_key` are the one definition of that top
for every suite that runs on it (``tests/firmware/helpers.py``).
"""

import functools
import gc
import warnings

from sim.firmware.common import BIT_RATE, CLK_HZ

__all__ = ["SYSTEM_NAME", "SYSTEM_KEY", "system_top", "system_key", "ports", "view", "View"]

#: The system top's Verilog name (and build folder prefix).
SYSTEM_NAME = "system"


def system_top(bit_rate=BIT_RATE):
    """:func:`firmware.system.simulation_top` (the designs' benches run at 1.28 Mbit/s)."""
    from firmware.system import simulation_top

    return simulation_top(bit_rate)


def system_key(bit_rate=BIT_RATE):
    """The ``key`` of ``mlcms.toolchain.run_bench`` for :func:`system_top`: one emit per process."""
    from firmware.system import simulation_key

    return simulation_key(bit_rate)


#: :func:`system_key` of the benches' top.
SYSTEM_KEY = system_key()


@functools.cache
def ports():
    """``{design: {pin: is_input}}`` of :func:`system_top`, from its signature."""
    from amaranth.hdl import UnusedElaboratable
    from amaranth.lib.wiring import In

    from firmware.system import DOMAINS

    out = {name: {} for name in DOMAINS}
    # built for its signature only: collected here, its "never elaborated"
    # warning silenced, not in whichever test runs next
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnusedElaboratable)
        top = system_top()
        for path, member, _ in top.signature.flatten(top):
            if path[0] in out:
                out[path[0]]["__".join(map(str, path[1:]))] = member.flow == In
        del top
        gc.collect()
    return out


class View:
    """The pins of ``design`` in ``dut`` (a :func:`system_top`) under their own names.

    ``clk`` and ``rst`` are the design's ``clk_<design>`` and
    ``rst_<design>``, ``_log`` the top's log; any other attribute ``x`` is
    ``<design>__x``, and only a pin of the design: a wrong name raises
    ``AttributeError`` (as no such pin of the design alone would).
    """

    def __init__(self, dut, design):
        pins = ports()
        if design not in pins:
            raise ValueError(f"Design must be one of {', '.join(map(repr, pins))}, not {design!r}")
        handles = {"clk": _handle(dut, f"clk_{design}"), "rst": _handle(dut, f"rst_{design}")}
        # every pin resolved now: a top that is not system_top() fails here, by name
        for pin in pins[design]:
            handles[pin] = _handle(dut, f"{design}__{pin}")
        object.__setattr__(self, "_handles", handles)
        object.__setattr__(self, "_design", design)
        object.__setattr__(self, "_log", dut._log)
        object.__setattr__(self, "_dut", dut)

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._handles[name]
        except KeyError:
            raise AttributeError(f"the {self._design} design has no pin {name!r} "
                                 f"(no {self._design}__{name} in the system top)") from None

    def __setattr__(self, name, value):
        raise AttributeError(f"cannot set {name!r} on the {self._design} design's view: set a pin's .value")

    def __dir__(self):
        return sorted(self._handles)


def _handle(dut, name):
    try:
        return getattr(dut, name)
    except AttributeError:
        raise AttributeError(f"the top {getattr(dut, '_name', dut)!s} has no port {name!r}: "
                             f"not the system top of sim/firmware/view.py?") from None


def view(dut, design):
    """``design``'s pins in the system top ``dut`` (a :class:`View`); every
    other design held in reset, its clock stopped low, its inputs at 0."""
    v = View(dut, design)
    for other, pins in ports().items():
        if other == design:
            continue
        _handle(dut, f"rst_{other}").value = 1
        _handle(dut, f"clk_{other}").value = 0
        for pin, is_input in pins.items():
            if is_input:
                _handle(dut, f"{other}__{pin}").value = 0
    return v
