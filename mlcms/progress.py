"""Progress output for long runs: a bar on a terminal, sparse lines in a log."""

import sys

from tqdm import tqdm


def bar(total, desc, unit="it", enabled=True):
    """A progress bar on stderr, quiet when ``enabled`` is false.

    On a terminal it redraws in place; in CI logs it prints at most every
    10 seconds so that logs stay short.
    """
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        unit_scale=True,
        disable=not enabled,
        file=sys.stderr,
        mininterval=0.2 if sys.stderr.isatty() else 10.0,
        dynamic_ncols=True,
        leave=False,
    )
