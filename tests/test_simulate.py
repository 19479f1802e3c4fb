"""Trajectories: Jeffery orbits, alignment, the critical slip from outcomes, interrupted runs (checks a-d)."""

import h5py
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

import integrators.loop as loop
from dynplate import BrethertonLaw, Discretization, Platelet, assemble_rigid_body, critical_slip_length
from dynplate.core.scene import scene_from_dict, scene_from_toml
from dynplate.dynamics.vector_field import rigid_rhs, rigid_traction
from dynplate.io.trajectory import read_trajectory
from dynplate.stokes.solve import shear_gradient_in_body_frame, solve_mobility
from integrators import simulate

COARSE = {"resolution": 4, "joint_levels": 2}


def scene(shape, aspect, slip, *, t_end, numerics=None, **run):
    return scene_from_dict(
        {
            "platelet": {"shape": shape, "aspect_ratio": aspect, "slip_length": slip},
            "run": {"t_end": t_end, **run},
            "numerics": numerics or {},
        }
    )


def test_jeffery_period_from_a_trajectory(tmp_path):
    ratio = 5.0
    trajectory = simulate(
        scene("ellipse", ratio, 0.0, t_end=200.0, max_revolutions=3, numerics={"resolution": 4}),
        tmp_path / "jeffery.h5",
    )
    assert trajectory.outcome == "tumbling" and trajectory.revolutions == 3
    # against Jeffery (issue floor 1e-5) and against the same solver's B (integration error alone,
    # floor 1e-7); measured 8.8e-10 for both at rtol = 1e-10.
    assert trajectory.period == pytest.approx(2 * np.pi * (ratio + 1 / ratio), rel=1e-8)
    bretherton = trajectory.attributes["bretherton"]
    assert trajectory.period == pytest.approx(BrethertonLaw((bretherton - 1) / 2).period, rel=1e-8)
    assert np.all(np.diff(trajectory.half_turn_times) > 0) and trajectory.half_turn_times.size == 6


def test_aligned_graphene_reaches_the_root_of_omega(tmp_path):
    aspect, slip = 10.0, 8.0  # lambda / b = 80
    trajectory = simulate(scene("graphene", aspect, slip, t_end=200.0, numerics=COARSE), tmp_path / "aligned.h5")
    assert trajectory.outcome == "aligned"
    body = assemble_rigid_body(Platelet("graphene", aspect, slip_length=slip), Discretization(**COARSE))
    factorization = body.factor(slip)
    root = brentq(lambda phi: float(body.free_motion(factorization, phi).omega), 0.0, np.pi / 4, xtol=1e-14)
    assert trajectory.phi_c == pytest.approx(root, abs=2e-10)  # measured 2.3e-11
    assert abs(trajectory.omega[-1]) < 1e-10


@pytest.mark.parametrize("symmetric", [False, True], ids=["full", "folded"])
def test_superposed_right_hand_side_equals_a_direct_solve(symmetric):
    """Omega and the traction at any phi from the three unit-flow responses (of the full system, or of
    the quarter-folded one) equal a direct full solve at that phi."""
    platelet = Platelet("graphene", 20.0, slip_length=0.05)
    full = assemble_rigid_body(platelet, Discretization(**COARSE), symmetric=False)
    full_factors = full.factor(0.05)
    body = assemble_rigid_body(platelet, Discretization(**COARSE), symmetric=symmetric)
    field = body.field(body.factor(0.05))
    for phi in (0.0, 0.4, -1.3, 2.9):
        direct = solve_mobility(full.surface, full_factors, shear_gradient_in_body_frame(phi))
        assert float(rigid_rhs(0.0, jnp.asarray(phi), field)) == pytest.approx(float(direct.omega), abs=1e-14)
        np.testing.assert_allclose(rigid_traction(jnp.asarray(phi), field), direct.traction, atol=1e-12)


def test_critical_slip_from_trajectory_outcomes_matches_the_root_solve(tmp_path):
    """Bisection on aligned / tumbling at a/b = 10 brackets lambda_c of the core within 1e-3."""
    aspect = 10.0
    core = critical_slip_length(Platelet("graphene", aspect), Discretization(**COARSE)).slip_length
    low, high = 0.6 * core, 1.5 * core  # not symmetric: the first midpoint must not be lambda_c itself
    runs = 0
    while (high - low) / core > 5e-4:
        middle = 0.5 * (low + high)
        outcome = simulate(
            scene("graphene", aspect, middle, t_end=20000.0, max_revolutions=1, numerics=COARSE),
            tmp_path / f"run{runs}.h5",
        ).outcome
        assert outcome in ("aligned", "tumbling"), (middle / core, outcome)
        low, high = (low, middle) if outcome == "aligned" else (middle, high)
        runs += 1
    assert 0.5 * (low + high) == pytest.approx(core, rel=1e-3)


def test_file_schema_and_round_trip(tmp_path):
    path = tmp_path / "run.h5"
    made = scene("ellipse", 3.0, 0.0, t_end=30.0, max_revolutions=1, numerics={"resolution": 2})
    returned = simulate(made, path)
    with h5py.File(path, "r") as file:
        lengths = {file["trajectory"][name].shape for name in ("t", "phi", "omega")}
        assert len(lengths) == 1 and file["trajectory/t"].maxshape == (None,)
        for key in ("outcome", "scene_toml", "dynplate_version", "num_steps", "wall_time_s", "period"):
            assert key in file.attrs
    again = read_trajectory(path)
    np.testing.assert_array_equal(again.phi, returned.phi)
    assert np.all(np.diff(again.t) > 0)  # no repeated row where a segment ends
    assert scene_from_toml(again.attributes["scene_toml"]) == made
    with pytest.raises(FileExistsError):
        simulate(made, path)


