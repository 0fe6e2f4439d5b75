"""Parameter checks shared by the motion cores (exact messages, pinned by tests)."""


def check_int(value, what, minimum=1):
    """Raise unless ``value`` is an ``int`` (not ``bool``) of at least ``minimum``."""
    if not isinstance(value, int) or isinstance(value, bool):
        if minimum == 1:
            raise TypeError(f"{what} must be a positive integer, not {value!r}")
        raise TypeError(f"{what} must be an integer of at least {minimum}, not {value!r}")
    if value < minimum:
        if minimum == 1:
            raise ValueError(f"{what} must be a positive integer, not {value!r}")
        raise ValueError(f"{what} must be an integer of at least {minimum}, not {value!r}")
    return value
