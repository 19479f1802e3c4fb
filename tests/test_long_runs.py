"""Runs of any length keep their accuracy: the segments' own time keeps the crossing's root find and
the step control exact however large t grows, and the step error measured as a time shift keeps the
period accurate where the body turns slowly (near the critical slip length). Every period comes with
an error estimate that bounds its error."""

import math

import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body, critical_slip_length
from dynplate.core.scene import scene_from_dict
from integrators import simulate

TINY = Discretization(resolution=2, nodes_per_panel=8, joint_levels=0)  # 96 surface nodes
NUMERICS = {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8}


def near_critical_slip(below_over_b: float) -> tuple[float, float]:
    """The slip length lambda_c - below_over_b * b of single-layer graphene a/b = 10 on TINY, and B there."""
    platelet = Platelet("graphene", 10.0, slip_length=0.0)
    critical = critical_slip_length(platelet, TINY).slip_length
    slip = critical - below_over_b / 10.0
    body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=slip), TINY)
    return slip, body.law(body.factor(slip)).bretherton


def closed_form_period(bretherton: float) -> float:
    return 4.0 * math.pi / math.sqrt((1.0 - bretherton) * (1.0 + bretherton))


def test_a_run_to_a_million_shear_times_keeps_its_period(tmp_path):
    """1 - B ~ 1e-7 (period ~ 3e4): the run goes on to t = 1.2e6 (about 40 revolutions; before, the
    event's root find on the run's own t ran out of steps near t = 1.6e4) and its mean period and its
    last revolution's period both equal 4 pi / sqrt(1 - B^2) of the run's own B to 1e-8 (measured
    ~1e-10 at the default rtol; B's rounding alone allows 5e-10)."""
    slip, bretherton = near_critical_slip(2e-6)
    assert 3e-8 < 1.0 - bretherton < 1e-6
    expected = closed_form_period(bretherton)
    scene = scene_from_dict(
        {
            "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": slip},
            "run": {"t_end": 1.2e6, "max_revolutions": 100000},
            "numerics": NUMERICS,
        }
    )
    trajectory = simulate(scene, tmp_path / "million.h5")
    assert trajectory.outcome == "tumbling" and trajectory.t[-1] == pytest.approx(1.2e6, rel=1e-9)
    assert trajectory.revolutions == int(1.2e6 // expected)
    assert trajectory.period == pytest.approx(expected, rel=1e-8)
    last = trajectory.half_turn_times[-1] - trajectory.half_turn_times[-3]
    assert last == pytest.approx(expected, rel=1e-8)
    assert abs(trajectory.period - expected) <= trajectory.period_error_estimate < 1e-6 * expected


def test_the_period_near_the_critical_slip_is_known_to_its_estimate(tmp_path):
    """Graphene a/b 10, rigid, lambda/b 1e-5 below lambda_c (period ~1.3e4): at the default tolerances
    the period is within 1e-8 of 4 pi / sqrt(1 - B^2) with the run's own B (before: 6.6e-8 off,
    unreported; measured 3e-10 now), and its error estimate covers the error and is reported."""
    slip, bretherton = near_critical_slip(1e-5)
    expected = closed_form_period(bretherton)
    scene = scene_from_dict(
        {
            "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": slip},
            "run": {"t_end": 4e4, "max_revolutions": 2},
            "numerics": NUMERICS,
        }
    )
    trajectory = simulate(scene, tmp_path / "critical.h5")
    assert 1e4 < expected < 2e4 and trajectory.revolutions == 2
    error = abs(trajectory.period / expected - 1.0)
    assert error < 1e-8
    assert error * expected <= trajectory.period_error_estimate < 1e-7 * expected
    assert trajectory.attributes["period_error_estimate"] == trajectory.period_error_estimate


@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
def test_the_period_error_estimate_bounds_the_jeffery_error(rtol, tmp_path):
    """A Jeffery ellipse r = 3 at three tolerances: against 4 pi / sqrt(1 - B^2) of the run's own B
    (on this coarse grid within 1e-8 of Jeffery's 2 pi (r + 1/r)), the reported estimate is at least
    the actual error and within 1e4 of it (the embedded estimate belongs to the lower-order solution:
    measured 10-500x)."""
    scene = scene_from_dict(
        {
            "platelet": {"shape": "ellipse", "aspect_ratio": 3.0, "slip_length": 0.0},
            "run": {"t_end": 200.0, "max_revolutions": 3},
            "numerics": {**NUMERICS, "rtol": rtol, "atol": rtol / 100},
        }
    )
    trajectory = simulate(scene, tmp_path / "jeffery.h5")
    assert trajectory.period == pytest.approx(2 * math.pi * (3 + 1 / 3), rel=1e-6)
    error = abs(trajectory.period - closed_form_period(trajectory.attributes["bretherton"]))
    assert error <= trajectory.period_error_estimate <= 1e4 * max(error, 1e-15 * trajectory.period)
    np.testing.assert_allclose(np.diff(trajectory.half_turn_times[1::2]), trajectory.period, rtol=100 * rtol)
