"""The free (force- and torque-free) motion of a body of any shape in a linear flow, as a function of
its surface, with a forward-mode derivative that moves the surface without differentiating the
assembled matrix or its LU factors.

The system A(s, lambda) z = b(s, G) (:mod:`dynplate.stokes.solve`; the half system where the body has
the half-turn symmetry) changes with the surface s, the slip length lambda and the velocity gradient
G as dz = A^-1 (db - dA z). dA z has two parts: what the layer potentials S and D contribute,
-d(S F) + d(D U) with the traction F and the slip velocity U = lambda t (t . F) held
(:func:`~dynplate.stokes.surface_tangent.layer_tangents`), and the rest of A (the gauge, the slip
projector, the rotation column, the torque row) differentiated with S and D held. The one LU of the
solve serves every tangent. Equal to differentiating through the assembly and the factorisation, to
rounding (tested), at a fraction of the cost for a batch of tangents (a flexible body's shape
Jacobian).
"""

from functools import partial

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from dynplate.geometry.panels import Surface
from dynplate.stokes.assembly import BoundaryOperators, assemble_operators, near_field
from dynplate.stokes.solve import (
    Factorization,
    MobilitySolution,
    factorize,
    half_mobility_matrix,
    half_mobility_rhs,
    mobility_matrix,
    mobility_rhs,
    solve_half_mobility,
    solve_mobility,
)
from dynplate.stokes.surface_tangent import layer_tangents
from dynplate.stokes.symmetry import INVARIANT, NodeSymmetry, unfold


def _targets(surface: Surface, symmetry: NodeSymmetry | None) -> Int[Array, " T"]:
    """The rows the system is assembled for: every node, or the half's."""
    return jnp.arange(surface.nodes.shape[0]) if symmetry is None else symmetry.region


def _system(
    surface: Surface, symmetry: NodeSymmetry | None, operators: BoundaryOperators, slip_length, slip: bool
) -> Float[Array, "K K"]:
    """The free body's system matrix: the whole one, or the half's."""
    if symmetry is None:
        return mobility_matrix(surface, operators, slip_length, slip=slip)
    return half_mobility_matrix(surface, symmetry, operators, slip_length, slip=slip)


def _rhs(surface: Surface, symmetry: NodeSymmetry | None, gradient: Float[Array, "2 2"]) -> Float[Array, " K"]:
    return mobility_rhs(surface, gradient) if symmetry is None else half_mobility_rhs(surface, symmetry, gradient)


def _solved(
    surface: Surface,
    gradient: Float[Array, "2 2"],
    slip_length: Float[Array, ""],
    symmetry: NodeSymmetry | None,
    near_panels: int,
    levels: int,
    slip: bool,
) -> tuple[BoundaryOperators, Factorization, MobilitySolution]:
    """The operators, the system's LU factors and the free motion, differentiable through all three
    (the reference :func:`free_motion`'s derivative is tested against)."""
    targets = _targets(surface, symmetry)
    operators = assemble_operators(
        surface, near_panels=near_panels, levels=levels, with_double_layer=slip, targets=targets
    )
    factorization = factorize(_system(surface, symmetry, operators, slip_length, slip))
    if symmetry is None:
        motion = solve_mobility(surface, factorization, gradient)
    else:
        motion = solve_half_mobility(surface, symmetry, factorization, gradient)
    return operators, factorization, motion


@partial(jax.custom_jvp, nondiff_argnums=(4, 5, 6))
def free_motion(
    surface: Surface,
    gradient: Float[Array, "2 2"],
    slip_length: Float[Array, ""],
    symmetry: NodeSymmetry | None,
    near_panels: int,
    levels: int,
    slip: bool,
) -> tuple[MobilitySolution, Float[Array, ""]]:
    """(The free body's MobilitySolution in the velocity gradient ``gradient`` (body frame), the
    near-field margin of its operators): the whole system, or its half where ``symmetry`` is given;
    ``near_panels``, ``levels`` and ``slip`` (the double layer) as for
    :func:`~dynplate.stokes.assembly.assemble_operators`."""
    operators, _, motion = _solved(surface, gradient, slip_length, symmetry, near_panels, levels, slip)
    return motion, operators.near_field.margin


@free_motion.defjvp
def _free_motion_jvp(near_panels, levels, slip, primals, tangents):
    surface, gradient, slip_length, symmetry = primals
    d_surface, d_gradient, d_slip, _ = tangents
    operators, factorization, motion = _solved(surface, gradient, slip_length, symmetry, near_panels, levels, slip)
    targets = _targets(surface, symmetry)
    count = surface.nodes.shape[0]
    if symmetry is None:
        z = jnp.concatenate([motion.traction.reshape(-1), motion.translation, motion.omega[None]])
    else:
        z = jnp.concatenate([motion.traction[symmetry.region].reshape(-1), motion.omega[None]])

    def residual(moved, slip_moved, gradient_moved):  # A z - b with S and D held
        return _system(moved, symmetry, operators, slip_moved, slip) @ z - _rhs(moved, symmetry, gradient_moved)

    _, d_rest = jax.jvp(residual, (surface, slip_length, gradient), (d_surface, d_slip, d_gradient))
    along = surface.node_tangents
    slip_velocity = slip_length * along * jnp.sum(along * motion.traction, axis=-1, keepdims=True)
    d_single, d_double = layer_tangents(
        surface,
        d_surface,
        targets,
        operators.near_field,
        levels,
        motion.traction,
        slip_velocity,
        with_double_layer=slip,
    )
    d_layers = (d_double - d_single).reshape(-1)
    d_z = factorization.solve(-(d_rest + jnp.concatenate([d_layers, jnp.zeros(d_rest.shape[0] - d_layers.shape[0])])))
    if symmetry is None:
        d_motion = MobilitySolution(d_z[: 2 * count].reshape(count, 2), d_z[2 * count : 2 * count + 2], d_z[-1])
    else:
        d_motion = MobilitySolution(unfold(d_z[:-1].reshape(-1, 2), symmetry, INVARIANT, count), jnp.zeros(2), d_z[-1])
    _, d_margin = jax.jvp(lambda moved: near_field(moved, near_panels, targets).margin, (surface,), (d_surface,))
    return (motion, operators.near_field.margin), (d_motion, d_margin)
