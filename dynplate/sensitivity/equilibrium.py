"""Derivatives of a flexible platelet's stable state in its slip length, rigidity and aspect ratio,
and of its critical slip in the rigidity and aspect ratio, by the implicit function theorem.

The stable state x = (theta, phi_c) solves R(x; p) = 0 with R = (G(theta, phi; p) - theta,
Omega(theta, phi; p)) (the coupled map's fixed point and zero rotation,
:func:`~dynplate.coupled.coupling.coupled_step`) and p = (lambda/a, sigma-tilde, a/b), the body moved
with a/b on its panel layout (:mod:`dynplate.sensitivity.flexible_geometry`). Then
dx/dp = -(dR/dx)^-1 dR/dp, solved by GMRES (:mod:`dynplate.numerics.krylov`) whose products are
forward-mode passes through one linearisation of the map (one compiled program per panel layout),
dR/dp from three more (the one along a/b through the assembly). The critical slip is the same system
with the slip unknown at phi = 0. n0(-1) = sum_j w_j sin theta_j + xi sin theta(-L) is differentiated
analytically in theta, and in a/b at fixed theta (w_j and xi/a move with it) by one more forward
pass. The derivatives are the discretised state's, on the grid the state is computed on.
"""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from dynplate.coupled.coupling import CoupledProblem, FlexibleBody, coupled_step, flexible_body
from dynplate.elastic.deformation import deflection
from dynplate.geometry.shapes import ProfileLayout, profile_layout
from dynplate.numerics.krylov import gmres
from dynplate.runtime.program_cache import persistent_jit
from dynplate.sensitivity.flexible_geometry import body_at_aspect_ratio

SLIP_LENGTH, RIGIDITY, ASPECT_RATIO = "slip_length", "rigidity", "aspect_ratio"


KRYLOV_TOLERANCE = 1e-12  # relative residual of each solve with dR/dx


@persistent_jit(static_argnames=("solve_for", "layout"))
def _implicit_derivatives(
    body: FlexibleBody, theta, unknown, phi, slip_length, rigidity, aspect_ratio, solve_for: str, layout: ProfileLayout
):
    """(dx/dp (M + 1, 3), dn0(-1)/d(a/b) at fixed theta, the Krylov solves' largest relative residual)
    with x = (theta, ``unknown``) and p = (slip, rigidity, a/b), the body moved with a/b on ``layout``
    (:mod:`dynplate.sensitivity.flexible_geometry`): ``solve_for`` "phi" (the stable state: unknown phi)
    or "slip_length" (the critical slip: unknown slip at the fixed ``phi``; the slip's column is then
    not meaningful)."""

    def residual(x, p):
        orientation, slip = (x[-1], p[0]) if solve_for == "phi" else (phi, x[-1])
        moved = body_at_aspect_ratio(body, layout, p[2])
        new, omega, _ = coupled_step(moved, x[:-1], orientation, slip, p[1])
        return jnp.concatenate([new - x[:-1], omega[None]])

    x, p = jnp.concatenate([theta, unknown[None]]), jnp.stack([slip_length, rigidity, aspect_ratio])
    _, along_x = jax.linearize(lambda y: residual(y, p), x)
    _, along_p = jax.linearize(lambda q: residual(x, q), p)
    forcing = jax.vmap(along_p)(jnp.eye(3))

    def solve(b):
        return gmres(along_x, -b, tolerance=KRYLOV_TOLERANCE, max_iterations=x.size)

    solutions = jax.vmap(solve)(forcing)
    _, deflection_along_aspect_ratio = jax.jvp(
        lambda ratio: deflection(body_at_aspect_ratio(body, layout, ratio).grid, theta), (aspect_ratio,), (1.0,)
    )
    return solutions.x.T, deflection_along_aspect_ratio, jnp.max(solutions.relative_residual)


def with_slip(problem: CoupledProblem) -> FlexibleBody:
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
    derivative, explicit, krylov_residual = _implicit_derivatives(
        with_slip(problem),
        *(jnp.asarray(v, dtype=float) for v in (theta, phi, phi, slip, rigidity, problem.platelet.aspect_ratio)),
        solve_for="phi",
        layout=profile_layout(problem.platelet, problem.discretization),
    )
    derivative = np.asarray(derivative)
    gradient = _deflection_gradient(problem, theta)
    keys = (SLIP_LENGTH, RIGIDITY, ASPECT_RATIO)
    deflection_derivative = {key: float(gradient @ derivative[:-1, k]) for k, key in enumerate(keys)}
    deflection_derivative[ASPECT_RATIO] += float(explicit)  # the weights and xi/a move with a/b too
    return StateDerivatives(
        {key: float(derivative[-1, k]) for k, key in enumerate(keys)},
        deflection_derivative,
        float(krylov_residual),
    )


def critical_slip_derivative(
    problem: CoupledProblem, theta: np.ndarray, slip_length: float, rigidity: float
) -> tuple[dict, float]:
    """({rigidity: dlambda_c/d(rigidity), aspect_ratio: dlambda_c/d(a/b)}, the Krylov residual) at the
    flexible critical slip ``slip_length``, where the quasi-static shape ``theta`` at phi = 0 has
    Omega = 0 (:mod:`dynplate.coupled.critical_slip`): the unknowns (theta, lambda_c) of the fixed point
    and Omega(0) = 0 move with the rigidity and a/b."""
    derivative, _, krylov_residual = _implicit_derivatives(
        with_slip(problem),
        *(
            jnp.asarray(v, dtype=float)
            for v in (theta, slip_length, 0.0, slip_length, rigidity, problem.platelet.aspect_ratio)
        ),
        solve_for="slip_length",
        layout=profile_layout(problem.platelet, problem.discretization),
    )
    row = np.asarray(derivative)[-1]
    return {RIGIDITY: float(row[1]), ASPECT_RATIO: float(row[2])}, float(krylov_residual)
