"""Legendre polynomials on the reference panel [-1, 1]: Gauss nodes, values, derivatives and the
divided differences that keep near-singular geometry free of cancellation.

A quantity sampled at the ``p`` Gauss-Legendre nodes of a panel is represented exactly by its Legendre
coefficients ``c = coefficients_matrix(p) @ values``; evaluating ``legendre_values(t, p) @ c`` then
interpolates it at any parameter ``t``. All functions are pure and vectorised over ``t``. By default
the recurrences are unrolled (the fastest to run); ``compact=True`` runs them as a loop
(``lax.scan``): the same arithmetic to rounding in a
smaller program, which loads faster from the compilation cache but runs slower where the loop turns
often (see ``compact`` in :func:`dynplate.stokes.assembly.assemble_operators`: the rigid near-field
assembly on 1856 nodes 2.2 -> 1.4 MB, 0.9-1.2 -> 0.5-0.8 s to load, the same run time).
"""

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float


def gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (numpy, static)."""
    return np.polynomial.legendre.leggauss(order)


def coefficients_matrix(order: int) -> np.ndarray:
    """Matrix ``C`` (order x order) with ``c = C @ values``: Legendre coefficients of the degree
    ``order - 1`` polynomial through the values at the Gauss nodes (exact by discrete orthogonality)."""
    nodes, weights = gauss_legendre(order)
    vandermonde = np.polynomial.legendre.legvander(nodes, order - 1)  # (node, degree)
    norms = (2 * np.arange(order) + 1) / 2.0
    return norms[:, None] * vandermonde.T * weights[None, :]


def _scan_columns(step, initial: tuple, inputs, leading: list) -> Array:
    """Columns ``leading`` followed by the outputs of ``lax.scan(step, initial, inputs)``, stacked on
    the last axis."""
    _, rest = jax.lax.scan(step, initial, inputs)
    return jnp.concatenate([jnp.stack(leading, axis=-1), jnp.moveaxis(rest, 0, -1)], axis=-1)


def legendre_values(t: Float[Array, "..."], order: int, *, compact: bool = False) -> Float[Array, "... order"]:
    """P_0(t) ... P_{order-1}(t) by the three-term recurrence."""
    t = jnp.asarray(t)
    columns = [jnp.ones_like(t), t]
    if compact and order > 2:

        def step(carry, m):
            previous, current = carry
            following = ((2 * m + 1) * t * current - m * previous) / (m + 1)
            return (current, following), following

        return _scan_columns(step, (columns[0], t), jnp.arange(1.0, order - 1), columns)
    for m in range(1, order - 1):
        columns.append(((2 * m + 1) * t * columns[m] - m * columns[m - 1]) / (m + 1))
    return jnp.stack(columns[:order], axis=-1)


def legendre_derivatives(
    t: Float[Array, "..."], order: int, *, compact: bool = False
) -> tuple[Float[Array, "... order"], Float[Array, "... order"], Float[Array, "... order"]]:
    """Values, first and second derivatives of P_0 ... P_{order-1} at ``t``.

    Uses P'_{m+1} = P'_{m-1} + (2m+1) P_m and its derivative.
    """
    values = legendre_values(t, order, compact=compact)
    t = jnp.asarray(t)
    zeros, ones = jnp.zeros_like(t), jnp.ones_like(t)
    if compact and order > 2:

        def step(carry, inputs):
            m, value = inputs
            first_previous, first, second_previous, second = carry
            first_next = first_previous + (2 * m + 1) * value
            second_next = second_previous + (2 * m + 1) * first
            return (first, first_next, second, second_next), (first_next, second_next)

        inputs = (jnp.arange(1.0, order - 1), jnp.moveaxis(values[..., 1 : order - 1], -1, 0))
        _, (first, second) = jax.lax.scan(step, (zeros, ones, zeros, zeros), inputs)
        return (
            values,
            jnp.concatenate([jnp.stack([zeros, ones], -1), jnp.moveaxis(first, 0, -1)], -1),
            jnp.concatenate([jnp.stack([zeros, zeros], -1), jnp.moveaxis(second, 0, -1)], -1),
        )
    first = [zeros, ones]
    second = [zeros, zeros]
    for m in range(1, order - 1):
        first.append(first[m - 1] + (2 * m + 1) * values[..., m])
        second.append(second[m - 1] + (2 * m + 1) * first[m])
    return values, jnp.stack(first[:order], axis=-1), jnp.stack(second[:order], axis=-1)


def legendre_divided_differences(
    t: Float[Array, "..."], t_star: Float[Array, "..."], order: int, *, compact: bool = False
) -> Float[Array, "... order"]:
    """(P_m(t) - P_m(t_star)) / (t - t_star) for m < order, computed without cancellation.

    With D_m that quotient, the recurrence of P_m gives
    D_{m+1} = [(2m+1) (P_m(t) + t_star D_m) - m D_{m-1}] / (m+1), D_0 = 0, D_1 = 1; it stays accurate
    as t -> t_star, where it tends to P'_m(t_star). This lets the distance vector from a point on a
    panel to a nearby point of the same panel be formed as (t - t_star) * (divided difference), so that
    kernels such as (r . n) / |r|^2 keep full relative accuracy down to |r| ~ 1e-12.
    """
    values = legendre_values(t, order, compact=compact)
    t = jnp.asarray(t)
    columns = [jnp.zeros_like(t), jnp.ones_like(t)]
    if compact and order > 2:

        def step(carry, inputs):
            m, value = inputs
            previous, current = carry
            following = ((2 * m + 1) * (value + t_star * current) - m * previous) / (m + 1)
            return (current, following), following

        inputs = (jnp.arange(1.0, order - 1), jnp.moveaxis(values[..., 1 : order - 1], -1, 0))
        return _scan_columns(step, tuple(columns), inputs, columns)
    for m in range(1, order - 1):
        columns.append(((2 * m + 1) * (values[..., m] + t_star * columns[m]) - m * columns[m - 1]) / (m + 1))
    return jnp.stack(columns[:order], axis=-1)
