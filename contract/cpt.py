"""Parameter checks of the CPT primary selector, shared by the gateware
(``hdl/cpt/selector.py``) and its model (``host/cpt/selector.py``): one
text, the messages the tests pin. A contract, not behaviour: it imports
neither side.
"""

from .checks import check_int, is_int

__all__ = ["check_selector_parameters"]


def check_selector_parameters(layout, dead_zone, dead_time, mode_lead, position_bits):
    """Validate the selector's parameters (shared wording with the gateware).

    Raises
    ------
    TypeError, ValueError
    """
    position_bits = check_int(position_bits, "Position width", minimum=2, maximum=32)
    rule = "a non-empty sequence of rectangles"
    if not isinstance(layout, (tuple, list)):
        raise TypeError(f"Coil layout must be {rule}, not {layout!r}")
    if len(layout) == 0:
        raise ValueError(f"Coil layout must be {rule}, not {layout!r}")
    lo, hi = -(1 << (position_bits - 1)), (1 << (position_bits - 1)) - 1
    rects = []
    for rect in layout:
        if not isinstance(rect, (tuple, list)) or len(rect) != 4 or not all(is_int(v) for v in rect):
            raise TypeError(f"Coil rectangle must be 4 integers (x_lo, x_hi, y_lo, y_hi), not {rect!r}")
        x0, x1, y0, y1 = (int(v) for v in rect)
        if not (x0 < x1 and y0 < y1):
            raise ValueError(f"Coil rectangle must have x_lo < x_hi and y_lo < y_hi, not {rect!r}")
        if not all(lo <= v <= hi + 1 for v in (x0, x1, y0, y1)):
            raise ValueError(f"Coil rectangle must lie within the {position_bits}-bit position range, "
                             f"not {rect!r}")
        rects.append((x0, x1, y0, y1))
    for i, a in enumerate(rects):
        for b in rects[i + 1:]:
            if a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]:
                raise ValueError(f"Coil rectangles must not overlap, not {a!r} and {b!r}")
    if not is_int(dead_zone):
        raise TypeError(f"Dead zone must be a non-negative even integer, not {dead_zone!r}")
    if dead_zone < 0 or dead_zone % 2:
        raise ValueError(f"Dead zone must be a non-negative even integer, not {dead_zone!r}")
    mode_lead = check_int(mode_lead, "Mode lead", minimum=1)
    check_int(dead_time, "Dead time", minimum=2 * mode_lead + 1)
    return tuple(rects)
