"""The rigid rotation law near the critical slip: phi_c and the period without cancellation.

B = 1 + 2 Omega(0) -> 1 at lambda_c, where arccos(1/B)/2 and 4 pi/sqrt(1 - B^2) lose digits to the
subtraction B - 1. BrethertonLaw works from Omega(0) itself; the references here evaluate the
textbook definitions in 50-digit decimal arithmetic from the same Omega(0) (cos 2 phi_c = 1/B by
bisection with a Taylor-series cosine; the period from 1 - B^2 and a decimal square root).
"""

import math
from decimal import Decimal, localcontext

import pytest

from dynplate import BrethertonLaw, Discretization, Platelet, assemble_rigid_body, critical_slip_length

PI = Decimal("3.14159265358979323846264338327950288419716939937510")


def _cos(x: Decimal) -> Decimal:
    term = total = Decimal(1)
    k = 0
    while abs(term) > Decimal(10) ** -48:
        k += 2
        term = -term * x * x / (k * (k - 1))
        total += term
    return total


def reference_angle(omega_zero: float) -> float:
    with localcontext() as context:
        context.prec = 50
        inverse = 1 / (1 + 2 * Decimal(omega_zero))
        low, high = Decimal(0), PI / 4  # cos 2 phi - 1/B falls from 1 - 1/B > 0 to -1/B < 0
        for _ in range(170):
            middle = (low + high) / 2
            low, high = (middle, high) if _cos(2 * middle) > inverse else (low, middle)
        return float((low + high) / 2)


def reference_period(omega_zero: float) -> float:
    with localcontext() as context:
        context.prec = 50
        bretherton = 1 + 2 * Decimal(omega_zero)
        return float(4 * PI / (1 - bretherton * bretherton).sqrt())


@pytest.fixture(scope="module")
def near_critical():
    """Omega(0) of a/b = 10 graphene at lambda_c (1 +- 1e-8), on a coarse grid (its own lambda_c)."""
    discretization = Discretization(resolution=3, joint_levels=1)
    platelet = Platelet("graphene", 10.0)
    critical = critical_slip_length(platelet, discretization).slip_length
    body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=critical), discretization)
    return {sign: body.law(body.factor(critical * (1 + sign * 1e-8))).omega_zero for sign in (1, -1)}


def test_aligned_angle_just_above_the_critical_slip(near_critical):
    omega_zero = near_critical[1]
    assert 0 < omega_zero < 1e-8
    law = BrethertonLaw(omega_zero)
    reference = reference_angle(omega_zero)
    assert law.aligned_angle == pytest.approx(reference, rel=1e-14)
    # The formula written in B loses about half the digits here (measured 7e-8 relative).
    textbook = 0.5 * math.acos(1.0 / (1.0 + 2.0 * omega_zero))
    assert abs(textbook / reference - 1) > 1e-11
    # and the stable root of Omega is there: Omega(phi_c) = 0 to rounding, slope negative
    assert abs(law.omega(law.aligned_angle)) < 1e-22 and law.slope_at_aligned_angle < 0


def test_period_just_below_the_critical_slip(near_critical):
    omega_zero = near_critical[-1]
    assert -1e-8 < omega_zero < 0
    law = BrethertonLaw(omega_zero)
    assert law.period == pytest.approx(reference_period(omega_zero), rel=1e-14)
    textbook = 4 * math.pi / math.sqrt(1 - law.bretherton**2)  # measured 5.5e-8 off
    assert abs(textbook / law.period - 1) > 1e-11


def test_law_refuses_what_it_does_not_describe():
    with pytest.raises(ValueError, match="tumbles"):
        BrethertonLaw(-0.01).aligned_angle
    with pytest.raises(ValueError, match="does not tumble"):
        BrethertonLaw(0.01).period
    assert BrethertonLaw(-0.5).period == pytest.approx(4 * math.pi)  # B = 0: a circle
