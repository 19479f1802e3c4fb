"""Every file a run writes is read by the commands that take files, and every other file is named:
Brownian paths are analysed and plotted like trajectories (one writer and reader protocol for both),
a sweep's NetCDF and a file that is not HDF5 get a named error (exit 2); printed JSON is valid at any
depth."""

import json
import math

import h5py
import numpy as np
import pytest

from dynplate.cli import json_safe, main
from dynplate.io.brownian_file import read_brownian
from dynplate.io.run_file import writer_status
from integrators.langevin import simulate_langevin


def run_json(capsys, argv, status=0):
    assert main(argv) == status, capsys.readouterr().err
    return json.loads(capsys.readouterr().out, parse_constant=_refuse)


def _refuse(name):
    raise AssertionError(f"invalid JSON constant {name}")


@pytest.fixture(scope="module")
def brownian_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("brownian") / "paths.h5"
    simulate_langevin(1.25, 30.0, path, realisations=64, t_end=50.0, dt=0.05, saves=100, seed=3, chunks=4)
    return path


def test_analyze_and_plot_read_a_brownian_file(brownian_file, tmp_path, capsys):
    """analyze: the paths' moments with their standard errors beside the Fokker-Planck values of the
    drift recorded in the file (before: a traceback); plot: the histogram against that density."""
    report = run_json(capsys, ["analyze", str(brownian_file), "--json"])
    assert report["outcome"] == "finished" and report["realisations"] == 64 and report["saved_times"] == 101
    for key in ("mean_cos_2phi", "mean_rotation_rate"):
        assert abs(report[key] - report["fokker_planck"][key]) < 5 * report[key + "_error"] + 1e-3
    assert run_json(capsys, ["plot", str(brownian_file), "-o", str(tmp_path / "b.png"), "--json"])["figure"].endswith(
        "b.png"
    )
    assert (tmp_path / "b.png").stat().st_size > 0


def test_brownian_files_carry_versions_and_open_in_plain_h5py(brownian_file):
    with h5py.File(brownian_file, "r") as file:
        assert {"dynplate_version", "jax_version", "diffrax_version"} <= set(file.attrs)
        assert file["brownian/phi"].shape == (101, 64)
    assert writer_status(brownian_file).state == "none"


def test_an_interrupted_brownian_run_keeps_its_chunks_and_says_so(tmp_path, monkeypatch):
    """Ctrl-C in the third chunk: the file says interrupted (before: running) with the two chunks done."""
    import integrators.langevin as langevin

    real, calls = langevin._paths, []

    def interrupted(*args):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(langevin, "_paths", interrupted)
    path = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate_langevin(1.25, 30.0, path, realisations=8, t_end=40.0, dt=0.05, saves=80, chunks=4)
    paths = read_brownian(path)
    assert paths.outcome == "interrupted" and paths.message.startswith("interrupted at t = 20")
    assert paths.t.size == 41 and paths.phi.shape == (41, 8)


def test_files_that_are_not_run_files_are_named(tmp_path, capsys):
    """A sweep's NetCDF, an HDF5 file of another program, a text file, a missing file: exit 2 from
    analyze and plot, with what the file is."""
    import xarray as xr

    sweep = tmp_path / "sweep.nc"
    xr.Dataset({"phi_c": ("x", [0.1])}, attrs={"sweep_toml": "task = 'omega'", "axes": '["x"]'}).to_netcdf(
        sweep, engine="h5netcdf"
    )
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as file:
        file["data"] = np.arange(3)
    text = tmp_path / "notes.txt"
    text.write_text("not a trajectory")
    for path, said in (
        (sweep, "is a sweep file"),
        (other, "not one dynplate simulate wrote (groups: data)"),
        (text, "is not an HDF5 file"),
        (tmp_path / "missing.h5", "does not exist"),
    ):
        for command in ("analyze", "plot"):
            argv = [command, str(path)] + (["-o", str(tmp_path / "x.png")] if command == "plot" else [])
            assert main(argv) == 2
            assert said in capsys.readouterr().err
    assert main(["plot", str(text), "-o", str(tmp_path / "x.docx")]) == 2
    assert "suffix must be one of" in capsys.readouterr().err


def test_json_is_valid_at_every_depth():
    """NaN and infinities nested in lists and dicts become null and "inf"/"-inf" (before: only the
    top level was cleaned and json.dumps wrote NaN / Infinity)."""
    record = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf, "d": [math.nan]}], "e": (math.nan,)}
    text = json.dumps(json_safe(record), allow_nan=False)
    assert json.loads(text) == {"a": None, "b": [1.0, "inf", {"c": "-inf", "d": [None]}], "e": [None]}


def test_brownian_paths_are_saved_on_their_step_grid():
    """Saved times are whole numbers of steps (before: t_end = 333 at dt = 0.01 and 2000 saves put
    each saved phi 0.65 of a step past a step, where diffrax interpolates the path linearly)."""
    from integrators.langevin import saved_times

    for t_end, dt, saves in ((333.0, 0.01, 2000), (100.0, 0.05, 2000), (1.0, 0.3, 10), (50.0, 0.05, 100)):
        times = saved_times(t_end, dt, saves)
        steps = times / dt
        assert np.max(np.abs(steps - np.round(steps))) < 1e-6 and times[-1] <= t_end + 1e-12
        assert times.size >= 2 and np.all(np.diff(times) > 0)


def test_statistics_of_paths_streamed_in_blocks_equal_those_in_memory(brownian_file, monkeypatch):
    """The moments read in blocks of three rows (as a million realisations are) equal the same
    moments over the whole array."""
    import dynplate.io.brownian_file as module
    from dynplate.io.brownian_file import path_statistics

    paths = read_brownian(brownian_file)
    whole = path_statistics(paths, 5.0)
    monkeypatch.setattr(module, "BLOCK_VALUES", 3 * paths.realisations)
    streamed = path_statistics(paths, 5.0)
    phi = paths.phi[paths.t >= 5.0]
    assert streamed == pytest.approx(whole, rel=1e-12)
    assert whole["mean_cos_2phi"] == pytest.approx(float(np.cos(2 * phi).mean()), rel=1e-12)
