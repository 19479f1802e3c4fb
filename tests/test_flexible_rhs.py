"""The flexible right-hand side: Omega at the equilibrium shape and a shape rate consistent with
quasi-static equilibrium (implicit differentiation checked against finite differences)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet
from dynplate.beam import BeamModel
from dynplate.coupling import CoupledProblem
from dynplate.vector_field import FlexibleState, make_flexible_rhs

PLATELET = Platelet("graphene", 10.0, slip_length=8.0)
TINY = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)


def test_shape_rate_is_the_derivative_of_the_equilibrium_shape():
    problem = CoupledProblem(PLATELET, TINY, BeamModel())
    rigidity, phi = 0.3, 0.1
    rhs = jax.jit(make_flexible_rhs(problem.body, sensitivity_tolerance=1e-10))
    start = problem.solve(rigidity, np.zeros(problem.grid.size), phi, find_phi=False, omega_slope=1.0)
    rate = rhs(0.0, FlexibleState(jnp.asarray(phi), jnp.asarray(start.theta)),
               (jnp.asarray(PLATELET.slip_length), jnp.asarray(rigidity)))
    assert float(rate.phi) == pytest.approx(start.omega, abs=1e-10)
    step = 1e-5
    above = problem.solve(rigidity, start.theta, phi + step, find_phi=False, omega_slope=1.0, tolerance=1e-13)
    below = problem.solve(rigidity, start.theta, phi - step, find_phi=False, omega_slope=1.0, tolerance=1e-13)
    finite_difference = (above.theta - below.theta) / (2 * step) * start.omega
    # Central difference with step 1e-5 on shapes converged to 1e-13: error ~1e-8 of the rate's size
    # (measured agreement 7e-10 relative).
    np.testing.assert_allclose(rate.theta, finite_difference, atol=1e-7 * np.abs(finite_difference).max())
