"""Figures of a dynamic-shape run: the platelet's centreline at snapshots over the run, in the lab
frame (left), and a kymograph of theta(s, t) (right); an animation of the platelet moving (GIF, pillow
writer). Drawn without pyplot (:mod:`dynplate.plots.figure`)."""

from pathlib import Path

import numpy as np

from dynplate.io.shape_file import ShapeRun
from dynplate.plots.figure import new_figure, save_figure

SNAPSHOTS = 12
ANIMATION_FRAMES = 120


def lab_centreline(run: ShapeRun) -> np.ndarray:
    """(T, S, 2) the centreline in the lab frame (midpoint at the origin): the body-frame one turned by phi."""
    phi = run["phi"][:, None]
    body = run["centreline"]
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([c * body[..., 0] - s * body[..., 1], s * body[..., 0] + c * body[..., 1]], axis=-1)


def shape_figure(run: ShapeRun):
    """Snapshots of the centreline (left, colour by time) and the kymograph of theta(s, t) (right)."""
    figure, (left, right) = new_figure(1, 2, figsize=(11, 4.5), layout="constrained")
    lab = lab_centreline(run)
    t = run["t"]
    picks = np.unique(np.linspace(0, t.size - 1, min(SNAPSHOTS, t.size)).round().astype(int))
    from matplotlib import colormaps

    for rank, index in enumerate(picks):
        colour = colormaps["viridis"](rank / max(picks.size - 1, 1))
        left.plot(lab[index, :, 0], lab[index, :, 1], color=colour, lw=1.5, label=f"t = {t[index]:.3g}")
    left.set_aspect("equal")
    left.set_xlabel("x / a")
    left.set_ylabel("y / a")
    left.set_title(f"{run.outcome}: centreline at {picks.size} times")
    left.legend(fontsize=7, ncol=2, loc="upper right")
    image = right.pcolormesh(t, run["s"], run["theta"].T, shading="auto", cmap="RdBu_r")
    figure.colorbar(image, ax=right, label=r"$\theta(s, t)$ (rad)")
    right.set_xlabel(r"$t\,\dot\gamma$")
    right.set_ylabel("s / a")
    right.set_title(r"kymograph of the body-frame tangent angle $\theta$")
    return figure


def plot_shape_run(run: ShapeRun, path: str | Path) -> Path:
    return save_figure(shape_figure(run), path, dpi=120)


def animate_shape_run(run: ShapeRun, path: str | Path, *, frames: int = ANIMATION_FRAMES, fps: int = 20) -> Path:
    """A GIF of the platelet's centreline moving over the run (``frames`` states, equally spaced in
    saved index), with the time and the tip deflection."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    lab = lab_centreline(run)
    t = run["t"]
    picks = np.unique(np.linspace(0, t.size - 1, min(frames, t.size)).round().astype(int))
    figure, axes = new_figure(1, 1, figsize=(5, 5), layout="constrained")
    reach = 1.1 * float(np.max(np.abs(lab))) if lab.size else 1.0
    axes.set_xlim(-reach, reach)
    axes.set_ylim(-reach, reach)
    axes.set_aspect("equal")
    axes.set_xlabel("x / a")
    axes.set_ylabel("y / a")
    (line,) = axes.plot([], [], "-", lw=3, color="C0")
    label = axes.set_title("")

    def draw(frame: int):
        index = picks[frame]
        line.set_data(lab[index, :, 0], lab[index, :, 1])
        label.set_text(f"t = {t[index]:.3g}, n0(-1) = {run['deflection'][index, 0]:.3g}")
        return line, label

    animation = FuncAnimation(figure, draw, frames=picks.size, blit=False)
    path = Path(path)
    animation.save(path, writer=PillowWriter(fps=fps))
    return path
