"""Both FPGA designs in one top level, each on its own clock: the system benches' DUT.

::

    clk_ground, rst_ground -> GroundDesign  (domain "ground")  ground__*   pins
    clk_platform, rst_platform -> PlatformDesign (domain "platform") platform__* pins

Nothing joins the two inside: the radio lines are ports (``ground__radio__tx``,
``platform__radio__rx``, ...), and the bench joins them through its channel
model (``sim/system/channel.py``), as the air does between two boards. The two
clocks are two crystals: the bench drives them at their own periods and
phases. Every pin of both designs is a port named ``<design>__<group>__<pin>``,
so a bench of one design alone can run on this top too (the other's clock
stopped).

It is a simulation top: on a board each design is its own top
(``firmware/top.py``).
"""

from amaranth import ClockDomain, ClockSignal, DomainRenamer, Module, ResetSignal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from contract.checks import check_int

from .ground import GroundDesign
from .platform import PlatformDesign

__all__ = ["SystemTop", "DOMAINS", "NAME", "CLK_HZ", "simulation_top", "simulation_key"]

#: The designs, in the order of their ports.
DOMAINS = ("ground", "platform")


class SystemTop(wiring.Component):
    """The ground and the platform design side by side.

    Parameters
    ----------
    clk_hz : int, Hz
        Both designs' nominal clock (the crystals' offset is the bench's).
    bit_rate : int, bit/s
    ground, platform : dict
        Further keyword parameters of :class:`GroundDesign` and :class:`PlatformDesign`.

    Attributes
    ----------
    clk_ground, rst_ground, clk_platform, rst_platform : In(1)
        Each design's clock and synchronous reset.
    ground, platform : the designs' ports (their signatures).
    """

    def __init__(self, *, clk_hz, bit_rate=1_280_000, ground=None, platform=None):
        self.clk_hz = check_int(clk_hz, "Clock frequency", minimum=1)
        self.bit_rate = check_int(bit_rate, "Bit rate", minimum=1)
        self._designs = {
            "ground": GroundDesign(clk_hz=clk_hz, bit_rate=bit_rate, **(ground or {})),
            "platform": PlatformDesign(clk_hz=clk_hz, bit_rate=bit_rate, **(platform or {})),
        }
        members = {}
        for name in DOMAINS:
            members[f"clk_{name}"] = In(1)
            members[f"rst_{name}"] = In(1)
        for name, design in self._designs.items():
            members[name] = Out(design.signature)
        super().__init__(members)

    def elaborate(self, platform):
        m = Module()
        for name, design in self._designs.items():
            m.domains += ClockDomain(name)
            m.d.comb += [ClockSignal(name).eq(getattr(self, f"clk_{name}")),
                         ResetSignal(name).eq(getattr(self, f"rst_{name}"))]
            m.submodules[name] = DomainRenamer({"sync": name})(design)
            outer = getattr(self, name)
            inner = dict((path, (member, value)) for path, member, value
                         in design.signature.flatten(design))
            for path, member, value in outer.signature.flatten(outer):
                _, inside = inner[path]
                if member.flow == Out:
                    m.d.comb += value.eq(inside)
                else:
                    m.d.comb += inside.eq(value)
        return m


#: The simulation top's Verilog name (and build folder prefix).
NAME = "system"
#: The thesis' oscillator (spec/system.md), both designs' nominal clock.
CLK_HZ = 24_756_000


def simulation_top(bit_rate=1_280_000):
    """The top every system bench and design bench runs on: both designs at
    the thesis' clock and ``bit_rate``, the ground design as on the ULX3S (with
    the CPT primary selector), the platform design's defaults. One definition,
    so that the suite, ``mlcms system``, ``mlcms bench system`` and ``mlcms
    monitor --sim`` share one compile per bit rate."""
    return SystemTop(clk_hz=CLK_HZ, bit_rate=bit_rate, ground={"selector": True})


def simulation_key(bit_rate=1_280_000):
    """The ``key`` of ``mlcms.toolchain.run_bench`` for :func:`simulation_top`."""
    return (NAME, CLK_HZ, bit_rate)
