"""Health of a coupled equilibrium (theta, phi) of a flexible platelet at fixed rigidity: how well it
solves its equations and how far it is from singular.

The equations are F(theta, phi) = (G(theta, phi) - theta, Omega(theta, phi)) = 0 (the coupled map's
fixed point and the torque-free rotation rate; :mod:`dynplate.coupled.coupling`). Reported:

    coupled_residual           max |G - theta| and |Omega| at the state (one coupled map);
    jacobian_singular_value    an estimate of the smallest singular value of dF/d(theta, phi): that of
                               the Hessenberg matrix of ARNOLDI_STEPS Arnoldi steps on derivatives of F
                               along the basis vectors. J V_k = V_{k+1} H_k makes it an upper bound of
                               the true value, which it approaches as the steps grow; it falls toward 0
                               at a fold of the equilibrium (tested against the dense Jacobian);
    coupled_error_estimate     coupled_residual / jacobian_singular_value, the first-order error of the
                               state the residual leaves. An estimate, not a bound: the singular value
                               above is an upper bound of the true one, so this can fall short of the
                               first-order error where the Krylov space misses the smallest singular
                               direction (on the tested grids it is within 3.5e-9 of the dense
                               Jacobian's value, relative, so within that of the true first-order error).

The derivatives are forward differences of the coupled map, step DIFFERENCE_STEP (1 + max |theta|)
along unit vectors, through the compiled map the branch tracker already runs (forward-mode derivatives
needed a program of their own: 17 s to compile and 0.75 s per product on the paper scene's grid,
against 0.3 s per map). The map's rounding is ~1e-14, so the differences keep about 8 digits: the
estimate agreed with the forward-mode one to 1.7e-7 relative (10 steps) and with the dense Jacobian to
3.5e-9 (steps spanning the space).

A warning is raised when the singular value is below SINGULAR_WARNING (the state is at or near a fold:
neighbouring rigidities or orientations may have no state, or a different one) or when the error
estimate exceeds the tolerance asked for.
"""

import math
from dataclasses import dataclass

import numpy as np

from dynplate.coupled.coupling import COUPLING_MESSAGES, COUPLING_OK, CoupledProblem

ARNOLDI_STEPS = 10
SINGULAR_WARNING = 1e-3
INVARIANCE = 1e-8  # relative size of the new direction below which the Krylov space is taken as invariant
DIFFERENCE_STEP = 1e-7


def _residual(
    problem: CoupledProblem, x: np.ndarray, rigidity: float, slip_length: float, find_phi: bool
) -> tuple[np.ndarray, int]:
    """F at x = (theta, phi) (without ``find_phi``: G - theta alone) and the coupled map's status."""
    new, omega, status = problem.evaluate(x[:-1], x[-1], rigidity, slip_length)
    value = new - x[:-1]
    return (np.concatenate([value, [omega]]) if find_phi else value), status


@dataclass(frozen=True)
class CoupledHealth:
    """See the module docstring; ``warnings`` lists what the numbers say is wrong (empty: healthy)."""

    fixed_point_residual: float
    omega_residual: float
    jacobian_singular_value: float | None  # None where the coupled map fails next to the state
    coupled_error_estimate: float | None
    warnings: list[str]

    def record(self) -> dict:
        return {
            "coupled_residual": max(self.fixed_point_residual, self.omega_residual),
            "jacobian_singular_value": self.jacobian_singular_value,
            "coupled_error_estimate": self.coupled_error_estimate,
            "warnings": self.warnings,
        }


def coupled_health(
    problem: CoupledProblem,
    rigidity: float,
    theta: np.ndarray,
    phi: float,
    *,
    find_phi: bool = True,
    tolerance: float | None = None,
    steps: int = ARNOLDI_STEPS,
    slip_length: float | None = None,
) -> CoupledHealth:
    """Health of the state (``theta``, ``phi``) of ``problem`` at ``rigidity`` (module docstring);
    ``find_phi=False``: of the shape at the fixed orientation ``phi`` (the Jacobian dG/dtheta - I, what
    a trajectory's quasi-static shape needs). ``slip_length`` overrides the platelet's."""
    x = np.concatenate([np.asarray(theta, dtype=float), [phi]])
    slip = problem.platelet.slip_length if slip_length is None else slip_length
    size = x.shape[0] if find_phi else x.shape[0] - 1
    steps = min(steps, size)
    value, status = _residual(problem, x, rigidity, slip, find_phi)
    fixed_point = float(np.max(np.abs(value[:-1] if find_phi else value)))
    omega = float(abs(value[-1])) if find_phi else 0.0
    step = DIFFERENCE_STEP * (1.0 + float(np.max(np.abs(x[:-1]))))
    start = np.cos(np.arange(size) * 1.3 + 0.4)  # fixed, not aligned with any symmetry of the grid
    basis = [start / np.linalg.norm(start)]
    hessenberg = np.zeros((steps + 1, steps))
    usable = status == COUPLING_OK
    for k in range(steps if usable else 0):
        direction = basis[k] if find_phi else np.concatenate([basis[k], [0.0]])
        shifted, status = _residual(problem, x + step * direction, rigidity, slip, find_phi)
        if status != COUPLING_OK:
            usable = False
            break
        w = (shifted - value) / step
        vectors = np.array(basis)
        for _ in range(2):  # classical Gram-Schmidt against the whole basis, twice (J is near -I: each
            coefficients = vectors @ w  # new direction is small, so orthogonality must be restored)
            hessenberg[: k + 1, k] += coefficients
            w = w - coefficients @ vectors
        norm = float(np.linalg.norm(w))
        hessenberg[k + 1, k] = norm
        if norm <= INVARIANCE * float(np.linalg.norm(hessenberg[: k + 2, k])):
            # The Krylov space is invariant to INVARIANCE (J = dG/dtheta - I, and dG/dtheta has a few
            # dominant directions): its square block holds the small singular values, and the rest of
            # the space, where J is -I to that accuracy, adds none. Going on would normalise rounding.
            hessenberg = hessenberg[: k + 1, : k + 1]
            break
        basis.append(w / norm)
    if not usable:
        return CoupledHealth(
            fixed_point,
            omega,
            None,
            None,
            [
                f"coupled health not evaluated: the coupled map fails at or next to the state "
                f"({COUPLING_MESSAGES[status]})"
            ],
        )
    singular = float(np.linalg.svd(hessenberg, compute_uv=False)[-1])
    error = max(fixed_point, omega) / singular if singular > 0.0 else math.inf
    warnings = []
    if not (math.isfinite(singular) and singular >= SINGULAR_WARNING):
        warnings.append(
            f"near-singular coupled equilibrium: the smallest singular value of its Jacobian "
            f"is about {singular:.1e} (< {SINGULAR_WARNING:g}): the state is at or near a fold, "
            "where a nearby rigidity or orientation has no state or another one"
        )
    if tolerance is not None and not error <= tolerance:
        warnings.append(
            f"the coupled residual leaves an error of about {error:.1e} in the state, more than "
            f"the tolerance {tolerance:.1e}"
        )
    return CoupledHealth(fixed_point, omega, singular, error, warnings)
