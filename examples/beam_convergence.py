"""Paper Fig. 3(c): error of the beam solver at s = -L against the grid spacing.

The polynomial load of Eq. (14) (a1 = 0.47, a2 = 0.005, a3 = -0.01) is solved exactly by the spectral
elements (error at rounding for every grid), so a smooth non-polynomial load (theta''' = sin 3s) is shown
beside it: its error falls faster than any power of the spacing, where the paper's second-order scheme
falls like Delta s^2. Writes outputs/fig3c_beam_convergence.png. Run:
    .venv/bin/python examples/beam_convergence.py
"""

from pathlib import Path

import jax.numpy as jnp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import quad  # noqa: E402

import dynplate as dp  # noqa: E402
from dynplate.elastic.beam import solve_beam  # noqa: E402
from dynplate.elastic.beam_grid import beam_grid  # noqa: E402
from dynplate.elastic.loads import Loads  # noqa: E402
from dynplate.geometry import build_shape  # noqa: E402

A1, A2, A3 = 0.47, 0.005, -0.01


def loads_for(normal, grid, first_end=0.0, second_end=0.0):
    zero = jnp.zeros(grid.size)
    return Loads(
        normal, zero, zero, zero, jnp.asarray(0.0), jnp.asarray(0.0), jnp.asarray(-second_end), jnp.asarray(first_end)
    )


def end_value(grid, solution) -> float:
    """theta(-L) = theta(0) - int_{-L}^0 theta' ds, exact for the piecewise polynomial theta'."""
    return -float(jnp.asarray(grid.weights) @ solution.slope)


def polynomial_solution(length: float):
    """Eq. (14)'s exact solution on [-L, 0]: (c, k) with d3theta/ds3 = c s^3 + a3 s and
    theta(s) = c s^6/120 + a3 s^4/24 + k s^2/2, theta'(-L) = a1, theta''(-L) = a2."""
    s = -length
    return np.linalg.solve([[s**5 / 20, s], [s**4 / 4, 1.0]], [A1 - A3 * s**3 / 6, A2 - A3 * s**2 / 2])


def polynomial_error(grid) -> float:
    length = grid.slender_half_length
    s = -length
    c, k = polynomial_solution(length)
    exact = c * s**6 / 120 + A3 * s**4 / 24 + k * s**2 / 2
    nodes = jnp.asarray(grid.s)
    solution = solve_beam(
        grid, loads_for(-(c * nodes**3 + A3 * nodes), grid, A1, A2), jnp.asarray(1.0), dp.BeamModel(tension=False)
    )
    return abs(end_value(grid, solution) - exact)


def smooth_error(grid) -> float:
    length = grid.slender_half_length
    solution = solve_beam(
        grid, loads_for(-jnp.sin(3 * jnp.asarray(grid.s)), grid), jnp.asarray(1.0), dp.BeamModel(tension=False)
    )

    def slope(x):
        return (np.cos(3 * length) * (x + length) - (np.sin(3 * x) + np.sin(3 * length)) / 3) / 3

    exact = -quad(slope, -length, 0.0, epsabs=1e-14, epsrel=1e-14, limit=200)[0]
    return abs(end_value(grid, solution) - exact)


def draw(axis) -> None:
    """Fig. 3(c) on ``axis``, printing its table."""
    rows = []
    print(f"{'panels':>6} {'nodes':>6} {'mean spacing':>13} {'Eq. 14 error':>13} {'sin 3s error':>13}")
    for resolution in (2, 3, 4, 6, 8):
        grid = beam_grid(
            build_shape(dp.Platelet("graphene", 10.0), dp.Discretization(resolution, nodes_per_panel=6, joint_levels=0))
        )
        spacing = grid.slender_half_length / grid.size
        rows.append((spacing, polynomial_error(grid), smooth_error(grid)))
        print(f"{grid.size // 6:>6d} {grid.size:>6d} {spacing:>13.4e} {rows[-1][1]:>13.2e} {rows[-1][2]:>13.2e}")
    spacing, polynomial, smooth = map(np.array, zip(*rows))
    axis.loglog(spacing, np.maximum(polynomial, 1e-17), "o-", label="Eq. (14) load (exact)")
    axis.loglog(spacing, np.maximum(smooth, 1e-17), "s-", label=r"$\theta''' = \sin 3s$")
    axis.loglog(spacing, 0.1 * spacing**2, "k--", label=r"$\Delta s^2$ (paper's scheme)")
    axis.set_xlabel(r"mean node spacing $\Delta s$")
    axis.set_ylabel(r"error of $\theta(-L)$")
    axis.legend(fontsize=8)


def main() -> None:
    dp.enable_float64()
    figure, axis = plt.subplots(figsize=(5, 4), constrained_layout=True)
    draw(axis)
    Path("outputs").mkdir(exist_ok=True)
    figure.savefig("outputs/fig3c_beam_convergence.png", dpi=120)
    plt.close(figure)
    print("wrote outputs/fig3c_beam_convergence.png")


if __name__ == "__main__":
    main()
