"""Resume (issue 10, item 3 and check c): a run interrupted, failed or killed (SIGKILL) continues from
its last saved row to the outcome of an uninterrupted run; files stay readable while a run goes; a
finished run or another scene's file is refused."""

import json
import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dynplate.hdf5 import read_attributes, read_trajectory
from dynplate.scene import scene_from_dict, scene_to_toml
from dynplate.validation import ParameterError
from integrators import simulate

# Rigid ellipse a/b = 5 (Jeffery period 2 pi (5 + 1/5) = 32.67): three revolutions in 40 chunks.
ELLIPSE = {"platelet": {"shape": "ellipse", "aspect_ratio": 5.0, "slip_length": 0.0},
           "run": {"t_end": 200.0, "max_revolutions": 3},
           "numerics": {"resolution": 4, "chunks": 40}}
LONG = {**ELLIPSE, "run": {"t_end": 2500.0, "max_revolutions": 60}, "numerics": {"resolution": 4, "chunks": 400}}
# Flexible, tabulated (a/b = 10, no slip, rigidity 1, 96 surface nodes).
FLEXIBLE = {"platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.0, "rigidity": 1.0},
            "run": {"t_end": 200.0, "max_revolutions": 2},
            "numerics": {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8, "chunks": 40,
                         "quasi_static": "tabulated", "rtol": 1e-8, "atol": 1e-10}}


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


@pytest.mark.slow  # subprocesses that each compile the run: about a minute
def test_killed_run_stays_readable_and_resumes(tmp_path):
    """`dynplate simulate` killed with SIGKILL at random moments of a long run (60 revolutions in
    400 chunks): each time the file opens, its datasets agree in length to within the row being
    written and its outcome is still "running"; the last one resumes to the uninterrupted period."""
    scene = scene_from_dict(LONG)
    scene_file = tmp_path / "ellipse.toml"
    scene_file.write_text(scene_to_toml(scene))
    rng = random.Random(7)
    environment = {**os.environ, "PYTHONUNBUFFERED": "1"}
    for attempt in range(4):
        path = tmp_path / f"killed{attempt}.h5"
        process = subprocess.Popen([sys.executable, "-m", "dynplate.cli", "simulate", str(scene_file),
                                    "-o", str(path)], env=environment, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and process.poll() is None:
            if path.exists():
                try:
                    if read_attributes(path)[1] > 1:
                        break
                except OSError:
                    pass  # the writer is creating the file
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 0.3))
        process.send_signal(signal.SIGKILL)
        process.wait()
        killed = read_trajectory(path)
        lengths = {killed.t.size, killed.phi.size, killed.omega.size}
        assert max(lengths) - min(lengths) <= 1 and killed.t.size > 1
        if killed.outcome == "running":
            break
    assert killed.outcome == "running", "the run finished before every kill"
    resumed = simulate(scene, path, resume=True)
    whole = simulate(scene, tmp_path / "whole.h5")
    assert resumed.outcome == whole.outcome == "tumbling"
    assert resumed.period == pytest.approx(whole.period, rel=1e-9)


def test_resume_refuses_a_finished_run_and_another_scene(tmp_path, uninterrupted):
    finished = tmp_path / "finished.h5"
    simulate(scene_from_dict({**ELLIPSE, "run": {**ELLIPSE["run"], "max_revolutions": 1}}), finished)
    with pytest.raises(ParameterError, match="has finished"):
        simulate(scene_from_dict({**ELLIPSE, "run": {**ELLIPSE["run"], "max_revolutions": 1}}), finished,
                 resume=True)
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
    spec = {"platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 8.0},
            "run": {"t_end": 200.0}, "numerics": {"resolution": 4, "joint_levels": 2, "chunks": 100}}
    whole = simulate(scene_from_dict(spec), tmp_path / "whole.h5")
    path = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate(scene_from_dict(spec), path, progress=_interrupt_after(4.0))
    assert read_trajectory(path).outcome == "interrupted"
    resumed = simulate(scene_from_dict(spec), path, resume=True)
    assert resumed.outcome == whole.outcome == "aligned"
    assert resumed.phi_c == pytest.approx(whole.phi_c, rel=1e-9)
