"""The tabulated quasi-static manifold (dynplate.dynamics.tabulation, dynplate.dynamics.trajectory_table) against what
it replaces: the trigonometric interpolant against exact functions, the periodic and the swept-interval
tables against the direct equilibrium at orientations off their grids, and tabulated trajectories
against the quasi-static period, the direct stable state and the direct-mode run."""

import math

import h5py
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

from dynplate.core.scene import scene_from_dict
from dynplate.core.validation import ComputationError
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.stable_state import stable_state
from dynplate.dynamics.period import quasi_static_period
from dynplate.dynamics.phase_line import phase_line_outcome
from dynplate.dynamics.tabulation import NoQuasiStaticState, sample_tolerance, tabulate
from dynplate.dynamics.trajectory_table import swept_interval, trajectory_table
from dynplate.dynamics.vector_field import FlexibleField, FlexibleState, observe_flexible
from dynplate.io.trajectory import read_trajectory
from dynplate.numerics.trigonometric import interpolation_error, trig_interpolant
from integrators import simulate

TUMBLING = {  # a/b = 10, no slip, rigidity 1, 96 surface nodes (the flexible smoke-test grid)
    "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.0, "rigidity": 1.0},
    "run": {"t_end": 200.0, "phi0": 0.0, "max_revolutions": 2},
    "numerics": {
        "resolution": 2,
        "joint_levels": 0,
        "nodes_per_panel": 8,
        "rtol": 1e-12,
        "atol": 1e-14,
        "chunks": 4,
        "quasi_static": "tabulated",
        "tolerance": 4e-11,
    },
}
OFF_GRID = np.array([0.0123, 0.4567, 1.3, 2.2, 3.0])
PAPER = {  # the paper's case (slip 8, rigidity 0.1) on the same 96 nodes, from phi0 = 0: it aligns
    **TUMBLING,
    "platelet": {**TUMBLING["platelet"], "slip_length": 8.0, "rigidity": 0.1},
    "run": {"t_end": 200.0, "phi0": 0.0},
    "numerics": {**{k: v for k, v in TUMBLING["numerics"].items() if k != "tolerance"}, "rtol": 1e-10, "atol": 1e-12},
}


def _exact(phi):
    return 0.3 + np.cos(2 * phi) - 0.2 * np.sin(4 * phi) + 0.05 * np.cos(6 * phi)


def test_trig_interpolant_reproduces_a_trigonometric_polynomial():
    angles = np.arange(8) * math.pi / 8
    interpolant = trig_interpolant(np.stack([_exact(angles), 2 * _exact(angles)], axis=1))
    phis = jnp.linspace(-4.0, 4.0, 41)
    values = np.asarray(jax.vmap(interpolant)(phis))
    np.testing.assert_allclose(values[:, 0], _exact(np.asarray(phis)), atol=1e-14)
    np.testing.assert_allclose(values[:, 1], 2 * _exact(np.asarray(phis)), atol=1e-14)
    slope = np.asarray(jax.vmap(interpolant.derivative)(phis))[:, 0]
    expected = -2 * np.sin(2 * phis) - 0.8 * np.cos(4 * phis) - 0.3 * np.sin(6 * phis)
    np.testing.assert_allclose(slope, expected, atol=1e-13)


@pytest.mark.parametrize("points", [8, 16, 32, 64])
def test_interpolation_error_estimate_bounds_the_true_error(points):
    # 1 / (1 - 0.6 cos 2 phi): analytic, its coefficients of cos 2k phi decay like 3^-k, so the
    # N/2-point interpolant (harmonics up to N/4) is off by about 3^(-N/4)
    function = lambda phi: 1.0 / (1.0 - 0.6 * np.cos(2 * phi))  # noqa: E731
    samples = function(np.arange(points) * math.pi / points)
    fine = np.linspace(0.0, math.pi, 2001)
    true = np.max(np.abs(np.asarray(jax.vmap(trig_interpolant(samples))(jnp.asarray(fine))) - function(fine)))
    estimate = interpolation_error(samples)
    assert true <= estimate or estimate < 1e-14
    assert 3.0 ** (-points / 4) / 10 < estimate < 5 * 3.0 ** (-points / 4) or estimate < 1e-14


