"""Panel quadrature for the single and double layer: the smooth rule and a graded rule for singular
and near-singular target-panel pairs. Returns weights only; assembly decides where they go.

Far pairs use the panel's own Gauss-Legendre rule (spectrally accurate once the target is more than about
one panel length away). A target on or near a panel (its own panel, the neighbours, and, for a thin body,
the panels of the opposite face only 2b away) instead gets a composite Gauss rule on sub-intervals graded
geometrically (ratio 1/4) toward the parameter t* of the closest point on the panel: each sub-interval
then lies at least about its own length from the (complex) kernel singularity, so its ``order``-point
Gauss rule converges like 3^(-2 order) whatever the target distance, and for a target on the panel
(t* a node) the log singularity is integrated down to an interval of width 4^(-levels). The density and
the geometry are the panel's interpolating polynomials; distance vectors are formed from Legendre divided
differences (:func:`dynplate.legendre.legendre_divided_differences`) so that no cancellation occurs as
the sub-points approach t*.

References: the graded (geometric) refinement for near-singular boundary integrals follows the adaptive
panel quadratures reviewed in Klinteberg & Tornberg, Adv. Comput. Math. 44 (2018); the kernels are those
of :mod:`dynplate.stokes.kernels`.
"""

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Float

from ..legendre import (
    coefficients_matrix,
    gauss_legendre,
    legendre_derivatives,
    legendre_divided_differences,
    legendre_values,
)
from .kernels import double_layer_kernel, single_layer_kernel

GRADING_RATIO = 0.25
DEFAULT_LEVELS = 16
NEWTON_STEPS = 12


def graded_fractions(levels: int, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights, as fractions of a side's length measured from t*, of the graded rule.

    Sub-interval edges are 1, 1/4, ..., 4^-levels, 0; each sub-interval gets ``order`` Gauss points.
    """
    edges = np.concatenate([GRADING_RATIO ** np.arange(levels + 1), [0.0]])
    nodes, weights = gauss_legendre(order)
    left, right = edges[1:, None], edges[:-1, None]
    fractions = 0.5 * (left + right) + 0.5 * (right - left) * nodes
    return fractions.ravel(), (0.5 * (right - left) * weights).ravel()


def closest_parameter(
    coefficients: Float[Array, "p 2"], target: Float[Array, " 2"], start: Float[Array, ""]
) -> Float[Array, ""]:
    """Parameter t* in [-1, 1] of the point of the panel closest to ``target`` (Newton, clipped)."""
    order = coefficients.shape[0]

    def step(t, _):
        values, first, second = legendre_derivatives(t, order)
        offset = values @ coefficients - target
        velocity = first @ coefficients
        gradient = offset @ velocity
        curvature = velocity @ velocity + offset @ (second @ coefficients)
        t_next = t - gradient / jnp.maximum(curvature, 1e-3 * (velocity @ velocity))
        return jnp.clip(t_next, -1.0, 1.0), None

    t_star, _ = jax.lax.scan(step, start, None, length=NEWTON_STEPS)
    return t_star


def near_weights(
    coefficients: Float[Array, "p 2"],
    target: Float[Array, " 2"],
    t_star: Float[Array, ""],
    on_panel: Bool[Array, ""],
    fractions: np.ndarray,
    fraction_weights: np.ndarray,
    with_double_layer: bool = True,
) -> tuple[Float[Array, "2 2 p"], Float[Array, "2 2 p"]]:
    """Single- and double-layer weights W (2, 2, p) of one panel for one target, graded rule.

    ``(S f)(target) = sum_k W_S[:, :, k] @ f_k`` over the panel's nodes k; likewise for D. ``on_panel``
    marks a target that is one of the panel's own nodes (then t* is that node and the offset is 0).
    """
    order = coefficients.shape[0]
    right = 1.0 - t_star
    left = 1.0 + t_star
    t = jnp.concatenate([t_star + right * fractions, t_star - left * fractions])
    dt = jnp.concatenate([right * fraction_weights, left * fraction_weights])

    values, first, _ = legendre_derivatives(t, order)
    velocity = first @ coefficients
    speed = jnp.linalg.norm(velocity, axis=-1)
    normal = jnp.stack([velocity[:, 1], -velocity[:, 0]], axis=-1) / speed[:, None]
    closest = legendre_values(t_star, order) @ coefficients
    offset = jnp.where(on_panel, 0.0, closest - target)
    along = (t - t_star)[:, None] * (legendre_divided_differences(t, t_star, order) @ coefficients)
    r = offset + along
    # A zero-length side (t* at an end of the panel) has zero weight; keep its kernel finite.
    degenerate = (dt == 0.0)[:, None]
    r = jnp.where(degenerate, 1.0, r)

    # Moments against P_l first, then the map from Legendre coefficients to node values (the density's
    # Lagrange basis is P(t) @ C): cheaper than forming the basis at every sub-point.
    measure = dt * speed
    to_nodes = jnp.asarray(coefficients_matrix(order))
    single = jnp.einsum("m,mij,ml->ijl", measure, single_layer_kernel(r), values) @ to_nodes
    if not with_double_layer:  # static: no slip, so the double layer is never used
        return single, jnp.zeros_like(single)
    double = jnp.einsum("m,mij,ml->ijl", measure, double_layer_kernel(r, normal), values) @ to_nodes
    return single, double
