"""The right-hand side dphi/dt = Omega(phi) of a platelet's orientation: pure and jit-able.

For a rigid body the system matrix in the body frame is independent of phi, so it is factored once
(:class:`RigidField` carries the LU factors) and every evaluation is one pair of triangular solves for
the shear seen in the body frame at the current phi (paper Eq. 13). Integrator-agnostic: any solver
calling ``rhs(t, y, field)`` gets Omega.
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .geometry.panels import Surface
from .stokes.solve import Factorization, shear_gradient_in_body_frame, solve_mobility


class RigidField(eqx.Module):
    """Everything the rigid right-hand side needs (final class): surface and LU factors."""

    surface: Surface
    factorization: Factorization


def rigid_rhs(t: Float[Array, ""], phi: Float[Array, ""], field: RigidField) -> Float[Array, ""]:
    """dphi/dt = Omega(phi) for a rigid platelet; ``t`` is unused (the flow is steady)."""
    del t
    solution = solve_mobility(field.surface, field.factorization, shear_gradient_in_body_frame(phi))
    return jnp.asarray(solution.omega)
