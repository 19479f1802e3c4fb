"""Derivatives of a flexible platelet's stable state in its slip length and rigidity, and of its
critical slip in the rigidity, by the implicit function theorem.

The stable state x = (theta, phi_c) solves R(x; p) = 0 with R = (G(theta, phi; p) - theta,
Omega(theta, phi; p)) (the coupled map's fixed point and zero rotation,
:func:`~dynplate.coupled.coupling.coupled_step`) and p = (lambda/a, sigma-tilde). Then
dx/dp = -(dR/dx)^-1 dR/dp, solved by GMRES (:mod:`dynplate.numerics.krylov`) whose products are
forward-mode passes through one linearisation of the map (one compiled program per panel layout), dR/dp
from two more. The critical slip is the same system with the slip unknown at phi = 0. n0(-1) =
sum_j w_j sin theta_j + xi sin theta(-L) is differentiated analytically. The derivatives are the
discretised state's, on the grid the state is computed on.
"""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from dynplate.coupled.coupling import CoupledProblem, FlexibleBody, coupled_step, flexible_body
from dynplate.numerics.krylov import gmres
from dynplate.runtime.program_cache import persistent_jit

SLIP_LENGTH, RIGIDITY = "slip_length", "rigidity"


KRYLOV_TOLERANCE = 1e-12  # relative residual of each solve with dR/dx


@persistent_jit(static_argnames="solve_for")
def _implicit_derivatives(body: FlexibleBody, theta, unknown, phi, slip_length, rigidity, solve_for: str):
    """(dx/dp (M + 1, 2), the Krylov solves' largest relative residual) with x = (theta, ``unknown``):
    ``solve_for`` "phi" (the stable state: unknown phi, p = (slip, rigidity)) or "slip_length" (the
    critical slip: unknown slip at the fixed ``phi``; only the column of p = rigidity is meaningful)."""

    def residual(x, p):
        orientation, slip = (x[-1], p[0]) if solve_for == "phi" else (phi, x[-1])
        new, omega, _ = coupled_step(body, x[:-1], orientation, slip, p[1])
        return jnp.concatenate([new - x[:-1], omega[None]])

    x, p = jnp.concatenate([theta, unknown[None]]), jnp.stack([slip_length, rigidity])
    _, along_x = jax.linearize(lambda y: residual(y, p), x)
    _, along_p = jax.linearize(lambda q: residual(x, q), p)
    forcing = jax.vmap(along_p)(jnp.eye(2))

    def solve(b):
        return gmres(along_x, -b, tolerance=KRYLOV_TOLERANCE, max_iterations=x.size)

    solutions = jax.vmap(solve)(forcing)
    return solutions.x.T, jnp.max(solutions.relative_residual)


def _with_slip(problem: CoupledProblem) -> FlexibleBody:
    """The problem's body, rebuilt with the double layer where it was assembled without (no slip): a
    derivative in the slip length needs it."""
    if problem.body.slip:
        return problem.body
    return flexible_body(problem.shape, problem.model, slip=True, symmetric=problem.symmetric, flow=problem.flow)


def _deflection_gradient(problem: CoupledProblem, theta: np.ndarray) -> np.ndarray:
    grid = problem.grid
    left_end = np.asarray(grid.left_end)
    return np.asarray(grid.weights) * np.cos(theta) + grid.corner_radius * np.cos(left_end @ theta) * left_end


@dataclass(frozen=True)
class StateDerivatives:
    """d phi_c and d n0(-1) in ``slip_length`` and ``rigidity`` (dicts keyed by them), with the relative
    residual the Krylov solves with dR/dx reached (``KRYLOV_TOLERANCE`` unless dR/dx is near singular:
    at a fold, where the derivatives diverge)."""

    phi_c: dict
    deflection: dict
    krylov_residual: float


def state_derivatives(
    problem: CoupledProblem, theta: np.ndarray, phi: float, rigidity: float, slip_length: float | None = None
) -> StateDerivatives:
    """The derivatives of the stable state (``theta``, ``phi``) of ``problem`` at ``rigidity`` and
    ``slip_length`` (default: the platelet's), a state the equilibrium found."""
    slip = problem.platelet.slip_length if slip_length is None else slip_length
    derivative, krylov_residual = _implicit_derivatives(
        _with_slip(problem),
        *(jnp.asarray(v, dtype=float) for v in (theta, phi, phi, slip, rigidity)),
        solve_for="phi",
    )
    derivative = np.asarray(derivative)
    gradient = _deflection_gradient(problem, theta)
    keys = (SLIP_LENGTH, RIGIDITY)
    return StateDerivatives(
        {key: float(derivative[-1, k]) for k, key in enumerate(keys)},
        {key: float(gradient @ derivative[:-1, k]) for k, key in enumerate(keys)},
        float(krylov_residual),
    )


def critical_slip_derivative(
    problem: CoupledProblem, theta: np.ndarray, slip_length: float, rigidity: float
) -> tuple[float, float]:
    """(dlambda_c/d(rigidity), the Krylov residual) at the flexible critical slip ``slip_length``, where
    the quasi-static shape ``theta`` at phi = 0 has Omega = 0 (:mod:`dynplate.coupled.critical_slip`):
    the unknowns (theta, lambda_c) of the fixed point and Omega(0) = 0 move with the rigidity."""
    derivative, krylov_residual = _implicit_derivatives(
        _with_slip(problem),
        *(jnp.asarray(v, dtype=float) for v in (theta, slip_length, 0.0, slip_length, rigidity)),
        solve_for="slip_length",
    )
    return float(np.asarray(derivative)[-1, 1]), float(krylov_residual)
