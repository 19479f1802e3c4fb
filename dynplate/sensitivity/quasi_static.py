"""Derivatives of a flexible platelet's quasi-static rotation rate Omega*(phi) and of its tumbling period
in the slip length, the rigidity and the aspect ratio, by the implicit function theorem at each state.

At a fixed orientation phi the quasi-static shape theta* solves G(theta; phi, p) = theta (the coupled
map, :func:`~dynplate.coupled.coupling.coupled_step`), p = (lambda/a, sigma-tilde, a/b), and
Omega* = Omega(theta*; phi, p). Then dtheta*/dp = (I - dG/dtheta)^-1 dG/dp (GMRES with forward-mode
products of one linearisation of the map) and dOmega*/dp = dOmega/dp + dOmega/dtheta dtheta*/dp; along
a/b the body moves on its panel layout (:mod:`dynplate.sensitivity.flexible_geometry`). The period
T = 2 pi mean(1 / |Omega*|) over the quadrature's N uniform angles in [0, pi)
(:func:`~dynplate.dynamics.period.quasi_static_period`) gives dT/dp = -2 pi mean(sign(Omega*) dOmega*/dp
/ Omega*^2), the derivative of the discrete period on its own angles and grid.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np

from dynplate.coupled.coupling import CoupledProblem, FlexibleBody, coupled_step
from dynplate.geometry.shapes import ProfileLayout, profile_layout
from dynplate.numerics.krylov import gmres
from dynplate.runtime.program_cache import persistent_jit
from dynplate.sensitivity.equilibrium import KRYLOV_TOLERANCE, with_slip
from dynplate.sensitivity.flexible_geometry import body_at_aspect_ratio

PARAMETERS = ("slip_length", "rigidity", "aspect_ratio")


@persistent_jit(static_argnames="layout")
def _omega_tangent(body: FlexibleBody, theta, phi, slip_length, rigidity, aspect_ratio, layout: ProfileLayout):
    """(dOmega*/dp (3,), the largest relative residual of the Krylov solves) at the quasi-static state
    ``theta`` at ``phi``: one program for every state of a layout, whatever their number."""
    p = jnp.stack([slip_length, rigidity, aspect_ratio])

    def step(x, q):
        new, omega, _ = coupled_step(body_at_aspect_ratio(body, layout, q[2]), x, phi, q[0], q[1])
        return new - x, omega

    _, along_theta = jax.linearize(lambda y: step(y, p), theta)
    _, along_p = jax.linearize(lambda q: step(theta, q), p)
    shape_forcing, omega_forcing = jax.vmap(along_p)(jnp.eye(3))

    def solve(b):
        return gmres(lambda v: along_theta(v)[0], -b, tolerance=KRYLOV_TOLERANCE, max_iterations=theta.size)

    solutions = jax.vmap(solve)(shape_forcing)
    omega_change = jax.vmap(lambda v: along_theta(v)[1])(solutions.x)
    return omega_forcing + omega_change, jnp.max(solutions.relative_residual)


def omega_derivatives(
    problem: CoupledProblem, thetas: np.ndarray, phis: np.ndarray, slip_length: float, rigidity: float
) -> tuple[np.ndarray, float]:
    """dOmega*/d(slip, rigidity, a/b) (N, 3) at the quasi-static states ``thetas`` (N, M) at ``phis``
    of ``problem``, and the Krylov solves' largest relative residual."""
    body = with_slip(problem)
    layout = profile_layout(problem.platelet, problem.discretization)
    scalars = [jnp.asarray(v, dtype=float) for v in (slip_length, rigidity, problem.platelet.aspect_ratio)]
    tangents, residuals = zip(
        *(
            _omega_tangent(
                body, jnp.asarray(theta, dtype=float), jnp.asarray(phi, dtype=float), *scalars, layout=layout
            )
            for theta, phi in zip(thetas, phis)
        )
    )
    return np.stack([np.asarray(t) for t in tangents]), float(max(float(r) for r in residuals))


def period_derivatives(omegas: np.ndarray, omega_tangents: np.ndarray) -> dict:
    """dT/dp by parameter name from Omega* (N,) on the period's uniform angles and dOmega*/dp (N, 3)."""
    weights = -np.sign(omegas) / omegas**2
    change = 2.0 * math.pi * np.mean(weights[:, None] * omega_tangents, axis=0)
    return {name: float(value) for name, value in zip(PARAMETERS, change)}
