"""Chebyshev interpolation on an interval of orientations: the quasi-static table of an aligning
trajectory, which only visits the angles between phi0 and its stable state (:mod:`dynplate.dynamics.tabulation`).

On [lower, upper] with x = (2 phi - lower - upper) / (upper - lower), the interpolant through the N + 1
Chebyshev-Lobatto points phi_j (x_j = -cos(j pi / N), ascending) is f(phi) = sum_k c_k T_k(x), k = 0..N,
its coefficients from the samples by a type-I discrete cosine transform. For a function analytic on the
interval the coefficients, and the error, fall geometrically in N (Trefethen, *Approximation Theory and
Approximation Practice*, SIAM 2013, chs. 3 and 8). The points of N are every other point of 2N, so the
interpolant of the even-indexed samples evaluated at the odd ones measures the error of the N/2
interpolant (:func:`chebyshev_interpolation_error`), as :mod:`dynplate.numerics.trigonometric` does for a
periodic table.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float


class ChebyshevInterpolant(eqx.Module):
    """sum_k c_k T_k(x) on [lower, upper] (final class; a pytree, so one compilation serves every table
    with the same number of points). Values may carry trailing axes (a shape). Outside the interval,
    beyond a relative 1e-9 of its width, the value is NaN: a table says nothing there, and NaN makes a
    trajectory's step be rejected or the run stop, never extrapolate silently."""

    coefficients: Float[Array, "K ..."]
    lower: Float[Array, ""]
    upper: Float[Array, ""]

    def _x(self, phi):
        return (2.0 * phi - self.lower - self.upper) / (self.upper - self.lower)

    def __call__(self, phi: Float[Array, ""]) -> Float[Array, "..."]:
        x = self._x(phi)

        def clenshaw(carry, coefficient):  # b_k = c_k + 2 x b_{k+1} - b_{k+2}, from the top
            after, after_next = carry
            return (coefficient + 2.0 * x * after - after_next, after), None

        zero = jnp.zeros_like(self.coefficients[0])
        (b1, b2), _ = jax.lax.scan(clenshaw, (zero, zero), self.coefficients[:0:-1])
        value = self.coefficients[0] + x * b1 - b2
        return jnp.where(jnp.abs(x) <= 1.0 + 1e-9, value, jnp.nan)

    def at(self, phis: np.ndarray) -> np.ndarray:
        """The interpolant at every angle of ``phis`` (n, ...), in numpy (varying numbers of angles
        would compile a jitted version anew each time); NaN outside the interval."""
        x = np.asarray(self._x(np.asarray(phis, dtype=float)))
        values = np.moveaxis(np.polynomial.chebyshev.chebval(x, np.asarray(self.coefficients)), -1, 0)
        outside = (np.abs(x) > 1.0 + 1e-9).reshape((-1,) + (1,) * (values.ndim - 1))
        return np.where(outside, np.nan, values)


def chebyshev_points(lower: float, upper: float, degree: int) -> np.ndarray:
    """The ``degree`` + 1 Chebyshev-Lobatto points of [lower, upper], ascending, ends included exactly."""
    x = -np.cos(np.arange(degree + 1) * math.pi / degree)
    points = 0.5 * (lower + upper) + 0.5 * (upper - lower) * x
    points[0], points[-1] = lower, upper
    return points


def chebyshev_interpolant(samples: np.ndarray, lower: float, upper: float) -> ChebyshevInterpolant:
    """The interpolant through ``samples`` (N + 1, ...) at :func:`chebyshev_points` (lower, upper, N)."""
    samples = np.asarray(samples, dtype=float)
    degree = samples.shape[0] - 1
    descending = samples[::-1]  # at x_j = cos(j pi / N)
    even_extension = np.concatenate([descending, descending[-2:0:-1]], axis=0)
    coefficients = np.fft.fft(even_extension, axis=0).real[: degree + 1] / degree
    coefficients[0] /= 2.0
    coefficients[-1] /= 2.0
    return ChebyshevInterpolant(jnp.asarray(coefficients), jnp.asarray(float(lower)), jnp.asarray(float(upper)))


def chebyshev_interpolation_error(samples: np.ndarray, lower: float, upper: float) -> float:
    """Largest |difference| between the interpolant of the even-indexed samples (degree N/2), evaluated
    at the odd-indexed points, and the samples there: the error of the N/2 interpolant (conservative
    for N). ``samples`` (N + 1, ...) at :func:`chebyshev_points` with N even."""
    samples = np.asarray(samples, dtype=float)
    degree = samples.shape[0] - 1
    if degree < 2 or degree % 2:
        raise ValueError(f"samples: N + 1 = {degree + 1} points; the estimate needs an even N >= 2")
    coarse = chebyshev_interpolant(samples[::2], lower, upper)
    odd = chebyshev_points(lower, upper, degree)[1::2]
    return float(np.max(np.abs(coarse.at(odd) - samples[1::2])))
