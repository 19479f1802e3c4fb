"""Time averages over a tumbling orbit, exact where the body is rigid and to a tolerance otherwise.

A platelet tumbling with dphi/dt = Omega(phi) (pi-periodic, one sign) spends dt = dphi / |Omega| at
each orientation, so the time average of an orientation function f over the orbit is

    <f>_orbit = int_0^pi f / |Omega| dphi  /  int_0^pi 1 / |Omega| dphi,

and the mean rotation rate is pi / int_0^pi dphi / Omega. Near the critical slip the body turns ever
more slowly through its bottleneck and 1 / |Omega| becomes a narrow peak that any fixed set of angles
misses (4096 angles are 28% off at 1 - B = 1e-7).

- Rigid (Omega = -1/2 + (B/2) cos 2phi, |B| < 1): with x = 2 phi, 1 / (1 - B cos x) =
  (1 + 2 sum_k rho^k cos kx) / sqrt(1 - B^2) (the Poisson kernel), rho = B / (1 + sqrt(1 - B^2)), so
  <cos 2k phi>_orbit = rho^k, <sin 2k phi>_orbit = 0 and the mean rate is -sqrt(1 - B^2) / 2 exactly,
  for every B up to 1 (:func:`rigid_orbit_moments`).
- Any other drift: the trapezoidal rule (spectral for the periodic integrands), doubled until the
  change of every average between N/2 and N angles, relative to its largest entry, is below the
  tolerance (:func:`orbit_average`), with that change as the error estimate and ``converged`` false
  where ``max_points`` angles do not reach it.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

INITIAL_POINTS = 64
MAX_POINTS = 1 << 20
DEFAULT_TOLERANCE = 1e-12


@dataclass(frozen=True)
class OrbitAverage:
    """An orbit average (array or scalar), its estimated error (relative to its largest entry, 0 for a
    closed form), the angles used (0 for a closed form) and whether the estimate met the tolerance."""

    value: np.ndarray | float
    error_estimate: float
    points: int
    converged: bool


def rigid_orbit_moments(bretherton: float, harmonics: int) -> np.ndarray:
    """<cos 2k phi>_orbit = rho^k for k = 0 .. harmonics of the rigid law with |B| < 1 (module
    docstring); <sin 2k phi>_orbit = 0."""
    if not abs(bretherton) < 1.0:
        raise ValueError(f"bretherton = {bretherton}: a rigid body tumbles only for |B| < 1")
    rho = bretherton / (1.0 + math.sqrt((1.0 - bretherton) * (1.0 + bretherton)))
    return rho ** np.arange(harmonics + 1)


def rigid_mean_rate(bretherton: float) -> float:
    """-sqrt(1 - B^2) / 2 (0 where |B| >= 1: the body aligns)."""
    if abs(bretherton) >= 1.0:
        return 0.0
    return -0.5 * math.sqrt((1.0 - bretherton) * (1.0 + bretherton))


def _doubled(
    sample: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    finish: Callable,
    *,
    tolerance: float,
    max_points: int,
) -> OrbitAverage:
    """The trapezoidal rule over [0, pi) doubled until ``finish(sums of sample's parts)`` changes by
    at most ``tolerance`` relative to its largest entry. ``sample(angles)`` returns the integrands'
    values, each (angles, ...)."""
    angles = np.arange(INITIAL_POINTS) * math.pi / INITIAL_POINTS
    parts = [np.asarray(part, dtype=float) for part in sample(angles)]
    previous = None
    while True:
        value = finish(*(part.mean(axis=0) for part in parts))
        if previous is not None:
            scale = max(float(np.max(np.abs(value))), np.finfo(float).tiny)
            estimate = float(np.max(np.abs(value - previous))) / scale
            if estimate <= tolerance or 2 * angles.size > max_points:
                return OrbitAverage(value, estimate, int(angles.size), estimate <= tolerance)
        previous = value
        midpoints = angles + 0.5 * math.pi / angles.size
        angles = np.concatenate([angles, midpoints])
        parts = [np.concatenate([part, np.asarray(new, dtype=float)]) for part, new in zip(parts, sample(midpoints))]


def orbit_average(
    function: Callable[[np.ndarray], np.ndarray],
    omega: Callable[[np.ndarray], np.ndarray],
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    max_points: int = MAX_POINTS,
) -> OrbitAverage:
    """<function>_orbit for the drift ``omega`` (both called with an array of angles; ``function``
    returns (angles, ...) values), by the doubled trapezoidal rule (module docstring). ``omega`` must
    keep one sign on [0, pi)."""

    def sample(angles: np.ndarray):
        weights = 1.0 / np.abs(np.asarray(omega(angles), dtype=float))
        values = np.asarray(function(angles), dtype=float)
        return values * weights.reshape(weights.shape + (1,) * (values.ndim - 1)), weights

    return _doubled(sample, lambda weighted, weights: weighted / weights, tolerance=tolerance, max_points=max_points)


def mean_rotation_rate(
    omega: Callable[[np.ndarray], np.ndarray], *, tolerance: float = DEFAULT_TOLERANCE, max_points: int = MAX_POINTS
) -> OrbitAverage:
    """pi / int_0^pi dphi / Omega of a drift of one sign (the run's mean dphi/dt)."""
    return _doubled(
        lambda angles: (1.0 / np.asarray(omega(angles), dtype=float),),
        lambda inverse: 1.0 / inverse,
        tolerance=tolerance,
        max_points=max_points,
    )