@pytest.mark.parametrize(
    ("error", "outcome"), [(RuntimeError("injected"), "failed"), (KeyboardInterrupt(), "interrupted")]
)
def test_interrupted_run_keeps_its_steps(tmp_path, monkeypatch, error, outcome):
    real_segment = loop.run_segment
    calls = {"n": 0}

    def failing_segment(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 4:
            raise error
        return real_segment(*args, **kwargs)

    monkeypatch.setattr(loop, "run_segment", failing_segment)
    path = tmp_path / "cut.h5"
    with pytest.raises(type(error)):
        simulate(scene("ellipse", 3.0, 0.0, t_end=40.0, numerics={"resolution": 2, "chunks": 10}), path)
    trajectory = read_trajectory(path)
    assert trajectory.outcome == outcome
    # Three segments (chunks of 4, or shorter where a half turn ended one) were written.
    assert trajectory.attributes["segments"] == 3 and trajectory.t.size > 3
    assert f"t = {trajectory.t[-1]:g}" in trajectory.message


def test_step_budget_bounds_the_whole_run(tmp_path):
    """numerics.max_steps counts the steps of every segment together (it was applied per segment: with
    max_steps = 40 a run of ten chunks took 50)."""
    trajectory = simulate(
        scene("ellipse", 3.0, 0.0, t_end=20.0, numerics={"resolution": 2, "max_steps": 40, "chunks": 20}),
        tmp_path / "short.h5",
    )
    assert trajectory.outcome == "failed"
    assert trajectory.attributes["num_steps"] == 40
    assert trajectory.attributes["segments"] > 1
    assert "numerics.max_steps = 40" in trajectory.message


def test_failed_run_reports_the_revolutions_it_made(tmp_path):
    """A run stopped by its step budget after two full turns still reports them and their period."""
    ratio = 3.0
    trajectory = simulate(
        scene("ellipse", ratio, 0.0, t_end=1000.0, max_revolutions=10, numerics={"resolution": 2, "max_steps": 700}),
        tmp_path / "turns.h5",
    )
    assert trajectory.outcome == "failed"
    assert trajectory.revolutions >= 2
    assert trajectory.period == pytest.approx(2 * np.pi * (ratio + 1 / ratio), rel=1e-8)


def test_non_finite_observation_ends_the_run_with_the_steps_before_it(tmp_path, monkeypatch):
    """A NaN Omega (injected below phi = -1) is never written nor used to restart: the run fails there
    and keeps every finite step before it."""
    real = loop.observe_rows

    def poisoned(system, segment, keep):
        observed, omega, diagnostics = real(system, segment, keep)
        return observed, np.where(system.phi(observed) < -1.0, np.nan, omega), diagnostics

    monkeypatch.setattr(loop, "observe_rows", poisoned)
    trajectory = simulate(scene("ellipse", 3.0, 0.0, t_end=40.0, numerics={"resolution": 2}), tmp_path / "nan.h5")
    assert trajectory.outcome == "failed" and "non-finite" in trajectory.message
    assert np.all(np.isfinite(trajectory.omega)) and trajectory.t.size > 3
    assert trajectory.phi[-1] >= -1.0 and trajectory.phi.min() >= -1.0


def test_non_finite_stability_slope_is_a_failure_not_an_unstable_point(tmp_path, monkeypatch):
    monkeypatch.setattr(loop, "omega_slope", lambda system, y: float("nan"))
    trajectory = simulate(scene("graphene", 10.0, 8.0, t_end=200.0, numerics=COARSE), tmp_path / "s.h5")
    assert trajectory.outcome == "failed" and "stability unknown" in trajectory.message


def test_incomplete_when_t_end_is_too_short(tmp_path):
    trajectory = simulate(scene("ellipse", 3.0, 0.0, t_end=1.0, numerics={"resolution": 2}), tmp_path / "brief.h5")
    assert trajectory.outcome == "incomplete" and "increase run.t_end" in trajectory.message


def test_long_run_keeps_every_half_turn_and_its_period(tmp_path):
    """100 revolutions (hard case: before phi was shifted back at each half turn, the crossing's root
    find could not meet its 1e-13 tolerance on phi - level once |phi| ~ 570 and ended the run after 91
    revolutions, and the step control relative to |phi| let the period drift by 4e-10 per revolution).
    Every half turn is found, each revolution's period equals Jeffery's to the integrator tolerance
    (rtol 1e-8 here, to keep the test short; at rtol 1e-10 measured over 1000 revolutions: spread
    3e-10, drift per revolution 7e-15)."""
    ratio = 5.0
    trajectory = simulate(
        scene(
            "ellipse",
            ratio,
            0.0,
            t_end=4000.0,
            max_revolutions=100,
            numerics={"resolution": 4, "chunks": 10, "rtol": 1e-8, "atol": 1e-10},
        ),
        tmp_path / "long.h5",
    )
    assert trajectory.outcome == "tumbling" and trajectory.revolutions == 100
    crossings = trajectory.half_turn_times
    assert crossings.size == 200
    periods = crossings[2::2] - crossings[:-2:2]
    np.testing.assert_allclose(periods, 2 * np.pi * (ratio + 1 / ratio), rtol=1e-7)
    assert abs(np.polyfit(np.arange(periods.size), periods, 1)[0]) < 1e-8 * periods.mean()
    assert abs(trajectory.phi[-1] - trajectory.phi[0]) == pytest.approx(200 * np.pi, rel=1e-12)
