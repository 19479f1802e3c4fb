"""Resume: a run interrupted (Ctrl-C, SIGTERM), failed or killed (SIGKILL) continues from its last
committed row to the outcome of an uninterrupted run; files open with plain tools while a run goes
and after a kill; a live writer's file, a finished run with nothing left to do and another scene's
file are refused."""

import json
import random
import signal
import time

import numpy as np
import processes
import pytest

from dynplate.core.scene import scene_from_dict, scene_to_toml
from dynplate.core.validation import ParameterError
from dynplate.io.trajectory import read_trajectory
from integrators import simulate

# Rigid ellipse a/b = 5 (Jeffery period 2 pi (5 + 1/5) = 32.67): three revolutions in 40 chunks.
ELLIPSE = {
    "platelet": {"shape": "ellipse", "aspect_ratio": 5.0, "slip_length": 0.0},
    "run": {"t_end": 200.0, "max_revolutions": 3},
    "numerics": {"resolution": 4, "chunks": 40},
}
LONG = {**ELLIPSE, "run": {"t_end": 2500.0, "max_revolutions": 60}, "numerics": {"resolution": 4, "chunks": 400}}
# The killed run of the reliability review, on 96 surface nodes: rigid graphene a/b 10 tumbling (slip
# 0.05, lambda/b 0.5), at rtol 1e-11 (the review's 1e-13 runs in `make hardcases`).
KILLED = {
    "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.05},
    "run": {"t_end": 40000.0, "max_revolutions": 200},
    "numerics": {
        "resolution": 2,
        "joint_levels": 0,
        "nodes_per_panel": 8,
        "rtol": 1e-11,
        "atol": 1e-13,
        "chunks": 400,
        "max_steps": 1000000,
    },
}
# Flexible, tabulated (a/b = 10, no slip, rigidity 1, 96 surface nodes).
FLEXIBLE = {
    "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.0, "rigidity": 1.0},
    "run": {"t_end": 200.0, "max_revolutions": 2},
    "numerics": {
        "resolution": 2,
        "joint_levels": 0,
        "nodes_per_panel": 8,
        "chunks": 40,
        "quasi_static": "tabulated",
        "rtol": 1e-8,
        "atol": 1e-10,
    },
}


def _interrupt_after(t_stop: float):
    def progress(_fraction: float, message: str) -> None:  # the segment loop reports "t = ..., ..."
        if message.startswith("t = ") and float(message[4:].split(",")[0]) > t_stop:
            raise KeyboardInterrupt

    return progress


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    path = tmp_path_factory.mktemp("resume") / "whole.h5"
    return simulate(scene_from_dict(ELLIPSE), path)


def test_interrupted_run_resumes_to_the_uninterrupted_period(tmp_path, uninterrupted):
    """Ctrl-C after 1.5 revolutions, then --resume: the same outcome and period (measured 3.6e-10
    relative at the default rtol 1e-10; asserted 1e-9, the issue's floor), times strictly increasing across the join."""
    path = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate(scene_from_dict(ELLIPSE), path, progress=_interrupt_after(50.0))
    cut = read_trajectory(path)
    assert cut.outcome == "interrupted" and 1 <= cut.half_turn_times.size < 6
    resumed = simulate(scene_from_dict(ELLIPSE), path, resume=True)
    assert resumed.outcome == uninterrupted.outcome == "tumbling"
    assert resumed.period == pytest.approx(uninterrupted.period, rel=1e-9)
    np.testing.assert_allclose(resumed.half_turn_times, uninterrupted.half_turn_times, rtol=1e-9)
    assert np.all(np.diff(resumed.t) > 0) and resumed.t.size == resumed.phi.size == resumed.omega.size
    assert json.loads(resumed.attributes["resumed_at"]) == [pytest.approx(cut.t[-1])]
    assert resumed.attributes["num_steps"] > cut.attributes["num_steps"]


