"""Coupled fluid-structure equilibrium: rigid limit (check b), exact balance at the fixed point,
branch tracking in rigidity and the equilibrium command."""

import json
import math

import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import BeamModel, Discretization, Platelet, assemble_rigid_body
from dynplate.cli import main
from dynplate.core.validation import ParameterError
from dynplate.coupled.branch import track_branch
from dynplate.coupled.coupling import COUPLING_OK, CoupledProblem, CoupledState
from dynplate.elastic.beam import half_body_balance, solve_beam
from dynplate.elastic.deformation import deformed_surface
from dynplate.elastic.loads import beam_loads

COARSE = Discretization(resolution=3, joint_levels=1)
PLATELET = Platelet("graphene", 10.0, slip_length=8.0)


@pytest.fixture(scope="module")
def problem():
    body = assemble_rigid_body(PLATELET, COARSE)
    law = body.law(body.factor(PLATELET.slip_length))
    return CoupledProblem(PLATELET, COARSE, BeamModel()), law.aligned_angle, law.slope_at_aligned_angle


def test_rigid_limit_deflection_falls_like_one_over_rigidity(problem):
    coupled, rigid_phi, slope = problem
    states = [
        coupled.solve(rigidity, np.zeros(coupled.grid.size), rigid_phi, find_phi=True, omega_slope=slope)
        for rigidity in (1e2, 1e3, 1e4)
    ]
    assert all(state.converged for state in states)
    scaled = np.array([state.rigidity * state.deflection for state in states])
    angle_shift = np.array([state.rigidity * (state.phi - rigid_phi) for state in states])
    # rigidity * n0(-1) and rigidity * (phi_c - phi_rigid) tend to fixed values: successive changes
    # shrink tenfold per decade (first-order corrections in 1/rigidity).
    for series in (scaled, angle_shift):
        assert abs(series[2] - series[1]) < 0.2 * abs(series[1] - series[0])
    # rigidity * theta collapses onto one profile (paper Fig. 6b)
    profiles = [state.rigidity * state.theta for state in states]
    assert np.abs(profiles[2] - profiles[1]).max() < 0.2 * np.abs(profiles[1] - profiles[0]).max()


def test_fixed_point_balances_the_half_body(problem):
    coupled, rigid_phi, slope = problem
    state = coupled.solve(0.3, np.zeros(coupled.grid.size), rigid_phi, find_phi=True, omega_slope=slope)
    assert state.converged and abs(state.omega) < 1e-10
    # Recompute loads on the converged shape: the beam returns the same shape and balances exactly.
    body = assemble_rigid_body(PLATELET, COARSE)
    surface = deformed_surface(body.shape, coupled.grid, jnp.asarray(state.theta))
    from dynplate.stokes.assembly import assemble_operators
    from dynplate.stokes.solve import factorize, mobility_matrix, shear_gradient_in_body_frame, solve_mobility

    operators = assemble_operators(surface)
    motion = solve_mobility(
        surface,
        factorize(mobility_matrix(surface, operators, PLATELET.slip_length, slip=True)),
        shear_gradient_in_body_frame(state.phi),
    )
    loads = beam_loads(coupled.grid, surface, motion.traction, jnp.asarray(state.theta))
    solution = solve_beam(coupled.grid, loads, jnp.asarray(0.3), BeamModel())
    np.testing.assert_allclose(solution.theta, state.theta, atol=1e-9)
    force, torque = half_body_balance(coupled.grid, loads, solution, jnp.asarray(0.3))
    assert float(jnp.abs(force).max()) < 1e-8 and abs(float(torque)) < 1e-8
    assert abs(float(solution.edge_residual)) < 1e-8  # the edge shear condition holds there too


