"""A flexible trajectory in the fast suite: a few steps on the coarsest grid (96 surface nodes), the
file it writes, the re-equilibrated shapes, and a second run of the same scene that compiles nothing
(the right-hand side is a pytree holding the body, not a closure compared by identity)."""

import functools
import logging

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import integrators.loop as loop
import integrators.preparation as preparation
import integrators.system as system_module
from dynplate.core.scene import scene_from_dict
from dynplate.coupled.coupling import CoupledProblem
from dynplate.dynamics.vector_field import FlexibleState
from integrators import simulate
from integrators.branch_jumps import branch_jumps

# One worker runs the whole module (make test uses --dist loadgroup): the trajectory of the module
# fixture is computed once, not once on each worker (75 s each).
pytestmark = pytest.mark.xdist_group("flexible_simulate")

SCENE = {
    "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.0, "rigidity": 1.0},
    "run": {"t_end": 1.0, "phi0": 0.0},
    "numerics": {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8, "rtol": 1e-4, "atol": 1e-6, "chunks": 2},
}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    scene = scene_from_dict(SCENE)
    path = tmp_path_factory.mktemp("flexible") / "first.h5"
    return scene, simulate(scene, path), path


def test_flexible_run_records_quasi_static_shapes(first_run):
    scene, trajectory, _ = first_run
    assert trajectory.outcome == "incomplete" and "increase run.t_end" in trajectory.message
    steps = trajectory.t.size
    assert steps >= 3 and np.all(np.diff(trajectory.t) > 0)
    assert trajectory.phi[-1] < 0 and np.all(trajectory.omega < 0)  # turning with the vorticity
    problem = CoupledProblem(scene.platelet.platelet(), scene.numerics.discretization(), scene.model)
    assert trajectory.theta.shape == (steps, problem.grid.size)
    assert trajectory.centerline.shape == (steps, 2 * problem.grid.size, 2)
    for array in (trajectory.theta, trajectory.centerline, trajectory.omega, trajectory.coupling_residual):
        assert np.all(np.isfinite(array))
    # The last saved shape is the quasi-static one at its phi (direct fixed point from a flat start).
    direct = problem.solve(1.0, np.zeros(problem.grid.size), float(trajectory.phi[-1]), find_phi=False, omega_slope=1.0)
    assert direct.converged
    np.testing.assert_allclose(trajectory.theta[-1], direct.theta, atol=1e-8)
    assert trajectory.omega[-1] == pytest.approx(direct.omega, abs=1e-9)
    assert trajectory.branch_jumps == []


def test_flexible_file_opens_in_xarray_with_named_node_dimensions(first_run):
    import xarray as xr

    _, trajectory, path = first_run
    with xr.open_dataset(path, group="trajectory", engine="h5netcdf") as steps:
        assert steps.theta.dims == ("t", "s") and steps.centerline.dims == ("t", "centerline_s", "component")
        np.testing.assert_array_equal(steps.theta.values, trajectory.theta)
        np.testing.assert_array_equal(steps.t.values, trajectory.t)
        assert steps.centerline.attrs["units"] == "1" and steps.s.attrs["units"] == "1"


def test_branch_jumps_flag_a_shape_that_leaves_the_integrated_branch():
    """The detector on synthetic rows: shapes along a smooth branch, integrated to 1e-9, have no jump;
    an observed branch 0.05 away from row 6 on (the integrated shape staying on the old one) is one
    jump at row 6, not one per row; a shape that stops changing (a steady state) is none, and neither
    is a carried shape that drifts by less than the allowed fraction of its path (``drift``)."""
    phis = np.linspace(0.0, -0.5, 12)
    nodes = np.linspace(0.0, 1.0, 9)
    branch = 0.1 * np.sin(2.0 * phis)[:, None] * nodes[None, :]
    ts = np.arange(1.0, 13.0)
    start = np.zeros(9)
    assert branch_jumps(start, branch + 1e-9, branch, ts, phis) == []
    other = branch + 0.05 * (np.arange(12) >= 6)[:, None]
    jumps = branch_jumps(start, branch, other, ts, phis)
    assert [jump["t"] for jump in jumps] == [7.0] and jumps[0]["phi"] == phis[6]
    assert jumps[0]["shape_jump"] == pytest.approx(0.05 / (1.0 + np.abs(other[6]).max()))
    steady = np.tile(branch[-1], (12, 1))
    assert branch_jumps(branch[-1], steady + 1e-10, steady, ts, phis) == []
    # the carried shape drifting off by 0.2% of its path (the shape rate's tolerance), while the steps
    # shrink toward a steady state: drift within the allowance, not a jump; the jump above still is one
    path = np.cumsum(np.max(np.abs(np.diff(np.vstack([start, branch]), axis=0)), axis=1))
    slowing = branch[-1] + (branch - branch[-1]) * np.exp(-np.arange(12))[:, None]
    drifted = slowing + 2e-3 * path[:, None] * nodes[None, :]
    assert len(branch_jumps(start, drifted, slowing, ts, phis)) == 1  # no allowance: flagged
    assert branch_jumps(start, drifted, slowing, ts, phis, drift=1e-2) == []
    assert len(branch_jumps(start, branch, other, ts, phis, drift=1e-2)) == 1


