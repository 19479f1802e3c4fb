"""Single- and double-layer operators on a discrete surface, as matrices and as apply functions.

Ordering (owned here, STYLE.md rule 6): a density on the surface is an (N, 2) node-major array; its flattened
vector has component b of node j at index 2 j + b, and the matrices are (2N, 2N) in that ordering. Rows may be
restricted to a set of T target nodes (``targets``; the matrices are then (2T, 2N)): a doubly symmetric body
needs only the quarter's rows (:mod:`dynplate.stokes.symmetry`). Nystrom discretisation: (S f)(x_i) = sum_j
W_ij f_j with W_ij = G(x_j - x_i) w_j for target and panel far apart, and the graded-rule weights of
:mod:`dynplate.stokes.quadrature` for the ``near_panels`` panels nearest to each target (its own panel always
among them).
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from dynplate.geometry.panels import Surface, panel_index_of_nodes
from dynplate.numerics.legendre import gauss_legendre, legendre_values
from dynplate.stokes.kernels import double_layer_kernel, single_layer_kernel
from dynplate.stokes.quadrature import (
    GRADING_RATIO,
    closest_parameter,
    graded_fractions,
    near_weights,
    own_panel_weights,
)

DEFAULT_NEAR_PANELS = 8
NEAR_LEVELS = 10
# Grading levels beyond the fewest that make the last sub-interval no longer than the target's
# distance (:func:`near_levels`): measured, one extra level already gives the 10-level weights to
# 1.1e-15 of the largest (graphene a/b 10 / 30 / 1000 and the 96-node grid).
NEAR_LEVEL_MARGIN = 2
# Gauss points per graded sub-interval: the panel's order, but at least this many. Each sub-interval's
# rule converges like 3^(-2 points) (:mod:`dynplate.stokes.quadrature`): 8 points (8-node panels) left a
# floor of 3e-9 relative in a flexible platelet's Omega (a/b 10, no slip; 12 points move it by 3e-10 and
# agree with 16 to 1.4e-13, and with the 16-node panels' limit), at 1.4 times the cost of a coupled map.
MIN_GRADED_POINTS = 12
# Far pairs must lie at least this many panel lengths from the panel centre for the smooth rule.
# Measured by examples/near_field_margin.py (graphene a/b = 10, 100, 1000 and an ellipse r = 5, with
# and without slip, Omega against 12 graded panels per target): the margins these panel layouts give
# fall at 0.50 (a target at the end of a panel left to the smooth rule: errors 7e-8 to 6e-7) or at
# 0.795 and above (rounding, <= 1.2e-14); the threshold is the smallest safe margin measured, 0.795,
# rounded down.
FAR_FIELD_MARGIN = 0.79


class NearField(eqx.Module):
    """Which panels each target treats with the graded rule (final class).

    panels : (N, K) panel indices: the target's own panel, then the others nearest first.
    margin : smallest (distance to panel centre / panel length) among the panels not in ``panels``;
        the smooth rule is trusted when it exceeds ``FAR_FIELD_MARGIN``.
    """

    panels: Int[Array, "N K"]
    margin: Float[Array, ""]


class BoundaryOperators(eqx.Module):
    """Discrete layer potentials on one surface (final class): (2T, 2N) matrices, T the targets
    (all N nodes unless restricted)."""

    single_layer: Float[Array, "2T 2N"]
    double_layer: Float[Array, "2T 2N"]
    near_field: NearField


def _panel_centres(surface: Surface) -> Float[Array, "P 2"]:
    order = surface.points.shape[1]
    return legendre_values(jnp.zeros(()), order) @ surface.coefficients


def _all_nodes(surface: Surface) -> Int[Array, " N"]:
    return jnp.arange(surface.nodes.shape[0])


def near_field(
    surface: Surface, near_panels: int = DEFAULT_NEAR_PANELS, targets: Int[Array, " T"] | None = None
) -> NearField:
    """The ``near_panels`` panels nearest each target node (all nodes by default), measured in panel
    lengths from the panel centre."""
    targets = _all_nodes(surface) if targets is None else targets
    centres = _panel_centres(surface)
    distance = jnp.linalg.norm(surface.nodes[targets][:, None, :] - centres[None, :, :], axis=-1)
    metric = distance / surface.panel_lengths[None, :]
    count = min(near_panels + 1, metric.shape[1])
    negative, panels = jax.lax.top_k(-metric, count)
    margin = jnp.min(-negative[:, near_panels]) if count > near_panels else jnp.asarray(jnp.inf)
    panels = panels[:, :near_panels].astype(jnp.int_)
    # the target's own panel first (the node lies on it, so it is among the nearest; were it not, it
    # would replace the farthest), the rest in order
    own = jnp.asarray(panel_index_of_nodes(*surface.points.shape[:2]))[targets][:, None]
    panels = panels.at[:, -1].set(jnp.where(jnp.any(panels == own, axis=1), panels[:, -1], own[:, 0]))
    position = jnp.where(panels == own, -1, jnp.arange(near_panels)[None, :])
    return NearField(jnp.take_along_axis(panels, jnp.argsort(position, axis=1), axis=1), margin)


def _host_geometry(surface: Surface) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Panel coefficients (P, p, 2), nodes (N, 2) and panel lengths (P,) as numpy arrays (eager)."""
    with jax.ensure_compile_time_eval():
        return (np.asarray(surface.coefficients), np.asarray(surface.nodes), np.asarray(surface.panel_lengths))


