"""Hard cases at the edges of a run's life: runs of 10^3 to 10^4 revolutions and t up to 1e6 that must
end by themselves with their period as accurate at the last revolution as at the first, and runs
killed (SIGKILL) at many moments or stopped (SIGTERM) that must leave a file plain h5py and xarray
open and resume to the uninterrupted period. All are slow (`make hardcases`); measured values are in
each docstring."""

import math
import random
import signal
import time

import h5py
import numpy as np
import processes
import pytest
import xarray as xr

from dynplate import Discretization, Platelet, critical_slip_length
from dynplate.core.scene import scene_from_dict, scene_to_toml
from dynplate.io.trajectory import read_trajectory
from integrators import simulate

TINY = {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8}  # 96 surface nodes


def closed_form_period(bretherton: float) -> float:
    return 4.0 * math.pi / math.sqrt((1.0 - bretherton) * (1.0 + bretherton))


def near_critical_slip(below_over_b: float) -> float:
    """lambda_c - below_over_b * b of single-layer graphene a/b 10 on the TINY grid."""
    critical = critical_slip_length(Platelet("graphene", 10.0, slip_length=0.0), Discretization(**TINY)).slip_length
    return critical - below_over_b / 10.0


LONG_RUNS = [
    pytest.param("ellipse", 3.0, 0.0, 1e-10, 1000, 2.2e4, id="Jeffery r=3, 1000 revolutions, rtol 1e-10"),
    pytest.param("ellipse", 3.0, 0.0, 1e-6, 10000, 2.2e5, id="Jeffery r=3, 10^4 revolutions, rtol 1e-6"),
    pytest.param("graphene", 10.0, 0.05, 1e-8, 3000, 2.1e5, id="graphene lambda/b 0.5, 3000 revolutions, rtol 1e-8"),
    pytest.param("graphene", 10.0, None, 1e-10, 100000, 1.2e6, id="graphene near lambda_c, t to 1.2e6, rtol 1e-10"),
]


@pytest.mark.slow
@pytest.mark.parametrize("shape, aspect, slip, rtol, revolutions, t_end", LONG_RUNS)
def test_long_runs_end_by_themselves_with_their_period(
    shape, aspect, slip, rtol, revolutions, t_end, hard_case, tmp_path
):
    """Each run reaches its revolutions or t_end (before: 782 Jeffery revolutions at t = 16388, the
    crossing's root find out of steps); its mean period and its last revolution's period equal
    4 pi / sqrt(1 - B^2) of the run's own B within 100 rtol, and the reported estimate covers the
    mean's error (measured: 3e-12 at r = 3 and rtol 1e-10 over 1000 revolutions, the worst single
    revolution 7e-12)."""
    slip = near_critical_slip(2e-6) if slip is None else slip
    scene = scene_from_dict(
        {
            "platelet": {"shape": shape, "aspect_ratio": aspect, "slip_length": slip},
            "run": {"t_end": t_end, "max_revolutions": revolutions},
            "numerics": {**TINY, "rtol": rtol, "atol": rtol / 100, "max_steps": 10**8},
        }
    )
    trajectory = simulate(scene, tmp_path / "long.h5")
    expected = closed_form_period(trajectory.attributes["bretherton"])
    periods = np.diff(np.concatenate([[0.0], trajectory.half_turn_times[1::2]]))
    worst = float(np.max(np.abs(periods / expected - 1.0)))
    error = abs(trajectory.period / expected - 1.0)
    hard_case(
        status=trajectory.outcome,
        invariant=f"{trajectory.revolutions} periods = 4 pi / sqrt(1 - B^2)",
        error=worst,
        bound=100 * rtol,
    )
    assert trajectory.outcome == "tumbling"
    assert trajectory.revolutions == revolutions or trajectory.t[-1] == pytest.approx(t_end, rel=1e-12)
    assert worst <= 100 * rtol and abs(periods[-1] / expected - 1.0) <= 100 * rtol
    assert error * expected <= trajectory.period_error_estimate


