"""The command line contract: JSON fields, readable tables, and errors before any computation."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dynplate.cli import main
from dynplate.stokes import critical_slip, rotation


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_omega_json_for_ellipse_matches_jeffery(capsys):
    record = run_json(
        capsys,
        [
            "omega",
            "--shape",
            "ellipse",
            "--aspect-ratio",
            "5",
            "--slip-length",
            "0",
            "--phi",
            "0",
            "--resolution",
            "4",
            "--json",
        ],
    )
    assert record["omega"] == pytest.approx(-1 / 26, rel=1e-10)
    assert record["bretherton"] == pytest.approx(24 / 26, rel=1e-10)


def test_omega_circle_takes_no_aspect_ratio(capsys):
    record = run_json(
        capsys, ["omega", "--shape", "circle", "--slip-length", "0.3", "--phi", "1", "--resolution", "2", "--json"]
    )
    assert record["omega"] == pytest.approx(-0.5, abs=1e-12)


def test_critical_slip_json(capsys):
    """The CLI gives the library's value (pinned in test_critical_slip.py: 0.812245627 at the default
    discretisation; resolution 4 / joint_levels 1 is within 1e-6 of it)."""
    record = run_json(
        capsys, ["critical-slip", "--aspect-ratio", "10", "--resolution", "4", "--joint-levels", "1", "--json"]
    )
    assert record["converged"] is True
    assert record["slip_over_b"] == pytest.approx(0.812245627005394, rel=1e-6)
    assert record["slip_length"] == pytest.approx(0.0812245627005394, rel=1e-6)


@pytest.mark.slow  # about 45 s: bisection on trajectory outcomes through the CLI
def test_critical_slip_by_trajectory_outcomes_json(capsys):
    """--method trajectory on a stiff platelet (96 nodes): the bracket holds the rigid root of the same
    discretisation (0.8121611), and every outcome is listed."""
    grid = ["--resolution", "2", "--joint-levels", "0", "--nodes-per-panel", "8"]
    rigid = run_json(capsys, ["critical-slip", "--aspect-ratio", "10", *grid, "--json"])
    record = run_json(
        capsys,
        ["critical-slip", "--aspect-ratio", "10", "--rigidity", "1000", "--method", "trajectory", *grid, "--json"],
    )
    assert record["converged"] is True and record["method"] == "trajectory"
    low, high = record["bracket"]
    assert low <= rigid["slip_length"] <= high and record["relative_width"] <= 1e-4
    assert len(record["outcomes"]) == record["evaluations"] >= 10
    assert {o["outcome"] for o in record["outcomes"]} == {"aligned", "tumbling"}


def test_unknown_critical_slip_method_is_refused_by_name(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["critical-slip", "--aspect-ratio", "10", "--method", "bisect"])
    assert stop.value.code == 2
    error = capsys.readouterr().err
    assert "--method" in error and "trajectory" in error


def test_readable_table(capsys):
    assert main(["omega", "--shape", "circle", "--resolution", "2"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split()[0] == "omega"


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["omega", "--shape", "graphene", "--aspect-ratio", "1", "--slip-length", "0"], "aspect_ratio"),
        (["omega", "--shape", "graphene", "--aspect-ratio", "10", "--slip-length", "-1"], "slip_length"),
        (["omega", "--shape", "graphene", "--aspect-ratio", "10", "--layers", "1.5"], "layers"),
        (["omega", "--shape", "graphene", "--aspect-ratio", "10", "--layers", "0"], "layers"),
        (["omega", "--shape", "graphene", "--aspect-ratio", "10", "--resolution", "1"], "resolution"),
        (["omega", "--shape", "hexagon", "--aspect-ratio", "10"], "shape"),
        (["omega", "--shape", "graphene", "--aspect-ratio", "nan"], "aspect_ratio"),
        (["omega", "--shape", "graphene", "--aspect-ratio", "10", "--phi", "nan"], "phi"),
        (["critical-slip", "--aspect-ratio", "0.5"], "aspect_ratio"),
    ],
)
def test_bad_input_fails_before_computing(capsys, monkeypatch, argv, named):
    def must_not_run(*args, **kwargs):
        raise AssertionError("computation started before validation")

    monkeypatch.setattr(rotation, "rotation_rate", must_not_run)
    monkeypatch.setattr(critical_slip, "critical_slip_length", must_not_run)
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert named in error and "error" in error


def test_console_script_entry_point():
    """The installed ``dynplate`` script (pyproject [project.scripts]), not ``python -m``."""
    script = Path(sys.executable).parent / "dynplate"
    assert script.is_file(), f"console script not installed beside {sys.executable}"
    completed = subprocess.run(
        [str(script), "omega", "--shape", "circle", "--resolution", "2", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(completed.stdout)["omega"] == pytest.approx(-0.5, abs=1e-14)
    help_text = subprocess.run([str(script), "--help"], capture_output=True, text=True, check=True).stdout
    assert "critical-slip" in help_text and "simulate" in help_text


def test_simulate_analyze_plot(tmp_path, capsys):
    scene = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "jeffery_ellipse.toml"
    output = tmp_path / "jeffery.h5"
    record = run_json(
        capsys,
        [
            "simulate",
            str(scene),
            "-o",
            str(output),
            "--set",
            "numerics.resolution=3",
            "--set",
            "run.max_revolutions=1",
            "--json",
        ],
    )
    assert record["outcome"] == "tumbling" and record["revolutions"] == 1
    analyzed = run_json(capsys, ["analyze", str(output), "--json"])
    assert analyzed["period"] == pytest.approx(2 * np.pi * (5 + 1 / 5), rel=1e-8)
    assert analyzed["phi_c"] is None
    figure = tmp_path / "jeffery.png"
    assert main(["plot", str(output), "-o", str(figure)]) == 0
    assert figure.stat().st_size > 10_000
    # never overwrite: a second run to the same file is refused before any work
    assert main(["simulate", str(scene), "-o", str(output)]) == 2
    assert "exists" in capsys.readouterr().err
    # a finished run cannot be resumed; --resume with -o is ambiguous
    grid = ["--set", "numerics.resolution=3", "--set", "run.max_revolutions=1"]
    assert main(["simulate", str(scene), "--resume", str(output), *grid]) == 2
    assert "has finished (outcome 'tumbling'" in capsys.readouterr().err
    assert main(["simulate", str(scene), "--resume", str(output), "-o", str(output)]) == 2
    assert "give one of them" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["simulate", "missing.toml"], "does not exist"),
        (["simulate", "SCENE", "--set", "platelet.slip=1"], "unknown key(s) platelet.slip"),
        (["simulate", "SCENE", "--set", "platelet.slip_length=-1"], "platelet.slip_length = -1"),
        (["analyze", "missing.h5"], "does not exist"),
        (["simulate", "SCENE", "--resume", "missing.h5"], "--resume 'missing.h5': no such trajectory file"),
    ],
)
def test_simulate_and_analyze_reject_bad_input(capsys, argv, named):
    scene = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "aligned_graphene.toml"
    assert main([str(scene) if a == "SCENE" else a for a in argv]) == 2
    assert named in capsys.readouterr().err


def test_bad_input_is_refused_before_jax_loads(tmp_path):
    """Issue 8 target 6: a command's bad input is named before anything heavy is imported (JAX,
    scipy's solvers), so the error comes in a fraction of a second."""
    import subprocess
    import sys

    scene = tmp_path / "scene.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 0.0\nrigidity = "inf"\n[run]\nt_end = 1.0\n'
    )
    for argv in (
        ["omega", "--aspect-ratio", "1"],
        ["brownian", str(scene), "--peclet", "-1"],
        ["rheology", str(scene), "--slip-sweep", "1", "10", "3"],
    ):
        code = (
            "import sys\nfrom dynplate.cli import main\nstatus = main(%r)\n"
            "heavy = [m for m in ('jax', 'scipy.linalg', 'scipy.optimize') if m in sys.modules]\n"
            "print(status, heavy)" % (argv,)
        )
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        assert out.stdout.split("\n")[0] == "2 []", (argv, out.stdout, out.stderr)


def test_the_command_ends_its_process_at_once_with_its_status_and_whole_output(tmp_path):
    """`python -m dynplate.cli` (the installed `dynplate` runs the same dynplate.cli.run): the process
    ends without the interpreter's teardown, so its exit status and everything it printed and wrote
    must already be out: a JSON line read whole, a trajectory file that opens, a refusal's status 2."""
    import h5py

    out = tmp_path / "jeffery.h5"
    scene = tmp_path / "jeffery.toml"
    scene.write_text(
        '[platelet]\nshape = "ellipse"\naspect_ratio = 3\nslip_length = 0.0\n[run]\nt_end = 2.0\n'
        "[numerics]\nresolution = 2\njoint_levels = 0\n"
    )
    command = [sys.executable, "-m", "dynplate.cli"]
    done = subprocess.run([*command, "simulate", str(scene), "-o", str(out), "--json"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1])["file"] == str(out)
    with h5py.File(out, "r") as file:
        assert file["trajectory/t"].shape[0] > 1
    refused = subprocess.run([*command, "omega", "--aspect-ratio", "1"], capture_output=True, text=True)
    assert refused.returncode == 2 and "aspect_ratio = 1 is outside" in refused.stderr
