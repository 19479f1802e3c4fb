"""Health of a coupled equilibrium (theta, phi) of a flexible platelet at fixed rigidity: how well it
solves its equations and how far it is from singular.

The equations are F(theta, phi) = (G(theta, phi) - theta, Omega(theta, phi)) = 0 (the coupled map's
fixed point and the torque-free rotation rate; :mod:`dynplate.coupling`). Reported:

    coupled_residual           max |G - theta| and |Omega| at the state (one coupled map);
    jacobian_singular_value    an estimate of the smallest singular value of dF/d(theta, phi): that of
                               the Hessenberg matrix of ARNOLDI_STEPS Arnoldi steps on forward-mode
                               derivatives (JVPs) of F. J V_k = V_{k+1} H_k makes it an upper bound of
                               the true value, which it approaches as the steps grow; it falls toward 0
                               at a fold of the equilibrium (tested against the dense Jacobian);
    coupled_error_estimate     coupled_residual / jacobian_singular_value, the first-order error of the
                               state the residual leaves.

A warning is raised when the singular value is below SINGULAR_WARNING (the state is at or near a fold:
neighbouring rigidities or orientations may have no state, or a different one) or when the error
estimate exceeds the tolerance asked for.
"""

import math
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .coupling import CoupledProblem, coupled_step

ARNOLDI_STEPS = 10
SINGULAR_WARNING = 1e-3
INVARIANCE = 1e-8  # relative size of the new direction below which the Krylov space is taken as invariant


@eqx.filter_jit
def _residual_and_derivative(body, x, v, slip_length, rigidity, find_phi: bool):
    """F and its derivative along v; without ``find_phi`` phi is held and F = G - theta alone (whose
    derivative in v's last, phi component is then dropped)."""
    def residual(y):
        new, omega, _ = coupled_step(body, y[:-1], y[-1], slip_length, rigidity)
        return jnp.concatenate([new - y[:-1], omega[None]])

    if find_phi:
        return jax.jvp(residual, (x,), (v,))
    value, derivative = jax.jvp(residual, (x,), (jnp.concatenate([v, jnp.zeros(1)]),))
    return value, derivative[:-1]


@dataclass(frozen=True)
class CoupledHealth:
    """See the module docstring; ``warnings`` lists what the numbers say is wrong (empty: healthy)."""

    fixed_point_residual: float
    omega_residual: float
    jacobian_singular_value: float
    coupled_error_estimate: float
    warnings: list[str]

    def record(self) -> dict:
        return {"coupled_residual": max(self.fixed_point_residual, self.omega_residual),
                "jacobian_singular_value": self.jacobian_singular_value,
                "coupled_error_estimate": self.coupled_error_estimate, "warnings": self.warnings}


def coupled_health(problem: CoupledProblem, rigidity: float, theta: np.ndarray, phi: float, *,
                   find_phi: bool = True, tolerance: float | None = None, steps: int = ARNOLDI_STEPS,
                   slip_length: float | None = None) -> CoupledHealth:
    """Health of the state (``theta``, ``phi``) of ``problem`` at ``rigidity`` (module docstring);
    ``find_phi=False``: of the shape at the fixed orientation ``phi`` (the Jacobian dG/dtheta - I, what
    a trajectory's quasi-static shape needs). ``slip_length`` overrides the platelet's."""
    x = jnp.concatenate([jnp.asarray(theta), jnp.asarray([phi])])
    slip = jnp.asarray(problem.platelet.slip_length if slip_length is None else slip_length)
    stiffness = jnp.asarray(rigidity)
    size = x.shape[0] if find_phi else x.shape[0] - 1
    steps = min(steps, size)
    start = np.cos(np.arange(size) * 1.3 + 0.4)  # fixed, not aligned with any symmetry of the grid
    basis = [start / np.linalg.norm(start)]
    hessenberg = np.zeros((steps + 1, steps))
    value = None
    for k in range(steps):
        value_k, w = _residual_and_derivative(problem.body, x, jnp.asarray(basis[k]), slip, stiffness,
                                                    find_phi)
        value = np.asarray(value_k) if value is None else value
        w = np.asarray(w)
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
    singular = float(np.linalg.svd(hessenberg, compute_uv=False)[-1])
    fixed_point = float(np.max(np.abs(value[:-1])))
    omega = float(abs(value[-1])) if find_phi else 0.0
    error = max(fixed_point, omega) / singular if singular > 0.0 else math.inf
    warnings = []
    if not (math.isfinite(singular) and singular >= SINGULAR_WARNING):
        warnings.append(f"near-singular coupled equilibrium: the smallest singular value of its Jacobian "
                        f"is about {singular:.1e} (< {SINGULAR_WARNING:g}): the state is at or near a fold, "
                        "where a nearby rigidity or orientation has no state or another one")
    if tolerance is not None and not error <= tolerance:
        warnings.append(f"the coupled residual leaves an error of about {error:.1e} in the state, more than "
                        f"the tolerance {tolerance:.1e}")
    return CoupledHealth(fixed_point, omega, singular, error, warnings)
