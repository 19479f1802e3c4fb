"""Convergence studies (slow): the observed order of Omega(0) with resolution (check f)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import convergence_omega  # noqa: E402

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("aspect_ratio", [10.0, 100.0])
def test_slip_error_is_second_order_in_the_joint_panel_size(aspect_ratio):
    """The slip traction is not smooth where the curvature jumps; halving the panels there divides
    the error by 4 (measured order 1.97 at a/b = 10 and 100)."""
    rows = convergence_omega.joint_study(aspect_ratio, 1.0, joint_levels=(0, 1, 2, 3))
    orders = np.array([order for _, _, order in rows[1:]])
    assert np.all((orders > 1.8) & (orders < 2.2))


@pytest.mark.parametrize("aspect_ratio", [10.0, 100.0])
def test_refining_everywhere_converges(aspect_ratio):
    """With slip: error decreasing with resolution, overall order >= 1.5 from R = 2 to 8; below 1e-10
    at the default. Without slip: spectral, below 1e-12 from R = 4 on."""
    slip = convergence_omega.resolution_study(aspect_ratio, 1.0, resolutions=(2, 4, 8))
    errors = np.array([error for _, error, _ in slip])
    assert np.all(np.diff(errors) < 0)
    assert np.log(errors[0] / errors[-1]) / np.log(4.0) > 1.5
    assert errors[-1] < 1e-10
    no_slip = convergence_omega.resolution_study(aspect_ratio, 0.0, resolutions=(4, 6))
    assert max(error for _, error, _ in no_slip) < 1e-12
