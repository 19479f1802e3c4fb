"""The right-hand side dphi/dt = Omega(phi) of a platelet's orientation: pure and jit-able.

Rigid body. In the body frame the system matrix of paper Eq. (13) does not depend on phi: only the
background shear does, and it decomposes exactly as

    R(phi)^T E R(phi) = W + cos(2 phi) E1 + sin(2 phi) E2,
    W = [[0, 1/2], [-1/2, 0]],  E1 = [[0, 1/2], [1/2, 0]],  E2 = [[1/2, 0], [0, -1/2]],

(E = [[0, 1], [0, 0]] the shear u = y e_x). Stokes flow is linear, so the matrix is factored once and
solved for the three unit flows W, E1, E2 (:func:`rigid_field`); every right-hand-side evaluation then
returns the BIM solution at phi as the same combination of the three responses, exact to rounding and
O(1) per evaluation. A test checks it against a direct solve at the same phi.
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .geometry.panels import Surface
from .stokes.solve import Factorization, solve_mobility

UNIT_FLOWS = jnp.array([
    [[0.0, 0.5], [-0.5, 0.0]],  # W: rotation with the vorticity of u = y e_x
    [[0.0, 0.5], [0.5, 0.0]],  # E1: strain along the body's diagonals
    [[0.5, 0.0], [0.0, -0.5]],  # E2: strain along the body's axes
])


class RigidField(eqx.Module):
    """Responses of a rigid free body to the unit flows W, E1, E2 (final class).

    omega_responses : (3,) Omega for each unit flow.
    traction_responses : (3, N, 2) surface traction for each unit flow.
    """

    omega_responses: Float[Array, " 3"]
    traction_responses: Float[Array, "3 N 2"]


def rigid_field(surface: Surface, factorization: Factorization) -> RigidField:
    """Solve the factored free-body system once for each unit flow."""
    solutions = [solve_mobility(surface, factorization, flow) for flow in UNIT_FLOWS]
    return RigidField(jnp.stack([s.omega for s in solutions]), jnp.stack([s.traction for s in solutions]))


def _shear_weights(phi: Float[Array, ""]) -> Float[Array, " 3"]:
    return jnp.stack([jnp.ones_like(phi), jnp.cos(2.0 * phi), jnp.sin(2.0 * phi)])


def rigid_rhs(t: Float[Array, ""], phi: Float[Array, ""], field: RigidField) -> Float[Array, ""]:
    """dphi/dt = Omega(phi) for a rigid platelet in u = y e_x; ``t`` is unused (steady flow)."""
    del t
    return field.omega_responses @ _shear_weights(phi)


def rigid_traction(phi: Float[Array, ""], field: RigidField) -> Float[Array, "N 2"]:
    """Surface traction (N, 2), body frame, of the free rigid body at orientation phi."""
    return jnp.einsum("k,kna->na", _shear_weights(phi), field.traction_responses)
