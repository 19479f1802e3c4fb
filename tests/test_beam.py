"""Beam: exactness on the polynomial load of paper Eq. (14) (check a), the half-body balance of every
model variant, and the one-way deflection of the paper's case (check c, first part)."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import quad

from dynplate import BeamModel, Discretization, Platelet, assemble_rigid_body
from dynplate.elastic.beam import half_body_balance, solve_beam
from dynplate.elastic.beam_grid import beam_grid
from dynplate.elastic.deformation import end_state
from dynplate.elastic.loads import Loads, beam_loads
from dynplate.geometry import build_shape

A1, A2, A3 = 0.47, 0.005, -0.01  # paper Fig. 3


def polynomial_solution(length):
    """theta''' = c s^3 + a3 s, theta even, theta(0) = 0, theta'(-L) = a1, theta''(-L) = a2 (Eq. 14):
    theta = c s^6/120 + a3 s^4/24 + k s^2/2, with c and k from the two end conditions."""
    s = -length
    matrix = np.array([[s**5 / 20, s], [s**4 / 4, 1.0]])
    c, k = np.linalg.solve(matrix, [A1 - A3 * s**3 / 6, A2 - A3 * s**2 / 2])
    return lambda x: c * x**6 / 120 + A3 * x**4 / 24 + k * x**2 / 2, c


def polynomial_loads(grid, c):
    s = jnp.asarray(grid.s)
    zero = jnp.zeros_like(s)
    # B = 1, no tension, no torque density: B theta''' = -g_n, B theta'(-L) = T_E, B theta''(-L) = -F_E,n.
    return Loads(
        normal=-(c * s**3 + A3 * s),
        tangential=zero,
        torque_density=zero,
        torque_density_slope=zero,
        torque_density_at_edge=jnp.asarray(0.0),
        edge_force_s=jnp.asarray(0.0),
        edge_force_n=jnp.asarray(-A2),
        edge_torque=jnp.asarray(A1),
    )


@pytest.mark.parametrize("resolution", [2, 6])
def test_polynomial_load_is_solved_exactly(resolution):
    """Spectral elements integrate the degree-6 solution exactly: error at rounding for any grid
    (the paper's second-order scheme needs Delta s ~ 1e-3 for 1e-6)."""
    grid = beam_grid(build_shape(Platelet("graphene", 10.0), Discretization(resolution=resolution)))
    exact, c = polynomial_solution(grid.slender_half_length)
    solution = solve_beam(grid, polynomial_loads(grid, c), jnp.asarray(1.0), BeamModel(tension=False))
    np.testing.assert_allclose(solution.theta, exact(grid.s), atol=1e-14)
    theta_end = float(grid.left_end @ solution.theta)
    assert theta_end == pytest.approx(exact(-grid.slender_half_length), abs=1e-14)


def test_smooth_load_converges_spectrally():
    """A non-polynomial load: theta''' = sin 3s with theta'(-L) = theta''(-L) = 0 and theta(0) = 0.
    The error of theta(-L) falls faster than any power of the panel size (6 nodes per panel here)."""
    errors = []
    for resolution in (2, 3, 4):
        grid = beam_grid(
            build_shape(Platelet("graphene", 10.0), Discretization(resolution, nodes_per_panel=6, joint_levels=0))
        )
        s = jnp.asarray(grid.s)
        length = grid.slender_half_length
        zero = jnp.zeros_like(s)
        loads = Loads(
            -jnp.sin(3 * s), zero, zero, zero, jnp.asarray(0.0), jnp.asarray(0.0), jnp.asarray(0.0), jnp.asarray(0.0)
        )
        theta = solve_beam(grid, loads, jnp.asarray(1.0), BeamModel(tension=False)).theta

        def slope(x):
            return (np.cos(3 * length) * (x + length) - (np.sin(3 * x) + np.sin(3 * length)) / 3) / 3

        exact_end = -quad(slope, -length, 0.0, epsabs=1e-14, epsrel=1e-14)[0]
        errors.append(abs(float(grid.left_end @ theta) - exact_end))
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-9


@pytest.fixture(scope="module")
def paper_case():
    """a/b = 10, lambda-tilde = 8, n = 1: rigid flat body at its phi_c, loads from the BIM."""
    platelet = Platelet("graphene", 10.0, slip_length=8.0)
    body = assemble_rigid_body(platelet, Discretization(resolution=4, joint_levels=2))
    factorization = body.factor(platelet.slip_length)
    motion = body.free_motion(factorization, body.law(factorization).aligned_angle)
    grid = beam_grid(body.shape)
    return grid, beam_loads(grid, body.surface, motion.traction, jnp.zeros(grid.size))


