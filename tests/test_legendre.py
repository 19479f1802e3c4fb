"""Legendre tools: interpolation through Gauss nodes and cancellation-free divided differences."""

import jax.numpy as jnp
import numpy as np

from dynplate.numerics.legendre import (
    coefficients_matrix,
    gauss_legendre,
    legendre_derivatives,
    legendre_divided_differences,
    legendre_values,
)

ORDER = 12


def test_interpolation_is_exact_for_polynomials_of_degree_below_order():
    nodes, _ = gauss_legendre(ORDER)
    polynomial = np.polynomial.Polynomial(np.linspace(1.0, -2.0, ORDER))
    coefficients = coefficients_matrix(ORDER) @ polynomial(nodes)
    t = jnp.linspace(-1.0, 1.0, 7)
    values, first, _ = legendre_derivatives(t, ORDER)
    np.testing.assert_allclose(values @ coefficients, polynomial(np.asarray(t)), atol=1e-12)
    np.testing.assert_allclose(first @ coefficients, polynomial.deriv()(np.asarray(t)), atol=1e-10)


def test_divided_differences_match_direct_quotient_and_derivative_limit():
    t_star = jnp.asarray(0.3)
    t = jnp.asarray([-0.9, 0.1, 0.8])
    direct = (legendre_values(t, ORDER) - legendre_values(t_star, ORDER)) / (t - t_star)[:, None]
    np.testing.assert_allclose(legendre_divided_differences(t, t_star, ORDER), direct, atol=1e-12)
    # As t -> t*, the quotient tends to P'(t*) with no loss of accuracy (a direct quotient loses ~8 digits).
    near = legendre_divided_differences(t_star + 1e-13, t_star, ORDER)
    _, derivative, _ = legendre_derivatives(t_star, ORDER)
    np.testing.assert_allclose(near, derivative, rtol=1e-11, atol=1e-11)


def test_the_compact_recurrences_equal_the_unrolled_ones():
    """``compact=True`` (the recurrences as a loop, for small programs) gives the unrolled values to
    rounding (a few units in the last place of the largest entry): values, derivatives (up to ~m^4
    for P'') and divided differences, with the same shapes, for every order from 1."""
    t = jnp.asarray(np.random.default_rng(0).uniform(-1.0, 1.0, (5, 9)))
    t_star = jnp.asarray(0.3)
    for order in (1, 2, 3, 8, 16):
        unrolled = (*legendre_derivatives(t, order), legendre_divided_differences(t, t_star, order))
        compact = (
            *legendre_derivatives(t, order, compact=True),
            legendre_divided_differences(t, t_star, order, compact=True),
        )
        for a, b in zip(unrolled, compact):
            assert a.shape == b.shape
            np.testing.assert_allclose(
                np.asarray(b), np.asarray(a), rtol=0.0, atol=1e-14 * max(1.0, float(jnp.abs(a).max()))
            )