def test_killed_run_opens_with_plain_tools_says_so_and_resumes(tmp_path):
    """`dynplate simulate` killed with SIGKILL a random moment into its integration: the file opens
    with plain h5py and xarray (before: only with swmr=True), every dataset holds the same rows,
    `analyze` says the writer is gone with the rows and revolutions the file holds, and the resumed
    run gives the uninterrupted period to 1e-9."""
    import h5py
    import xarray as xr

    from dynplate.cli import main

    scene = scene_from_dict(KILLED)
    scene_file = tmp_path / "graphene.toml"
    scene_file.write_text(scene_to_toml(scene))
    path = tmp_path / "killed.h5"
    process = processes.start("simulate", str(scene_file), "-o", str(path))
    assert processes.wait_for_rows(process, path)
    time.sleep(random.Random(11).uniform(0.2, 1.0))
    processes.stop(process, signal.SIGKILL)
    with h5py.File(path, "r") as file:
        rows = {file["trajectory"][name].shape[0] for name in ("t", "phi", "omega")}
        assert len(rows) == 1 and file.attrs["outcome"] == "running"
    with xr.open_dataset(path, group="trajectory", engine="h5netcdf") as steps:
        assert steps.sizes["t"] == rows.pop() > 1
    killed = read_trajectory(path)
    assert killed.outcome == "killed" and killed.writer.state == "gone"
    report = json.loads(_analyze_json(main, path))
    assert report["outcome"] == "killed" and "stopped without finishing" in report["message"]
    assert report["revolutions"] == killed.half_turn_times.size // 2 and f"{killed.t.size} rows" in report["message"]
    resumed = simulate(scene, path, resume=True)
    whole = simulate(scene, tmp_path / "whole.h5")
    assert resumed.outcome == whole.outcome == "tumbling"
    assert resumed.period == pytest.approx(whole.period, rel=1e-9)


def _analyze_json(main, path) -> str:
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["analyze", str(path), "--json"]) == 0
    return out.getvalue()


@pytest.mark.slow  # 10 s; make hardcases kills with SIGTERM at several moments
def test_sigterm_ends_a_run_as_ctrl_c_does_and_it_resumes(tmp_path):
    """SIGTERM (a batch scheduler's time limit) a moment into the run: exit status 143, a message, the
    file closed with outcome interrupted ("terminated (SIGTERM)"), and --resume finishes it with the
    uninterrupted period (before: killed at once, the file left saying running, nothing printed)."""
    scene = scene_from_dict(KILLED)
    scene_file = tmp_path / "graphene.toml"
    scene_file.write_text(scene_to_toml(scene))
    path = tmp_path / "terminated.h5"
    process = processes.start("simulate", str(scene_file), "-o", str(path))
    assert processes.wait_for_rows(process, path)
    time.sleep(0.3)
    status, _, err = processes.stop(process, signal.SIGTERM)
    assert status == 143 and "terminated (SIGTERM)" in err
    cut = read_trajectory(path)
    assert cut.outcome == "interrupted" and cut.message.startswith("terminated (SIGTERM) at t = ")
    assert cut.writer.state == "none"
    resumed = simulate(scene, path, resume=True)
    whole = simulate(scene, tmp_path / "whole.h5")
    assert resumed.period == pytest.approx(whole.period, rel=1e-9)


def test_resume_of_a_live_run_is_refused(tmp_path):
    """While a writer holds the file (here this process, as another would), --resume is refused
    before any work (before: it forked the file), and so is a second writer."""
    from dynplate.io.trajectory_file import TrajectoryWriter

    path = tmp_path / "live.h5"
    with TrajectoryWriter(path, {"scene_toml": scene_to_toml(scene_from_dict(ELLIPSE))}) as writer:
        writer.append_steps(np.array([0.0, 1.0]), np.array([0.0, -0.1]), np.array([-0.1, -0.1]))
        writer.commit()
        with pytest.raises(ParameterError, match="still running"):
            simulate(scene_from_dict(ELLIPSE), path, resume=True)
        with pytest.raises(ParameterError, match="being written by another run"):
            TrajectoryWriter.resume(path)
        assert read_trajectory(path).outcome == "running"
    assert read_trajectory(path).writer.state == "none"


def test_a_run_that_spent_its_step_budget_resumes_with_a_larger_one(tmp_path, uninterrupted):
    """max_steps reached: failed, then resumed with a larger numerics.max_steps (before: refused as
    another scene) to the uninterrupted period; the other limits may change too."""
    path = tmp_path / "budget.h5"
    short = {**ELLIPSE, "numerics": {**ELLIPSE["numerics"], "max_steps": 400}}
    cut = simulate(scene_from_dict(short), path)
    assert cut.outcome == "failed" and "numerics.max_steps = 400 exhausted" in cut.message
    resumed = simulate(scene_from_dict(ELLIPSE), path, resume=True)
    assert resumed.outcome == "tumbling"
    assert resumed.period == pytest.approx(uninterrupted.period, rel=1e-9)


