"""The zero-thickness limit of the centre torque density (dynplate/stokes/thin_plate.py) and the paper's Eq. (15)
against the BIM (issue 9, check d)."""

import math

import numpy as np
import pytest

from dynplate import Platelet
from dynplate.core.validation import ParameterError
from dynplate.elastic.flat_loads import flat_loads
from dynplate.stokes.thin_plate import PAPER_C1, thin_plate_traction


def test_thin_plate_traction_reaches_the_free_slip_crack_and_the_small_slip_slope_of_eq_15():
    """Large slip: tau -> sqrt(1 - x^2)/(2 lambda) (the mode-II crack), with a 1/lambda correction.
    Small slip: tau(0) = 1 - c1 lambda + o(lambda) with the paper's c1 = 4/pi."""
    for slip, bound in ((100.0, 1e-2), (1e4, 1e-4)):
        tau = thin_plate_traction(slip)
        assert abs(2.0 * slip * tau.centre - 1.0) < bound
        x = np.array([0.3, 0.6, 0.9])
        np.testing.assert_allclose(2.0 * slip * tau(x), np.sqrt(1.0 - x**2), rtol=bound)
    slopes = [(1.0 - thin_plate_traction(slip).centre) / slip for slip in (1e-2, 1e-3)]
    deviations = [abs(slope / PAPER_C1 - 1.0) for slope in slopes]
    assert deviations[1] < 1e-2  # measured 4.2e-3
    assert deviations[0] > 5.0 * deviations[1]  # measured 2.7e-2: the slope tends to 4/pi
    with pytest.raises(ParameterError, match="slip_length"):
        thin_plate_traction(0.0)


@pytest.mark.parametrize("slip", [0.0, 0.01, 1.0, 8.0])
def test_bim_centre_torque_density_tends_to_the_thin_plate_limit_at_first_order_in_b_over_a(slip):
    """q(0) of the flat platelet at phi = 0 against -2 (b/a) tau(0) for a/b = 10, 100, 1000: the relative
    difference falls like (b/a)^p with p ~ 0.87-0.99 (measured), not (b/a)^2, and is below 6e-3 at
    a/b = 1000 (measured 1.3e-3 to 5.0e-3). Eq. (15) with c1 = 4/pi holds only at small slip: at
    lambda-tilde = 1 the limit is 22% below it (0.3434 against 0.4399)."""
    tau = 1.0 if slip == 0.0 else thin_plate_traction(slip).centre
    differences = []
    for aspect in (10.0, 100.0, 1000.0):
        loads = flat_loads(Platelet("graphene", aspect, slip_length=slip), phi=0.0)
        differences.append(abs(-loads.centre_torque_density * aspect / 2.0 / tau - 1.0))
    orders = [math.log10(differences[k] / differences[k + 1]) for k in range(2)]
    assert differences[0] > differences[1] > differences[2]
    assert differences[2] < 6e-3
    assert 0.75 < orders[1] < 1.25
    paper = 1.0 / (1.0 + PAPER_C1 * slip)
    if slip >= 1.0:
        assert tau < 0.8 * paper
