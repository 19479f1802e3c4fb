"""Orientation statistics of a Brownian platelet in shear: the steady Fokker-Planck
equation on the orientation circle,

    d/dphi (Omega(phi) psi) = Pe^-1 d^2 psi / dphi^2,

with psi pi-periodic (phi and phi + pi are one orientation), int_0^pi psi dphi = 1, and the rotary
Peclet number Pe = shear rate / D_r (D_r the rotary diffusivity kT / zeta_r; times in 1/shear rate, so
the diffusion coefficient is 1/Pe). The drift Omega(phi) (:class:`Drift`) is a pi-periodic
trigonometric polynomial: -1/2 + (B/2) cos 2phi for a rigid platelet (B from the BIM), Omega*(phi)
of the quasi-static table for a flexible one (the interpolant through its samples, held to the
table's tolerance; D_r then is the flat body's, the thermal couple's bending neglected). zeta_r is
the rotational resistance of the body with its slip from the BIM (torque per unit rotation rate, per
unit depth in 2D: eta a^2 times the nondimensional ``rotational_resistance``, 2 pi for a flat plate
without slip), so in physical units Pe = shear rate x zeta_r x depth / (k T) (:func:`physical_peclet`).

Two solutions, which agree to 1e-10 (tested):

- Fourier-Galerkin (:func:`fourier_solution`): psi = sum_k c_k e^{2ikphi}, Omega = sum_m w_m e^{2imphi}
  (|m| <= M). Mode k != 0 obeys
      2ik sum_m w_m c_{k-m} + (4k^2 / Pe) c_k = 0,
  a banded system of bandwidth M over |k| <= K (tridiagonal for a rigid platelet), with the row k = 0
  replaced by c_0 = 1/pi (normalisation); K doubled until the last modes are below rounding. No
  exponential appears, so any Pe (1e-2 to 1e6 and beyond) is free of overflow; at large Pe in an
  aligning drift the density is a peak of width ~ (Pe |Omega'(phi_c)|)^(-1/2) and K grows like its
  inverse.
- Quadrature (:func:`quadrature_solution`): the constant probability flux J = Omega psi - psi'/Pe gives
      psi(phi) proportional to int_0^pi exp(Pe [V(phi - u) - V(phi)]) du,  V' = -Omega,
  evaluated in logarithms (the exponent's maximum taken out per phi), Gauss-Legendre in u.

Moments: <cos 2phi> = pi Re c_1, <sin 2phi> = -pi Im c_1, <cos 4phi> = pi Re c_2,
<sin 4phi> = -pi Im c_2, and the mean rotation rate <Omega> = pi sum_m w_m c_{-m} exactly
(-1/2 + (B/2) <cos 2phi> for a rigid platelet).
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from dynplate.core.orientation import wrap_orientation
from dynplate.core.validation import ComputationError, ParameterError, check_real

MIN_MODES = 16
MAX_MODES = 2**20
MODE_TOLERANCE = 1e-17  # |c_k| / c_0 below which the last modes count as resolved
PECLET_RANGE = (1e-4, 1e9)
ROOT_SAMPLES = 256  # plus 64 per drift harmonic: the grid on which Omega's sign changes are found


@dataclass(frozen=True)
class Drift:
    """Omega(phi) = a_0 + sum_{m=1}^{M} [a_m cos 2m phi + b_m sin 2m phi] (``cosines`` a_0..a_M,
    ``sines`` b_0..b_M with b_0 = 0), with the Bretherton constant B of a rigid platelet's drift (None
    for a tabulated one)."""

    cosines: np.ndarray
    sines: np.ndarray
    bretherton: float | None = None

    @classmethod
    def rigid(cls, bretherton: float) -> "Drift":
        """-1/2 + (B/2) cos 2phi."""
        return cls(np.array([-0.5, 0.5 * bretherton]), np.zeros(2), float(bretherton))

    @classmethod
    def tabulated(cls, cosines, sines) -> "Drift":
        """A trigonometric interpolant's coefficients (:class:`dynplate.numerics.trigonometric.TrigInterpolant`)."""
        cosines, sines = np.asarray(cosines, dtype=float), np.asarray(sines, dtype=float)
        if cosines.ndim != 1 or cosines.shape != sines.shape or not np.all(np.isfinite(cosines + sines)):
            raise ParameterError("a tabulated drift needs finite cosine and sine coefficients of one length")
        return cls(cosines, sines)

    @property
    def harmonics(self) -> int:
        return self.cosines.size - 1

    @property
    def complex_coefficients(self) -> np.ndarray:
        """w_0..w_M of Omega = sum_m w_m e^{2imphi} (w_{-m} = conj w_m)."""
        w = 0.5 * (self.cosines - 1j * self.sines)
        w[0] = self.cosines[0]
        return w

    def roots(self) -> tuple[list[float], list[float]]:
        """The stable (Omega from + to -) and unstable roots of Omega in [0, pi), refined by Brent."""
        from scipy.optimize import brentq  # here: the command line checks its input before scipy loads

        phi = np.linspace(0.0, math.pi, ROOT_SAMPLES + 64 * self.harmonics + 1)
        values = self(phi)
        stable, unstable = [], []
        for i in np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]:
            if values[i] == 0.0 and i > 0:
                continue  # counted with the interval that ends on it
            root = brentq(lambda angle: float(self(angle)), phi[i], phi[i + 1], xtol=1e-15, rtol=1e-15)
            (stable if values[i] > 0 else unstable).append(root % math.pi)
        return stable, unstable

    def stable_roots(self) -> list[float]:
        """The angles where the platelet rests without noise, in [-pi/2, pi/2)."""
        return [wrap_orientation(root) for root in self.roots()[0]]

    def __call__(self, phi) -> np.ndarray:
        harmonics = 2.0 * np.arange(self.cosines.size) * np.asarray(phi, dtype=float)[..., None]
        return np.cos(harmonics) @ self.cosines + np.sin(harmonics) @ self.sines

    def potential(self, phi) -> np.ndarray:
        """V(phi) with V' = -Omega and V(0) = 0 (not periodic: V(phi + pi) = V(phi) - pi a_0)."""
        m = np.arange(1, self.cosines.size)
        harmonics = 2.0 * m * np.asarray(phi, dtype=float)[..., None]
        return (
            -self.cosines[0] * np.asarray(phi, dtype=float)
            - np.sin(harmonics) @ (self.cosines[1:] / (2 * m))
            + (np.cos(harmonics) - 1.0) @ (self.sines[1:] / (2 * m))
        )


