"""Figures without pyplot: a ``matplotlib.figure.Figure`` and its axes, written to a file whose suffix
picks the renderer, so no backend is chosen or switched and nothing stays open in a notebook.
"""

from pathlib import Path


def new_figure(rows: int = 1, columns: int = 1, **options):
    """A figure and its axes (``Figure.subplots``), outside pyplot's state."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=options.pop("figsize", None), layout=options.pop("layout", None))
    return figure, figure.subplots(rows, columns, **options)


def save_figure(figure, path: str | Path, dpi: int = 130) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    return path
