"""Means of smooth periodic functions by the trapezoidal rule, refined until an error estimate meets a
tolerance.

For an analytic periodic integrand the N-point trapezoidal rule converges geometrically, with error
~ rho^N where rho < 1 shrinks as the integrand's nearest complex singularity moves away from the real
axis. For the tumbling period, T = 2 int_0^pi dphi / |Omega(phi)|, rho -> 1 as the platelet approaches
the critical slip: for the rigid law Omega = -1/2 + (B/2) cos 2phi, rho = (1 - sqrt(1 - B^2)) / B, so
64 angles leave 1e-5 at B = 0.983, 3e-3 at B = 0.995 and 12% at B = 0.999. A fixed number of angles is
therefore never enough. Here the error of the N-point mean is estimated by comparing it with the N/2-point
mean on every other sample (no new work; under geometric convergence the difference is the error of the
coarser rule, so the estimate is conservative for the finer one), and N is doubled, adding only the
midpoints, until the estimate meets the tolerance or ``max_points`` is reached.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PeriodicMean:
    """The mean of a periodic function and how well it is known.

    value : trapezoidal mean over ``points`` equally spaced angles.
    error_estimate : |mean(N) - mean(N/2)|, absolute.
    converged : error_estimate <= tolerance * |value|.
    angles, samples : the angles used, ascending, and the function's values there.
    """

    value: float
    error_estimate: float
    points: int
    converged: bool
    angles: np.ndarray
    samples: np.ndarray


def periodic_mean(
    sample: Callable[[np.ndarray], np.ndarray], period: float, *, initial_points: int, tolerance: float, max_points: int
) -> PeriodicMean:
    """Mean over one ``period`` of the function that ``sample(angles) -> values`` evaluates.

    ``sample`` is called with the initial angles k period / N, then with each set of midpoints, in
    ascending order (so a sampler can start each new point from its left neighbour). ``initial_points``
    must be even and at least 4.
    """
    if initial_points < 4 or initial_points % 2:
        raise ValueError(f"initial_points = {initial_points}: an even number >= 4 is needed")
    angles = np.arange(initial_points) * period / initial_points
    values = np.asarray(sample(angles), dtype=float)
    while True:
        mean = float(values.mean())
        estimate = abs(mean - float(values[::2].mean()))
        converged = bool(estimate <= tolerance * abs(mean))
        if converged or 2 * angles.size > max_points:
            return PeriodicMean(mean, estimate, int(angles.size), converged, angles, values)
        midpoints = angles + 0.5 * period / angles.size
        new_values = np.asarray(sample(midpoints), dtype=float)
        angles = np.stack([angles, midpoints], axis=1).reshape(-1)
        values = np.stack([values, new_values], axis=1).reshape(-1)
