"""Panel quadrature for the single and double layer: the smooth rule and a graded rule for singular
and near-singular target-panel pairs. Returns weights only; assembly decides where they go.

Far pairs use the panel's own Gauss-Legendre rule (spectrally accurate once the target is more than about
one panel length away). A target on or near a panel (its own panel, the neighbours, and, for a thin body,
the panels of the opposite face only 2b away) instead gets a composite Gauss rule on sub-intervals graded
geometrically (ratio 1/4) toward the parameter t* of the closest point on the panel: each sub-interval
then lies at least about its own length from the (complex) kernel singularity, so its Gauss rule (the
panel's ``order`` points, at least ``MIN_GRADED_POINTS`` of :mod:`dynplate.stokes.assembly`)
converges like 3^(-2 points) whatever the target distance, and for a target on the panel
(t* a node) the log singularity is integrated down to an interval of width 4^(-levels). The density and
the geometry are the panel's interpolating polynomials; distance vectors are formed from Legendre divided
differences (:func:`dynplate.numerics.legendre.legendre_divided_differences`) so that no cancellation occurs as
the sub-points approach t*.

A target that is one of the panel's own nodes t_j (:func:`own_panel_weights`) is integrated instead by
product integration on ``OWN_PANEL_POINTS`` Gauss points: with r = (t - t_j) D(t) (D the divided
difference, smooth and nonzero), log |r| = log |t - t_j| + log |D|, where log |D|, r r / |r|^2 and the
double-layer kernel are smooth (plain Gauss) and log |t - t_j| times the smooth rest is integrated with
weights exact for polynomials of degree < ``OWN_PANEL_POINTS`` (from the moments int log |t - t_j| P_n dt,
computed once in numpy by a 60-level graded rule). It agrees with the graded rule (16 levels, 544
points) to 2e-12 of the largest weight, and with itself at 24, 48 and 64 points to 5e-14 (measured):
the difference is the graded rule's own error at the singular point.

References: the graded (geometric) refinement for near-singular boundary integrals follows the adaptive
panel quadratures reviewed in Klinteberg & Tornberg, Adv. Comput. Math. 44 (2018); the product
integration of the logarithmic singularity on the own panel is the classical one (Kress, Linear
Integral Equations, Sec. 12.3; Alpert, SIAM J. Sci. Comput. 20 (1999) for its hybrid forms); the kernels
are those of :mod:`dynplate.stokes.kernels`.
"""

from functools import lru_cache

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from dynplate.numerics.legendre import (
    coefficients_matrix,
    gauss_legendre,
    legendre_derivatives,
    legendre_divided_differences,
    legendre_values,
)
from dynplate.stokes.kernels import double_layer_kernel, single_layer_kernel

GRADING_RATIO = 0.25
DEFAULT_LEVELS = 16
NEWTON_STEPS = 12
OWN_PANEL_POINTS = 32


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
    coefficients: Float[Array, "p 2"],
    target: Float[Array, " 2"],
    start: Float[Array, ""],
    compact: bool = False,
) -> Float[Array, ""]:
    """Parameter t* in [-1, 1] of the point of the panel closest to ``target`` (Newton, clipped);
    ``compact``: the Legendre recurrences as loops (:mod:`dynplate.numerics.legendre`).

    t* is where the graded rule is centred, not part of what it integrates: the integral does not
    depend on it and the rule's weights only through the rule's error, so derivatives hold it where it
    is (no tangent). Carrying one through the Newton steps (:func:`closest_parameter_newton`) and the
    Legendre recurrences at every graded point was a third of a bent body's forward-mode cost and moved
    the sensitivities by ~1e-12 relative (measured; tested in a/b)."""
    return closest_parameter_newton(*jax.lax.stop_gradient((coefficients, target, start)), compact)