def test_branch_reaches_the_requested_rigidities(problem):
    """The tracked branch passes every requested rigidity, and the state there is the coupled solution
    at that rigidity (the same as a direct solve from the flat shape, where that converges)."""
    coupled, rigid_phi, slope = problem
    branch = track_branch(coupled, [2.0, 1.0], rigid_phi, slope)
    assert branch.reached and branch.status == "reached" and branch.fold is None
    assert [stop.rigidity for stop in branch.stops] == [2.0, 1.0]
    direct = coupled.solve(1.0, np.zeros(coupled.grid.size), rigid_phi, find_phi=True, omega_slope=slope)
    assert direct.converged
    assert branch.final.phi == pytest.approx(direct.phi, abs=1e-9)
    np.testing.assert_allclose(branch.final.theta, direct.theta, atol=1e-9)
    rigidities = [point.rigidity for point in branch.points]
    arclengths = [point.arclength for point in branch.points]
    assert rigidities[0] == 10.0 and np.all(np.diff(rigidities) < 0) and np.all(np.diff(arclengths) > 0)
    deflections = [abs(stop.deflection) for stop in branch.stops]
    assert deflections[0] < deflections[1]


def test_equilibrium_command(tmp_path, capsys):
    scene = tmp_path / "flex.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 8.0\n'
        "rigidity = 3.0\n[run]\nt_end = 1.0\n[numerics]\nresolution = 3\njoint_levels = 1\n"
    )
    assert main(["equilibrium", str(scene), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["converged"] is True and record["phi_c"] < record["rigid_phi_c"]
    assert record["deflection"] < 0 and record["branch_status"] == "reached"
    assert record["branch"][0]["rigidity"] == 10.0 and "fold_rigidity" not in record
    assert record["branch_tracked_on"] == {"resolution": 2, "nodes_per_panel": 8, "joint_levels": 0}
    assert main(["equilibrium", str(scene), "--set", "platelet.slip_length=0.01", "--json"]) == 1
    assert "tumbles" in json.loads(capsys.readouterr().out)["status"]


def test_flexible_critical_slip_tends_to_rigid_and_grows_with_flexibility(capsys):
    """Fig. 9(a): lambda_c(rigidity) -> the rigid value as rigidity grows, and increases as the
    platelet softens (paper: slowly). Measured at a/b = 10: +0.6% at rigidity 0.1."""
    from dynplate.coupled.critical_slip import flexible_critical_slip_length
    from dynplate.stokes.critical_slip import critical_slip_length

    tiny = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    platelet = Platelet("graphene", 10.0)
    rigid = critical_slip_length(platelet, tiny).slip_length
    stiff = flexible_critical_slip_length(platelet, 1e3, tiny)
    soft = flexible_critical_slip_length(platelet, 0.1, tiny)
    assert stiff.converged and soft.converged
    assert stiff.slip_length == pytest.approx(rigid, rel=1e-5)
    assert soft.slip_length > stiff.slip_length * 1.001
    assert main(["critical-slip", "--aspect-ratio", "10", "--rigidity", "-1"]) == 2
    assert "rigidity" in capsys.readouterr().err


@pytest.mark.slow  # 41 s; make test keeps the period's quadrature check near the critical slip
def test_period_command_tends_to_the_rigid_period(tmp_path, capsys):
    """A stiff platelet's quasi-static period is the rigid 4 pi / sqrt(1 - B^2): the quadrature is
    refined from 48 angles to its tolerance 1e-8 (192 used), and flexibility at rigidity 1e4 moves the
    period by 1.8e-10 (measured); a rigid scene is refused before any work."""
    scene = tmp_path / "stiff.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 0.0\n'
        "rigidity = 1e4\n[run]\nt_end = 1.0\n[numerics]\nresolution = 2\njoint_levels = 0\n"
        "nodes_per_panel = 8\n"
    )
    assert main(["period", str(scene), "--points", "48", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    body = assemble_rigid_body(Platelet("graphene", 10.0), Discretization(2, 8, 0))
    assert record["converged"] and record["error_estimate"] <= 1e-8
    assert record["period"] == pytest.approx(body.law(body.factor(0.0)).period, rel=2e-9)
    assert main(["period", str(scene), "--set", "platelet.rigidity=inf"]) == 2


def test_phi_update_is_a_newton_step(problem):
    """The joint solve moves phi by -Omega / slope with the slope's sign (at a stable root slope < 0).
    The step with the sign dropped (phi - Omega / |slope|, the code before the fix) doubles the error
    of phi at each iteration; Anderson mixing still rescues it, but it takes more maps (measured at
    rigidity 0.3 from phi_c + 0.05: 9 against 11)."""
    coupled, rigid_phi, slope = problem
    assert slope < 0
    start = np.zeros(coupled.grid.size)
    newton = coupled.solve(0.3, start, rigid_phi + 0.05, find_phi=True, omega_slope=slope)
    anti_newton = coupled.solve(0.3, start, rigid_phi + 0.05, find_phi=True, omega_slope=-slope)
    assert newton.converged and anti_newton.converged
    assert newton.phi == pytest.approx(anti_newton.phi, abs=1e-9)
    assert newton.iterations < anti_newton.iterations
    with pytest.raises(ValueError, match="omega_slope"):
        coupled.solve(0.3, start, rigid_phi, find_phi=True, omega_slope=0.0)


class _Folding:
    """A stand-in coupled problem with a known fold: one beam node, the fixed point of
    theta -> theta + c (mu_f - mu - theta^2) (mu = ln 1/rigidity), so the branch theta = sqrt(mu_f - mu)
    started at rigidity 10 turns back at rigidity exp(-mu_f)."""

    fold_mu = 1.0
    grid = type("Grid", (), {"size": 1})()

    def evaluate(self, theta, phi, rigidity, slip_length=None):
        return theta + 0.3 * (self.fold_mu + math.log(rigidity) - theta**2), 0.0, COUPLING_OK

    def deflection(self, theta):
        return float(theta[0])

    def solve(self, rigidity, theta, phi, **options):
        root = math.sqrt(self.fold_mu + math.log(rigidity))
        return CoupledState(rigidity, np.array([root]), phi, 0.0, root, True, 1, 0.0, "converged")


def test_branch_tracking_locates_a_fold_and_refuses_past_it():
    """A requested rigidity beyond the fold is not reached; the fold is found where it is (to 1e-6
    relative, the issue asks 1e-3) and the branch's points all solve the equations."""
    stand_in = _Folding()
    branch = track_branch(stand_in, [0.1], 0.0, 1.0, find_phi=False)
    assert not branch.reached and branch.status == "folded" and branch.final is None
    assert branch.fold.rigidity == pytest.approx(math.exp(-stand_in.fold_mu), rel=1e-6)
    assert "folds at rigidity" in branch.message
    for point in branch.points:
        assert point.theta[0] ** 2 == pytest.approx(stand_in.fold_mu - point.mu, abs=1e-8)
    for bad in ([], [0.0], [float("nan")]):
        with pytest.raises(ParameterError, match="stop_rigidities"):
            track_branch(stand_in, bad, 0.0, 1.0, find_phi=False)
    # Steps that land far from their prediction are refused: the accepted ones never jump.
    assert all(abs(b.theta[0] - a.theta[0]) < 0.6 for a, b in zip(branch.points, branch.points[1:]))


@pytest.fixture
def fresh_compilations():
    """Tests that patch a traced module constant must not meet (or leave) a cached compilation."""
    import jax

    jax.clear_caches()
    yield
    jax.clear_caches()


@pytest.mark.slow  # 28 s: caches cleared, so the coupled map and the CLI run compile afresh
def test_unresolved_quadrature_has_its_own_status_and_exits_1(tmp_path, capsys, monkeypatch, fresh_compilations):
    """With every value finite, a near-field margin below FAR_FIELD_MARGIN (forced here by raising the
    threshold) is reported as such, not as a non-finite solution, and `dynplate simulate` exits 1
    (a computation failure), not 2 (bad input)."""
    import dynplate.coupled.coupling as coupling

    monkeypatch.setattr(coupling, "FAR_FIELD_MARGIN", 1e9)
    problem = CoupledProblem(PLATELET, Discretization(resolution=2, joint_levels=0, nodes_per_panel=8), BeamModel())
    theta, omega, status = problem.evaluate(np.zeros(problem.grid.size), 0.3, 1.0)
    assert status == coupling.QUADRATURE_UNRESOLVED and np.isfinite(omega) and np.all(np.isfinite(theta))
    state = problem.solve(1.0, np.zeros(problem.grid.size), 0.3, find_phi=False, omega_slope=1.0)
    assert not state.converged and "near-field margin" in state.status
    scene = tmp_path / "flex.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 8.0\n'
        "rigidity = 1.0\n[run]\nt_end = 1.0\n[numerics]\nresolution = 2\njoint_levels = 0\n"
        "nodes_per_panel = 8\n"
    )
    assert main(["simulate", str(scene), "-o", str(tmp_path / "out.h5"), "--json"]) == 1
    captured = capsys.readouterr()
    assert "near-field margin" in captured.err
    assert json.loads(captured.out)["outcome"] == "failed"


@pytest.mark.parametrize("slip_length", [pytest.param(0.0, marks=pytest.mark.slow), 8.0])
def test_half_turn_folded_coupled_map_equals_the_full_one(slip_length):
    """The coupled map on the left half (the bent body's symmetry x -> -x) against the whole system:
    Omega to 1e-12, the new shape to 1e-9 (measured 5e-16 and 6e-11 at 640 nodes; rounding that the
    beam amplifies without slip), and the joint equilibrium's deflection to 1e-10."""
    platelet = Platelet("graphene", 10.0, slip_length=slip_length)
    tiny = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    full = CoupledProblem(platelet, tiny, BeamModel(), symmetric=False)
    half = CoupledProblem(platelet, tiny, BeamModel())
    theta = 0.05 * np.asarray(full.grid.s) ** 2
    (theta_full, omega_full, status_full), (theta_half, omega_half, status_half) = (
        problem.evaluate(theta, 0.3, 0.3) for problem in (full, half)
    )
    assert status_full == status_half == 0
    assert omega_half == pytest.approx(omega_full, abs=1e-12)
    np.testing.assert_allclose(theta_half, theta_full, atol=1e-9)
    if slip_length > 0:
        states = [
            problem.solve(0.3, np.zeros(problem.grid.size), 0.3, find_phi=True, omega_slope=-0.7)
            for problem in (full, half)
        ]
        assert all(state.converged for state in states)
        assert states[1].deflection == pytest.approx(states[0].deflection, abs=1e-10)
        assert states[1].phi == pytest.approx(states[0].phi, abs=1e-10)


@pytest.mark.slow  # 7 min (measured with the cores shared): two branches from rigidity 10 to 0.01
def test_branch_to_low_rigidity_is_continuous_and_independent_of_the_step():
    """Check a of the low-rigidity issue at the paper case (a/b 10, slip 8; resolution 3, joint_levels 1):
    from rigidity 10 to 0.01 the branch never jumps (n0(-1) stays negative and grows in size, phi_c
    falls, both monotone along the branch: the fixed-ladder continuation jumped to n0(-1) = +0.51 at
    resolution 4), and halving the largest allowed step changes no reported state beyond the
    equilibrium tolerance."""
    discretization = Discretization(resolution=3, joint_levels=1)
    body = assemble_rigid_body(PLATELET, discretization)
    law = body.law(body.factor(PLATELET.slip_length))
    coupled = CoupledProblem(PLATELET, discretization, BeamModel())
    stops = [0.1, 0.03, 0.01]
    branches = [
        track_branch(coupled, stops, law.aligned_angle, law.slope_at_aligned_angle, max_step=max_step)
        for max_step in (0.5, 0.25)
    ]
    for branch in branches:
        assert branch.reached, branch.message
        deflections = np.array([point.deflection for point in branch.points])
        angles = np.array([point.phi for point in branch.points])
        assert np.all(deflections < 0) and np.all(np.diff(deflections) < 0) and np.all(np.diff(angles) < 0)
    for coarse, fine in zip(*(branch.stops for branch in branches)):
        assert coarse.rigidity == fine.rigidity
        assert coarse.phi == pytest.approx(fine.phi, abs=1e-9)
        assert coarse.deflection == pytest.approx(fine.deflection, abs=1e-9)
    assert branches[0].stops[-1].deflection == pytest.approx(-0.0768, abs=1e-3)


@pytest.mark.slow  # about 40 s
def test_fixed_orientation_branch_folds_where_its_jacobian_is_singular():
    """Check b: the quasi-static shape at phi = 0 of a/b = 10 at the rigid critical slip (the branch the
    flexible lambda_c needs) turns back at rigidity 0.0395 (0.0394966 here; 0.0395011 at resolution 3,
    joint_levels 1). There the Jacobian dG/dtheta - I of the coupled equations is singular (its smallest
    singular value falls from 1 at rigidity 10 to ~3e-6, and its determinant changes sign between the
    points on either side), and the points on both sides satisfy the coupled equations."""
    from dynplate.coupled.coupled_health import coupled_health
    from dynplate.coupled.extended_system import extended_jacobian
    from dynplate.stokes.critical_slip import critical_slip_length

    tiny = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    slip = critical_slip_length(Platelet("graphene", 10.0), tiny).slip_length
    coupled = CoupledProblem(Platelet("graphene", 10.0, slip_length=slip), tiny, BeamModel())
    branch = track_branch(coupled, [0.01], 0.0, 1.0, find_phi=False)
    assert branch.status == "folded" and not branch.reached
    assert branch.fold.rigidity == pytest.approx(0.0394966, rel=1e-4)
    m = coupled.grid.size
    pinned = jnp.zeros(m + 2).at[-1].set(1.0)

    def jacobian(point):
        x = jnp.concatenate([jnp.asarray(point.theta), jnp.array([point.phi, point.mu])])
        return np.asarray(extended_jacobian(coupled.body, x, x, pinned, jnp.asarray(slip), jnp.asarray(1.0), False))[
            :m, :m
        ]

    def smallest_singular_value(point):
        return np.linalg.svd(jacobian(point), compute_uv=False)[-1]

    assert smallest_singular_value(branch.points[0]) > 0.5
    assert smallest_singular_value(branch.fold) < 1e-4
    # The health report's Arnoldi estimate sees the fold (measured 4.9e-5 against the dense 3.7e-5).
    health = coupled_health(coupled, branch.fold.rigidity, branch.fold.theta, 0.0, find_phi=False, slip_length=slip)
    assert smallest_singular_value(branch.fold) <= health.jacobian_singular_value < 1e-4
    assert any("near-singular" in warning for warning in health.warnings)
    assert (
        coupled_health(
            coupled, branch.points[0].rigidity, branch.points[0].theta, 0.0, find_phi=False, slip_length=slip
        ).warnings
        == []
    )
    before, after = branch.points[-3], branch.points[-1]
    assert before.mu < branch.fold.mu and after.mu < branch.fold.mu and after.deflection > before.deflection
    assert np.sign(np.linalg.det(jacobian(before))) != np.sign(np.linalg.det(jacobian(after)))
    for point in (before, after):
        theta, _, status = coupled.evaluate(point.theta, 0.0, point.rigidity, slip)
        assert status == 0 and np.abs(theta - point.theta).max() < 1e-9
