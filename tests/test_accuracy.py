"""Accuracy on request (dynplate.core.accuracy, ``--tolerance``, ``numerics.tolerance``).

The refinement logic on a synthetic ladder, then the true error against a much finer run on scenes the
calibration (examples/accuracy_calibration.py: a/b = 10, 30, 100, 1000; flexible rigidity 1) did not
use: rigid a/b = 20 and 300 here, the flexible paper case at rigidity 0.3 in the slow suite.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from dynplate import Discretization, Platelet, critical_slip_length
from dynplate.cli import main
from dynplate.core.accuracy import FLEXIBLE_LADDER, RIGID_LADDER, Ladder, Rung, refine, starting_rung
from dynplate.core.scene import load_scene, with_discretization
from dynplate.core.scene import scene_from_toml as load_scene_text
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.stable_state import stable_state
from dynplate.dynamics.period import quasi_static_period
from dynplate.dynamics.scene_discretization import initial_rate_to_tolerance
from dynplate.stokes.rigid_body import assemble_rigid_body
from integrators import simulate

LADDER = Ladder(tuple(Rung(Discretization(2 + k, 16, k), {"x": (10.0 ** -(k + 1),)}) for k in range(5)), (10.0,))


def synthetic(discretization: Discretization) -> float:
    """A value converging like 10^-(k+2) with the rung k (each rung ten times better)."""
    return 1.0 + 10.0 ** -(discretization.joint_levels + 2)


def test_refinement_starts_at_the_calibrated_rung_and_stops_when_the_estimate_meets_the_tolerance():
    assert starting_rung(LADDER, "x", 1e-3, 10.0) == 2
    assert starting_rung(LADDER, "x", 1e-9, 10.0) == len(LADDER.rungs) - 2
    refinement = refine(synthetic, lambda v: (v,), LADDER, "x", 2e-4, 10.0, start=0)
    assert refinement.converged and refinement.discretization.joint_levels == 3
    assert len(refinement.rungs) == 4
    assert refinement.error_estimate == pytest.approx(9e-5, rel=1e-4)  # relative to 1.00001
    assert abs(refinement.result - 1.0) < refinement.error_estimate  # the estimate bounds the error


def test_preparing_the_next_rung_in_the_background_changes_no_value():
    """``prepare`` (a body assembled per rung): the second rung, always needed, is prepared in a
    background thread while the first is; the others where they are evaluated; the refinement is
    the same as without it."""
    import threading

    threads = {}

    def prepare(discretization: Discretization) -> Discretization:
        threads[discretization.joint_levels] = threading.current_thread() is threading.main_thread()
        return discretization

    plain = refine(synthetic, lambda v: (v,), LADDER, "x", 2e-4, 10.0, start=0)
    prepared = refine(synthetic, lambda v: (v,), LADDER, "x", 2e-4, 10.0, start=0, prepare=prepare)
    assert threads == {0: True, 1: False, 2: True, 3: True}
    assert prepared.result == plain.result and prepared.error_estimate == plain.error_estimate
    assert [r["values"] for r in prepared.rungs] == [r["values"] for r in plain.rungs]


def test_calibrated_error_is_interpolated_in_log_aspect_ratio():
    at_10, at_30 = (RIGID_LADDER.expected_error(4, "critical_slip", a) for a in (10.0, 30.0))
    between = RIGID_LADDER.expected_error(4, "critical_slip", 20.0)
    assert at_10 < between < at_30
    assert RIGID_LADDER.expected_error(4, "critical_slip", 5000.0) == RIGID_LADDER.expected_error(
        4, "critical_slip", 1000.0
    )


def test_refinement_says_when_the_ladder_ends_or_a_rung_has_no_result():
    short = refine(synthetic, lambda v: (v,), LADDER, "x", 1e-12, 10.0)
    assert not short.converged and "not met by the finest rung" in short.message
    missing = refine(synthetic, lambda v: None, LADDER, "x", 1e-3, 10.0)
    assert not missing.converged and missing.error_estimate is None and "no result" in missing.message


def run_json(capsys, argv) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow  # 39 s; the ladder is tested fast above and by test_simulate_records_the_chosen_discretisation
def test_critical_slip_tolerance_met_at_held_out_aspect_ratio_20(capsys):
    tolerance = 1e-7
    record = run_json(capsys, ["critical-slip", "--aspect-ratio", "20", "--tolerance", str(tolerance), "--json"])
    # Resolution 12 / joint_levels 7: calibrated error 1e-11 to 2e-11 at a/b = 10 and 30.
    fine = critical_slip_length(Platelet("graphene", 20.0), RIGID_LADDER.rungs[-3].discretization).slip_over_b
    assert record["converged"] and record["discretization_choice"] == "tolerance"
    assert abs(record["slip_over_b"] / fine - 1) < tolerance
    assert record["error_estimate"] <= tolerance and len(record["rungs"]) >= 2


@pytest.mark.slow  # 33 s
def test_omega_tolerance_met_at_held_out_aspect_ratio_300(capsys):
    """Omega(0) with slip lambda = 0.9 b (near the critical slip), absolute tolerance 1e-10."""
    tolerance = 1e-10
    record = run_json(
        capsys, ["omega", "--aspect-ratio", "300", "--slip-length", "0.003", "--tolerance", str(tolerance), "--json"]
    )
    platelet = Platelet("graphene", 300.0, slip_length=0.003)
    body = assemble_rigid_body(platelet, RIGID_LADDER.rungs[-3].discretization)  # error ~1e-13 there
    fine = body.law(body.factor(platelet.slip_length)).omega_zero
    assert record["converged"] and abs(record["omega"] - fine) < tolerance
    assert record["error_estimate"] <= tolerance


def test_explicit_discretisation_overrides_the_tolerance(capsys):
    record = run_json(
        capsys,
        ["omega", "--shape", "ellipse", "--aspect-ratio", "3", "--resolution", "3", "--tolerance", "1e-6", "--json"],
    )
    assert record["discretization_choice"] == "explicit" and record["resolution"] == 3
    assert record["error_estimate"] is None


def test_simulate_records_the_chosen_discretisation(tmp_path):
    """The aligning graphene scene (no [numerics] discretisation) with numerics.tolerance: the HDF5
    attributes and the stored scene carry the rung chosen for Omega(phi0) and its estimate."""
    scene = load_scene("examples/scenes/aligned_graphene.toml", ("numerics.tolerance=1e-6", "run.t_end=5.0"))
    assert scene.numerics.refines
    attributes = simulate(scene, tmp_path / "run.h5").attributes
    assert attributes["discretization_choice"] == "tolerance" and attributes["tolerance"] == 1e-6
    assert attributes["error_estimate"] <= 1e-6
    rungs = json.loads(attributes["tolerance_rungs"])
    assert len(rungs) >= 2 and rungs[-1]["resolution"] == attributes["resolution"]
    stored = load_scene_text(attributes["scene_toml"])
    assert stored.numerics.discretization() == Discretization(
        attributes["resolution"], attributes["nodes_per_panel"], attributes["joint_levels"]
    )


@pytest.mark.slow
def test_equilibrium_tolerance_met_for_held_out_flexible_rigidity_0_3(capsys, tmp_path):
    """The paper case (a/b 10, slip 8) at rigidity 0.3 (calibrated at rigidity 1), its [numerics]
    discretisation removed: phi_c and n0(-1) within T = 1e-4 (relative) of the finest flexible rung."""
    tolerance = 1e-4
    free = _free_grid(tmp_path, "examples/scenes/flexible_graphene.toml")
    overrides = ("platelet.rigidity=0.3",)
    record = run_json(
        capsys, ["equilibrium", str(free), "--set", overrides[0], "--tolerance", str(tolerance), "--json"]
    )
    finest = with_discretization(load_scene(free, overrides), FLEXIBLE_LADDER.rungs[-1].discretization)
    reference = stable_state(finest)
    assert record["converged"] and record["discretization_choice"] == "tolerance"
    assert record["error_estimate"] <= tolerance
    for key in ("phi_c", "deflection"):
        assert abs(record[key] / reference[key] - 1) < tolerance


def _free_grid(tmp_path: Path, scene: str) -> Path:
    """A copy of an example scene without its [numerics] discretisation (so a tolerance chooses it)."""
    lines = [
        line
        for line in Path(scene).read_text().splitlines()
        if not line.startswith(("resolution", "joint_levels", "nodes_per_panel"))
    ]
    path = tmp_path / Path(scene).name
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.slow
def test_period_tolerance_covers_quadrature_and_discretisation(capsys, tmp_path):
    """The flexible tumbling scene (rigidity 1, no slip) at T = 1e-3: the estimate adds the quadrature's
    (held to T/4) to the rungs' difference, and the period is within T of the next finer rung's."""
    tolerance = 1e-3
    free = _free_grid(tmp_path, "examples/scenes/flexible_tumbling.toml")
    record = run_json(capsys, ["period", str(free), "--tolerance", str(tolerance), "--json"])
    assert record["converged"] and record["discretization_choice"] == "tolerance"
    assert record["quadrature_error_estimate"] <= tolerance / 4
    assert record["error_estimate"] <= tolerance
    finer = (
        next(
            i
            for i, rung in enumerate(FLEXIBLE_LADDER.rungs)
            if rung.discretization.resolution == record["resolution"]
            and rung.discretization.joint_levels == record["joint_levels"]
            and rung.discretization.nodes_per_panel == record["nodes_per_panel"]
        )
        + 1
    )
    reference = quasi_static_period(
        with_discretization(load_scene(free), FLEXIBLE_LADDER.rungs[finer].discretization), tolerance=tolerance / 20
    )
    assert abs(record["period"] / reference["period"] - 1) < tolerance


@pytest.mark.slow
def test_flexible_trajectory_grid_is_chosen_by_omega_at_phi0(tmp_path):
    """What simulate does with numerics.tolerance on a flexible scene: Omega at phi0 with the
    quasi-static shape, within T (absolute) of the finest flexible rung's."""
    tolerance = 1e-4
    scene = load_scene(
        _free_grid(tmp_path, "examples/scenes/flexible_tumbling.toml"), (f"numerics.tolerance={tolerance}",)
    )
    refinement = initial_rate_to_tolerance(scene)
    assert refinement.converged and refinement.error_estimate <= tolerance
    problem = CoupledProblem(scene.platelet.platelet(), FLEXIBLE_LADDER.rungs[-1].discretization, scene.model)
    finest = problem.solve(
        scene.platelet.rigidity, np.zeros(problem.grid.size), scene.run.phi0, find_phi=False, omega_slope=1.0
    )
    assert finest.converged and abs(refinement.result - finest.omega) < tolerance
