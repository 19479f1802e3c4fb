"""The dynamic shape mode: the shape's rate of change from one linear solve (a massless elastic body in
Stokes flow).

State: the Chebyshev coefficients c of the tangent angle alpha(s) over the whole span
(:mod:`dynplate.elastic.span`). Unknowns of one right-hand side: the surface traction f (2N), the
velocity U (2) of the centreline's midpoint and the shape rates dc/dt (K). The surface moves with
u_body = U + J dc/dt, J = d x_surface / dc (every cross-section rigid on its centreline point, the edge
pieces rigid on the end frame; a uniform dc_0 is a rotation about the midpoint). Equations:

- the boundary integral equation of the exterior flow with Navier slip relative to the local body
  velocity (:func:`dynplate.stokes.solve.traction_operator`, paper Eqs. 3-4), written for a body
  velocity that need not be rigid: (D - I/2)[u_body] + D[u_sl] - S[f] - u_sl/2 = -u_inf. The paper's
  Eq. (4) writes u_body in place of -(D - I/2)[u_body], the identity of a rigid motion; a deformation
  velocity keeps its double layer (zero for a sheet of zero thickness, O(b/a) otherwise);
- force-free: int f dl = 0;
- generalised forces (virtual work): for every shape coordinate, the fluid traction's work on the
  motion J_k equals the bending energy's gradient, J^T W f = B G c. The row of c_0 is zero torque.

The tension is the Lagrange multiplier of inextensibility: it never enters the solve (the shape
coordinates move inextensibly) and is recovered afterwards from the force balance of the part beyond
each s (:func:`tension_of`). The bending power B c . G dc/dt equals the traction's work on the body
int f . u_body dl at the solution: their difference, relative to the bending power, is the per-step
power-balance residual. With dc/dt = 0 the equations are those of a quasi-static equilibrium (the
traction's load balanced by the bending moment at every s, the body torque-free), so a dynamic steady
state is the quasi-static shape.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from dynplate.elastic.span import Span, build_span
from dynplate.geometry.body import rigid_surface
from dynplate.geometry.panels import surface_from_points
from dynplate.geometry.shapes import BodyShape
from dynplate.stokes.assembly import FAR_FIELD_MARGIN, assemble_operators, near_levels, near_panel_count
from dynplate.stokes.solve import background_velocity, gradient_in_body_frame, traction_operator
from dynplate.stokes.stresslet import body_stresslet


class DynamicBody(eqx.Module):
    """A flexible platelet in the dynamic shape mode (final class): its span, its quadrature choices
    (static, from the undeformed surface with one spare panel and level, as the quasi-static body's),
    whether the double layer of the slip enters (static) and the lab-frame flow weights (traced)."""

    span: Span
    flow_weights: Float[Array, " 3"]
    slip: bool = eqx.field(static=True)
    near_panels: int = eqx.field(static=True)
    near_levels: int = eqx.field(static=True)


def dynamic_body(shape: BodyShape, flow_weights, *, slip: bool, modes: int) -> DynamicBody:
    surface = rigid_surface(shape)
    panels = near_panel_count(surface, spare=1)
    return DynamicBody(
        build_span(shape, modes),
        jnp.asarray(flow_weights, dtype=float),
        slip,
        panels,
        near_levels(surface, panels, spare=1),
    )


class ShapeMotion(eqx.Module):
    """One right-hand side's solution: dc/dt, the midpoint velocity U, the traction f (N, 2) on the
    surface, the surface velocity (N, 2), the surface's quadrature weights (N,), the bending energy and
    power, the traction's work rate on the body and the near-field margin of the bent surface (below
    FAR_FIELD_MARGIN: unresolved)."""

    rates: Float[Array, " K"]
    translation: Float[Array, " 2"]
    traction: Float[Array, "N 2"]
    velocity: Float[Array, "N 2"]
    surface_weights: Float[Array, " N"]
    bending_energy: Float[Array, ""]
    bending_power: Float[Array, ""]
    fluid_power: Float[Array, ""]
    stresslet: Float[Array, "2 2"]
    margin: Float[Array, ""]

    @property
    def quadrature_resolved(self):
        return self.margin >= FAR_FIELD_MARGIN


def _motions(span: Span, c) -> Float[Array, "2N 2+K"]:
    """Surface velocity per unit rate of each coordinate: translation (e_x, e_y), then d x / d c_k."""
    jacobian = jax.jacfwd(lambda coefficients: span.surface_points(coefficients).reshape(-1))(c)
    return jnp.concatenate([jnp.tile(jnp.eye(2), (jacobian.shape[0] // 2, 1)), jacobian], axis=1)


def _generalised_forces(span: Span, c, traction) -> Float[Array, " 2+K"]:
    """The work of the (fixed) flattened ``traction`` on each coordinate's motion of the shape ``c``,
    int f . d x / d q_k dl."""
    weights = jnp.repeat(surface_from_points(span.surface_points(c)).node_weights, 2)
    return _motions(span, c).T @ (weights * traction)


class _Solve(eqx.Module):
    """What one right-hand side's solve leaves for its derivative: the factors of the system, its
    solution z = [f, U, dc/dt], the coordinates' motions, the double layer and the lab-frame velocity
    gradient."""

    factors: tuple
    solution: Float[Array, " M"]
    motions: Float[Array, "2N 2+K"]
    double_layer: Float[Array, "2N 2N"]
    gradient: Float[Array, "2 2"]
    motion: ShapeMotion


def _solve(body: DynamicBody, c, slip_length, rigidity) -> _Solve:
    span = body.span
    surface = surface_from_points(span.surface_points(c))
    count = surface.nodes.shape[0]
    motions = _motions(span, c)
    operators = assemble_operators(surface, near_panels=body.near_panels, levels=body.near_levels)
    body_velocity = operators.double_layer @ motions - 0.5 * motions  # (D - I/2)[u_body] per coordinate
    weights = jnp.repeat(surface.node_weights, 2)[:, None]
    coordinates = motions.shape[1]
    matrix = jnp.block(
        [
            [traction_operator(surface, operators, slip_length, slip=body.slip), body_velocity],
            [(motions * weights).T, jnp.zeros((coordinates, coordinates))],
        ]
    )
    gradient = gradient_in_body_frame(body.flow_weights, jnp.zeros(()))  # phi = 0: the lab frame
    energy_gradient = rigidity * (jnp.asarray(span.gram) @ c)
    rhs = jnp.concatenate([-background_velocity(surface, gradient).reshape(-1), jnp.zeros(2), energy_gradient])
    factors = jax.scipy.linalg.lu_factor(matrix)
    solution = jax.scipy.linalg.lu_solve(factors, rhs)
    traction = solution[: 2 * count]
    generalised_velocity = solution[2 * count :]
    velocity = motions @ generalised_velocity
    rates = generalised_velocity[2:]
    motion = ShapeMotion(
        rates=rates,
        translation=generalised_velocity[:2],
        traction=traction.reshape(count, 2),
        velocity=velocity.reshape(count, 2),
        surface_weights=surface.node_weights,
        bending_energy=span.bending_energy(c, rigidity),
        bending_power=energy_gradient @ rates,
        fluid_power=(traction * weights[:, 0]) @ velocity,
        stresslet=body_stresslet(
            surface, traction.reshape(count, 2), slip_length if body.slip else 0.0, velocity.reshape(count, 2)
        ),
        margin=operators.near_field.margin,
    )
    return _Solve(factors, solution, motions, operators.double_layer, gradient, motion)


def shape_motion(body: DynamicBody, c, slip_length, rigidity) -> ShapeMotion:
    """Solve one right-hand side (module docstring) for the shape ``c``. Pure and traceable."""
    return _solve(body, c, slip_length, rigidity).motion


def shape_rates(body: DynamicBody, c, slip_length, rigidity) -> Float[Array, " K"]:
    """dc/dt of the shape ``c``, differentiable exactly (linear stability of a state)."""
    return shape_motion(body, c, slip_length, rigidity).rates


@jax.custom_jvp
def stepped_shape_rates(body: DynamicBody, c, slip_length, rigidity) -> Float[Array, " K"]:
    """dc/dt of the shape ``c`` as the implicit integrator steps it: the values of :func:`shape_rates`
    with the Jacobian at frozen boundary operators. It keeps every dependence on the shape but that of
    the single- and double-layer matrices (and the slip's tangents): the bending stiffness B G, the
    geometric stiffness (the traction's work on the motions changes with the shape: the tension times
    the curvature, which buckles a compressed plate), the flow at the moved nodes and the motions'
    own change. What it leaves out, the hydrodynamic interactions' change with the shape, has rates of
    the order of the flow rate and only slows the integrator's chord iteration, which solves its stage
    equations with the exact right-hand side: the solution is unchanged. The exact Jacobian
    differentiates the quadrature's assembly (~12x a right-hand side); this one costs about one."""
    return shape_rates(body, c, slip_length, rigidity)


@stepped_shape_rates.defjvp
def _stepped_shape_rates_jvp(primals, tangents):
    body, c, slip_length, rigidity = primals
    c_tangent = tangents[1]
    span = body.span
    solved = _solve(body, c, slip_length, rigidity)
    count = solved.motion.traction.shape[0]
    traction = solved.solution[: 2 * count]
    generalised_velocity = solved.solution[2 * count :]
    # The motions' change at fixed rates, and the nodes' displacement, along c_tangent.
    motion_change = jax.jvp(lambda x: _motions(span, x) @ generalised_velocity, (c,), (c_tangent,))[1]
    displacement = (solved.motions[:, 2:] @ c_tangent).reshape(count, 2)
    force_change = jax.jvp(lambda x: _generalised_forces(span, x, traction), (c,), (c_tangent,))[1]
    rhs_change = jnp.concatenate(
        [
            -(displacement @ solved.gradient.T).reshape(-1)
            - (solved.double_layer @ motion_change - 0.5 * motion_change),
            -force_change[:2],
            rigidity * (jnp.asarray(span.gram) @ c_tangent) - force_change[2:],
        ]
    )
    return solved.motion.rates, jax.scipy.linalg.lu_solve(solved.factors, rhs_change)[2 * count + 2 :]
