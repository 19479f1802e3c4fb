"""Chebyshev interpolation on an interval (dynplate.numerics.chebyshev) against exact functions: exact for
polynomials, geometric convergence at the rate the Bernstein ellipse predicts, and an error estimate
that bounds the true error."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate.numerics.chebyshev import (
    chebyshev_interpolant,
    chebyshev_interpolation_error,
    chebyshev_points,
)

LOWER, UPPER = 0.2, 1.1
# 1 / (phi - POLE): analytic on [LOWER, UPPER], its singularity at z0 = 1.5 on the standard interval
POLE = UPPER + 0.25 * (UPPER - LOWER)


def _pole(phi):
    return 1.0 / (phi - POLE)


def _fine():
    return np.linspace(LOWER, UPPER, 1001)


def test_points_nest_and_keep_the_ends():
    coarse, fine = chebyshev_points(LOWER, UPPER, 8), chebyshev_points(LOWER, UPPER, 16)
    assert coarse[0] == LOWER and coarse[-1] == UPPER and np.all(np.diff(coarse) > 0)
    np.testing.assert_array_equal(fine[::2], coarse)  # bit for bit: doubling solves only the new ones


def test_interpolant_reproduces_a_polynomial_with_trailing_axes():
    polynomial = np.polynomial.Polynomial([0.3, -1.0, 2.0, 0.5, -0.1, 0.02])
    points = chebyshev_points(LOWER, UPPER, 5)
    interpolant = chebyshev_interpolant(np.stack([polynomial(points), -3 * polynomial(points)], axis=1), LOWER, UPPER)
    fine = _fine()
    values = interpolant.at(fine)
    np.testing.assert_allclose(values[:, 0], polynomial(fine), atol=1e-13)
    np.testing.assert_allclose(values[:, 1], -3 * polynomial(fine), atol=1e-13)
    # the compiled evaluation (Clenshaw) equals numpy's
    compiled = np.asarray(jax.vmap(interpolant)(jnp.asarray(fine)))
    np.testing.assert_allclose(compiled, values, atol=1e-14)


def test_interpolant_is_nan_outside_its_interval():
    interpolant = chebyshev_interpolant(np.cos(chebyshev_points(LOWER, UPPER, 8)), LOWER, UPPER)
    width = UPPER - LOWER
    inside, outside = np.array([LOWER, UPPER]), np.array([LOWER - 1e-6 * width, UPPER + 1e-6 * width])
    assert np.all(np.isfinite(interpolant.at(inside)))
    assert np.all(np.isnan(interpolant.at(outside)))
    assert np.isnan(float(interpolant(jnp.asarray(outside[1]))))
    assert np.isfinite(float(interpolant(jnp.asarray(UPPER))))


def test_convergence_is_geometric_at_the_bernstein_ellipse_rate():
    # error ~ rho^-N with rho = z0 + sqrt(z0^2 - 1), z0 the pole on the standard interval
    z0 = (2 * POLE - LOWER - UPPER) / (UPPER - LOWER)
    rho = z0 + math.sqrt(z0**2 - 1.0)
    degrees = np.array([8, 12, 16, 20, 24])
    errors = []
    for degree in degrees:
        points = chebyshev_points(LOWER, UPPER, int(degree))
        interpolant = chebyshev_interpolant(_pole(points), LOWER, UPPER)
        errors.append(np.max(np.abs(interpolant.at(_fine()) - _pole(_fine()))))
    observed = -np.polyfit(degrees, np.log(errors), 1)[0]
    assert observed == pytest.approx(math.log(rho), rel=0.05)


@pytest.mark.parametrize("degree", [4, 8, 16, 32])
def test_error_estimate_bounds_the_true_error(degree):
    points = chebyshev_points(LOWER, UPPER, degree)
    samples = _pole(points)
    true = np.max(np.abs(chebyshev_interpolant(samples, LOWER, UPPER).at(_fine()) - _pole(_fine())))
    estimate = chebyshev_interpolation_error(samples, LOWER, UPPER)
    assert true <= estimate or estimate < 1e-14
    # it is the error of the degree N/2 interpolant: not loose by more than that
    half = chebyshev_points(LOWER, UPPER, degree // 2)
    coarse = np.max(np.abs(chebyshev_interpolant(_pole(half), LOWER, UPPER).at(_fine()) - _pole(_fine())))
    assert coarse / 10 < estimate <= 1.01 * coarse or estimate < 1e-14


def test_error_estimate_needs_an_even_degree():
    with pytest.raises(ValueError, match="even N"):
        chebyshev_interpolation_error(np.ones(4), LOWER, UPPER)
