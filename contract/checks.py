"""One parameter-check policy for every core, model and command.

- ``TypeError`` for a value of the wrong type, ``ValueError`` for a value of
  the right type out of range; the messages are exact, and tests pin them.
- ``bool`` is never an integer or a number here (``True`` is not a width).
- Integers are Python ``int`` or numpy integers; reals are ``int``, ``float``
  or numpy reals, finite unless ``finite=False``.

Every check returns the value (as ``int`` or ``float``), so a constructor
can write ``self.width = check_int(width, "Counter width", minimum=1)``.

Messages read ``"<What> must be <rule>, not <value!r>"``, for example
``"Bit rate must be a positive integer, not 0"``.
"""

import math
import numbers

__all__ = ["is_int", "is_real", "check_int", "check_real", "check_choice", "check_bool"]


def is_int(value):
    """An integer that is not a ``bool`` (numpy integers count)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool) \
        and type(value).__name__ != "bool_"


def is_real(value):
    """A real number that is not a ``bool`` (ints, floats, numpy reals)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) \
        and type(value).__name__ != "bool_"


def _int_rule(minimum, maximum):
    if minimum is not None and maximum is not None:
        return f"an integer in {minimum}..{maximum}"
    if minimum == 1:
        return "a positive integer"
    if minimum == 0:
        return "a non-negative integer"
    if minimum is not None:
        return f"an integer >= {minimum}"
    if maximum is not None:
        return f"an integer <= {maximum}"
    return "an integer"


def check_int(value, what, *, minimum=None, maximum=None):
    """Check an integer parameter; return it as ``int``.

    Raises
    ------
    TypeError
        ``value`` is not an integer (a ``bool``, a float, a string ...).
    ValueError
        ``value`` is below ``minimum`` or above ``maximum``.
    """
    rule = _int_rule(minimum, maximum)
    if not is_int(value):
        raise TypeError(f"{what} must be {rule}, not {value!r}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ValueError(f"{what} must be {rule}, not {value!r}")
    return int(value)


def _fmt(x):
    return f"{x:g}" if isinstance(x, float) else str(x)


def _real_rule(minimum, maximum, above):
    low = ">" if above else ">="
    if minimum is not None and maximum is not None:
        if above:
            return f"a number > {_fmt(minimum)} and <= {_fmt(maximum)}"
        return f"a number in {_fmt(minimum)}..{_fmt(maximum)}"
    if minimum is not None:
        if minimum == 0:
            return "a positive number" if above else "a non-negative number"
        return f"a number {low} {_fmt(minimum)}"
    if maximum is not None:
        return f"a number <= {_fmt(maximum)}"
    return "a finite number"


def check_real(value, what, *, minimum=None, maximum=None, above=False, finite=True):
    """Check a real parameter; return it as ``float``.

    ``above=True`` makes ``minimum`` exclusive (``value > minimum``), so
    ``check_real(dt, "Time step", minimum=0, above=True)`` says "a positive
    number". NaN is always out of range; infinities are unless
    ``finite=False``.

    Raises
    ------
    TypeError
        ``value`` is not a real number.
    ValueError
        ``value`` is NaN, infinite (with ``finite``), or out of range.
    """
    rule = _real_rule(minimum, maximum, above)
    if not is_real(value):
        raise TypeError(f"{what} must be {rule}, not {value!r}")
    v = float(value)
    bad = math.isnan(v) or (finite and math.isinf(v))
    if minimum is not None:
        bad = bad or (v <= minimum if above else v < minimum)
    if maximum is not None:
        bad = bad or v > maximum
    if bad:
        raise ValueError(f"{what} must be {rule}, not {value!r}")
    return v


def check_choice(value, what, choices):
    """Check that ``value`` is one of ``choices``; return it.

    Raises
    ------
    ValueError
        ``value`` is not one of ``choices`` (a ``bool`` never matches an int).
    """
    names = ", ".join(repr(c) for c in choices)
    if isinstance(value, bool) and not any(isinstance(c, bool) for c in choices):
        raise ValueError(f"{what} must be one of {names}, not {value!r}")
    try:
        ok = value in choices
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"{what} must be one of {names}, not {value!r}")
    return value


def check_bool(value, what):
    """Check a flag: only ``True`` or ``False`` (not 0, 1 or "yes")."""
    if not isinstance(value, bool):
        raise TypeError(f"{what} must be True or False, not {value!r}")
    return value
