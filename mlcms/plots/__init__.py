"""Figures of the studies and benches: one function per figure, one save helper.

Each figure module (``mlcms/plots/<area>.py``) has functions that take the
study's data and return a matplotlib ``Figure``; :func:`save` lays it out,
writes it and closes it. Plots are written with the Agg backend, so no
display is needed.
"""

from pathlib import Path

__all__ = ["figure", "save"]


def figure(*args, **kwargs):
    """``matplotlib.pyplot.subplots`` on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save(fig, path, dpi=110):
    """Lay out, write (PNG) and close ``fig``; return the path written."""
    import matplotlib.pyplot as plt

    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
