"""How the layer potentials' action on fixed densities changes as the surface moves: the forward-mode
derivative d(S F)[ds] and d(D U)[ds] at the target nodes, for a surface tangent ds (every field of
:class:`~dynplate.geometry.panels.Surface` moved consistently), with the densities F and U held.

The weights are those of :func:`~dynplate.stokes.assembly.assemble_operators` (smooth rule for far
pairs, the own panel's product integration, the graded rule on the other near panels, its centre t*
held as there), so the result is the derivative of the assembled matrices times the densities, to
rounding, without forming any matrix's tangent. The graded rule, most of the cost, is differentiated
once per surface, whatever the number of tangents: at each of its points the integrand
w (K(r) . density) is differentiated in r and the curve's velocity (4 numbers), contracted with the
Legendre basis into each target-panel pair's Jacobian in that panel's coefficients and the target's
position; a tangent then costs one small product per pair. The smooth and own-panel parts, cheap, are
differentiated per tangent.
"""

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from dynplate.geometry.panels import Surface
from dynplate.numerics.legendre import (
    coefficients_matrix,
    gauss_legendre,
    legendre_derivatives,
    legendre_divided_differences,
    legendre_values,
)
from dynplate.stokes.assembly import (
    MIN_GRADED_POINTS,
    NearField,
    near_columns,
    smooth_blocks,
)
from dynplate.stokes.quadrature import closest_parameter, graded_fractions, own_panel_weights


def _integrand_gradients(r, velocity, weight, single_density, double_density):
    """The graded rule's integrands at one point, (w |x'| G(r) f, w |x'| D(r, n) u) with n from the
    velocity x' (the panel's outward normal), differentiated: their Jacobians (4, 2) in r and in x'.
    By hand (checked against forward mode): w |x'| n = w J x' makes the double layer's linear in x'."""
    identity = jnp.eye(2)
    rho2 = r @ r
    speed = jnp.sqrt(velocity @ velocity)
    r_f = r @ single_density
    single = (-0.5 * jnp.log(rho2) * single_density + r * r_f / rho2) / (4.0 * jnp.pi)
    single_in_r = (
        (identity * r_f + jnp.outer(r, single_density) - jnp.outer(single_density, r)) / rho2
        - 2.0 * r_f * jnp.outer(r, r) / rho2**2
    ) / (4.0 * jnp.pi)
    turned = jnp.stack([velocity[1], -velocity[0]])  # |x'| n
    r_u, r_n = r @ double_density, r @ turned
    scale = -weight / (jnp.pi * rho2**2)
    double = scale * r * r_u * r_n
    double_in_r = scale * (identity * r_u * r_n + jnp.outer(r, double_density) * r_n + jnp.outer(r, turned) * r_u)
    double_in_r = double_in_r - 4.0 * jnp.outer(double, r) / rho2
    double_in_velocity = scale * r_u * jnp.outer(r, jnp.stack([-r[1], r[0]]))
    return (
        jnp.concatenate([weight * speed * single_in_r, double_in_r]),
        jnp.concatenate([jnp.outer(single, velocity) * (weight / speed), double_in_velocity]),
    )


