"""Sweeps (issue 11, items 3-4, checks b-d): a 2-worker LocalCluster equals the serial run point by
point, a re-run skips the points already in OUT, a failing point is recorded, not fatal, xarray reads
the NetCDF, and the phase diagram's boundary lies on the critical-slip curve to the grid spacing."""

import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import dynplate.sweeps.tasks as sweep_tasks
from dynplate.cli import main
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.validation import ParameterError
from dynplate.stokes.critical_slip import critical_slip_length
from dynplate.sweeps.blocks import blocks, run_block
from dynplate.sweeps.definition import load_sweep
from dynplate.sweeps.runner import run_sweep
from dynplate.sweeps.tasks import run_point

TINY = "resolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"


def sweep_file(tmp_path, axes: str, task: str = "omega", name: str = "sweep.toml"):
    path = tmp_path / name
    path.write_text(
        f'task = "{task}"\n[base.platelet]\nshape = "graphene"\naspect_ratio = 10.0\n'
        f"slip_length = 0.0\n[base.run]\nt_end = 100.0\n[base.numerics]\n{TINY}[axes]\n{axes}"
    )
    return path


def test_local_cluster_equals_the_serial_run(tmp_path):
    """Two points on a real 2-worker distributed.LocalCluster (one block: they share an assembly), equal
    to the bit to the block run here and to rounding to run_point, point by point; the file opens in
    xarray with the axis as its coordinate."""
    sweep = load_sweep(sweep_file(tmp_path, '"platelet.slip_over_b" = [0.3, 3.0]\n'))
    summary = run_sweep(sweep, tmp_path / "cluster.nc", workers=2, progress=False)
    assert summary["computed"] == 2 and summary["failed"] == 0
    with xr.open_dataset(tmp_path / "cluster.nc", engine="h5netcdf") as result:
        assert list(result.indexes) == ["platelet.slip_over_b"]
        np.testing.assert_array_equal(result["platelet.slip_over_b"].values, [0.3, 3.0])
        here = run_block("omega", [tables for _, tables in sweep.points()], [None, None])
        for k, (index, tables) in enumerate(sweep.points()):
            serial = run_point("omega", tables)
            assert result.outcome.values[k] == serial["outcome"] == here[k]["outcome"]
            assert result.bretherton.values[k] == here[k]["bretherton"]
            assert result.omega.values[k] == here[k]["omega"]
            assert result.bretherton.values[k] == pytest.approx(serial["bretherton"], rel=1e-13, abs=0)
            assert result.omega.values[k] == pytest.approx(serial["omega"], rel=1e-13, abs=1e-15)
        assert list(result.outcome.values) == ["tumbling", "aligned"]  # lambda_c/b = 0.81 between them
        assert result.phi_c.attrs["units"] == "rad" and "sweep_toml" in result.attrs
    assert main(["plot-sweep", str(tmp_path / "cluster.nc"), "-o", str(tmp_path / "curves.png")]) == 0
    assert (tmp_path / "curves.png").stat().st_size > 10_000  # one axis: the curves


def test_points_that_differ_in_the_slip_share_one_assembly(tmp_path, monkeypatch):
    """2 aspect ratios x 4 slips: two blocks of 4, each one assembly (counted), every point equal to
    run_point's to rounding."""
    import dynplate.stokes.rigid_body as rigid_body

    axes = '"platelet.aspect_ratio" = [10.0, 30.0]\n"platelet.slip_length" = [0.0, 0.01, 0.05, 0.2]\n'
    sweep = load_sweep(sweep_file(tmp_path, axes))
    grouped = blocks("omega", list(sweep.indices()), sweep.tables)
    assert [len(block) for block in grouped] == [4, 4]
    assemblies = []
    original = rigid_body.assemble_odd_body
    monkeypatch.setattr(rigid_body, "assemble_odd_body", lambda *a: assemblies.append(a) or original(*a))
    summary = run_sweep(sweep, tmp_path / "blocks.nc", workers=0, progress=False)
    assert len(assemblies) == 2 and summary["failed"] == 0
    with xr.open_dataset(tmp_path / "blocks.nc", engine="h5netcdf") as result:
        for index, tables in sweep.points():
            found = {name: result[name].values[index] for name in ("outcome", "bretherton", "omega")}
            serial = run_point("omega", tables)
            assert found["outcome"] == serial["outcome"]
            assert found["bretherton"] == pytest.approx(serial["bretherton"], rel=1e-13, abs=0)
            assert found["omega"] == pytest.approx(serial["omega"], rel=1e-13, abs=1e-15)


