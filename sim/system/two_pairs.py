"""Two systems in one room: two ground + platform pairs, format 2, on one downlink channel.

The top (:class:`TwoPairsTop`) holds four designs, each on its own clock,
composed as :class:`firmware.system.SystemTop` composes one pair:

::

    ground_a (link_identity = identity of the run) --radio__tx--+--> capture --> platform_a (identity_a)
    ground_b (link_identity = identity of the run) --radio__tx--+--> capture --> platform_b (identity_b)

Both grounds and both platforms are built with ``format_version=2``; the
platforms' identities are build parameters, the grounds' are written over
the UART into their register maps (``link_identity``) by the bench, as a
PC does. The bench is ``sim/system/two_pairs_bench.py``, the channel
``sim/system/shared_channel.py``; :func:`run` runs it and returns its figures
(``docs/firmware.md``, "Two pairs on one channel").
"""

import json
import tempfile
from pathlib import Path

from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from contract.checks import check_int
from firmware.ground import GroundDesign
from firmware.platform import PlatformDesign
from firmware.system import CLK_HZ, SystemTop
from hdl.link.check12 import check_identity

__all__ = ["TwoPairsTop", "NAME", "IDENTITIES", "DESIGNS", "simulation_top", "run"]

#: The Verilog top's name (and build folder prefix).
NAME = "two_pairs"
#: The designs, in the order of their ports (and clock domains).
DESIGNS = ("ground_a", "platform_a", "ground_b", "platform_b")
#: The two platforms' build identities (any two different 12-bit values).
IDENTITIES = (0x2C7, 0x13A)


class TwoPairsTop(SystemTop):
    """Two ground designs and two platform designs side by side, format 2.

    :class:`SystemTop`'s composition (each design in its own clock domain,
    every pin a port ``<design>__<group>__<pin>``) for four designs; nothing
    joins them inside, the bench's channel model does.

    Parameters
    ----------
    clk_hz : int, Hz
    bit_rate : int, bit/s
    identities : (int, int)
        The link identities platform A and platform B are built with (0..4095).

    Attributes
    ----------
    clk_<design>, rst_<design> : In(1)
        Each design's clock and synchronous reset (``DESIGNS``).
    ground_a, platform_a, ground_b, platform_b : the designs' ports.
    """

    def __init__(self, *, clk_hz=CLK_HZ, bit_rate=1_280_000, identities=IDENTITIES):
        self.clk_hz = check_int(clk_hz, "Clock frequency", minimum=1)
        self.bit_rate = check_int(bit_rate, "Bit rate", minimum=1)
        if not isinstance(identities, tuple) or len(identities) != 2:
            raise TypeError(f"Identities must be a tuple (platform A, platform B), not {identities!r}")
        self.identities = tuple(check_identity(i) for i in identities)
        ground = dict(clk_hz=clk_hz, bit_rate=bit_rate, selector=False, format_version=2)
        self._designs = {
            "ground_a": GroundDesign(**ground),
            "platform_a": PlatformDesign(clk_hz=clk_hz, bit_rate=bit_rate, format_version=2,
                                         identity=self.identities[0]),
            "ground_b": GroundDesign(**ground),
            "platform_b": PlatformDesign(clk_hz=clk_hz, bit_rate=bit_rate, format_version=2,
                                         identity=self.identities[1]),
        }
        members = {}
        for name in DESIGNS:
            members[f"clk_{name}"] = In(1)
            members[f"rst_{name}"] = In(1)
        for name in DESIGNS:
            members[name] = Out(self._designs[name].signature)
        wiring.Component.__init__(self, members)


def simulation_top(bit_rate=1_280_000, identities=IDENTITIES):
    """The two-pair bench's top at the thesis' clock."""
    return TwoPairsTop(clk_hz=CLK_HZ, bit_rate=bit_rate, identities=tuple(identities))


#: Emitted Verilog per (bit rate, identities), in this process (emitting takes seconds).
_VERILOG = {}


def run(*, frames, ground_identities, bit_rate=1_280_000, identities=IDENTITIES, seed=1, progress=None,
        emit_lock=None, **params):
    """One run of the two-pair bench; returns its figures (the bench's ``result`` JSON).

    Parameters
    ----------
    frames : int
        SPI frames each pair's controller sends (one downlink packet each).
    ground_identities : (int, int)
        What the bench writes into ground A's and ground B's ``link_identity``:
        ``identities`` for two properly configured pairs; ``(identities[0],
        identities[0])`` for the uncured case seen from platform A (ground B
        seals with platform A's identity).
    identities : (int, int)
        The platforms' build identities (``(I, I)``: two pairs built alike,
        the baseline of ``mlcms bench system``).
    progress : str or None
        A file the bench appends ``k frames`` to every 10 frames.
    emit_lock : context manager or None
        Held while the design is emitted (Amaranth elaborates in this
        process: one emit at a time when runs go in threads).
    params : further bench parameters (``sim/system/two_pairs_bench.py``).

    Raises
    ------
    AssertionError
        The bench's checks failed (``mlcms.toolchain.simulate``).
    """
    import contextlib

    from mlcms import toolchain

    check_int(frames, "Frame count", minimum=1, maximum=20_000)
    ground_identities = [check_identity(i) for i in ground_identities]
    identities = tuple(check_identity(i) for i in identities)
    key = (bit_rate, identities)
    with emit_lock or contextlib.nullcontext():
        if key not in _VERILOG:
            _VERILOG[key] = toolchain.emit(simulation_top(bit_rate, identities), NAME)
    build_dir = toolchain.compile_design(NAME, {f"{NAME}.v": _VERILOG[key]}, NAME)
    with tempfile.TemporaryDirectory(prefix="mlcms-two-pairs-") as tmp:
        result = Path(tmp) / "result.json"
        toolchain.simulate(build_dir, NAME, "sim.system.two_pairs_bench",
                           params={**params, "bit_rate": bit_rate, "frames": frames, "seed": seed,
                                   "identities": list(identities), "ground_identities": ground_identities,
                                   "result": str(result), **({"progress": progress} if progress else {})})
        return json.loads(result.read_text())