def _graded_jacobians(
    surface: Surface,
    near: NearField,
    levels: int,
    targets: Int[Array, " T"],
    single_density: Float[Array, "N 2"],
    double_density: Float[Array, "N 2"],
    batch_size: int,
) -> tuple[Float[Array, "T K 4 p 2"], Float[Array, "T 4 2"]]:
    """For every target and each near panel but its own: the Jacobian of (S F, D U)'s graded part in
    the panel's coefficients (4, p, 2), and, summed over those panels, in the target's position (4, 2)."""
    panel_count, order, _ = surface.points.shape
    fractions, fraction_weights = graded_fractions(levels, max(order, MIN_GRADED_POINTS))
    reference_nodes = jnp.asarray(gauss_legendre(order)[0])
    to_nodes = jnp.asarray(coefficients_matrix(order))
    single_panels = single_density.reshape(panel_count, order, 2)
    double_panels = double_density.reshape(panel_count, order, 2)
    gradients = jax.vmap(_integrand_gradients)

    def one_target(args):
        target, panels = args

        def one_panel(panel):
            coefficients = surface.coefficients[panel]
            nearest_node = jnp.argmin(jnp.sum((surface.points[panel] - target) ** 2, axis=-1))
            t_star = closest_parameter(coefficients, target, reference_nodes[nearest_node])
            right, left = 1.0 - t_star, 1.0 + t_star
            t = jnp.concatenate([t_star + right * fractions, t_star - left * fractions])
            dt = jnp.concatenate([right * fraction_weights, left * fraction_weights])
            values, first, _ = legendre_derivatives(t, order)
            basis = values @ to_nodes
            # r = x(t) - target formed as near_weights forms it (no cancellation near t*); its
            # derivative in the coefficients is P(t). A zero-length side has zero weight.
            offset = legendre_values(t_star, order) @ coefficients - target
            along = (t - t_star)[:, None] * (legendre_divided_differences(t, t_star, order) @ coefficients)
            r = jnp.where((dt == 0.0)[:, None], 1.0, offset + along)
            along_r, along_velocity = gradients(
                r, first @ coefficients, dt, basis @ single_panels[panel], basis @ double_panels[panel]
            )  # (m, 4, 2) each
            in_coefficients = jnp.einsum("moc,ml->olc", along_r, values) + jnp.einsum(
                "moc,ml->olc", along_velocity, first
            )
            return in_coefficients, -jnp.sum(along_r, axis=0)

        in_coefficients, in_target = jax.vmap(one_panel)(panels[1:])  # the first is the own panel
        return in_coefficients, jnp.sum(in_target, axis=0)

    return jax.lax.map(one_target, (surface.nodes[targets], near.panels), batch_size=batch_size)


def layer_tangents(
    surface: Surface,
    tangent: Surface,
    targets: Int[Array, " T"],
    near: NearField,
    levels: int,
    single_density: Float[Array, "N 2"],
    double_density: Float[Array, "N 2"],
    *,
    with_double_layer: bool,
    batch_size: int = 16,
) -> tuple[Float[Array, "T 2"], Float[Array, "T 2"]]:
    """(d(S F), d(D U)) at ``targets`` along the surface tangent ``tangent``, F = ``single_density``
    and U = ``double_density`` (N, 2) held; ``near`` and ``levels`` as the operators were assembled
    with (d(D U) is zero without the double layer)."""
    order = surface.points.shape[1]
    columns = near_columns(near, order)
    rows = jnp.arange(targets.shape[0])[:, None, None]
    far = jnp.zeros((targets.shape[0], surface.nodes.shape[0]), dtype=bool).at[rows, columns].set(True)

    def smooth_and_own(moved: Surface):
        single, double = smooth_blocks(moved, targets, excluded=far)
        own_panels = near.panels[:, 0]
        own_nodes = targets % order

        def own(panel, node):
            return own_panel_weights(moved.coefficients[panel], node, with_double_layer)

        own_single, own_double = jax.vmap(own)(own_panels, own_nodes)  # (T, 2, 2, p)
        own_columns = columns[:, 0]
        return (
            jnp.einsum("tnab,nb->ta", single, single_density)
            + jnp.einsum("tabp,tpb->ta", own_single, single_density[own_columns]),
            jnp.einsum("tnab,nb->ta", double, double_density)
            + jnp.einsum("tabp,tpb->ta", own_double, double_density[own_columns]),
        )

    _, (single, double) = jax.jvp(smooth_and_own, (surface,), (tangent,))
    in_coefficients, in_target = _graded_jacobians(
        surface, near, levels, targets, single_density, double_density, batch_size
    )
    moved_coefficients = tangent.coefficients[near.panels[:, 1:]]  # (T, K-1, p, 2)
    graded = jnp.einsum("tkolc,tklc->to", in_coefficients, moved_coefficients) + jnp.einsum(
        "toc,tc->to", in_target, tangent.nodes[targets]
    )
    single = single + graded[:, :2]
    if not with_double_layer:
        return single, jnp.zeros_like(single)
    return single, double + graded[:, 2:]
