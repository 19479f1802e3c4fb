"""The extended equilibrium system of branch tracking (:mod:`dynplate.coupled.branch`) and its Newton-Krylov step.

Unknowns x = (theta, phi, mu) with mu = ln(1 / rigidity); M + 2 equations

    G(theta, phi; e^-mu) - theta = 0                  (the coupled map's fixed point, M rows)
    Omega(theta, phi; e^-mu) / |omega_slope| = 0      (phi is solved for; else phi - prediction_phi = 0)
    <direction, x - prediction>_W = 0                 (pseudo-arclength, or mu pinned when direction = e_mu)

with <a, b>_W = mean(a_theta b_theta) + a_phi b_phi + a_mu b_mu, the metric of the branch's arclength.
The system stays regular through a turning point in mu. One Newton step solves J dx = -F by GMRES
(:mod:`dynplate.numerics.krylov`) whose products are forward-mode derivatives (JVPs) of F: it converges where
the fixed-point iteration meets an eigenvalue of dG/dtheta beyond the unit circle. The iteration may
also stop on the size of its correction (the error of x), which stays at rounding where the map's
rounding keeps |F| above the tolerance; the caller verifies such an iterate's residual.
Compiled once per panel layout and model (the body is a traced argument; ``find_phi`` is static).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from dynplate.coupled.coupling import COUPLING_OK, FlexibleBody, coupled_step
from dynplate.numerics.krylov import KrylovSolution, gmres
from dynplate.runtime.program_cache import persistent_jit

NEWTON_KRYLOV_TOLERANCE = 1e-6
MAX_KRYLOV_DIMENSION = 40


def metric_weights(size: int) -> np.ndarray:
    """The weights W of <a, b>_W for M = ``size`` beam nodes (numpy: a constant in compiled code)."""
    return np.concatenate([np.full(size, 1.0 / size), np.ones(2)])


def extended_residual(body: FlexibleBody, x, prediction, direction, slip_length, omega_scale, find_phi: bool):
    """(F(x), Omega, status) of the extended system (module docstring)."""
    m = body.grid.size
    theta, phi, mu = x[:m], x[m], x[m + 1]
    new, omega, status = coupled_step(body, theta, phi, slip_length, jnp.exp(-mu))
    orientation = omega / omega_scale if find_phi else phi - prediction[m]
    constraint = jnp.sum(metric_weights(m) * direction * (x - prediction))
    return jnp.concatenate([new - theta, orientation[None], constraint[None]]), omega, status


class NewtonStep(eqx.Module):
    """One Newton step of the extended system from x: the new x, whether x already solved it
    (``solved``: the fixed-point change below ``tolerance`` (1 + max |theta|), |Omega| and the
    constraint below ``tolerance``; x is then returned unchanged), the size of the correction (max of
    |d theta| / (1 + max |theta|), |d phi|, |d mu|; 0 when solved), Omega and the coupled map's status
    at the old x, and the GMRES solve's relative residual."""

    x: Float[Array, " M2"]
    solved: Array
    correction: Float[Array, ""]
    omega: Float[Array, ""]
    status: Array
    krylov_residual: Float[Array, ""]


@persistent_jit(static_argnames="find_phi")
def newton_step(
    body: FlexibleBody, x, prediction, direction, slip_length, omega_scale, tolerance, find_phi: bool
) -> NewtonStep:
    m = body.grid.size

    def residual(y):
        return extended_residual(body, y, prediction, direction, slip_length, omega_scale, find_phi)[0]

    value, omega, status = extended_residual(body, x, prediction, direction, slip_length, omega_scale, find_phi)
    scale = 1.0 + jnp.max(jnp.abs(x[:m]))
    solved = (
        (jnp.max(jnp.abs(value[:m])) < tolerance * scale)
        & ((jnp.abs(omega) < tolerance) | (not find_phi))
        & (jnp.abs(value[m + 1]) < tolerance)
    )
    usable = (status == COUPLING_OK) & jnp.all(jnp.isfinite(value))

    def solve(_):
        return gmres(
            lambda v: jax.jvp(residual, (x,), (v,))[1],
            -value,
            tolerance=NEWTON_KRYLOV_TOLERANCE,
            max_iterations=min(x.shape[0], MAX_KRYLOV_DIMENSION),
        )

    def skip(_):
        return KrylovSolution(jnp.zeros_like(x), jnp.asarray(0.0), jnp.asarray(0))

    # The Krylov solve runs only when a step is needed.
    solution = jax.lax.cond(solved | ~usable, skip, solve, None)
    correction = jnp.maximum(jnp.max(jnp.abs(solution.x[:m])) / scale, jnp.max(jnp.abs(solution.x[m:])))
    return NewtonStep(x + solution.x, solved & usable, correction, omega, status, solution.relative_residual)


@persistent_jit(static_argnames="find_phi")
def extended_jacobian(
    body: FlexibleBody, x, prediction, direction, slip_length, omega_scale, find_phi: bool
) -> Float[Array, "M2 M2"]:
    """The dense Jacobian dF/dx (M + 2 forward-mode derivatives): for checks at small sizes, such as
    the singular values at a fold."""
    return jax.jacfwd(
        lambda y: extended_residual(body, y, prediction, direction, slip_length, omega_scale, find_phi)[0]
    )(x)
