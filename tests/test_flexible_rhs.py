"""The flexible right-hand side: Omega at the equilibrium shape and a shape rate consistent with
quasi-static equilibrium (implicit differentiation checked against finite differences).

The tests share one layout (no slip, 96 surface nodes) and one field configuration, so that they share
the compilation of the right-hand side (:func:`dynplate.dynamics.vector_field.flexible_rate`)."""

import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet
from dynplate.core.model import BeamModel
from dynplate.coupled.coupling import CoupledProblem
from dynplate.dynamics.vector_field import (
    EQUILIBRIUM_TOLERANCE,
    PICARD_RATE_LIMIT,
    SHAPE_RATE_TOLERANCE,
    FlexibleField,
    FlexibleState,
    flexible_rate,
    observe_flexible,
)

PLATELET = Platelet("graphene", 10.0)
TINY = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
SENSITIVITY_TOLERANCE = 1e-10  # tight enough for the finite-difference check below


# the paper's case (slip 8, rigidity 0.1) in the slow suite: 45 s of compilation for a second grid of
# the same check, kept out of the CI budget
@pytest.mark.parametrize(
    "slip_length, rigidity, phi", [(0.0, 1.0, 0.3), pytest.param(8.0, 0.1, 2.6, marks=pytest.mark.slow)]
)
def test_differenced_shape_rate_matches_the_forward_mode_one(slip_length, rigidity, phi):
    """The default shape rate (differences of the coupled map about its last input) against forward-mode
    derivatives: Omega is the same number (the equilibrium does not depend on how the rate is taken)
    and the rate agrees to the solve's tolerance: the error is the relative residual (at most
    SHAPE_RATE_TOLERANCE = 1e-3) times |(I - dG/dtheta)^-1| (about 1 where G contracts fast), plus the
    differences' own ~1e-5. Measured 1.05e-3 (no slip, rigidity 1) and 1.4e-4 (slip 8, rigidity 0.1)."""
    problem = CoupledProblem(PLATELET, TINY, BeamModel())
    state = problem.solve(
        rigidity, np.zeros(problem.grid.size), phi, find_phi=False, omega_slope=1.0, slip_length=slip_length
    )
    assert state.converged
    start = FlexibleState(jnp.asarray(phi), jnp.asarray(0.99 * state.theta))
    args = (jnp.asarray(slip_length), jnp.asarray(rigidity))
    differenced = flexible_rate(FlexibleField(problem.body), start, args)
    forward = flexible_rate(
        FlexibleField(problem.body, sensitivity_tolerance=SENSITIVITY_TOLERANCE, shape_rate="forward"), start, args
    )
    assert float(differenced.phi) == float(forward.phi)
    error = np.abs(np.asarray(differenced.theta - forward.theta)).max() / np.abs(forward.theta).max()
    print(f"shape rate, differences against forward mode: {error:.2e} relative")
    assert error < 2 * SHAPE_RATE_TOLERANCE


@pytest.mark.slow  # 38 s: finite differences of equilibria solved to 1e-13
def test_shape_rate_is_the_derivative_of_the_equilibrium_shape():
    problem = CoupledProblem(PLATELET, TINY, BeamModel())
    rigidity, phi = 0.3, 0.1
    field = FlexibleField(problem.body, sensitivity_tolerance=SENSITIVITY_TOLERANCE, shape_rate="forward")
    start = problem.solve(rigidity, np.zeros(problem.grid.size), phi, find_phi=False, omega_slope=1.0)
    rate = flexible_rate(
        field,
        FlexibleState(jnp.asarray(phi), jnp.asarray(start.theta)),
        (jnp.asarray(PLATELET.slip_length), jnp.asarray(rigidity)),
    )
    assert float(rate.phi) == pytest.approx(start.omega, abs=1e-10)
    # Five-point central differences of shapes converged to 1e-13, step 1e-3: truncation ~h^4 and
    # rounding ~1e-12 / h stay near 1e-11; measured agreement 4.3e-11 relative (5.9e-12 with slip 8).
    step = 1e-3
    shapes = {
        k: problem.solve(rigidity, start.theta, phi + k * step, find_phi=False, omega_slope=1.0, tolerance=1e-13).theta
        for k in (-2, -1, 1, 2)
    }
    derivative = (shapes[-2] - 8 * shapes[-1] + 8 * shapes[1] - shapes[2]) / (12 * step)
    finite_difference = derivative * start.omega
    np.testing.assert_allclose(rate.theta, finite_difference, atol=5e-10 * np.abs(finite_difference).max())


