"""The Python API is the command line without the shell: every command's function, given the same
scene (or platelet) as the command, returns the fields the command prints, equal to the last digit
(wall times and the paths of written files aside)."""

import contextlib
import io
import json
import math

import pytest

import dynplate as dp
from dynplate.cli import main

TINY = dp.Discretization(resolution=2, nodes_per_panel=8, joint_levels=0)
GRID = ["--resolution", "2", "--joint-levels", "0", "--nodes-per-panel", "8"]
NUMERICS = "[numerics]\nresolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"
RIGID = '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 8.0\n[run]\nt_end = 200.0\n' + NUMERICS
FLEXIBLE = RIGID.replace("slip_length = 8.0", "slip_length = 8.0\nrigidity = 1.0")
TUMBLING = RIGID.replace("slip_length = 8.0", "slip_length = 0.0\nrigidity = 1.0").replace(
    "t_end = 200.0", "t_end = 400.0\nmax_revolutions = 1"
)
ELLIPSE = (
    '[platelet]\nshape = "ellipse"\naspect_ratio = 3\nslip_length = 0.0\n[run]\nt_end = 100.0\n'
    "max_revolutions = 1\n" + NUMERICS
)


def printed(argv: list[str]) -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(argv)
    assert status == 0, argv
    return json.loads(out.getvalue())


def comparable(record):
    """The record without what differs between two equal runs: wall times and written paths."""
    if isinstance(record, dict):
        return {
            key: comparable(value)
            for key, value in record.items()
            if "wall_time" not in key and key not in ("file", "figure")
        }
    if isinstance(record, list):
        return [comparable(value) for value in record]
    return record


def scene_file(tmp_path, name: str, text: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def test_rigid_answers_equal_the_commands():
    platelet = dp.Platelet("graphene", 10.0, slip_length=0.05)
    result = dp.omega(platelet, 0.3, discretization=TINY)
    assert result.ok and result.omega == result["omega"] < 0
    assert comparable(result.to_dict()) == comparable(
        printed(
            [
                "omega",
                "--shape",
                "graphene",
                "--aspect-ratio",
                "10",
                "--slip-length",
                "0.05",
                "--phi",
                "0.3",
                *GRID,
                "--json",
            ]
        )
    )
    critical = dp.critical_slip(dp.Platelet("graphene", 10.0), discretization=TINY)
    assert critical.converged and 0.7 < critical.slip_over_b < 0.9
    assert comparable(critical.to_dict()) == comparable(
        printed(["critical-slip", "--aspect-ratio", "10", *GRID, "--json"])
    )


def test_a_run_its_analysis_and_figure_equal_the_commands(tmp_path):
    scene = scene_file(tmp_path, "ellipse", ELLIPSE)
    trajectory = dp.simulate(scene, tmp_path / "api.h5")
    assert isinstance(trajectory, dp.Trajectory) and trajectory.outcome == "tumbling"
    command = printed(["simulate", str(scene), "-o", str(tmp_path / "cli.h5"), "--json"])
    assert comparable(trajectory.to_dict()) == comparable(command)
    assert trajectory.period == pytest.approx(2 * math.pi * (3 + 1 / 3), rel=1e-6)
    assert comparable(dp.analyze(tmp_path / "api.h5").to_dict()) == comparable(
        printed(["analyze", str(tmp_path / "cli.h5"), "--json"])
    )
    assert dp.plot(tmp_path / "api.h5", tmp_path / "api.png").figure.endswith("api.png")
    steps = trajectory.to_dataset()
    assert steps.sizes["t"] == trajectory.t.size and float(steps.phi[-1]) == trajectory.phi[-1]


def test_flexible_answers_equal_the_commands(tmp_path):
    flexible = scene_file(tmp_path, "flexible", FLEXIBLE)
    state = dp.equilibrium(flexible)
    assert state.converged and 0 < state.phi_c < 0.5
    assert comparable(state.to_dict()) == comparable(printed(["equilibrium", str(flexible), "--json"]))
    tumbling = scene_file(tmp_path, "tumbling", TUMBLING)
    orbit = dp.period(tumbling)
    assert orbit.converged and orbit.period > 30
    assert comparable(orbit.to_dict()) == comparable(printed(["period", str(tumbling), "--json"]))


def test_suspension_answers_equal_the_commands(tmp_path):
    rigid = scene_file(tmp_path, "rigid", RIGID)
    statistics = dp.brownian(rigid, peclet=100.0, peclet_sweep=(1.0, 1e3, 4), output=tmp_path / "pe.png")
    assert statistics.converged and statistics.to_dataset("peclet_sweep").sizes["peclet"] == 4
    assert comparable(statistics.to_dict()) == comparable(
        printed(
            [
                "brownian",
                str(rigid),
                "--peclet",
                "100",
                "--peclet-sweep",
                "1",
                "1e3",
                "4",
                "-o",
                str(tmp_path / "pe2.png"),
                "--json",
            ]
        )
    )
    rheology = dp.rheology(rigid, peclet=100.0)
    assert rheology.peclet == 100.0 and math.isfinite(rheology.intrinsic_viscosity)
    assert comparable(rheology.to_dict()) == comparable(printed(["rheology", str(rigid), "--peclet", "100", "--json"]))


def test_a_sweep_and_its_figure_equal_the_commands(tmp_path):
    definition = tmp_path / "sweep.toml"
    definition.write_text(
        'task = "omega"\n'
        + RIGID.replace("[", "[base.").replace("slip_length = 8.0", "slip_length = 0.0")
        + '[axes]\n"platelet.slip_over_b" = [0.3, 3.0]\n'
    )
    summary = dp.sweep(definition, tmp_path / "api.nc", workers=0)
    assert summary.computed == 2 and list(summary.to_dataset().outcome.values) == ["tumbling", "aligned"]
    assert comparable(summary.to_dict()) == comparable(
        printed(["sweep", str(definition), "-o", str(tmp_path / "cli.nc"), "--workers", "0", "--json"])
    )
    with summary.to_dataset() as api, dp.sweep(definition, tmp_path / "cli.nc", workers=0).to_dataset() as cli:
        assert (api.bretherton.values == cli.bretherton.values).all()
    assert comparable(dp.plot_sweep(tmp_path / "api.nc", tmp_path / "api.png").to_dict()) == comparable(
        printed(["plot-sweep", str(tmp_path / "cli.nc"), "-o", str(tmp_path / "cli.png"), "--json"])
    )


def test_bad_input_is_refused_by_the_functions_as_by_the_commands(tmp_path):
    with pytest.raises(dp.ParameterError, match="phi"):
        dp.omega(dp.Platelet("graphene", 10.0), float("nan"))
    with pytest.raises(dp.ParameterError, match="method"):
        dp.critical_slip(dp.Platelet("graphene", 10.0), method="guess")
    with pytest.raises(dp.ParameterError, match="exists"):
        existing = tmp_path / "taken.h5"
        existing.write_bytes(b"")
        dp.simulate(scene_file(tmp_path, "e", ELLIPSE), existing)
    with pytest.raises(dp.ParameterError, match="--peclet is required"):
        dp.brownian(scene_file(tmp_path, "r", RIGID))
