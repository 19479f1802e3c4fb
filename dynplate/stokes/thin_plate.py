"""The zero-thickness limit of the shear traction on a flat slip platelet at phi = 0, and the torque
density at its centre that it implies (the exact limit behind the paper's Eq. 15).

A plate of zero thickness on y = 0, |x| < 1 (lengths in a), aligned with the shear u = y e_x, feels a
shear traction tau(x) = sigma_xy on both faces (top f_x = tau, bottom f_x = -tau). Navier slip (Eq. 3)
makes the faces slide by +-lambda tau, a tangential velocity jump [u_x] = 2 lambda tau(x) across the
plate. A jump [u] along a straight segment shears the line it lies on by (Stokes flow = incompressible
elasticity with nu = 1/2; a glide-dislocation distribution)

    sigma_xy(x) = 1 + (1/pi) PV int_{-1}^{1} [u]'(t) / (t - x) dt,

and induces no normal traction there, so the tangential problem stands alone and reads

    tau(x) = 1 + (2 lambda / pi) PV int_{-1}^{1} tau'(t) / (t - x) dt.            (*)

Free slip (lambda -> inf) is the mode-II crack: [u] = sqrt(1 - x^2), hence tau(0) -> 1/(2 lambda).
No slip gives tau = 1. (*) is solved by Galerkin projection on tau = sqrt(1 - x^2) sum a_n U_{n-1}(x)
(n odd: tau is even), using PV int sqrt(1-t^2) U_{n-1}(t)/(t - x) dt = -pi T_n(x) and T_n' = n U_{n-1}:

    sum_n [M_mn + lambda pi n delta_mn] a_n = (pi/2) delta_m1,
    M_mn = int_{-1}^{1} (1 - x^2) U_{m-1} U_{n-1} dx = int_0^pi sin(m t) sin(n t) sin t dt (closed form).

The torque density of Eq. (7) on a flat body is q = -2 h tau (anticlockwise), so as b/a -> 0 at fixed
lambda-tilde = lambda/a

    q(0) -> -2 (b/a) tau(0),        tau(0) = 1 - (4/pi) lambda + ...  (small slip),  ~ 1/(2 lambda) (large).

The paper's Eq. (15), q(0) ~ (b/a)/(1 + c1 lambda) with c1 = 4/pi, holds its first order in lambda (with
q normalised to b/a at no slip, half of Eq. 7's value); at large slip the exact limit has c1 -> 2.
Light (numpy only): no JAX.
"""

from dataclasses import dataclass

import numpy as np

from dynplate.core.validation import ParameterError

PAPER_C1 = 4.0 / np.pi  # c1 of Eq. (15) for a 2D platelet
DEFAULT_TOLERANCE = 1e-10
MAX_TERMS = 4096


@dataclass(frozen=True)
class ThinPlateTraction:
    """Solution of (*) at one slip length: tau = sqrt(1 - x^2) sum_n a_n U_{n-1}(x), n = 1, 3, 5, ...

    slip_length : lambda/a.  coefficients : a_n.  orders : n.  centre_change : |tau(0)| change on the
    last doubling of the number of terms (the error estimate of :attr:`centre`).
    """

    slip_length: float
    coefficients: np.ndarray
    orders: np.ndarray
    centre_change: float

    @property
    def centre(self) -> float:
        """tau(0) = sum a_n U_{n-1}(0), U_{n-1}(0) = (-1)^((n-1)/2) for odd n."""
        return float(self.coefficients @ (-1.0) ** ((self.orders - 1) // 2))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """tau(x) for |x| <= 1, from sqrt(1 - x^2) U_{n-1}(cos t) = sin(n t)."""
        angle = np.arccos(np.clip(np.asarray(x, dtype=float), -1.0, 1.0))
        return np.sin(np.multiply.outer(angle, self.orders)) @ self.coefficients


def _sine_weight_integral(k: np.ndarray) -> np.ndarray:
    """int_0^pi cos(k t) sin t dt = (1 + (-1)^k) / (1 - k^2), and 0 for k = +-1."""
    k = np.asarray(k, dtype=float)
    unit = np.abs(k) == 1.0
    return np.where(unit, 0.0, (1.0 + np.cos(np.pi * k)) / np.where(unit, 1.0, 1.0 - k**2))


def _solve(slip_length: float, terms: int) -> tuple[np.ndarray, np.ndarray]:
    orders = np.arange(1, 2 * terms, 2)
    m, n = orders[:, None], orders[None, :]
    gram = 0.5 * (_sine_weight_integral(m - n) - _sine_weight_integral(m + n))
    matrix = gram + np.pi * slip_length * np.diag(orders.astype(float))
    rhs = np.zeros(terms)
    rhs[0] = np.pi / 2.0
    return np.linalg.solve(matrix, rhs), orders


def thin_plate_traction(slip_length: float, *, tolerance: float = DEFAULT_TOLERANCE) -> ThinPlateTraction:
    """Solve (*) at ``slip_length`` = lambda/a > 0, doubling the terms (from 32) until tau(0) changes by
    less than ``tolerance``. Small slips need many terms (tip layers of width ~lambda); raises
    ParameterError for slip_length <= 0 (use tau = 1) and RuntimeError if MAX_TERMS do not suffice."""
    if not np.isfinite(slip_length) or slip_length <= 0.0:
        raise ParameterError(
            f"slip_length = {slip_length!r}: must be a finite number > 0 (no slip gives tau = 1 exactly)"
        )
    terms, previous = 32, None
    while terms <= MAX_TERMS:
        coefficients, orders = _solve(slip_length, terms)
        centre = float(coefficients @ (-1.0) ** ((orders - 1) // 2))
        if previous is not None and abs(centre - previous) < tolerance:
            return ThinPlateTraction(slip_length, coefficients, orders, abs(centre - previous))
        previous, terms = centre, 2 * terms
    raise RuntimeError(
        f"thin-plate traction at slip_length = {slip_length:g} not converged to {tolerance:g} with {MAX_TERMS} terms"
    )


def thin_plate_centre_torque_density(slip_length: float, half_thickness: float) -> float:
    """q(0) -> -2 h tau(0) (Eq. 7, anticlockwise) for a flat body of half-thickness h = b/a << 1."""
    tau = 1.0 if slip_length == 0.0 else thin_plate_traction(slip_length).centre
    return -2.0 * half_thickness * tau


def paper_centre_torque_density(slip_length: float, half_thickness: float, c1: float = PAPER_C1) -> float:
    """Eq. (15) at s = 0, (b/a)/(1 + c1 lambda), in the paper's normalisation (b/a at no slip)."""
    return half_thickness / (1.0 + c1 * slip_length)
