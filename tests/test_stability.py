"""Stability of flexible equilibria on the quasi-static manifold (issue 9, item 2: dynplate/coupled/stability.py)."""

import math

import numpy as np
import pytest

import dynplate as dp
from dynplate import BeamModel, Discretization, Platelet
from dynplate.coupled.branch import solve_state
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.stability import manifold_slope, search_states

COARSE = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)  # 96 surface nodes
PLATELET = Platelet("graphene", 10.0, slip_length=8.0)


@pytest.fixture(scope="module")
def setting():
    problem = CoupledProblem(PLATELET, COARSE, BeamModel())
    body = dp.assemble_rigid_body(PLATELET, COARSE)
    return problem, body.law(body.factor(PLATELET.slip_length))


def test_stiff_platelet_has_the_rigid_stable_and_unstable_states(setting):
    """Rigidity 1e3: the stable state at phi_c and the unstable one at pi - phi_c, with the rigid
    body's dOmega/dphi = -+0.75003 (shape sensitivity included; measured -0.750014 and +0.750040,
    differences of order 1/rigidity)."""
    problem, law = setting
    flat = np.zeros(problem.grid.size)
    stable = solve_state(problem, 1e3, flat, law.aligned_angle, law.slope_at_aligned_angle)
    unstable = solve_state(problem, 1e3, flat, math.pi - law.aligned_angle, -law.slope_at_aligned_angle)
    assert stable.phi == pytest.approx(law.aligned_angle, abs=1e-4)
    assert unstable.phi == pytest.approx(math.pi - law.aligned_angle, abs=1e-4)
    assert manifold_slope(problem, stable) == pytest.approx(law.slope_at_aligned_angle, abs=1e-4)
    assert manifold_slope(problem, unstable) == pytest.approx(-law.slope_at_aligned_angle, abs=1e-4)


@pytest.mark.slow  # Newton-Krylov from far starts: about 40 s
def test_low_rigidity_state_is_stable_and_the_search_finds_nothing_spurious(setting):
    """Rigidity 0.003: the state reached from the flat shape at the rigid phi_c is stable (measured
    slope -0.5625); starts far from it (the shape x4 at phi0 = 1.2, where Newton-Krylov once stalled on
    a tiny correction with Omega = -1.09 and called it converged) give no other state."""
    problem, law = setting
    state = solve_state(problem, 3e-3, np.zeros(problem.grid.size), law.aligned_angle, law.slope_at_aligned_angle)
    assert state is not None and state.deflection < -0.07
    slope = manifold_slope(problem, state)
    assert -0.7 < slope < -0.4
    others = search_states(
        problem,
        3e-3,
        [(4.0 * state.theta, 1.2, "x4 at 1.2"), (state.theta, state.phi + 0.01, "near")],
        law.slope_at_aligned_angle,
        [state],
    )
    assert others == []