def test_second_run_of_the_same_scene_compiles_nothing(first_run, tmp_path, caplog):
    scene, trajectory, _ = first_run
    jax.config.update("jax_log_compiles", True)
    try:
        with caplog.at_level(logging.WARNING, logger="jax._src.interpreters.pxla"):
            again = simulate(scene, tmp_path / "second.h5")
    finally:
        jax.config.update("jax_log_compiles", False)
    compiled = [record.getMessage()[:80] for record in caplog.records if "Compiling" in record.getMessage()]
    assert compiled == []
    np.testing.assert_array_equal(again.phi, trajectory.phi)


def test_the_direct_mode_loads_ahead_the_programs_its_run_calls(first_run, tmp_path, monkeypatch):
    """The programs the direct mode loads in the background while the flat body is solved (the
    observation and the segment, :func:`integrators.preparation.warm_direct`) are those the run then
    calls: the same signature (a different one would load a program for nothing, and the run's own
    on the main thread)."""
    signatures: dict[str, list] = {"observe warm": [], "observe": [], "segment warm": [], "segment": []}

    class Recorder:
        def __init__(self, program, name):
            self.program, self.name = program, name

        def warm(self, *args, **kwargs):
            signatures[f"{self.name} warm"].append(self.program.signature(*args, **kwargs))

        def __call__(self, *args, **kwargs):
            signatures[self.name].append(self.program.signature(*args, **kwargs))
            return self.program(*args, **kwargs)

    observe, segment = (Recorder(system_module.observe_flexible, "observe"), Recorder(loop.run_segment, "segment"))
    for module in (preparation, system_module):
        monkeypatch.setattr(module, "observe_flexible", observe)
    for module in (preparation, loop):
        monkeypatch.setattr(module, "run_segment", segment)
    scene, trajectory, _ = first_run
    again = simulate(scene, tmp_path / "recorded.h5")
    np.testing.assert_array_equal(again.phi, trajectory.phi)
    for name in ("observe", "segment"):
        assert len(signatures[f"{name} warm"]) == 1 and signatures[name]
        assert signatures[f"{name} warm"][0] is not None
        assert all(call == signatures[f"{name} warm"][0] for call in signatures[name])


@pytest.mark.slow  # about 30 s: the injection recompiles the observation and the diagnosis
def test_failure_diagnosis_names_the_sensitivity_solve(first_run, monkeypatch):
    """When steps are rejected down to the minimum, the message says what failed: here the shape is
    found beyond phi = -0.02 but dG/dphi is NaN there (injected), so the GMRES sensitivity solve fails,
    which the message must not call a missing quasi-static shape."""
    import dynplate.dynamics.vector_field as vector_field

    original = vector_field.coupled_map

    def derivative_lost_beyond(body, theta, phi, slip_length, rigidity):
        new, omega, status = original(body, theta, phi, slip_length, rigidity)
        offset = phi + 0.02
        poison = jnp.where(offset < 0, jnp.sqrt(offset - offset) * 0.0, 0.0)  # value 0, derivative NaN
        return new + poison, omega, status

    monkeypatch.setattr(vector_field, "coupled_map", derivative_lost_beyond)
    # forward-mode shape rates, which meet the poisoned derivative (differences do not see it)
    monkeypatch.setattr(
        preparation, "FlexibleField", functools.partial(vector_field.FlexibleField, shape_rate="forward")
    )
    jax.clear_caches()
    try:
        scene, _, _ = first_run
        system, y0, _ = preparation.prepare(scene)
        state = eqx.tree_at(lambda s: s.phi, y0, jnp.asarray(-0.0199999))
        message = loop.flexible_failure(system, state, 1e-3, 0.0)
        assert "shape sensitivity solve" in message and "did not converge" in message
        assert "no quasi-static shape" not in message
        fine = loop.flexible_failure(system, FlexibleState(jnp.asarray(0.1), y0.theta), -1e-3, 0.0)
        assert "both found" in fine
    finally:
        monkeypatch.undo()
        jax.clear_caches()


@pytest.mark.slow  # about 30 s: the injection recompiles the right-hand side and the observation
def test_a_branch_jump_along_the_orbit_is_labelled(first_run, tmp_path, monkeypatch):
    """Beyond half the first run's final phi the coupled map's shapes are moved by 0.01 (injected:
    a second branch the run jumps to). The run goes on, and its file and outcome label the jump at
    that phi: outcome message, warnings and branch_jumps."""
    import dynplate.dynamics.vector_field as vector_field

    _, plain, _ = first_run
    assert plain.branch_jumps == [] and plain.warnings == []
    where = 0.5 * float(plain.phi[-1])
    original = vector_field.coupled_map

    def second_branch_beyond(body, theta, phi, slip_length, rigidity):
        new, omega, status = original(body, theta, phi, slip_length, rigidity)
        return new + jnp.where(phi < where, 0.01, 0.0), omega, status

    monkeypatch.setattr(vector_field, "coupled_map", second_branch_beyond)
    jax.clear_caches()
    try:
        jumped = simulate(scene_from_dict(SCENE), tmp_path / "jumped.h5")
    finally:
        monkeypatch.undo()
        jax.clear_caches()
    assert jumped.outcome == plain.outcome and "1 branch jump(s)" in jumped.message
    (jump,) = jumped.branch_jumps
    rows = np.flatnonzero(jumped.phi < where)
    assert jump["t"] == jumped.t[rows[0]] and jump["shape_jump"] > 5e-3
    assert any("branch jump" in warning for warning in jumped.warnings)
