"""Figures from a trajectory: phi(t) and Omega(phi), with the rigid-body law beside the data."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .hdf5 import Trajectory  # noqa: E402


def plot_trajectory(trajectory: Trajectory, path: str | Path) -> Path:
    """Write a two-panel PNG: phi(t) (left) and Omega against phi (right)."""
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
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

    wrapped = (trajectory.phi + np.pi / 2) % np.pi - np.pi / 2
    right.plot(wrapped, trajectory.omega, ".", ms=3, label="trajectory")
    bretherton = trajectory.attributes.get("bretherton")
    if bretherton is not None:
        grid = np.linspace(-np.pi / 2, np.pi / 2, 400)
        right.plot(grid, -0.5 + 0.5 * bretherton * np.cos(2 * grid), "k-", lw=0.8,
                   label=rf"$-\frac{{1}}{{2}} + \frac{{B}}{{2}}\cos 2\phi$, B = {bretherton:.6f}")
    right.axhline(0.0, color="0.6", lw=0.6)
    right.set_xlabel(r"$\phi$ mod $\pi$ (rad)")
    right.set_ylabel(r"$\Omega = d\phi/dt$")
    right.legend(fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path