def closest_parameter_newton(
    coefficients: Float[Array, "p 2"], target: Float[Array, " 2"], start: Float[Array, ""], compact: bool = False
) -> Float[Array, ""]:
    """The Newton steps of :func:`closest_parameter`, differentiable through every step."""
    order = coefficients.shape[0]

    def step(t, _):
        values, first, second = legendre_derivatives(t, order, compact=compact)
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
    fractions: np.ndarray,
    fraction_weights: np.ndarray,
    with_double_layer: bool = True,
) -> tuple[Float[Array, "2 2 p"], Float[Array, "2 2 p"]]:
    """Single- and double-layer weights W (2, 2, p) of one panel for one target, graded rule.

    ``(S f)(target) = sum_k W_S[:, :, k] @ f_k`` over the panel's nodes k; likewise for D. The target
    is off the panel (a target on its own panel is :func:`own_panel_weights`').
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
    offset = closest - target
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


def _log_moments(x: float, count: int) -> np.ndarray:
    """int_{-1}^{1} log |t - x| P_n(t) dt for n < ``count`` (numpy, once per node): 30-point Gauss on
    sub-intervals graded by halves 60 times toward x on both sides (accurate to rounding)."""
    nodes, weights = np.polynomial.legendre.leggauss(30)
    edges = np.concatenate([0.5 ** np.arange(60), [0.0]])
    left, right = edges[1:, None], edges[:-1, None]
    fractions = (0.5 * (left + right) + 0.5 * (right - left) * nodes).ravel()
    fraction_weights = (0.5 * (right - left) * weights).ravel()
    total = np.zeros(count)
    for side, length in ((1.0, 1.0 - x), (-1.0, 1.0 + x)):
        u = fractions * length
        total += np.polynomial.legendre.legvander(x + side * u, count - 1).T @ (fraction_weights * length * np.log(u))
    return total


@lru_cache(maxsize=None)
def log_product_weights(order: int, points: int = OWN_PANEL_POINTS) -> np.ndarray:
    """W (order, points): int_{-1}^{1} log |t - t_j| f(t) dt ~ sum_i W[j, i] f(s_i) for the panel's Gauss
    nodes t_j and the ``points``-point Gauss nodes s_i, exact for polynomials f of degree < ``points``."""
    own_nodes = gauss_legendre(order)[0]
    nodes, weights = gauss_legendre(points)
    if np.min(np.abs(own_nodes[:, None] - nodes[None, :])) < 1e-6:
        raise ValueError(f"the {points}-point rule shares a node with the {order}-point one")
    vandermonde = np.polynomial.legendre.legvander(nodes, points - 1)
    norms = (2 * np.arange(points) + 1) / 2.0
    return np.stack([weights * (vandermonde @ (norms * _log_moments(x, points))) for x in own_nodes])


def own_panel_weights(
    coefficients: Float[Array, "p 2"],
    node: Int[Array, ""],
    with_double_layer: bool = True,
    compact: bool = False,
) -> tuple[Float[Array, "2 2 p"], Float[Array, "2 2 p"]]:
    """Single- and double-layer weights W (2, 2, p) of a panel for its own node ``node`` (index), by
    product integration (module docstring); the same convention as :func:`near_weights`.
    ``compact``: the Legendre recurrences as loops (:mod:`dynplate.numerics.legendre`)."""
    order = coefficients.shape[0]
    nodes, weights = gauss_legendre(OWN_PANEL_POINTS)
    t = jnp.asarray(nodes)
    t_node = jnp.asarray(gauss_legendre(order)[0])[node]
    values, first, _ = legendre_derivatives(t, order, compact=compact)
    velocity = first @ coefficients
    speed = jnp.linalg.norm(velocity, axis=-1)
    quotient = legendre_divided_differences(t, t_node, order, compact=compact) @ coefficients  # r / (t - t_j)
    square = jnp.sum(quotient * quotient, axis=-1)
    identity = jnp.eye(2)
    smooth = (-0.5 * jnp.log(square))[:, None, None] * identity + (
        quotient[:, :, None] * quotient[:, None, :] / square[:, None, None]
    )
    basis = values @ jnp.asarray(coefficients_matrix(order))  # the panel's Lagrange basis at t
    measure = jnp.asarray(weights) * speed
    log_part = jnp.asarray(log_product_weights(order))[node] * speed
    single = (
        jnp.einsum("m,mij,ml->ijl", measure, smooth, basis)
        - jnp.einsum("m,ml->l", log_part, basis)[None, None, :] * identity[:, :, None]
    ) / (4.0 * jnp.pi)
    if not with_double_layer:
        return single, jnp.zeros_like(single)
    normal = jnp.stack([velocity[:, 1], -velocity[:, 0]], axis=-1) / speed[:, None]
    double = jnp.einsum("m,mij,ml->ijl", measure, double_layer_kernel((t - t_node)[:, None] * quotient, normal), basis)
    return single, double