@pytest.fixture(scope="module")
def tumbling_problem():
    scene = scene_from_dict(TUMBLING)
    return scene, CoupledProblem(scene.platelet.platelet(), scene.numerics.discretization(), scene.model)


@pytest.mark.parametrize(
    "tolerance",
    [
        1e-8,  # samples at 1e-9, the trajectory's own equilibrium tolerance
        pytest.param(1e-11, marks=pytest.mark.slow),  # samples at 1e-12
    ],
)
def test_table_equals_the_direct_equilibrium_off_its_grid(tumbling_problem, tolerance):
    _, problem = tumbling_problem
    table = tabulate(problem, 1.0, 0.0, tolerance=tolerance)
    assert table.converged and table.omega_error_estimate <= tolerance
    # the direct equilibrium to the table's own sample tolerance (one compilation for both)
    field = FlexibleField(problem.body, tolerance=sample_tolerance(tolerance))
    args = (jnp.asarray(0.0, dtype=float), jnp.asarray(1.0, dtype=float))
    omega, theta = table.omega_interpolant(), table.theta_interpolant()
    bound = 2e-12 if tolerance < 1e-10 else tolerance  # measured below 2e-12 at tolerance 1e-11
    for phi in OFF_GRID:
        state, direct, _ = observe_flexible(field, FlexibleState(jnp.asarray(phi, dtype=float), theta(phi)), args)
        assert abs(float(omega(phi)) - float(direct)) < bound
        assert float(jnp.max(jnp.abs(theta(phi) - state.theta))) < bound
    assert np.all(table.omega < 0)  # tumbling: no root


@pytest.mark.slow
def test_tabulated_run_has_the_quasi_static_period(tumbling_problem, tmp_path):
    scene, _ = tumbling_problem
    trajectory = simulate(scene, tmp_path / "tabulated.h5")
    assert trajectory.outcome == "tumbling" and trajectory.revolutions == 2
    attributes = trajectory.attributes
    assert attributes["quasi_static"] == "tabulated"
    assert attributes["table_error_estimate"] <= 1e-11 and attributes["table_points"] >= 32
    reference = quasi_static_period(scene, tolerance=1e-11)["period"]  # quadrature to 1e-11
    assert trajectory.period == pytest.approx(reference, rel=1e-10)
    # shapes recorded at every step, the table itself in the file
    assert trajectory.theta.shape[0] == trajectory.t.size and np.all(np.isfinite(trajectory.centerline))
    with h5py.File(tmp_path / "tabulated.h5") as file:
        table_shape = file["quasi_static_table/theta"].shape
    assert table_shape == (attributes["table_points"], trajectory.theta.shape[1])
    assert read_trajectory(tmp_path / "tabulated.h5").outcome == "tumbling"


@pytest.mark.slow
def test_tabulated_run_aligns_at_the_direct_stable_state(tmp_path):
    # a/b = 10, slip 8, rigidity 1 (aligns); the direct stable state (continuation in rigidity,
    # Anderson on theta and phi together) against the root the tabulated trajectory settles on
    scene = scene_from_dict(
        {
            **TUMBLING,
            "platelet": {**TUMBLING["platelet"], "slip_length": 8.0},
            "run": {"t_end": 400.0, "phi0": 0.0, "steady_tolerance": 1e-12},
        }
    )
    direct = stable_state(scene)
    trajectory = simulate(scene, tmp_path / "aligned.h5")
    assert trajectory.outcome == "aligned"
    assert trajectory.phi_c == pytest.approx(direct["phi_c"], abs=1e-10)
    assert trajectory.theta[-1] is not None


