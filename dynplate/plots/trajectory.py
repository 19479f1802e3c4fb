"""Figures from a run file: a trajectory's phi(t) and Omega(phi), with the rigid-body law beside the
data, and Brownian paths' orientation histogram against the Fokker-Planck density.

Every figure is a ``matplotlib.figure.Figure`` drawn without pyplot, so no backend is chosen or
switched (the file's suffix picks the renderer) and nothing is left open in a notebook.
"""

from pathlib import Path

import numpy as np

from dynplate.core.orientation import wrap_orientation
from dynplate.plots.figure import new_figure, save_figure


def plot_trajectory(trajectory, path: str | Path) -> Path:
    """Write :func:`trajectory_figure` to ``path``."""
    return save_figure(trajectory_figure(trajectory), path, dpi=120)


def trajectory_figure(trajectory):
    """Two panels: phi(t) (left) and Omega against phi (right)."""
    figure, (left, right) = new_figure(1, 2, figsize=(10, 4), layout="constrained")
    left.plot(trajectory.t, trajectory.phi, "-", lw=1.2)
    left.set_xlabel(r"$t\,\dot\gamma$")
    left.set_ylabel(r"$\phi$ (rad)")
    title = trajectory.outcome
    if trajectory.phi_c is not None:
        left.axhline(trajectory.phi_c, color="C3", ls="--", lw=1, label=rf"$\phi_c$ = {trajectory.phi_c:.6f}")
        left.legend()
    if trajectory.period is not None:
        title += f", period {trajectory.period:.6g}"
    left.set_title(title)

    right.plot(wrap_orientation(trajectory.phi), trajectory.omega, ".", ms=3, label="trajectory")
    bretherton = trajectory.attributes.get("bretherton")
    if bretherton is not None:
        grid = np.linspace(-np.pi / 2, np.pi / 2, 400)
        right.plot(
            grid,
            -0.5 + 0.5 * bretherton * np.cos(2 * grid),
            "k-",
            lw=0.8,
            label=rf"$-\frac{{1}}{{2}} + \frac{{B}}{{2}}\cos 2\phi$, B = {bretherton:.6f}",
        )
    right.axhline(0.0, color="0.6", lw=0.6)
    right.set_xlabel(r"$\phi$ mod $\pi$ (rad)")
    right.set_ylabel(r"$\Omega = d\phi/dt$")
    right.legend(fontsize=8)
    return figure


HISTOGRAM_BINS = 36
SHOWN_PATHS = 8


def plot_brownian(paths, path: str | Path) -> Path:
    """Write :func:`brownian_figure` to ``path``."""
    return save_figure(brownian_figure(paths), path, dpi=120)


def brownian_figure(paths):
    """Two panels of a Brownian file: a few paths' phi(t) (left) and the histogram of phi mod pi over
    every realisation after a tenth of the time, against the steady Fokker-Planck density of the
    drift the paths followed (right)."""
    from dynplate.suspension.fokker_planck import Drift, fourier_solution

    figure, (left, right) = new_figure(1, 2, figsize=(10, 4), layout="constrained")
    shown = min(SHOWN_PATHS, paths.realisations)
    left.plot(paths.t, paths.rows(0, paths.t.size, slice(0, shown)), lw=0.8)
    left.set_xlabel(r"$t\,\dot\gamma$")
    left.set_ylabel(r"$\phi$ (rad, unwrapped)")
    peclet = float(paths.attributes["peclet"])
    left.set_title(f"{paths.outcome}: {shown} of {paths.realisations} paths, Pe = {peclet:.3g}")
    edges = np.linspace(-np.pi / 2, np.pi / 2, HISTOGRAM_BINS + 1)
    counts = np.zeros(HISTOGRAM_BINS)
    first = int(np.searchsorted(paths.t, paths.t[-1] / 10)) if paths.t.size else 0
    for _, phi in paths.blocks(first):  # the histogram in blocks of rows (any number of paths)
        counts += np.histogram(wrap_orientation(phi).ravel(), edges)[0]
    width = edges[1] - edges[0]
    right.bar(
        edges[:-1],
        counts / max(counts.sum(), 1.0) / width,
        width=width,
        align="edge",
        color="C0",
        alpha=0.6,
        label="paths",
    )
    grid = np.linspace(-np.pi / 2, np.pi / 2, 400)
    density = fourier_solution(Drift.tabulated(*paths.drift_coefficients), peclet)
    right.plot(grid, density.density(grid), "k-", lw=1.2, label="Fokker-Planck")
    right.set_xlabel(r"$\phi$ mod $\pi$ (rad)")
    right.set_ylabel(r"probability density $\psi$")
    right.legend(fontsize=8)
    return figure
