"""A flexible platelet's body moved with a/b on its panel layout (dynplate.sensitivity.flexible_geometry):
equal to the body built at that a/b, and the flexible critical slip's derivative in a/b against roots
re-solved at a/b +- h (the stable state's: tests/test_sensitivities.py)."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from differences import relative, settled_difference

from dynplate.core.model import BeamModel
from dynplate.core.platelet import Discretization, Platelet
from dynplate.coupled.coupling import CoupledProblem
from dynplate.geometry.shapes import profile_layout
from dynplate.sensitivity.flexible_geometry import body_at_aspect_ratio

PAPER = Platelet("graphene", 10.0, 1, 8.0)  # the paper's case
TINY = Discretization(2, 8, 0)
GEOMETRY = ("s", "weights", "cumulative", "derivative", "half_thickness", "corner_radius", "slender_half_length")


def test_the_moved_body_is_the_body_built_at_its_aspect_ratio():
    """The profile and every beam-grid array the coupled map reads, moved from a/b 10 to 10 and to 10.02
    on a/b 10's layout, equal those built at that a/b (to rounding)."""
    body = CoupledProblem(PAPER, TINY, BeamModel()).body
    layout = profile_layout(PAPER, TINY)

    @jax.jit
    def geometry(ratio):
        moved = body_at_aspect_ratio(body, layout, ratio)
        return moved.shape.material_s, moved.shape.material_eta, [getattr(moved.grid, name) for name in GEOMETRY]

    for ratio in (10.0, 10.02):
        other = replace(PAPER, aspect_ratio=ratio)
        assert profile_layout(other, TINY) == layout
        built = CoupledProblem(other, TINY, BeamModel()).body
        material_s, material_eta, grid = geometry(jnp.asarray(ratio))
        np.testing.assert_allclose(material_s, built.shape.material_s, rtol=0, atol=1e-15)
        np.testing.assert_allclose(material_eta, built.shape.material_eta, rtol=0, atol=1e-15)
        for name, value in zip(GEOMETRY, grid):
            scale = np.max(np.abs(np.asarray(getattr(built.grid, name))))
            np.testing.assert_allclose(value, getattr(built.grid, name), rtol=0, atol=1e-13 * scale, err_msg=name)


@pytest.mark.slow  # 60 s: twelve flexible roots; the stable state's a/b derivative is in the fast suite
def test_flexible_critical_slip_in_the_aspect_ratio():
    """dlambda_c/d(a/b) of a flexible platelet (rigidity 1: the unknowns (theta, lambda_c) at phi = 0)
    against lambda_c re-solved at a/b +- h (Brent on Omega(0) with the shape's fixed point); measured
    agreement 1.5e-10."""
    from dynplate.coupled.critical_slip import flexible_critical_slip_length
    from dynplate.sensitivity.equilibrium import critical_slip_derivative

    rigidity = 1.0
    found = flexible_critical_slip_length(PAPER, rigidity, TINY, relative_tolerance=1e-13)
    assert found.converged
    problem = CoupledProblem(replace(PAPER, slip_length=found.slip_length), TINY, BeamModel())
    exact, residual = critical_slip_derivative(problem, np.asarray(found.root_shape), found.slip_length, rigidity)
    assert residual < 1e-10

    def root(ratio: float) -> float:
        again = flexible_critical_slip_length(
            replace(PAPER, aspect_ratio=ratio), rigidity, TINY, relative_tolerance=1e-13
        )
        assert again.converged
        return again.slip_length

    numeric = settled_difference(root, 10.0, first_step=1e-3)
    print(f"dlambda_c/d(a/b) {exact['aspect_ratio']:.10e} ({numeric:.10e})")
    assert relative(exact["aspect_ratio"], numeric) < 1e-6