@pytest.mark.slow
def test_a_manifold_that_jumps_is_refused_before_the_run(tmp_path, monkeypatch):
    """A quasi-static shape that jumps at phi = 1 (injected: 0.05 added to theta beyond it; before the
    beam was anchored at the centre, the paper case at rigidity 0.1 did this by itself): the estimate
    stops falling as the angles double, and the run is refused with that reason, nothing written."""
    import dynplate.dynamics.tabulation as tabulation

    original = tabulation.observe_flexible

    def jumping(field, state, args):
        observed, omega, diagnostics = original(field, state, args)
        jump = jnp.where(state.phi > 1.0, 0.05, 0.0)
        return type(observed)(observed.phi, observed.theta + jump), omega, diagnostics

    monkeypatch.setattr(tabulation, "observe_flexible", jumping)
    scene = scene_from_dict(
        {**TUMBLING, "numerics": {k: v for k, v in TUMBLING["numerics"].items() if k != "tolerance"}}
    )
    with pytest.raises(ComputationError, match="not a smooth function of phi"):
        simulate(scene, tmp_path / "jump.h5")
    assert not (tmp_path / "jump.h5").exists()


@pytest.fixture(scope="module")
def paper_problem():
    scene = scene_from_dict(PAPER)
    return scene, CoupledProblem(scene.platelet.platelet(), scene.numerics.discretization(), scene.model)


def test_swept_interval_ends_a_margin_beyond_the_stable_state():
    assert swept_interval(0.0, 0.27, 0.39) == pytest.approx((0.0, 0.297))  # a tenth of the sweep
    assert swept_interval(0.0, 0.27, 0.28) == pytest.approx((0.0, 0.28))  # never past `beyond`
    assert swept_interval(1.0, 0.27, 0.1) == pytest.approx((0.197, 1.0))  # moving down
    assert swept_interval(0.27, 0.27, 0.4) == pytest.approx((0.27, 0.28))  # starting on it: MINIMUM_MARGIN


def test_aligning_table_is_made_on_the_swept_interval_only(paper_problem):
    """The paper case (slip 8, rigidity 0.1) on 96 nodes from phi0 = 0: a table over every orientation
    is impossible (the shape is lost at phi = 2.55, test below), the trajectory's interval is
    tabulated instead; off its grid it equals the direct equilibrium, and its zero the stable state
    located by a root solve on direct equilibria."""
    scene, problem = paper_problem
    table = trajectory_table(scene, problem)
    assert not table.periodic and table.converged and table.omega_error_estimate <= table.tolerance
    assert table.record()["table_kind"] == "interval"
    lower, upper = table.layout.interval
    root = phase_line_outcome(problem, 0.1, 8.0, phi0=0.0, tolerance=sample_tolerance(table.tolerance))
    assert root.aligns and lower == 0.0 and root.phi_c < upper <= 1.1 * root.phi_c + 5e-3
    omega, theta = table.omega_interpolant(), table.theta_interpolant()
    field = FlexibleField(problem.body, tolerance=sample_tolerance(table.tolerance))
    args = (jnp.asarray(8.0, dtype=float), jnp.asarray(0.1, dtype=float))
    for phi in (0.0123, 0.1, 0.2, 0.28):
        state, direct, _ = observe_flexible(field, FlexibleState(jnp.asarray(phi, dtype=float), theta(phi)), args)
        assert abs(float(omega(phi)) - float(direct)) < table.tolerance
        assert float(jnp.max(jnp.abs(theta(phi) - state.theta))) < table.tolerance
    # the table's zero: its error estimate over |dOmega/dphi| ~ 0.65, 2.5e-11 measured
    table_root = brentq(lambda phi: float(omega(phi)), 0.2, upper, xtol=1e-15)
    assert table_root == pytest.approx(root.phi_c, abs=1e-10)


