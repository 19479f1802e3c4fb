"""dynplate's rigid solver against the NumPy reference written apart from it (examples/numpy_reference.py):
the same surface, its own quadrature, interpolation, system and root; lambda_c agrees to rounding."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import numpy_reference  # noqa: E402

from dynplate.core.platelet import Discretization, Platelet
from dynplate.stokes.critical_slip import critical_slip_length


@pytest.mark.parametrize("aspect_ratio", [10.0, 100.0])
def test_the_reference_critical_slip_equals_dynplates(aspect_ratio):
    """On one coarse rung (384 nodes) the two lambda_c agree to 1e-11 relative (measured 1.7e-13 at a/b 30),
    far below the rung's own discretisation error (~1e-6): the two codes compute the same discrete
    problem, by different quadrature, so neither has a bug the other lacks."""
    found = numpy_reference.reference_critical_slip(aspect_ratio, [(3, 16, 1)])
    ours = critical_slip_length(Platelet(aspect_ratio=aspect_ratio), Discretization(3, 16, 1))
    assert ours.converged
    assert abs(found["slip_over_b"] - ours.slip_over_b) <= 1e-11 * ours.slip_over_b


def test_the_reference_quadrature_is_exact_for_the_rigid_motions():
    """The reference's double layer reproduces D[c] = -c/2 for a constant density c (the jump relation, to
    1e-12), and its single layer of the normal vanishes (S[n] = 0, Sec. III A), on the same surface."""
    from dynplate.geometry import build_shape, rigid_surface

    points = np.asarray(rigid_surface(build_shape(Platelet(aspect_ratio=10.0), Discretization(3, 16, 1))).points)
    panels = numpy_reference.Panels.from_points(points)
    single, double = numpy_reference.layer_matrices(panels)
    count = single.shape[0]
    constant = np.tile([0.3, -0.7], count)
    np.testing.assert_allclose(double.reshape(2 * count, 2 * count) @ constant, -0.5 * constant, atol=1e-12)
    normal = panels.normal.reshape(-1)
    assert np.max(np.abs(single.reshape(2 * count, 2 * count) @ normal)) < 1e-12