def test_dask_tasks_are_runs_of_neighbouring_blocks():
    """Omega blocks travel to workers in runs of neighbours (which mostly share a panel layout, so a
    worker loads its programs once): every block once, in order; at least RUNS_PER_WORKER runs per
    worker while there are blocks enough; at most RUN_POINTS points a run. The points of the other
    tasks, seconds to minutes each, travel one block a run."""
    from dynplate.sweeps.blocks import RUN_POINTS, RUNS_PER_WORKER, runs

    phase_diagram = [[(a, s) for s in range(16)] for a in range(12)]  # 12 aspect ratios x 16 slips
    found = runs("omega", phase_diagram, 2)
    assert [block for run in found for block in run] == phase_diagram
    assert len(found) == RUNS_PER_WORKER * 2 and {len(run) for run in found} == {3}
    atlas = [[(a, s) for s in range(64)] for a in range(250)]
    assert max(sum(len(b) for b in run) for run in runs("omega", atlas, 2)) <= RUN_POINTS
    assert [len(run) for run in runs("omega", phase_diagram, 100)] == [1] * 12
    assert runs("omega", [], 2) == [] and runs("omega", [[(0,)]], 2) == [[[(0,)]]]
    simulations = [[(a,)] for a in range(500)]
    assert runs("simulate", simulations, 2) == [[block] for block in simulations]