def test_a_finished_run_goes_further_with_larger_limits(tmp_path, uninterrupted):
    """A tumbling run that stopped after one revolution, resumed with max_revolutions 3: its period
    and half turns equal the three-revolution run's; raised limits are the only change allowed."""
    path = tmp_path / "one.h5"
    one = {**ELLIPSE, "run": {**ELLIPSE["run"], "max_revolutions": 1}}
    assert simulate(scene_from_dict(one), path).revolutions == 1
    resumed = simulate(scene_from_dict(ELLIPSE), path, resume=True)
    assert resumed.outcome == "tumbling" and resumed.revolutions == 3
    np.testing.assert_allclose(resumed.half_turn_times, uninterrupted.half_turn_times, rtol=1e-9)
    assert "max_revolutions = 3" in resumed.attributes["scene_toml"]


def test_rows_a_kill_left_uneven_are_read_to_their_common_length(tmp_path):
    """A file of an older version killed between two appends (t holds a row more than phi and Omega,
    and a half turn after the last common row): read back, every dataset has the common rows and the
    half turns up to them (before: plot raised, analyze paired t(n) with phi(n - 1))."""
    import h5py

    path = tmp_path / "uneven.h5"
    with h5py.File(path, "w") as file:
        group = file.create_group("trajectory")
        group["t"], group["phi"], group["omega"] = np.arange(5.0), -0.1 * np.arange(4.0), -0.1 * np.ones(4)
        file.create_group("events")["half_turn_times"] = np.array([2.5, 4.0])
        file.attrs["outcome"] = "running"
    trajectory = read_trajectory(path)
    assert trajectory.t.size == trajectory.phi.size == trajectory.omega.size == 4
    np.testing.assert_array_equal(trajectory.half_turn_times, [2.5])
    assert trajectory.outcome == "killed"


def test_resume_refuses_a_finished_run_and_another_scene(tmp_path, uninterrupted):
    finished = tmp_path / "finished.h5"
    simulate(scene_from_dict({**ELLIPSE, "run": {**ELLIPSE["run"], "max_revolutions": 1}}), finished)
    with pytest.raises(ParameterError, match="has finished"):
        simulate(scene_from_dict({**ELLIPSE, "run": {**ELLIPSE["run"], "max_revolutions": 1}}), finished, resume=True)
    cut = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate(scene_from_dict(ELLIPSE), cut, progress=_interrupt_after(10.0))
    other = {**ELLIPSE, "platelet": {**ELLIPSE["platelet"], "aspect_ratio": 4.0}}
    with pytest.raises(ParameterError, match="another scene"):
        simulate(scene_from_dict(other), cut, resume=True)
    with pytest.raises(ParameterError, match="no such trajectory file"):
        simulate(scene_from_dict(ELLIPSE), tmp_path / "missing.h5", resume=True)
    assert read_trajectory(cut).outcome == "interrupted"  # refusals leave the file untouched


@pytest.mark.slow  # a table and two flexible runs: about a minute
def test_flexible_tabulated_run_resumes_to_the_integrator_tolerance(tmp_path):
    """Flexible (tabulated) run interrupted after a revolution: the resumed period equals the
    uninterrupted one to the integrator tolerance (rtol 1e-8; measured 5e-10)."""
    whole = simulate(scene_from_dict(FLEXIBLE), tmp_path / "whole.h5")
    path = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate(scene_from_dict(FLEXIBLE), path, progress=_interrupt_after(50.0))
    resumed = simulate(scene_from_dict(FLEXIBLE), path, resume=True)
    assert resumed.outcome == whole.outcome == "tumbling"
    assert resumed.period == pytest.approx(whole.period, rel=1e-8)
    assert resumed.theta.shape[0] == resumed.t.size


@pytest.mark.slow  # a second rigid body (graphene with slip) to assemble: about 15 s
def test_aligning_run_resumes_to_the_same_phi_c(tmp_path):
    """A rigid graphene platelet that aligns (a/b 10, slip 8), interrupted on its way: resumed, it
    settles at the uninterrupted run's phi_c (asserted to 1e-9 relative)."""
    spec = {
        "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 8.0},
        "run": {"t_end": 200.0},
        "numerics": {"resolution": 4, "joint_levels": 2, "chunks": 100},
    }
    whole = simulate(scene_from_dict(spec), tmp_path / "whole.h5")
    path = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate(scene_from_dict(spec), path, progress=_interrupt_after(4.0))
    assert read_trajectory(path).outcome == "interrupted"
    resumed = simulate(scene_from_dict(spec), path, resume=True)
    assert resumed.outcome == whole.outcome == "aligned"
    assert resumed.phi_c == pytest.approx(whole.phi_c, rel=1e-9)