def _as_drift(drift: "Drift | float") -> Drift:
    return (
        drift if isinstance(drift, Drift) else Drift.rigid(check_real("bretherton", drift, minimum=-1e6, maximum=1e6))
    )


@dataclass(frozen=True)
class OrientationStatistics:
    """The steady orientation distribution: its Fourier coefficients c_0..c_K (c_{-k} = conj(c_k)),
    the moments and the most probable angle (``bretherton`` None for a tabulated drift).
    ``converged``: the last modes fell below MODE_TOLERANCE of c_0 (``tail``: their largest, relative)
    within MAX_MODES; where they did not, the density is not resolved and every moment is NaN."""

    peclet: float
    bretherton: float | None
    coefficients: np.ndarray
    mean_cos_2phi: float
    mean_sin_2phi: float
    mean_cos_4phi: float
    mean_sin_4phi: float
    mean_rotation_rate: float
    most_probable_phi: float
    converged: bool = True
    tail: float = 0.0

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
        spectrum[points - modes :] = np.conj(self.coefficients[1:][::-1])
        return np.arange(points) * math.pi / points, np.real(np.fft.ifft(spectrum)) * points

    def record(self) -> dict:
        return {
            "peclet": self.peclet,
            "bretherton": self.bretherton,
            "mean_cos_2phi": self.mean_cos_2phi,
            "mean_sin_2phi": self.mean_sin_2phi,
            "mean_cos_4phi": self.mean_cos_4phi,
            "mean_sin_4phi": self.mean_sin_4phi,
            "most_probable_phi": self.most_probable_phi,
            "mean_rotation_rate": self.mean_rotation_rate,
            "modes": int(self.coefficients.size - 1),
            "converged": self.converged,
            "mode_tail": self.tail,
        }


BOLTZMANN = 1.380649e-23  # J/K (exact, SI 2019)


def physical_peclet(record: dict, rotational_resistance: float) -> float:
    """Pe = shear rate zeta_r / (k T) of a scene in physical units (its ``physical`` record, with
    temperature and depth): zeta_r = (rotational resistance, in eta a^2 per depth) eta a^2 depth."""
    missing = [key for key in ("temperature_K", "depth_m") if key not in record]
    if missing:
        raise ParameterError(
            "the Peclet number from physical units needs physical.temperature and "
            "physical.depth (the body's extent along the vorticity); give them or --peclet"
        )
    zeta = rotational_resistance * record["viscosity_Pa_s"] * record["half_length_m"] ** 2 * record["depth_m"]
    return record["shear_rate_per_s"] * zeta / (BOLTZMANN * record["temperature_K"])


