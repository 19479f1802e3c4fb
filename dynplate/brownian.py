"""Orientation statistics of a Brownian rigid platelet in shear (issue 12, item 1): the steady
Fokker-Planck equation on the orientation circle,

    d/dphi (Omega(phi) psi) = Pe^-1 d^2 psi / dphi^2,    Omega(phi) = -1/2 + (B/2) cos 2phi,

with psi pi-periodic (phi and phi + pi are one orientation), int_0^pi psi dphi = 1, and the rotary
Peclet number Pe = shear rate / D_r (D_r the rotary diffusivity kT / zeta_r; times in 1/shear rate, so
the diffusion coefficient is 1/Pe). zeta_r is the rotational resistance of the same body with its slip
from the BIM (torque per unit rotation rate, per unit depth in 2D: eta a^2 times the nondimensional
``rotational_resistance``, 2 pi for a flat plate without slip), so in physical units
Pe = shear rate x zeta_r x depth / (k T) (:func:`physical_peclet`).

Two solutions, which agree to 1e-10 (tested):

- Fourier-Galerkin (:func:`fourier_solution`): psi = sum_k c_k e^{2ikphi}. The drift couples only
  neighbouring modes, so mode k != 0 obeys the tridiagonal equation
      2ik [-c_k / 2 + (B/4)(c_{k-1} + c_{k+1})] + (4k^2 / Pe) c_k = 0,
  and c_0 = 1/pi normalises; a banded solve over |k| <= K, K doubled until the last modes are below
  rounding. No exponential appears, so any Pe (1e-2 to 1e6 and beyond) is free of overflow; at large Pe
  with B > 1 the density is a peak of width ~ (Pe |Omega'(phi_c)|)^(-1/2) and K grows like its inverse.
- Quadrature (:func:`quadrature_solution`): the constant probability flux J = Omega psi - psi'/Pe gives
      psi(phi) proportional to int_0^pi exp(Pe [V(phi - u) - V(phi)]) du,  V' = -Omega,
  evaluated in logarithms (the exponent's maximum taken out per phi), Gauss-Legendre in u.

Moments: <cos 2phi> = pi Re c_1, <sin 2phi> = -pi Im c_1, <cos 4phi> = pi Re c_2,
<sin 4phi> = -pi Im c_2, and the mean rotation rate <Omega> = -1/2 + (B/2) <cos 2phi> exactly.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded

from .validation import ParameterError, check_real

MIN_MODES = 16
MAX_MODES = 2 ** 20
MODE_TOLERANCE = 1e-17  # |c_k| / c_0 below which the last modes count as resolved
PECLET_RANGE = (1e-4, 1e9)


@dataclass(frozen=True)
class OrientationStatistics:
    """The steady orientation distribution of a rigid platelet: its Fourier coefficients c_0..c_K
    (c_{-k} = conj(c_k)), the moments and the most probable angle."""

    peclet: float
    bretherton: float
    coefficients: np.ndarray
    mean_cos_2phi: float
    mean_sin_2phi: float
    mean_cos_4phi: float
    mean_sin_4phi: float
    mean_rotation_rate: float
    most_probable_phi: float

    def density(self, phi: np.ndarray) -> np.ndarray:
        """psi at the angles ``phi`` (normalised on [0, pi))."""
        k = np.arange(1, self.coefficients.size)
        waves = np.exp(2j * np.outer(np.asarray(phi, dtype=float), k))
        return np.real(self.coefficients[0] + 2 * waves @ self.coefficients[1:])

    def density_on_grid(self, points: int) -> tuple[np.ndarray, np.ndarray]:
        """(phi, psi) on ``points`` equally spaced angles of [0, pi) by one FFT (``points`` > 2K)."""
        modes = self.coefficients.size - 1
        if points <= 2 * modes:
            raise ValueError(f"points = {points}: need more than 2K = {2 * modes}")
        spectrum = np.zeros(points, dtype=complex)
        spectrum[: modes + 1] = self.coefficients
        spectrum[points - modes:] = np.conj(self.coefficients[1:][::-1])
        return np.arange(points) * math.pi / points, np.real(np.fft.ifft(spectrum)) * points

    def record(self) -> dict:
        return {"peclet": self.peclet, "bretherton": self.bretherton, "mean_cos_2phi": self.mean_cos_2phi,
                "mean_sin_2phi": self.mean_sin_2phi, "mean_cos_4phi": self.mean_cos_4phi,
                "mean_sin_4phi": self.mean_sin_4phi, "most_probable_phi": self.most_probable_phi,
                "mean_rotation_rate": self.mean_rotation_rate, "modes": int(self.coefficients.size - 1)}


BOLTZMANN = 1.380649e-23  # J/K (exact, SI 2019)


def physical_peclet(record: dict, rotational_resistance: float) -> float:
    """Pe = shear rate zeta_r / (k T) of a scene in physical units (its ``physical`` record, with
    temperature and depth): zeta_r = (rotational resistance, in eta a^2 per depth) eta a^2 depth."""
    missing = [key for key in ("temperature_K", "depth_m") if key not in record]
    if missing:
        raise ParameterError("the Peclet number from physical units needs physical.temperature and "
                             "physical.depth (the body's extent along the vorticity); give them or --peclet")
    zeta = rotational_resistance * record["viscosity_Pa_s"] * record["half_length_m"] ** 2 * record["depth_m"]
    return record["shear_rate_per_s"] * zeta / (BOLTZMANN * record["temperature_K"])


def _check(bretherton: float, peclet: float) -> tuple[float, float]:
    bretherton = check_real("bretherton", bretherton, minimum=-1e6, maximum=1e6)
    peclet = check_real("peclet", peclet, minimum=PECLET_RANGE[0], maximum=PECLET_RANGE[1])
    return bretherton, peclet


def _modes(bretherton: float, peclet: float, count: int) -> np.ndarray:
    """c_0..c_K of the Galerkin system truncated at |k| <= K = count (c_{K+1} = 0)."""
    k = np.arange(1, count + 1)
    # Unknowns c_1..c_K (the negative modes are their conjugates, and c_0 = 1/pi is known):
    # (B/4)(2ik) c_{k-1} + (-ik + 4k^2/Pe) c_k + (B/4)(2ik) c_{k+1} = 0.
    off = 0.5j * bretherton * k
    banded = np.zeros((3, count), dtype=complex)
    banded[0, 1:] = off[:-1]          # superdiagonal: row k-1's c_k term
    banded[1] = -1j * k + 4.0 * k ** 2 / peclet
    banded[2, :-1] = off[1:]          # subdiagonal: row k+1's c_k term
    rhs = np.zeros(count, dtype=complex)
    rhs[0] = -off[0] / math.pi        # row 1's c_0 term moved to the right
    return np.concatenate([[1.0 / math.pi], solve_banded((1, 1), banded, rhs)])


def fourier_solution(bretherton: float, peclet: float) -> OrientationStatistics:
    """The steady distribution by Fourier-Galerkin (module docstring)."""
    bretherton, peclet = _check(bretherton, peclet)
    count = MIN_MODES
    while True:
        coefficients = _modes(bretherton, peclet, count)
        tail = np.max(np.abs(coefficients[-max(4, count // 8):]))
        if tail <= MODE_TOLERANCE * coefficients[0].real or count >= MAX_MODES:
            break
        count *= 2
    return _statistics(bretherton, peclet, coefficients)


def _statistics(bretherton: float, peclet: float, coefficients: np.ndarray) -> OrientationStatistics:
    c1, c2 = coefficients[1], coefficients[2]
    mean_cos = math.pi * c1.real
    stats = OrientationStatistics(peclet, bretherton, coefficients, mean_cos, -math.pi * c1.imag,
                                  math.pi * c2.real, -math.pi * c2.imag, -0.5 + 0.5 * bretherton * mean_cos,
                                  0.0)
    grid, density = stats.density_on_grid(4 * coefficients.size + 64)
    k = int(np.argmax(density))
    left, middle, right = density[k - 1], density[k], density[(k + 1) % grid.size]
    curvature = left - 2 * middle + right  # parabola through the three samples around the maximum
    shift = 0.5 * (left - right) / curvature if curvature < 0 else 0.0
    peak = grid[k] + shift * (grid[1] - grid[0])
    return OrientationStatistics(**{**stats.__dict__, "most_probable_phi": _wrap(peak)})


def _wrap(phi: float) -> float:
    return (phi + math.pi / 2) % math.pi - math.pi / 2


def barrier(bretherton: float) -> float | None:
    """Height Delta V of the drift potential V (V' = -Omega) from the stable root phi_c up to the
    unstable one -phi_c, B > 1: Delta V = sqrt(B^2 - 1)/2 - arccos(1/B)/2 (None for B <= 1: no
    barrier, the platelet tumbles)."""
    if bretherton <= 1.0:
        return None
    return 0.5 * math.sqrt(bretherton ** 2 - 1.0) - 0.5 * math.acos(1.0 / bretherton)


def critical_peclet(bretherton: float) -> float | None:
    """dynplate's critical Peclet number 1 / Delta V (:func:`barrier`): above it thermal escapes over
    the barrier, at a rate ~ exp(-Pe Delta V) (Kramers), become rare and the platelet stays aligned;
    below it they are frequent and it turns on average. None for B <= 1."""
    height = barrier(bretherton)
    return None if height is None else 1.0 / height


def order_parameter(statistics: OrientationStatistics) -> float:
    """The 2D nematic order parameter S = |<e^{2i phi}>| = sqrt(<cos 2phi>^2 + <sin 2phi>^2) (0:
    isotropic, 1: perfectly aligned)."""
    return math.hypot(statistics.mean_cos_2phi, statistics.mean_sin_2phi)


def peclet_sweep(bretherton: float, peclets: np.ndarray) -> dict:
    """Order parameter and mean rotation rate at each Pe (and the critical Pe), as plain lists."""
    solutions = [fourier_solution(bretherton, float(p)) for p in peclets]
    return {"peclet": [float(p) for p in peclets], "order_parameter": [order_parameter(s) for s in solutions],
            "mean_cos_2phi": [s.mean_cos_2phi for s in solutions],
            "mean_rotation_rate": [s.mean_rotation_rate for s in solutions],
            "critical_peclet": critical_peclet(bretherton)}


def plot_peclet_sweep(sweep: dict, bretherton: float, output) -> None:
    """Order parameter and mean rotation rate against Pe, the critical Pe marked (B > 1)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (top, bottom) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    top.semilogx(sweep["peclet"], sweep["order_parameter"], "o-", label="order parameter S")
    top.semilogx(sweep["peclet"], sweep["mean_cos_2phi"], "--", label="<cos 2 phi>")
    top.set_ylabel("order")
    top.legend()
    bottom.semilogx(sweep["peclet"], sweep["mean_rotation_rate"], "s-", color="C3")
    bottom.axhline(-0.5 * math.sqrt(max(0.0, 1 - bretherton ** 2)), color="0.5", lw=0.8,
                   label="deterministic mean rate")
    bottom.set_ylabel("mean rotation rate / shear rate")
    bottom.set_xlabel("rotary Peclet number Pe")
    for axis in (top, bottom):
        if sweep["critical_peclet"] is not None:
            axis.axvline(sweep["critical_peclet"], color="k", ls=":", label="critical Pe = 1 / Delta V")
    bottom.legend()
    top.set_title(f"Brownian platelet, B = {bretherton:.6g}")
    figure.tight_layout()
    figure.savefig(output, dpi=130)
    plt.close(figure)


def quadrature_solution(bretherton: float, peclet: float, angles: int = 256,
                        nodes: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """(phi, psi) on ``angles`` equally spaced angles of [0, pi), from the flux quadrature (module
    docstring; ``nodes`` Gauss-Legendre nodes in u), normalised by the trapezoidal rule (spectral for
    the periodic psi). For moderate Pe (the integrand's peaks must be resolved by ``nodes``)."""
    bretherton, peclet = _check(bretherton, peclet)
    phi = np.linspace(0.0, math.pi, angles, endpoint=False)
    x, w = np.polynomial.legendre.leggauss(nodes)
    u, weights = 0.5 * math.pi * (x + 1.0), 0.5 * math.pi * w

    def potential(angle):  # V with V' = -Omega
        return 0.5 * angle - 0.25 * bretherton * np.sin(2.0 * angle)

    exponent = peclet * (potential(phi[:, None] - u[None, :]) - potential(phi)[:, None])
    top = exponent.max(axis=1, keepdims=True)
    log_psi = top[:, 0] + np.log(np.exp(exponent - top) @ weights)
    log_psi -= log_psi.max()
    psi = np.exp(log_psi)
    return phi, psi / (psi.mean() * math.pi)
