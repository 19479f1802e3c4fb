"""Derivatives of the steady orientation statistics (:mod:`dynplate.suspension.fokker_planck`) in the
Peclet number and the drift's coefficients.

The Fourier-Galerkin coefficients solve A(w, 1/Pe) c = e_0 / pi, linear in both w (the drift's complex
coefficients) and 1/Pe, so dc = -A^-1 (dA c) with the same banded matrix (the tangent of the
discretised solution, exact to rounding); row k != 0 of dA c is
2ik sum_m dw_m c_{k-m} + 4k^2 d(1/Pe) c_k, and the normalisation row has none. The moments are linear
in c (and the mean rate bilinear in w and c), the order parameter S = |<e^{2i phi}>|.
"""

import math

import numpy as np

from dynplate.suspension.fokker_planck import Drift, OrientationStatistics, galerkin_bands

# the statistics differentiated, as in the brownian record
MOMENTS = ("mean_cos_2phi", "mean_sin_2phi", "mean_cos_4phi", "mean_sin_4phi", "mean_rotation_rate", "order_parameter")


def complex_change(cosines: np.ndarray, sines: np.ndarray) -> np.ndarray:
    """The drift's complex coefficients w_0 .. w_M (as :attr:`Drift.complex_coefficients`) from its
    cosine and sine coefficients a_m, b_m (or their changes)."""
    w = 0.5 * (cosines - 1j * sines)
    w[0] = cosines[0]
    return w


def coefficients_derivative(
    drift: Drift, statistics: OrientationStatistics, dw: np.ndarray, d_peclet: float
) -> np.ndarray:
    """dc_0 .. dc_K of ``statistics`` (the converged solution for ``drift`` at its Pe) along the change
    ``dw`` of the drift's complex coefficients w_0 .. w_M and ``d_peclet`` of Pe (module docstring)."""
    from scipy.linalg import solve_banded

    peclet, coefficients = statistics.peclet, statistics.coefficients
    count, bands = coefficients.size - 1, drift.harmonics
    full = np.concatenate([np.conj(coefficients[1:][::-1]), coefficients])  # c_{-K} .. c_K
    k = np.arange(-count, count + 1)
    change = 4.0 * k**2 * (-d_peclet / peclet**2) * full
    for m in range(-bands, bands + 1):
        weight = dw[m] if m >= 0 else np.conj(dw[-m])
        shifted = np.zeros_like(full)  # c_{k - m}
        if m >= 0:
            shifted[m:] = full[: full.size - m]
        else:
            shifted[:m] = full[-m:]
        change += 2j * k * weight * shifted
    change[count] = 0.0  # the normalisation row
    return -solve_banded((bands, bands), galerkin_bands(drift, peclet, count), change)[count:]


def statistics_derivative(
    drift: Drift,
    statistics: OrientationStatistics,
    *,
    d_cosines: np.ndarray | None = None,
    d_sines: np.ndarray | None = None,
    d_peclet: float = 0.0,
) -> dict:
    """The derivatives of the moments (``MOMENTS``) of ``statistics`` (the converged solution for
    ``drift`` at its Pe) along the drift change (``d_cosines``, ``d_sines``: of Drift's a_m, b_m) and
    the Pe change ``d_peclet``."""
    zeros = np.zeros(drift.harmonics + 1)
    dw = complex_change(
        zeros + (zeros if d_cosines is None else d_cosines), zeros + (zeros if d_sines is None else d_sines)
    )
    dc = coefficients_derivative(drift, statistics, dw, d_peclet)
    coefficients, w = statistics.coefficients, drift.complex_coefficients
    c1, dc1 = coefficients[1], dc[1]
    mean_rate = math.pi * (
        dw[0].real * coefficients[0].real
        + w[0].real * dc[0].real
        + 2.0 * np.sum(dw[1:] * np.conj(coefficients[1 : w.size]) + w[1:] * np.conj(dc[1 : w.size])).real
    )
    order = abs(c1)
    return {
        "mean_cos_2phi": math.pi * dc1.real,
        "mean_sin_2phi": -math.pi * dc1.imag,
        "mean_cos_4phi": math.pi * dc[2].real,
        "mean_sin_4phi": -math.pi * dc[2].imag,
        "mean_rotation_rate": float(mean_rate),
        "order_parameter": math.pi * float((c1.real * dc1.real + c1.imag * dc1.imag) / order) if order > 0 else 0.0,
    }