def test_a_run_from_an_angle_without_a_shape_is_refused_before_it(tmp_path):
    scene = scene_from_dict({**PAPER, "run": {"t_end": 200.0, "phi0": 2.7}})
    with pytest.raises(ComputationError, match="no quasi-static shape found at phi = 2.7"):
        simulate(scene, tmp_path / "paper.h5")
    assert not (tmp_path / "paper.h5").exists()


@pytest.mark.slow
def test_tabulated_paper_case_aligns_where_the_direct_run_does(paper_problem, tmp_path):
    """Check a of issue 8 for the swept-interval table: the tabulated run's phi_c against the direct
    mode's (96 nodes, rtol 1e-8) and the stable state by continuation, both to 1e-10. A table over
    every orientation is refused for this case: continued in phi the shape
    is lost at phi = 2.55 (the unstable state at pi - phi_c is bent to n0(-1) = -0.64 there and its
    branch ends at rigidity 0.0993), which a trajectory from phi0 = 0 never reaches."""
    scene, problem = paper_problem
    with pytest.raises(NoQuasiStaticState, match="no quasi-static shape found at phi = 2.5"):
        tabulate(problem, 0.1, 8.0)
    tabulated = simulate(scene, tmp_path / "tabulated.h5")
    direct = simulate(
        scene_from_dict(
            {**PAPER, "numerics": {**PAPER["numerics"], "quasi_static": "direct", "rtol": 1e-8, "atol": 1e-10}}
        ),
        tmp_path / "direct.h5",
    )
    assert tabulated.outcome == direct.outcome == "aligned"
    assert tabulated.attributes["table_kind"] == "interval"
    assert direct.attributes.get("branch_jumps") is None  # its slow approach is drift, not a jump

    def settled(trajectory):
        # a run stops once |Omega| < steady_tolerance (1e-10), up to 1.5e-10 short of its root at
        # dOmega/dphi = -0.65; one Newton step from the last row removes that (the direct mode cannot
        # be asked for a smaller |Omega|: its equilibria, at 1e-9, leave Omega a few 1e-10 of noise)
        return trajectory.phi_c - trajectory.omega[-1] / trajectory.attributes["omega_slope"]

    assert settled(tabulated) == pytest.approx(settled(direct), abs=1e-10)
    assert settled(tabulated) == pytest.approx(stable_state(scene)["phi_c"], abs=1e-10)
    assert np.all(np.isfinite(tabulated.theta))


def test_a_shape_lost_between_the_marched_angles_is_a_named_refusal(tumbling_problem, monkeypatch):
    """The table samples angles the phase line's march stepped over; where one has no quasi-static
    shape (injected here; found so at a/b 80, rigidity 0.14, lambda/b 0.05), the table is refused with
    the angle and what to do, as a march that loses the shape is: never an unexplained exception (the
    march and its states stubbed: only the refusal is under test)."""
    import dynplate.dynamics.trajectory_table as trajectory_tables
    from dynplate.dynamics.phase_line import PhaseLineOutcome
    from dynplate.dynamics.tabulation import NoQuasiStaticState

    def lost(*args, **kwargs):
        raise NoQuasiStaticState("no quasi-static shape found at phi = 2.06167 to the equilibrium tolerance 1e-09")

    def tumbles(problem, rigidity, slip_length, **kwargs):  # the march's answer for this scene
        return PhaseLineOutcome(slip_length, "tumbling", None, None, "no zero in a half turn", ([], []), 0.0)

    class Sampler:  # the states at run.phi0 are found (nothing solved here)
        def __init__(self, *args):
            pass

        def sample(self, *args):
            return np.zeros(1)

    monkeypatch.setattr(trajectory_tables, "QuasiStaticSampler", Sampler)
    monkeypatch.setattr(trajectory_tables, "phase_line_outcome", tumbles)
    monkeypatch.setattr(trajectory_tables, "refine_table", lost)
    scene, problem = tumbling_problem
    with pytest.raises(ComputationError, match=r"phi = 2.06167 .*between the angles the phase line marched.*dynamic"):
        trajectory_table(scene, problem)