def test_a_sweep_on_workers_does_not_import_jax_in_the_sweeping_process(tmp_path):
    """Only the workers compute: the sweeping process, up to submitting the points, never imports
    JAX (0.7 s of the phase diagram's whole process)."""
    path = sweep_file(tmp_path, '"platelet.slip_over_b" = [0.3, 3.0]\n')
    script = (
        "import sys\n"
        "import dynplate.sweeps.runner as runner\n"
        "from dynplate.cli import main\n"
        "def submitted(*args):\n"
        "    print('jax' in sys.modules)\n"
        "    raise SystemExit(0)\n"
        "runner._run_on_dask = submitted\n"
        f"main(['sweep', {str(path)!r}, '-o', {str(tmp_path / 'out.nc')!r}, '--workers', '2'])\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "False", done.stderr[-2000:]


@pytest.mark.slow  # a second cluster: 30 s
def test_running_scheduler_is_used_through_the_command_line(tmp_path, capsys):
    """--scheduler ADDRESS: the points go to a cluster started outside dynplate (here a LocalCluster
    of 2 workers standing in for `dask scheduler` and `dask worker`), same results as serial."""
    from distributed import LocalCluster

    path = sweep_file(tmp_path, '"platelet.slip_over_b" = [0.3, 3.0]\n')
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        assert (
            main(
                [
                    "sweep",
                    str(path),
                    "-o",
                    str(tmp_path / "remote.nc"),
                    "--scheduler",
                    cluster.scheduler_address,
                    "--json",
                ]
            )
            == 0
        )
    assert json.loads(capsys.readouterr().out)["computed"] == 2
    with xr.open_dataset(tmp_path / "remote.nc", engine="h5netcdf") as result:
        points = [tables for _, tables in load_sweep(path).points()]
        here = run_block("omega", points, [None] * len(points))
        for k, tables in enumerate(points):
            assert result.bretherton.values[k] == here[k]["bretherton"]
            assert result.bretherton.values[k] == pytest.approx(run_point("omega", tables)["bretherton"], rel=1e-13)


def test_rerun_skips_done_points_and_a_failing_point_is_recorded(tmp_path, monkeypatch):
    """Serial sweep of four points where one raises (injected): recorded as failed with its message,
    the others done. A killed sweep is mimicked by blanking one done point in OUT: the re-run
    computes that one and the failed one (retried), skips the rest, and a different sweep is refused."""
    original = sweep_tasks.TASK_FUNCTIONS["omega"]

    def failing_at_30(tables, path):
        if tables["platelet"]["aspect_ratio"] == 30.0:
            raise RuntimeError("injected failure")
        return original(tables, path)

    monkeypatch.setitem(sweep_tasks.TASK_FUNCTIONS, "omega", failing_at_30)
    path = sweep_file(tmp_path, '"platelet.aspect_ratio" = [10.0, 20.0, 30.0, 40.0]\n"platelet.slip_over_b" = [3.0]\n')
    out = tmp_path / "sweep.nc"
    first = run_sweep(load_sweep(path), out, workers=0, progress=False)
    assert first["computed"] == 4 and first["failed"] == 1
    with xr.open_dataset(out, engine="h5netcdf") as result:
        outcomes = list(result.outcome.values[:, 0])
        assert outcomes == ["aligned", "aligned", "failed", "aligned"]
        assert "RuntimeError: injected failure" in result.message.values[2, 0]
        kept = result.bretherton.values.copy()
        partial = result.load()
    partial["outcome"].values[1, 0] = ""  # as if killed before this point was written
    partial.to_netcdf(out, engine="h5netcdf")
    monkeypatch.setitem(sweep_tasks.TASK_FUNCTIONS, "omega", original)
    second = run_sweep(load_sweep(path), out, workers=0, progress=False)
    assert second["computed"] == 2 and second["skipped"] == 2 and second["failed"] == 0
    with xr.open_dataset(out, engine="h5netcdf") as result:
        assert list(result.outcome.values[:, 0]) == ["aligned"] * 4
        np.testing.assert_array_equal(result.bretherton.values[[0, 1, 3]], kept[[0, 1, 3]])
    other = sweep_file(tmp_path, '"platelet.aspect_ratio" = [10.0]\n', name="other.toml")
    with pytest.raises(ParameterError, match="holds another sweep"):
        run_sweep(load_sweep(other), out, workers=0, progress=False)


@pytest.mark.parametrize(
    "axes, named",
    [
        ('"platelet.slip_length" = []\n', "give at least one value"),
        ('"platelet.slip_length" = { geomspace = [0, 1, 3] }\n', "geomspace needs start and stop > 0"),
        ('"platelet.slip_length" = { logspace = [0, 1, 3] }\n', "give a list of values"),
        ('"slip_length" = [0.1]\n', "name a scene key"),
        ('"platelet.slip_length" = [-1.0]\n', "sweep point (platelet.slip_length = -1.0)"),
        ('"platelet.colour" = [1.0]\n', "unknown key(s) platelet.colour"),
    ],
)
def test_bad_sweep_files_are_named_before_any_work(tmp_path, axes, named):
    with pytest.raises(ParameterError) as error:
        load_sweep(sweep_file(tmp_path, axes))
    assert named in str(error.value)
    assert main(["sweep", str(sweep_file(tmp_path, axes)), "-o", str(tmp_path / "x.nc")]) == 2


def test_phase_diagram_boundary_lies_on_the_critical_curve(tmp_path, capsys):
    """A 3 x 6 sweep (a/b = 10, 30, 100; lambda/b geometric from 0.3 to 3) and its plot: in each
    column the last tumbling and the first aligned slip bracket lambda_c/b of critical-slip at that
    a/b, so the boundary lies on the curve to the grid spacing."""
    path = sweep_file(
        tmp_path,
        '"platelet.aspect_ratio" = [10.0, 30.0, 100.0]\n"platelet.slip_over_b" = { geomspace = [0.3, 3.0, 6] }\n',
    )
    out = tmp_path / "phase.nc"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["computed"] == 18
    with xr.open_dataset(out, engine="h5netcdf") as result:
        slips = result["platelet.slip_over_b"].values
        for k, aspect in enumerate(result["platelet.aspect_ratio"].values):
            outcome = list(result.outcome.values[k])
            first_aligned = outcome.index("aligned")
            assert outcome[:first_aligned] == ["tumbling"] * first_aligned and first_aligned > 0
            assert set(outcome[first_aligned:]) == {"aligned"}
            critical = critical_slip_length(
                Platelet("graphene", float(aspect)), Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
            )
            assert slips[first_aligned - 1] < critical.slip_over_b <= slips[first_aligned]
    figure = tmp_path / "phase.png"
    assert main(["plot-sweep", str(out), "-o", str(figure), "--no-critical-curve", "--json"]) == 0
    assert figure.stat().st_size > 10_000 and "critical_curve" not in json.loads(capsys.readouterr().out)


@pytest.mark.slow  # 24 critical slips: 15 s
def test_phase_diagram_plot_draws_the_critical_curve(tmp_path, capsys):
    path = sweep_file(tmp_path, '"platelet.aspect_ratio" = [10.0, 100.0]\n"platelet.slip_over_b" = [0.5, 2.0]\n')
    out = tmp_path / "phase.nc"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "0"]) == 0
    assert main(["plot-sweep", str(out), "-o", str(tmp_path / "phase.png"), "--json"]) == 0
    curve = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["critical_curve"]
    assert len(curve["platelet.slip_over_b"]) == 24 and curve["aspect_ratio"][0] == 10.0
    tiny = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    assert curve["platelet.slip_over_b"][-1] == pytest.approx(
        critical_slip_length(Platelet("graphene", 100.0), tiny).slip_over_b, rel=1e-12
    )


