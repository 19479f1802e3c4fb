"""The boundary integral solver for one rigid platelet: assemble once, factor per slip length, then the
rotation rate and surface traction at any orientation phi (paper Eq. 13 with u_D = Omega e_z x x).

The system matrix is built in the body frame, where it does not depend on phi: phi only rotates the
background shear (:func:`dynplate.stokes.solve.shear_gradient_in_body_frame`). Compiled functions are
keyed on array shapes, so all bodies with the same panel layout share one compilation, and the slip
length is a traced number (a sweep over it recompiles nothing).
"""

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from .bretherton import BrethertonLaw
from .geometry import BodyShape, Surface, build_shape, rigid_surface
from .platelet import Discretization, Platelet, require_float64
from .stokes.assembly import FAR_FIELD_MARGIN, BoundaryOperators, assemble_operators, near_panel_count
from .stokes.solve import (
    Factorization,
    MobilitySolution,
    factorize,
    mobility_matrix,
    shear_gradient_in_body_frame,
    solve_mobility,
    solve_resistance_torque,
)

_assemble = jax.jit(assemble_operators, static_argnames=("near_panels", "levels", "batch_size",
                                                         "with_double_layer"))


@jax.jit(static_argnames="slip")
def _factor(surface: Surface, operators: BoundaryOperators, slip_length, slip: bool) -> Factorization:
    return factorize(mobility_matrix(surface, operators, slip_length, slip=slip))


@jax.jit
def _free_body(surface: Surface, factorization: Factorization, phi) -> MobilitySolution:
    return solve_mobility(surface, factorization, shear_gradient_in_body_frame(phi))


@jax.jit(static_argnames="slip")
def _resistance(surface, operators, slip_length, slip: bool):
    return solve_resistance_torque(surface, operators, slip_length, jnp.asarray(1.0), slip=slip)


@dataclass(frozen=True)
class RigidBody:
    """An assembled rigid platelet: its panelled shape, surface and layer-potential matrices.

    Build with :func:`assemble_rigid_body`.
    """

    shape: BodyShape
    surface: Surface
    operators: BoundaryOperators
    with_slip: bool

    def factor(self, slip_length: float) -> Factorization:
        """LU factors of the free-body system at ``slip_length`` (lambda/a)."""
        if slip_length > 0.0 and not self.with_slip:
            raise ValueError("this RigidBody was assembled without the double layer (with_slip=False); "
                             "assemble it with with_slip=True to use slip_length > 0")
        return _factor(self.surface, self.operators, jnp.asarray(slip_length), slip=self.with_slip)

    def free_motion(self, factorization: Factorization, phi: float) -> MobilitySolution:
        """Traction, translation and Omega of the free body at orientation ``phi`` in u_inf = y e_x."""
        return _free_body(self.surface, factorization, jnp.asarray(phi))

    def law(self, factorization: Factorization) -> BrethertonLaw:
        """Omega(phi) = -1/2 + (B/2) cos 2 phi of this doubly symmetric body, from Omega(0)."""
        return BrethertonLaw(float(self.free_motion(factorization, 0.0).omega))

    def rotational_resistance(self, slip_length: float) -> float:
        """Torque on the body rotating at unit rate in quiescent fluid (negative: it resists)."""
        torque, _ = _resistance(self.surface, self.operators, jnp.asarray(slip_length),
                                slip=self.with_slip and slip_length > 0.0)
        return float(torque)

    @property
    def quadrature_resolved(self) -> bool:
        """True when every target-panel pair left to the smooth rule is far enough for it."""
        return bool(self.operators.near_field.margin >= FAR_FIELD_MARGIN)


def assemble_rigid_body(
    platelet: Platelet, discretization: Discretization = Discretization(), *, with_slip: bool | None = None
) -> RigidBody:
    """Assemble the boundary integral operators of ``platelet`` (undeformed).

    ``with_slip`` (static) includes the double layer needed for slip_length > 0; by default it follows
    ``platelet.has_slip``. Raises RuntimeError when JAX is not in float64.
    """
    require_float64()
    shape = build_shape(platelet, discretization)
    surface = rigid_surface(shape)
    slip = platelet.has_slip if with_slip is None else bool(with_slip)
    operators = _assemble(surface, near_panels=near_panel_count(surface), with_double_layer=slip)
    return RigidBody(shape, surface, operators, slip)