def _check_peclet(peclet: float) -> float:
    return check_real("peclet", peclet, minimum=PECLET_RANGE[0], maximum=PECLET_RANGE[1])


def galerkin_bands(drift: Drift, peclet: float, count: int) -> np.ndarray:
    """The Galerkin matrix over |k| <= K = ``count`` (module docstring) in banded storage (bandwidth M
    = ``drift.harmonics``: a[i, i - m] at [M + m, i - m]), the row k = 0 being c_0 = 1/pi's."""
    bands = drift.harmonics
    w = drift.complex_coefficients
    k = np.arange(-count, count + 1)
    banded = np.zeros((2 * bands + 1, k.size), dtype=complex)
    for m in range(-bands, bands + 1):  # a[i, i - m] = 2ik w_m, stored at banded[M + m, i - m]
        weight = w[m] if m >= 0 else np.conj(w[-m])
        rows = np.arange(max(0, m), min(k.size, k.size + m))
        banded[bands + m, rows - m] = 2j * k[rows] * weight
    banded[bands, :] += 4.0 * k**2 / peclet
    for m in range(-bands, bands + 1):  # the row k = 0 is c_0 = 1 / pi
        column = count - m
        if 0 <= column < k.size:
            banded[bands + m, column] = 1.0 if m == 0 else 0.0
    return banded


def _modes(drift: Drift, peclet: float, count: int) -> np.ndarray:
    """c_0..c_K of the Galerkin system truncated at |k| <= K = count: all 2K + 1 modes in one banded
    solve, whose solution has c_{-k} = conj(c_k)."""
    from scipy.linalg import solve_banded

    rhs = np.zeros(2 * count + 1, dtype=complex)
    rhs[count] = 1.0 / math.pi
    bands = drift.harmonics
    return solve_banded((bands, bands), galerkin_bands(drift, peclet, count), rhs)[count:]