def test_newton_krylov_takes_over_where_the_fixed_point_fails():
    """No slip, rigidity 0.01, phi = 2.6 (compressional quadrant): from a start 10% off the equilibrium
    the fixed-point iteration contracts slower than the switch-over rate (it diverges here), yet the
    right-hand side returns the Omega of the Anderson-accelerated solve and a finite shape rate. (At
    rigidity 0.1, phi = 1.2, the case used before the beam was anchored at the centre, the fixed point
    now contracts by 0.05 per map.)"""
    problem = CoupledProblem(PLATELET, TINY, BeamModel())
    rigidity, phi = 0.01, 2.6
    state = problem.solve(rigidity, np.zeros(problem.grid.size), phi, find_phi=False, omega_slope=1.0)
    assert state.converged
    iterates = [0.9 * state.theta]
    for _ in range(4):
        iterates.append(problem.evaluate(iterates[-1], phi, rigidity)[0])
    changes = [np.abs(b - a).max() for a, b in zip(iterates[:-1], iterates[1:])]
    assert changes[-1] > PICARD_RATE_LIMIT * changes[-2]
    field = FlexibleField(problem.body)
    rate = flexible_rate(
        field, FlexibleState(jnp.asarray(phi), jnp.asarray(iterates[0])), (jnp.asarray(0.0), jnp.asarray(rigidity))
    )
    assert float(rate.phi) == pytest.approx(state.omega, abs=1e-8)
    assert np.all(np.isfinite(np.asarray(rate.theta)))


@pytest.mark.slow  # 25 s cold: a 640-node coupled problem compiled for this test alone
def test_equilibrium_tolerance_clears_the_rounding_floor_of_finer_grids():
    """640 surface nodes: the coupled map's output jitters by ~1e-10 in theta (rounding), so a tolerance
    below that would report no equilibrium at a converged state (it did, at 1e-11). The equilibrium of
    every right-hand side is the observation's (same tolerance, same solver)."""
    problem = CoupledProblem(Platelet("graphene", 10.0), Discretization(resolution=4, joint_levels=2), BeamModel())
    state = problem.solve(1.0, np.zeros(problem.grid.size), 0.29, find_phi=False, omega_slope=1.0)
    observed, omega, diagnostics = observe_flexible(
        FlexibleField(problem.body),
        FlexibleState(jnp.asarray(0.29), jnp.asarray(state.theta)),
        (jnp.asarray(0.0), jnp.asarray(1.0)),
    )
    assert float(omega) == pytest.approx(state.omega, abs=1e-9)
    assert np.all(np.isfinite(np.asarray(observed.theta)))
    assert float(diagnostics.residual) <= EQUILIBRIUM_TOLERANCE * (1 + np.abs(state.theta).max())


@pytest.mark.slow  # 18 s at the paper's case; every fast flexible test runs the accelerated iteration
def test_accelerated_fixed_point_is_the_tight_equilibrium_in_fewer_maps():
    """Slip 8, rigidity 0.1 (the paper's case) on 96 nodes, started 1% off the shape: the coupled map
    has one slowly contracting mode here, so the plain fixed point needs many maps; the Anderson-
    accelerated one stops in fewer, at the Omega of a solve 1e4 times tighter (to the equilibrium
    tolerance's 1e-9 relative in theta, on Omega of order 0.1). Measured: 5 maps against 18, Omega
    1.5e-11 off."""
    problem = CoupledProblem(Platelet("graphene", 10.0, slip_length=8.0), TINY, BeamModel())
    rigidity, phi = 0.1, 0.1
    tight = problem.solve(
        rigidity, np.zeros(problem.grid.size), phi, find_phi=False, omega_slope=1.0, tolerance=1e-13, max_iterations=200
    )
    assert tight.converged
    start = 0.99 * tight.theta
    observed, omega, diagnostics = observe_flexible(
        FlexibleField(problem.body),
        FlexibleState(jnp.asarray(phi), jnp.asarray(start)),
        (jnp.asarray(8.0), jnp.asarray(rigidity)),
    )
    assert float(diagnostics.newton) == 0.0
    assert float(omega) == pytest.approx(tight.omega, abs=1e-10)
    plain, theta = 0, start
    while True:
        new = problem.evaluate(theta, phi, rigidity)[0]
        plain += 1
        if np.abs(new - theta).max() <= EQUILIBRIUM_TOLERANCE * (1 + np.abs(new).max()) or plain == 100:
            break
        theta = new
    print(
        f"maps: accelerated {float(diagnostics.iterations):.0f}, plain {plain}; "
        f"Omega off the tight solve by {abs(float(omega) - tight.omega):.1e}"
    )
    assert float(diagnostics.iterations) < plain