# The review's killed run on 96 surface nodes: rigid graphene a/b 10, slip 0.05 (lambda/b 0.5).
def killed_scene(rtol: float, revolutions: int) -> dict:
    return {
        "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.05},
        "run": {"t_end": 40000.0, "max_revolutions": revolutions},
        "numerics": {**TINY, "rtol": rtol, "atol": rtol / 100, "chunks": 400, "max_steps": 10**7},
    }


# A flexible one whose table is made once (tabulated: a run costs what a rigid one does).
FLEXIBLE = {
    "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.0, "rigidity": 1.0},
    "run": {"t_end": 40000.0, "max_revolutions": 120},
    "numerics": {**TINY, "chunks": 400, "quasi_static": "tabulated", "rtol": 1e-10, "atol": 1e-12, "max_steps": 10**7},
}

KILLS = [
    pytest.param(killed_scene(1e-13, 100), id="graphene rtol 1e-13, 100 revolutions"),
    pytest.param(killed_scene(1e-9, 1500), id="graphene rtol 1e-9"),
    pytest.param(FLEXIBLE, id="flexible tabulated rtol 1e-10"),
]


@pytest.mark.slow
@pytest.mark.parametrize("spec", KILLS)
def test_runs_killed_at_many_moments_open_and_resume_to_the_same_period(spec, hard_case, tmp_path):
    """SIGKILL at six random moments of the integration: each time the file opens with plain h5py and
    with xarray, every per-step dataset has the same rows, and --resume (in this process) ends with
    the uninterrupted period to 1e-9 (once, 4 of 6 resumes at rtol 1e-13 failed)."""
    scene = scene_from_dict(spec)
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(scene_to_toml(scene))
    whole = simulate(scene, tmp_path / "whole.h5")
    rng = random.Random(2026)
    worst, killed_runs = 0.0, 0
    for attempt in range(6):
        path = tmp_path / f"killed{attempt}.h5"
        process = processes.start("simulate", str(scene_file), "-o", str(path))
        assert processes.wait_for_rows(process, path)
        time.sleep(rng.uniform(0.0, 4.0))
        processes.stop(process, signal.SIGKILL)
        with h5py.File(path, "r") as file:
            names = [name for name in ("t", "phi", "omega", "theta") if name in file["trajectory"]]
            assert len({file["trajectory"][name].shape[0] for name in names}) == 1
        with xr.open_dataset(path, group="trajectory", engine="h5netcdf") as steps:
            assert steps.sizes["t"] >= 1
        cut = read_trajectory(path)
        if cut.outcome == "killed":
            killed_runs += 1
            resumed = simulate(scene, path, resume=True)
        else:  # the run ended before the signal: nothing to resume
            resumed = cut
        assert resumed.outcome == whole.outcome == "tumbling"
        worst = max(worst, abs(resumed.period / whole.period - 1.0))
    hard_case(
        status=f"{killed_runs} of 6 killed mid-run, resumed",
        invariant="period = uninterrupted",
        error=worst,
        bound=1e-9,
    )
    assert killed_runs >= 3 and worst <= 1e-9


@pytest.mark.slow
def test_sigterm_at_several_moments_interrupts_and_resumes(hard_case, tmp_path):
    """SIGTERM at three moments: exit 143, outcome interrupted with the SIGTERM message, and the
    resumed period equal to the uninterrupted one to 1e-9."""
    scene = scene_from_dict(killed_scene(1e-10, 600))
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(scene_to_toml(scene))
    whole = simulate(scene, tmp_path / "whole.h5")
    worst = 0.0
    for attempt, delay in enumerate((0.0, 1.0, 2.5)):
        path = tmp_path / f"term{attempt}.h5"
        process = processes.start("simulate", str(scene_file), "-o", str(path))
        assert processes.wait_for_rows(process, path)
        time.sleep(delay)
        status, _, err = processes.stop(process, signal.SIGTERM)
        cut = read_trajectory(path)
        assert status == 143 and cut.outcome == "interrupted" and "SIGTERM" in cut.message, err
        worst = max(worst, abs(simulate(scene, path, resume=True).period / whole.period - 1.0))
    hard_case(status="interrupted (SIGTERM), resumed", invariant="period = uninterrupted", error=worst, bound=1e-9)
    assert worst <= 1e-9