def test_every_task_fills_its_variables(tmp_path):
    """One point per task, serial: critical-slip gives lambda_c (equal to the direct call),
    equilibrium phi_c (rigid graphene above lambda_c), simulate a trajectory file per point with the
    Jeffery period of an r = 2 ellipse."""
    tiny = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    critical = run_sweep(
        load_sweep(sweep_file(tmp_path, '"platelet.aspect_ratio" = [10.0]\n', task="critical-slip", name="c.toml")),
        tmp_path / "c.nc",
        workers=0,
        progress=False,
    )
    equilibrium = run_sweep(
        load_sweep(sweep_file(tmp_path, '"platelet.slip_over_b" = [3.0]\n', task="equilibrium", name="e.toml")),
        tmp_path / "e.nc",
        workers=0,
        progress=False,
    )
    assert critical["failed"] == equilibrium["failed"] == 0
    with xr.open_dataset(tmp_path / "c.nc", engine="h5netcdf") as result:
        assert result.critical_slip_over_b.values[0] == pytest.approx(
            critical_slip_length(Platelet("graphene", 10.0), tiny).slip_over_b, rel=1e-12
        )
    with xr.open_dataset(tmp_path / "e.nc", engine="h5netcdf") as result:
        assert result.outcome.values[0] == "aligned" and 0.0 < result.phi_c.values[0] < 0.3
    path = tmp_path / "s.toml"
    path.write_text(
        'task = "simulate"\n[base.platelet]\nshape = "ellipse"\naspect_ratio = 2.0\n'
        "slip_length = 0.0\n[base.run]\nt_end = 40.0\nmax_revolutions = 1\n"
        f'[base.numerics]\n{TINY}[axes]\n"run.phi0" = [0.0]\n'
    )
    simulated = run_sweep(load_sweep(path), tmp_path / "s.nc", workers=0, progress=False)
    assert simulated["failed"] == 0 and (tmp_path / "s.points" / "point-0.h5").is_file()
    with xr.open_dataset(tmp_path / "s.nc", engine="h5netcdf") as result:
        assert result.outcome.values[0] == "tumbling"
        assert result.period.values[0] == pytest.approx(2 * np.pi * 2.5, rel=1e-6)


