"""The CPT cores at the thesis' numbers, for ``mlcms build`` and the benchmark.

``CORES()`` yields ``(name, factory)`` pairs (the hook ``mlcms.build.cores``
looks for). Times are converted to cycles of the thesis' 24.756 MHz clock.
"""

from .buffer import BufferController
from .selector import PrimarySelector

__all__ = ["CLOCK_HZ", "CORES", "thesis_layout", "buffer_controller", "primary_selector",
           "buffer_parameters", "selector_parameters"]

#: The thesis' oscillator (spec/system.md); any clock works, as a parameter.
CLOCK_HZ = 24_756_000


def _cycles(seconds, clock_hz):
    return int(round(seconds * clock_hz))


def _um(metres):
    q = metres * 1e6
    return int(q + 0.5) if q >= 0 else -int(-q + 0.5)


def thesis_layout(pitch=160e-3 / 3, boundary=12.5e-3, rows=3):
    """The six dual-use litz primaries (two columns of three on the 53.33 mm
    grid, hand-over at x = 12.5 mm) as rectangles in 1 um position words.

    The same layout as ``host.cpt.selector.thesis_layout`` (a test holds the
    two equal); gateware does not import the host models.
    """
    cols = [(boundary - pitch, boundary), (boundary, boundary + pitch)]
    rows_ = [((r - rows / 2) * pitch, (r + 1 - rows / 2) * pitch) for r in range(rows)]
    return tuple((_um(x0), _um(x1), _um(y0), _um(y1)) for x0, x1 in cols for y0, y1 in rows_)


def buffer_parameters(clock_hz=CLOCK_HZ):
    """The shipped buffer controller's parameters (the rest are its defaults:
    12-bit ADC, 2.5 V reference, 1/30 divider, 57.5/58.5 V, 61 V limit):
    10 us minimum on/off, 1 ms watchdog, in cycles."""
    return dict(min_on=_cycles(10e-6, clock_hz), min_off=_cycles(10e-6, clock_hz),
                timeout=_cycles(1e-3, clock_hz))


def buffer_controller(clock_hz=CLOCK_HZ):
    """The buffer controller at :func:`buffer_parameters`."""
    return BufferController(**buffer_parameters(clock_hz))


def selector_parameters(clock_hz=CLOCK_HZ, dead_time=30e-3, relay_time=5e-3, dead_zone=1e-3):
    """The shipped selector's parameters: six primaries, 20-bit 1 um
    positions, 1 mm dead zone, 30 ms dead time (mechanical relays,
    ch. 7.5.3), 5 ms mode lead, in cycles."""
    return dict(layout=thesis_layout(), dead_zone=2 * (_um(dead_zone) // 2),
                dead_time=_cycles(dead_time, clock_hz), mode_lead=_cycles(relay_time, clock_hz))


def primary_selector(clock_hz=CLOCK_HZ, dead_time=30e-3, relay_time=5e-3, dead_zone=1e-3):
    """The selector at :func:`selector_parameters`."""
    return PrimarySelector(**selector_parameters(clock_hz, dead_time, relay_time, dead_zone))


def CORES():
    """``(name, factory)`` of each CPT core at the thesis' numbers."""
    yield "cpt_buffer_controller", buffer_controller
    yield "cpt_primary_selector", primary_selector
