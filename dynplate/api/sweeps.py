"""``sweep`` and ``plot_sweep``: a task over a grid of scene values, on Dask, into NetCDF, and its
phase diagram or curves."""

from pathlib import Path

from dynplate.api.result import Result
from dynplate.core.validation import ParameterError, check_figure_path, check_integer


def sweep(
    sweep_file: str | Path,
    output: str | Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = False,
) -> Result:
    """Run the sweep file's task over its axes (``dynplate sweep``): ``workers`` local processes (0:
    here, one point after another) or the cluster at ``scheduler``; the points already done in
    ``output`` (same sweep, same scenes) are skipped. ``to_dataset()``: the NetCDF as xarray."""
    definition, workers = check_sweep_options(sweep_file, workers, scheduler)
    if workers == 0 and scheduler is None:  # computed here; on workers, each sets float64 itself
        from dynplate.api.preflight import before_computing

        before_computing()
    from dynplate.sweeps.runner import run_sweep

    return Result("sweep", run_sweep(definition, output, workers=workers, scheduler=scheduler, progress=progress))


def plot_sweep(path: str | Path, output: str | Path, *, critical_curve: bool = True) -> Result:
    """The sweep file's figure (``dynplate plot-sweep``): the phase diagram (two axes) with the rigid
    critical slip curve where the axes allow, or the curves of the task's variables (one axis)."""
    check_plot_sweep_options(path, output)
    from dynplate.api.preflight import before_computing

    before_computing()
    from dynplate.plots.sweep import plot_sweep as draw

    return Result("plot-sweep", draw(path, output, draw_critical=critical_curve))


def check_sweep_options(sweep_file: str | Path, workers: int, scheduler: str | None):
    """The sweep file read and every axis value checked, the workers and the scheduler's address:
    before any work. Returns the sweep and the number of workers."""
    from dynplate.sweeps.definition import load_sweep

    definition = load_sweep(sweep_file)
    workers = check_integer("--workers", workers, minimum=0, maximum=1024)
    if scheduler is not None and not scheduler.strip():
        raise ParameterError("--scheduler '': give an address such as tcp://127.0.0.1:8786")
    return definition, workers


def check_plot_sweep_options(path: str | Path, output: str | Path) -> None:
    check_figure_path("-o", output)
    if not Path(path).is_file():
        raise ParameterError(f"sweep file {str(path)!r} does not exist")