@pytest.mark.slow  # a sweep process killed with SIGKILL after its first points, then run again
def test_sweep_killed_with_sigkill_is_continued(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    # ten geometries (ten blocks of two slip lengths): the points finish a block at a time
    axes = '"platelet.aspect_ratio" = { geomspace = [5, 50, 10] }\n"platelet.slip_over_b" = [0.3, 3.0]\n'
    path = sweep_file(tmp_path, axes)
    out = tmp_path / "killed.nc"
    command = [sys.executable, "-m", "dynplate.cli", "sweep", str(path), "-o", str(out), "--workers", "0"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and process.poll() is None:
        if out.exists():
            with xr.open_dataset(out, engine="h5netcdf") as partial:
                done = int((partial.outcome.values != "").sum())
            if 0 < done < 20:
                process.send_signal(signal.SIGKILL)
                break
        time.sleep(0.2)
    process.wait()
    assert 0 < done < 20, "the sweep finished before it could be killed"
    summary = run_sweep(load_sweep(path), out, workers=0, progress=False)
    assert summary["skipped"] >= done and summary["computed"] == 20 - summary["skipped"]
    with xr.open_dataset(out, engine="h5netcdf") as result:
        assert set(result.outcome.values.ravel()) == {"aligned", "tumbling"}


def test_a_changed_base_scene_or_version_recomputes_the_points(tmp_path, monkeypatch):
    """A sweep whose base is a scene file: edited after a run, the re-run recomputes every point (its
    point_key differs; before: the old results were kept under the new scene); unchanged, it skips
    them; a new dynplate version recomputes them too."""
    from dynplate.runtime import versions

    scene = tmp_path / "base.toml"
    scene.write_text(
        f'[platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.0\n[run]\nt_end = 1.0\n'
        f"[numerics]\n{TINY}"
    )
    path = tmp_path / "sweep.toml"
    path.write_text('task = "omega"\nbase = "base.toml"\n[axes]\n"platelet.slip_over_b" = [0.3, 3.0]\n')
    out = tmp_path / "out.nc"
    assert run_sweep(load_sweep(path), out, workers=0, progress=False)["computed"] == 2
    assert run_sweep(load_sweep(path), out, workers=0, progress=False)["skipped"] == 2
    with xr.open_dataset(out, engine="h5netcdf") as result:
        before = result.bretherton.values.copy()
    scene.write_text(scene.read_text().replace("aspect_ratio = 10.0", "aspect_ratio = 20.0"))
    assert run_sweep(load_sweep(path), out, workers=0, progress=False)["computed"] == 2
    with xr.open_dataset(out, engine="h5netcdf") as result:
        assert np.all(result.bretherton.values != before)
        expected = run_point("omega", load_sweep(path).tables((0,)))["bretherton"]
        assert result.bretherton.values[0] == pytest.approx(expected, rel=1e-13)  # shared assembly: rounding
    monkeypatch.setattr(versions, "dynplate_version", lambda: "99.0.0")
    assert run_sweep(load_sweep(path), out, workers=0, progress=False)["computed"] == 2


def test_absurd_or_duplicated_sweeps_are_refused_before_any_work(tmp_path, monkeypatch):
    """More than MAX_POINTS points, a repeated value, slip_length beside slip_over_b: named errors.
    A large sweep within the cap is checked one scene per axis value (2000 for 10^6 points), not one
    per point (before: 9e4 points took 47 s to load)."""
    import dynplate.core.scene as scene_module

    huge = sweep_file(
        tmp_path,
        '"platelet.aspect_ratio" = { linspace = [5, 500, 10000] }\n'
        '"platelet.slip_length" = { linspace = [0, 1, 10000] }\n',
        name="huge.toml",
    )
    with pytest.raises(ParameterError, match="more than MAX_POINTS"):
        load_sweep(huge)
    with pytest.raises(ParameterError, match="appears twice"):
        load_sweep(sweep_file(tmp_path, '"platelet.slip_length" = [0.1, 0.2, 0.1]\n'))
    with pytest.raises(ParameterError, match="both given"):
        load_sweep(sweep_file(tmp_path, '"platelet.slip_length" = [0.1]\n"platelet.slip_over_b" = [1.0]\n'))
    calls = []
    real = scene_module.scene_from_dict
    monkeypatch.setattr(scene_module, "scene_from_dict", lambda tables: calls.append(1) or real(tables))
    big = load_sweep(
        sweep_file(
            tmp_path,
            '"platelet.aspect_ratio" = { geomspace = [5, 500, 1000] }\n'
            '"platelet.slip_over_b" = { geomspace = [0.1, 10, 1000] }\n',
        )
    )
    assert big.shape == (1000, 1000) and len(calls) == 2000


def test_a_point_whose_values_combine_badly_is_recorded_not_fatal(tmp_path):
    """Each axis value is valid with the others' first values, but one combination is not (an ellipse
    has one layer): that point is failed with the scene's message, the rest done."""
    path = tmp_path / "mixed.toml"
    path.write_text(
        'task = "omega"\n[base.platelet]\naspect_ratio = 10.0\nslip_length = 0.0\n[base.run]\n'
        f't_end = 1.0\n[base.numerics]\n{TINY}[axes]\n"platelet.shape" = ["graphene", "ellipse"]\n'
        '"platelet.layers" = [1, 2]\n'
    )
    summary = run_sweep(load_sweep(path), tmp_path / "mixed.nc", workers=0, progress=False)
    with xr.open_dataset(tmp_path / "mixed.nc", engine="h5netcdf") as result:
        outcomes = result.outcome.values
        assert list(outcomes[0]) == ["tumbling", "tumbling"] and outcomes[1, 0] == "tumbling"
        assert summary["failed"] == 1 and outcomes[1, 1] == "failed"
        assert result.message.values[1, 1].startswith("scene: platelet.layers = 2 applies")


def test_a_second_sweep_on_the_same_output_is_refused(tmp_path):
    """While one process writes OUT (its lock held here), a second sweep on it is refused with a
    clear message (before: BlockingIOError on the shared temporary name)."""
    from dynplate.io.run_file import WriterLock

    out = tmp_path / "shared.nc"
    lock = WriterLock(out)
    try:
        with pytest.raises(ParameterError, match="being written by another run"):
            run_sweep(
                load_sweep(sweep_file(tmp_path, '"platelet.slip_over_b" = [0.3]\n')), out, workers=0, progress=False
            )
    finally:
        lock.release()
    assert (
        run_sweep(load_sweep(sweep_file(tmp_path, '"platelet.slip_over_b" = [0.3]\n')), out, workers=0, progress=False)[
            "computed"
        ]
        == 1
    )


def test_tolerance_chooses_each_points_grid(tmp_path):
    """numerics.tolerance in the base scene: the omega task's points carry an error estimate within it
    (before: ignored, no accuracy field)."""
    path = tmp_path / "tolerance.toml"
    path.write_text(
        'task = "omega"\n[base.platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.0\n'
        '[base.run]\nt_end = 1.0\n[base.numerics]\ntolerance = 1e-6\n[axes]\n"platelet.slip_over_b" = [3.0]\n'
    )
    run_sweep(load_sweep(path), tmp_path / "tolerance.nc", workers=0, progress=False)
    with xr.open_dataset(tmp_path / "tolerance.nc", engine="h5netcdf") as result:
        assert 0 < result.error_estimate.values[0] <= 1e-6