def _centre_distances(coefficients: np.ndarray, nodes: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(N, P) distance of every node to every panel's centre in that panel's lengths (numpy): the
    metric by which :func:`near_field` chooses a target's near panels."""
    centre_values = np.polynomial.legendre.legvander(np.zeros(1), coefficients.shape[1] - 1)[0]
    centres = np.einsum("l,plc->pc", centre_values, coefficients)
    offset = nodes[:, None, :] - centres[None]
    return np.sqrt(offset[..., 0] ** 2 + offset[..., 1] ** 2) / lengths[None]


def near_panel_count(surface: Surface, spare: int = 0) -> int:
    """The fewest graded panels per target that leave every other target-panel pair at least
    ``FAR_FIELD_MARGIN`` panel lengths away on ``surface``, plus ``spare`` (room for a body that will
    deform); at least 3 (own panel and both neighbours). Evaluated eagerly in numpy: the count is
    static."""
    metric = np.sort(_centre_distances(*_host_geometry(surface)), axis=1)
    panel_count = metric.shape[1]
    count = next((k for k in range(3, panel_count) if metric[:, k].min() >= FAR_FIELD_MARGIN), panel_count)
    return min(count + spare, panel_count)


NEAR_LEVEL_SAMPLES = 65  # points per panel (ends included) at which near_levels measures distances


def near_levels(surface: Surface, near_panels: int, spare: int = 0) -> int:
    """Grading depth for the near panels other than a target's own: the fewest levels k with
    4^-k <= d / L over every such target-panel pair (d the target's distance to the panel, L the
    panel's length), plus ``NEAR_LEVEL_MARGIN`` and ``spare`` (room for a body that will deform), in
    [3, ``NEAR_LEVELS``]. Evaluated eagerly in numpy (the depth is static; nothing is compiled): d is
    measured at ``NEAR_LEVEL_SAMPLES`` points of each panel, its ends included (exact for a neighbour,
    whose closest point is its end; the margin covers the sampling elsewhere)."""
    coefficients, nodes, lengths = _host_geometry(surface)
    panel_count, order, _ = coefficients.shape
    basis = np.polynomial.legendre.legvander(np.linspace(-1.0, 1.0, NEAR_LEVEL_SAMPLES), order - 1)
    samples = np.einsum("sl,plc->psc", basis, coefficients)  # (P, S, 2)
    panels = np.argsort(_centre_distances(coefficients, nodes, lengths), axis=1)[:, :near_panels]
    own = np.asarray(panel_index_of_nodes(panel_count, order))[:, None]
    offset = samples[panels] - nodes[:, None, None, :]
    distance = np.sqrt((offset[..., 0] ** 2 + offset[..., 1] ** 2).min(axis=-1))
    ratio = np.where(panels == own, np.inf, distance / lengths[panels])
    smallest = float(ratio.min())
    if not np.isfinite(smallest) or smallest <= 0.0:
        return NEAR_LEVELS
    needed = math.ceil(math.log(1.0 / smallest) / math.log(1.0 / GRADING_RATIO)) if smallest < 1.0 else 0
    return int(min(NEAR_LEVELS, max(3, needed + NEAR_LEVEL_MARGIN + spare)))


def smooth_blocks(
    surface: Surface, targets: Int[Array, " T"], sources: Int[Array, " S"] | None = None, excluded: Array | None = None
) -> tuple[Float[Array, "T S 2 2"], Float[Array, "T S 2 2"]]:
    """Plain Gauss-rule blocks of S and D for every target-source node pair (all nodes as sources by
    default), zero where source = target or where ``excluded`` (T, S) is true."""
    sources = _all_nodes(surface) if sources is None else sources
    r = surface.nodes[sources][None, :, :] - surface.nodes[targets][:, None, :]
    skip = sources[None, :] == targets[:, None]
    skip = (skip if excluded is None else skip | excluded)[..., None]
    r = jnp.where(skip, 1.0, r)
    weights = surface.node_weights[sources][None, :, None, None]
    keep = ~skip[..., None]
    single = jnp.where(keep, single_layer_kernel(r) * weights, 0.0)
    double = jnp.where(keep, double_layer_kernel(r, surface.node_normals[sources][None, :, :]) * weights, 0.0)
    return single, double


def near_blocks(
    surface: Surface,
    near: NearField,
    levels: int,
    batch_size: int,
    with_double_layer: bool,
    targets: Int[Array, " T"],
    compact: bool = False,
):
    """Near-field weights (T, K, p, 2, 2) for every target and each of its near panels.

    A target's own panel (log singularity at a node) by product integration
    (:func:`~dynplate.stokes.quadrature.own_panel_weights`); other near panels, whose kernels are only
    nearly singular, by the graded rule ``levels`` deep (:func:`near_levels` chooses it from the
    targets' distances; at most ``NEAR_LEVELS``: 4^-10 ~ 1e-6 of the panel, far below the smallest
    target distance in panel units, ~1e-3 at a/b = 1e4).
    """
    panel_count, order, _ = surface.points.shape
    near_rule = graded_fractions(levels, max(order, MIN_GRADED_POINTS))
    reference_nodes = jnp.asarray(gauss_legendre(order)[0])
    node_in_panel = jnp.tile(jnp.arange(order), panel_count)

    def one_target(args):
        target, own_node, panels = args
        own = own_panel_weights(surface.coefficients[panels[0]], own_node, with_double_layer, compact)

        def one_panel(panel):
            coefficients = surface.coefficients[panel]
            nearest_node = jnp.argmin(jnp.sum((surface.points[panel] - target) ** 2, axis=-1))
            t_star = closest_parameter(coefficients, target, reference_nodes[nearest_node], compact)
            return near_weights(coefficients, target, t_star, *near_rule, with_double_layer)

        single, double = jax.vmap(one_panel)(panels[1:])  # the first is the own panel
        return (jnp.concatenate([own[0][None], single]), jnp.concatenate([own[1][None], double]))

    single, double = jax.lax.map(
        one_target, (surface.nodes[targets], node_in_panel[targets], near.panels), batch_size=batch_size
    )
    # (T, K, 2, 2, p) -> (T, K, p, 2, 2)
    return jnp.moveaxis(single, -1, 2), jnp.moveaxis(double, -1, 2)


def near_columns(near: NearField, order: int) -> Int[Array, "T K p"]:
    """The node index of every near panel's every node, per target."""
    return near.panels[:, :, None] * order + jnp.arange(order)[None, None, :]


def blocks_to_matrix(blocks: Float[Array, "T N 2 2"]) -> Float[Array, "2T 2N"]:
    """(T, N, 2, 2) node blocks as the (2T, 2N) matrix of the module's ordering."""
    rows, columns = blocks.shape[:2]
    return jnp.transpose(blocks, (0, 2, 1, 3)).reshape(2 * rows, 2 * columns)


def assemble_operators(
    surface: Surface,
    *,
    near_panels: int = DEFAULT_NEAR_PANELS,
    levels: int = NEAR_LEVELS,
    batch_size: int = 16,
    with_double_layer: bool = True,
    targets: Int[Array, " T"] | None = None,
    compact: bool = False,
) -> BoundaryOperators:
    """Matrices of S and D (paper Eq. 4) on ``surface``, rows for ``targets`` (all nodes by default).

    ``with_double_layer`` is static: without slip the double layer is not needed and its matrix is
    returned as zeros of the right shape without being assembled. ``compact`` (static) runs the
    Legendre recurrences of the closest-point Newton steps and of the own panel's rule as loops: the
    same weights to rounding in a program a third smaller, which loads from the compilation cache in
    half the time but runs the assembly slower (a flexible coupled map on 544 nodes by ~8%); for an
    assembly done once per command (a rigid body), not in every map.
    """
    targets = _all_nodes(surface) if targets is None else targets
    near = near_field(surface, near_panels, targets)
    single, double = smooth_blocks(surface, targets)
    near_single, near_double = near_blocks(surface, near, levels, batch_size, with_double_layer, targets, compact)
    rows = jnp.arange(targets.shape[0])[:, None, None]
    columns = near_columns(near, surface.points.shape[1])
    single = single.at[rows, columns].set(near_single)
    if with_double_layer:
        double = blocks_to_matrix(double.at[rows, columns].set(near_double))
    else:
        double = jnp.zeros((2 * targets.shape[0], 2 * surface.nodes.shape[0]))
    return BoundaryOperators(blocks_to_matrix(single), double, near)


def apply_operators(
    surface: Surface,
    single_density: Float[Array, "N 2"],
    double_density: Float[Array, "N 2"],
    *,
    near_panels: int = DEFAULT_NEAR_PANELS,
    levels: int = NEAR_LEVELS,
    batch_size: int = 16,
) -> tuple[Float[Array, "N 2"], Float[Array, "N 2"]]:
    """Apply form of S and D: the same kernels and weights as :func:`assemble_operators`, summed
    directly (smooth sum over all pairs, then the near pairs' smooth terms swapped for graded ones)."""
    targets = _all_nodes(surface)
    near = near_field(surface, near_panels)
    single, double = smooth_blocks(surface, targets)
    near_single, near_double = near_blocks(surface, near, levels, batch_size, True, targets)
    columns = near_columns(near, surface.points.shape[1])
    rows = jnp.arange(surface.nodes.shape[0])[:, None, None]

    def apply(smooth, graded, density):
        total = jnp.einsum("ijab,jb->ia", smooth, density)
        smooth_near = smooth[rows, columns]  # (N, K, p, 2, 2)
        local = density[columns]  # (N, K, p, 2)
        correction = jnp.einsum("ikpab,ikpb->ia", graded - smooth_near, local)
        return total + correction

    return apply(single, near_single, single_density), apply(double, near_double, double_density)
