"""The tumbling period's quadrature: refined until its error estimate meets the tolerance, or reported
not converged (issue: a fixed 64-angle rule was off by 12% at B = 0.999 and called it converged)."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from dynplate import BrethertonLaw, Discretization, Platelet, assemble_rigid_body
from dynplate.core.scene import scene_from_dict
from dynplate.dynamics.period import quasi_static_period
from dynplate.numerics.periodic import periodic_mean


def inverse_rate(bretherton):
    law = BrethertonLaw((bretherton - 1.0) / 2.0)
    return lambda phi: 1.0 / np.abs(law.omega(phi)), law.period


@pytest.mark.parametrize(("bretherton", "fixed_64_error"), [(0.983, 1e-5), (0.995, 3e-3), (0.999, 0.1)])
def test_fixed_rule_fails_near_the_critical_slip_and_the_refined_one_does_not(bretherton, fixed_64_error):
    integrand, exact = inverse_rate(bretherton)
    fixed = 2 * math.pi * integrand(np.arange(64) * math.pi / 64).mean()
    assert abs(fixed / exact - 1) > fixed_64_error  # what 64 angles alone give (issue's numbers)
    mean = periodic_mean(integrand, math.pi, initial_points=64, tolerance=1e-10, max_points=4096)
    assert mean.converged and mean.points > 64
    assert abs(2 * math.pi * mean.value / exact - 1) < 1e-10


def test_estimate_bounds_the_error_and_unconverged_is_reported():
    integrand, exact = inverse_rate(0.999)
    mean = periodic_mean(integrand, math.pi, initial_points=16, tolerance=1e-10, max_points=256)
    assert not mean.converged and mean.points == 256
    true_error = abs(2 * math.pi * mean.value - exact)
    assert mean.error_estimate * 2 * math.pi >= true_error  # conservative
    with pytest.raises(ValueError, match="even"):
        periodic_mean(integrand, math.pi, initial_points=7, tolerance=1e-8, max_points=64)


@pytest.mark.slow  # about 40 s on 2 cores (flexible quasi-static states near lambda_c)
def test_quasi_static_period_near_the_critical_slip():
    """A stiff platelet (rigidity 1e4, the rigid law to ~1e-7) at the slip where B = 0.995: the period
    meets its tolerance against 4 pi / sqrt(1 - B^2), and a budget too small for it is reported as
    not converged (64 angles alone would be 3e-3 off)."""
    discretization = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=0.05), discretization)
    slip = brentq(lambda s: body.law(body.factor(s)).bretherton - 0.995, 0.0, 0.081, xtol=1e-14)
    rigid = body.law(body.factor(slip))
    scene = scene_from_dict(
        {
            "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": slip, "rigidity": 1e4},
            "run": {"t_end": 1.0},
            "numerics": {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8},
        }
    )
    refined = quasi_static_period(scene, points=32, tolerance=1e-4)
    assert refined["converged"] and refined["points"] > 64 and refined["error_estimate"] <= 1e-4
    assert refined["period"] == pytest.approx(rigid.period, rel=1e-4)  # the contract: true error < T
    # The estimate is conservative (it is the error of the N/2 rule): measured 5e-9 from the rigid
    # law, which flexibility at rigidity 1e4 moves by ~1e-8.
    assert refined["period"] == pytest.approx(rigid.period, rel=1e-7)
    short = quasi_static_period(scene, points=32, tolerance=1e-4, max_points=64)
    assert not short["converged"] and "quadrature not converged" in short["status"]
    assert short["period"] is not None and short["error_estimate"] > 1e-4
