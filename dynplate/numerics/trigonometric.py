"""pi-periodic trigonometric polynomials: the interpolant through equally spaced samples of a function
of the orientation (the quasi-static table's Omega*(phi) and theta*(phi), a Brownian drift) and the
estimate of its interpolation error."""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float


class TrigInterpolant(eqx.Module):
    """f(phi) = a_0 + sum_k [a_k cos(2 k phi) + b_k sin(2 k phi)], k = 1 .. N/2: the pi-periodic
    trigonometric polynomial through N equally spaced samples (final class; a pytree, so one
    compilation serves every table of the same size). Values may carry trailing axes (a shape)."""

    cosines: Float[Array, "K ..."]
    sines: Float[Array, "K ..."]

    def __call__(self, phi: Float[Array, ""]) -> Float[Array, "..."]:
        k = jnp.arange(self.cosines.shape[0], dtype=jnp.float64)
        weights_c, weights_s = jnp.cos(2.0 * k * phi), jnp.sin(2.0 * k * phi)
        return jnp.tensordot(weights_c, self.cosines, axes=1) + jnp.tensordot(weights_s, self.sines, axes=1)

    def at(self, phis: np.ndarray) -> np.ndarray:
        """The interpolant at every angle of ``phis`` (n, ...), in numpy: callers pass varying numbers
        of angles (saved rows per segment, midpoints), which would compile a jitted version anew each
        time."""
        harmonics = 2.0 * np.arange(self.cosines.shape[0]) * np.asarray(phis, dtype=float)[:, None]
        return np.tensordot(np.cos(harmonics), np.asarray(self.cosines), axes=1) + np.tensordot(
            np.sin(harmonics), np.asarray(self.sines), axes=1
        )

    def derivative(self, phi: Float[Array, ""]) -> Float[Array, "..."]:
        k = jnp.arange(self.cosines.shape[0], dtype=jnp.float64)
        return jnp.tensordot(-2.0 * k * jnp.sin(2.0 * k * phi), self.cosines, axes=1) + jnp.tensordot(
            2.0 * k * jnp.cos(2.0 * k * phi), self.sines, axes=1
        )


def trig_interpolant(samples: np.ndarray) -> TrigInterpolant:
    """The interpolant through ``samples`` (N, ...) at the angles k pi / N, k = 0 .. N-1. For even N
    the Nyquist term is a cosine alone (the symmetric choice), so the interpolant is real."""
    samples = np.asarray(samples, dtype=float)
    count = samples.shape[0]
    spectrum = np.fft.rfft(samples, axis=0) / count
    cosines, sines = 2.0 * spectrum.real, -2.0 * spectrum.imag
    cosines[0], sines[0] = spectrum[0].real, 0.0
    if count % 2 == 0:
        cosines[-1], sines[-1] = spectrum[-1].real, 0.0
    return TrigInterpolant(jnp.asarray(cosines), jnp.asarray(sines))


def interpolation_error(samples: np.ndarray) -> float:
    """Largest |difference| between the interpolant of the even-indexed samples, evaluated at the odd
    angles, and the samples there: the error of the N/2-point interpolant (conservative for N)."""
    samples = np.asarray(samples, dtype=float)
    midpoints = np.arange(1, samples.shape[0], 2) * math.pi / samples.shape[0]
    return float(np.max(np.abs(trig_interpolant(samples[::2]).at(midpoints) - samples[1::2])))