@pytest.mark.parametrize("rigidity", [10.0, 0.1, 0.001])
def test_full_model_leaves_only_the_edge_shear_misfit_unbalanced(paper_case, rigidity):
    """The full model imposes M(0) = 0 (theta'(0) = 0, point symmetry) in place of the edge shear
    condition B theta''(-L) = q(-L) - F_E,n, which holds only where the loads balance the half body's
    torque on the solved shape (at the coupled fixed point; test_coupling). Here the rigid flat body's
    loads are placed on a bent shape, so the misfit e = edge_residual is nonzero, and it is the only
    load left unbalanced: the half-body residuals are the force e n(-L) and its moment (measured to
    1e-4 relative, the polynomial representation of theta'' at the edge). Shooting from the edge
    instead amplifies any such misfit by ~exp(L sqrt(l / B)) toward the centre (1e4 at rigidity 0.008)."""
    grid, loads = paper_case
    solution = solve_beam(grid, loads, jnp.asarray(rigidity), BeamModel())
    force, torque = half_body_balance(grid, loads, solution, jnp.asarray(rigidity))
    assert bool(solution.converged)
    assert abs(float(jnp.asarray(grid.right_end) @ solution.slope)) < 1e-12
    x0_end, theta_end = (np.asarray(v) for v in end_state(grid, solution.theta))
    misfit = float(solution.edge_residual) * np.array([np.sin(theta_end), np.cos(theta_end)])
    assert abs(float(solution.edge_residual)) > 1e-4
    np.testing.assert_allclose(np.asarray(force), misfit, rtol=1e-3, atol=1e-12)
    moment = x0_end[0] * misfit[1] - x0_end[1] * misfit[0]
    assert float(torque) == pytest.approx(moment, rel=1e-3)


@pytest.mark.parametrize(
    ("model", "broken"),
    [
        (BeamModel(tension=False), "force"),
        (BeamModel(torque_density=False), "torque"),
        (BeamModel(boundary="free"), "both"),
    ],
)
def test_each_variant_reports_the_load_it_neglects(paper_case, model, broken):
    grid, loads = paper_case
    solution = solve_beam(grid, loads, jnp.asarray(1.0), model)
    force, torque = half_body_balance(grid, loads, solution, jnp.asarray(1.0))
    force_error, torque_error = float(jnp.abs(force).max()), abs(float(torque))
    if broken in ("force", "both"):
        assert force_error > 1e-3
    if broken in ("torque", "both"):
        assert torque_error > 1e-3
    if broken == "torque":
        # dropping q leaves exactly int q ds unbalanced
        assert torque_error == pytest.approx(abs(float(jnp.asarray(grid.weights) @ loads.torque_density)), rel=1e-8)


def test_one_way_edge_rotation_matches_the_paper(paper_case):
    """Rigid flat load at phi_c (paper Sec. IV B): |sigma theta(-L)| = 0.024 in the paper."""
    grid, loads = paper_case
    solution = solve_beam(grid, loads, jnp.asarray(10.0), BeamModel(tension=False))
    value = abs(10.0 * float(grid.left_end @ solution.theta))
    assert value == pytest.approx(0.024, rel=0.05)  # measured 0.02313 (3.6% below)


def test_printed_signs_break_both_balances(paper_case):
    """The paper's printed signs (Eqs. 9-10) balance neither the force nor the torque on the half body
    (measured residuals 1.8 and 0.74 against loads of size ~1); ours balance both (test above)."""
    grid, loads = paper_case
    solution = solve_beam(grid, loads, jnp.asarray(1.0), BeamModel(equations="printed"))
    force, torque = half_body_balance(grid, loads, solution, jnp.asarray(1.0))
    assert float(jnp.linalg.norm(force)) > 0.5 and abs(float(torque)) > 0.5


def test_unloaded_ends_break_the_balance_by_the_edge_loads_only(paper_case):
    """Dropping the edge pieces' loads (but keeping V(-L) = 0) leaves exactly F_E and T_E unbalanced:
    the force residual is F_E(-L) and the torque residual its moment about the centre,
    T_E + x0(-L) x F_E, both placed on the solved shape."""
    grid, loads = paper_case
    solution = solve_beam(grid, loads, jnp.asarray(1.0), BeamModel(boundary="unloaded"))
    force, torque = half_body_balance(grid, loads, solution, jnp.asarray(1.0))
    x0_end, theta_end = (np.asarray(v) for v in end_state(grid, solution.theta))
    tangent = np.array([np.cos(theta_end), -np.sin(theta_end)])
    normal = np.array([np.sin(theta_end), np.cos(theta_end)])
    edge_force = float(loads.edge_force_s) * tangent + float(loads.edge_force_n) * normal
    edge_moment = float(loads.edge_torque) + x0_end[0] * edge_force[1] - x0_end[1] * edge_force[0]
    np.testing.assert_allclose(np.asarray(force), edge_force, atol=1e-10)
    assert float(torque) == pytest.approx(edge_moment, abs=1e-10)


def test_reversed_torque_density_misbalances_the_torque_by_twice_its_integral(paper_case):
    """The sign experiment (q reversed alone): the force still balances, the torque is off by exactly
    2 int q ds (the beam balances -q where the fluid applies +q)."""
    grid, loads = paper_case
    solution = solve_beam(grid, loads, jnp.asarray(1.0), BeamModel(equations="reversed_torque_density"))
    force, torque = half_body_balance(grid, loads, solution, jnp.asarray(1.0))
    integral = float(jnp.asarray(grid.weights) @ loads.torque_density)
    assert float(jnp.abs(force).max()) < 3e-10
    assert float(torque) == pytest.approx(2 * integral, rel=1e-8)
