"""Health of every solve (issue 10, item 4 and check d): the BIM's residual, condition estimate and the
rounding error of Omega, and the coupled equilibrium's residual and Jacobian singular value."""

import json

import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.cli import main
from dynplate.core.model import BeamModel
from dynplate.core.scene import scene_from_dict
from dynplate.coupled.coupled_health import coupled_health
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.extended_system import extended_jacobian
from integrators import simulate

TINY = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
COARSE = Discretization(resolution=3, joint_levels=1)


def true_omega_rounding_error(body, slip_length: float) -> tuple[float, np.ndarray]:
    """|Omega_E1 (float64 solve) - Omega_E1 refined once with residuals in extended precision| (x86
    long double: 64-bit mantissa), and the odd system's matrix."""
    matrix = np.asarray(body.systems.odd.at(slip_length))
    flow = np.array([[0.0, 0.5], [0.5, 0.0]])
    rhs = np.concatenate([-(np.asarray(body.surface.nodes[body.symmetry.region]) @ flow.T).reshape(-1), [0.0]])
    solution = np.linalg.solve(matrix, rhs)
    residual = rhs.astype(np.longdouble) - matrix.astype(np.longdouble) @ solution.astype(np.longdouble)
    return abs(np.linalg.solve(matrix, residual.astype(float))[-1]), matrix


@pytest.mark.parametrize("aspect, slip, ordinary", [(10.0, 0.0, True), (1000.0, 1e-3, True), (10.0, 1e8, False)])
def test_rounding_estimate_follows_the_true_rounding_error_of_omega(aspect, slip, ordinary):
    """Measured (default grid): true 8e-17 / 1e-16 / 5.8e-10 against estimates (x8 safety) 1.1e-15 /
    9e-16 / 1.3e-7. The estimate must bound the true error, stay within 1e3 of it where rounding
    matters, and report 1e-16-level errors where it does not; the condition estimate is a lower bound
    of kappa_1 within a factor 3 (Hager)."""
    body = assemble_rigid_body(Platelet("graphene", aspect, slip_length=slip), COARSE, with_slip=True)
    health = body.health(body.factor(slip), slip)
    true_error, matrix = true_omega_rounding_error(body, slip)
    estimate = float(health.rounding_error)
    assert true_error <= estimate
    if ordinary:
        assert estimate < 1e-14
    else:
        assert true_error > 1e-11 and estimate < 1e3 * true_error
    kappa = np.linalg.cond(matrix, 1)
    assert kappa / 3 <= float(health.condition_estimate) <= kappa * (1 + 1e-8)
    assert float(health.residual) < 1e-15


def test_full_and_folded_systems_both_report_a_healthy_solve():
    platelet = Platelet("graphene", 10.0, slip_length=0.05)
    folded = assemble_rigid_body(platelet, TINY)
    full = assemble_rigid_body(platelet, TINY, symmetric=False)
    a, b = folded.health(folded.factor(0.05), 0.05), full.health(full.factor(0.05), 0.05)
    assert float(a.rounding_error) < 1e-14 and float(b.rounding_error) < 1e-14
    assert float(a.residual) < 1e-15 and float(b.residual) < 1e-15


def run_json(capsys, argv):
    code = main(argv)
    return code, json.loads(capsys.readouterr().out)


def test_ill_conditioned_omega_reports_a_warning_not_a_silent_answer(capsys):
    """Check d: at slip 1e8 the slip term outweighs the single layer by 1e8 and Omega keeps about 8
    digits; asking for more gets a warning in the JSON. An ordinary case has none."""
    common = [
        "omega",
        "--shape",
        "graphene",
        "--aspect-ratio",
        "10",
        "--phi",
        "0",
        "--resolution",
        "3",
        "--joint-levels",
        "1",
        "--json",
    ]
    code, record = run_json(capsys, common + ["--slip-length", "1e8"])
    assert code == 0 and record["warnings"] and "ill-conditioned" in record["warnings"][0]
    assert record["rounding_error_estimate"] > 1e-10 and record["condition_estimate"] > 1e12
    code, record = run_json(capsys, common + ["--slip-length", "0.05"])
    assert code == 0 and record["warnings"] == [] and record["rounding_error_estimate"] < 1e-14
    assert record["solve_residual"] < 1e-15


def test_critical_slip_reports_the_rounding_error_of_lambda_c(capsys):
    code, record = run_json(
        capsys, ["critical-slip", "--aspect-ratio", "10", "--resolution", "3", "--joint-levels", "1", "--json"]
    )
    assert code == 0 and record["warnings"] == [] and 0.0 < record["rounding_error_estimate"] < 1e-12


def test_trajectory_file_records_the_solve_health(tmp_path):
    scene = scene_from_dict(
        {
            "platelet": {"shape": "ellipse", "aspect_ratio": 3.0, "slip_length": 0.0},
            "run": {"t_end": 1.0},
            "numerics": {"resolution": 2},
        }
    )
    attributes = simulate(scene, tmp_path / "health.h5").attributes
    assert attributes["solve_residual"] < 1e-15 and attributes["rounding_error_estimate"] < 1e-14
    assert attributes["condition_estimate"] > 1.0 and json.loads(attributes["warnings"]) == []


def dense_smallest_singular_value(problem, rigidity, theta, phi):
    m = problem.grid.size
    x = jnp.concatenate([jnp.asarray(theta), jnp.array([phi, -np.log(rigidity)])])
    pinned = jnp.zeros(m + 2).at[-1].set(1.0)
    jacobian = np.asarray(
        extended_jacobian(problem.body, x, x, pinned, jnp.asarray(problem.platelet.slip_length), jnp.asarray(1.0), True)
    )[: m + 1, : m + 1]
    return np.linalg.svd(jacobian, compute_uv=False)[-1]


@pytest.mark.slow  # 28 s: the dense Jacobian compiles M + 2 forward derivatives
def test_coupled_singular_value_estimate_bounds_the_dense_one():
    """The Arnoldi estimate is an upper bound of the smallest singular value of d(G - theta, Omega) /
    d(theta, phi), exact once the steps span the space (17 here); measured at the paper case with
    rigidity 0.1: 0.41436 from 10 steps (forward differences; forward-mode derivatives gave the same to
    1.7e-7), 0.39134 from 17, the dense value to 3.5e-9. (At the phi = 0 fold it falls to 4.9e-5, dense
    3.7e-5: slow test in test_coupling.py.)"""
    problem = CoupledProblem(Platelet("graphene", 10.0, slip_length=0.8), TINY, BeamModel())
    state = problem.solve(0.1, np.zeros(problem.grid.size), 0.27, find_phi=True, omega_slope=-0.6, tolerance=1e-12)
    assert state.converged
    dense = dense_smallest_singular_value(problem, 0.1, state.theta, state.phi)
    estimate = coupled_health(problem, 0.1, state.theta, state.phi)
    exact = coupled_health(problem, 0.1, state.theta, state.phi, steps=problem.grid.size + 1)
    assert dense * (1 - 1e-8) <= estimate.jacobian_singular_value <= 2 * dense
    assert exact.jacobian_singular_value == pytest.approx(dense, rel=1e-6)
    assert estimate.warnings == [] and max(estimate.fixed_point_residual, estimate.omega_residual) < 1e-10
    assert coupled_health(problem, 0.1, state.theta + 1e-3, state.phi, tolerance=1e-8).warnings