def fourier_solution(drift: "Drift | float", peclet: float) -> OrientationStatistics:
    """The steady distribution by Fourier-Galerkin (module docstring) for ``drift`` (a :class:`Drift`,
    or a rigid platelet's Bretherton constant B); ``converged`` false (and NaN moments) where
    MAX_MODES modes do not resolve it (an aligned peak narrower than pi / 2^20)."""
    drift, peclet = _as_drift(drift), _check_peclet(peclet)
    count = max(MIN_MODES, 4 * drift.harmonics)
    while True:
        coefficients = _modes(drift, peclet, count)
        tail = float(np.max(np.abs(coefficients[-max(4, count // 8) :])) / coefficients[0].real)
        if tail <= MODE_TOLERANCE or count >= MAX_MODES:
            break
        count *= 2
    if not tail <= MODE_TOLERANCE:  # not resolved: no moment is returned from it
        nan = float("nan")
        return OrientationStatistics(
            peclet, drift.bretherton, coefficients, nan, nan, nan, nan, nan, nan, converged=False, tail=tail
        )
    return replace(_statistics(drift, peclet, coefficients), tail=tail)


def _statistics(drift: Drift, peclet: float, coefficients: np.ndarray) -> OrientationStatistics:
    c1, c2 = coefficients[1], coefficients[2]
    w = drift.complex_coefficients
    mean_rate = math.pi * (
        w[0].real * coefficients[0].real + 2.0 * np.sum(w[1:] * np.conj(coefficients[1 : w.size])).real
    )
    stats = OrientationStatistics(
        peclet,
        drift.bretherton,
        coefficients,
        math.pi * c1.real,
        -math.pi * c1.imag,
        math.pi * c2.real,
        -math.pi * c2.imag,
        float(mean_rate),
        0.0,
    )
    grid, density = stats.density_on_grid(4 * coefficients.size + 64)
    k = int(np.argmax(density))
    left, middle, right = density[k - 1], density[k], density[(k + 1) % grid.size]
    curvature = left - 2 * middle + right  # parabola through the three samples around the maximum
    shift = 0.5 * (left - right) / curvature if curvature < 0 else 0.0
    peak = grid[k] + shift * (grid[1] - grid[0])
    return OrientationStatistics(**{**stats.__dict__, "most_probable_phi": wrap_orientation(peak)})


def barrier(drift: "Drift | float") -> float | None:
    """Height Delta V of the drift potential V (V' = -Omega) that a platelet resting at a stable root
    climbs to escape: the lower of the two climbs to the neighbouring unstable roots. For a rigid
    platelet with B > 1 that is from phi_c back to -phi_c, Delta V = sqrt(B^2 - 1)/2 - arccos(1/B)/2.
    None where Omega has no root (no barrier, the platelet tumbles); the smallest over the wells where
    it has several."""
    drift = _as_drift(drift)
    if drift.bretherton is not None:
        b = drift.bretherton
        return None if abs(b) <= 1.0 else 0.5 * math.sqrt(b * b - 1.0) - 0.5 * math.acos(1.0 / abs(b))
    stable, unstable = drift.roots()
    if not stable or not unstable:
        return None
    heights = []
    for root in stable:
        below = max((u for u in unstable if u < root), default=max(unstable) - math.pi)
        above = min((u for u in unstable if u > root), default=min(unstable) + math.pi)
        low = float(drift.potential(root))
        heights.append(min(float(drift.potential(below)) - low, float(drift.potential(above)) - low))
    return min(heights)


def critical_peclet(drift: "Drift | float") -> float | None:
    """dynplate's critical Peclet number 1 / Delta V (:func:`barrier`): above it thermal escapes over
    the barrier, at a rate ~ exp(-Pe Delta V) (Kramers), become rare and the platelet stays aligned;
    below it they are frequent and it turns on average. None where there is no barrier."""
    height = barrier(drift)
    return None if height is None else 1.0 / height


def deterministic_rate(drift: "Drift | float") -> float:
    """The mean rotation rate without noise: 0 where Omega has a root (the platelet aligns), else
    pi / int_0^pi dphi / Omega: -sqrt(1 - B^2) / 2 exactly for a rigid platelet, else the adaptive
    quadrature of :func:`dynplate.numerics.orbit_average.mean_rotation_rate` (raises ComputationError where it
    does not reach its tolerance)."""
    from dynplate.numerics.orbit_average import mean_rotation_rate, rigid_mean_rate

    drift = _as_drift(drift)
    if drift.bretherton is not None:
        return rigid_mean_rate(drift.bretherton)
    if drift.roots()[0] or drift.roots()[1]:
        return 0.0
    rate = mean_rotation_rate(drift)
    if not rate.converged:
        raise ComputationError(
            f"the deterministic mean rotation rate of this drift is known only to "
            f"{rate.error_estimate:.2g} (relative) with {rate.points} angles: its "
            "bottleneck is too narrow"
        )
    return float(rate.value)


def order_parameter(statistics: OrientationStatistics) -> float:
    """The 2D nematic order parameter S = |<e^{2i phi}>| = sqrt(<cos 2phi>^2 + <sin 2phi>^2) (0:
    isotropic, 1: perfectly aligned)."""
    return math.hypot(statistics.mean_cos_2phi, statistics.mean_sin_2phi)


def peclet_sweep(drift: "Drift | float", peclets: np.ndarray) -> dict:
    """Order parameter and mean rotation rate at each Pe (and the critical Pe and the deterministic
    mean rate), as plain lists."""
    drift = _as_drift(drift)
    solutions = [fourier_solution(drift, float(p)) for p in peclets]
    return {
        "peclet": [float(p) for p in peclets],
        "order_parameter": [order_parameter(s) for s in solutions],
        "mean_cos_2phi": [s.mean_cos_2phi for s in solutions],
        "mean_rotation_rate": [s.mean_rotation_rate for s in solutions],
        "converged": [s.converged for s in solutions],
        "critical_peclet": critical_peclet(drift),
        "deterministic_rate": deterministic_rate(drift),
    }


def quadrature_solution(
    drift: "Drift | float", peclet: float, angles: int = 256, nodes: int = 400
) -> tuple[np.ndarray, np.ndarray]:
    """(phi, psi) on ``angles`` equally spaced angles of [0, pi), from the flux quadrature (module
    docstring; ``nodes`` Gauss-Legendre nodes in u), normalised by the trapezoidal rule (spectral for
    the periodic psi). For moderate Pe (the integrand's peaks must be resolved by ``nodes``)."""
    drift, peclet = _as_drift(drift), _check_peclet(peclet)
    phi = np.linspace(0.0, math.pi, angles, endpoint=False)
    x, w = np.polynomial.legendre.leggauss(nodes)
    u, weights = 0.5 * math.pi * (x + 1.0), 0.5 * math.pi * w
    exponent = peclet * (drift.potential(phi[:, None] - u[None, :]) - drift.potential(phi)[:, None])
    top = exponent.max(axis=1, keepdims=True)
    log_psi = top[:, 0] + np.log(np.exp(exponent - top) @ weights)
    log_psi -= log_psi.max()
    psi = np.exp(log_psi)
    return phi, psi / (psi.mean() * math.pi)
