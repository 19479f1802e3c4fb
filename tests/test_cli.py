"""The command line contract: JSON fields, readable tables, and errors before any computation."""

import json
import subprocess
import sys

import pytest

from dynplate import analysis
from dynplate.cli import main


def run_json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_omega_json_for_ellipse_matches_jeffery(capsys):
    record = run_json(capsys, ["omega", "--shape", "ellipse", "--aspect-ratio", "5", "--slip-length", "0",
                               "--phi", "0", "--resolution", "4", "--json"])
    assert record["omega"] == pytest.approx(-1 / 26, rel=1e-10)
    assert record["bretherton"] == pytest.approx(24 / 26, rel=1e-10)


def test_omega_circle_takes_no_aspect_ratio(capsys):
    record = run_json(capsys, ["omega", "--shape", "circle", "--slip-length", "0.3", "--phi", "1",
                               "--resolution", "2", "--json"])
    assert record["omega"] == pytest.approx(-0.5, abs=1e-12)


def test_critical_slip_json(capsys):
    record = run_json(capsys, ["critical-slip", "--aspect-ratio", "10", "--resolution", "4", "--joint-levels", "1",
                               "--json"])
    assert record["converged"] is True
    assert record["slip_over_b"] == pytest.approx(10 * record["slip_length"])
    assert 0.75 < record["slip_over_b"] < 0.92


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

    monkeypatch.setattr(analysis, "rotation_rate", must_not_run)
    monkeypatch.setattr(analysis, "critical_slip_length", must_not_run)
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert named in error and "error" in error


def test_console_script_entry_point():
    completed = subprocess.run([sys.executable, "-m", "dynplate.cli", "omega", "--shape", "circle",
                                "--resolution", "2", "--json"], capture_output=True, text=True, check=True)
    assert json.loads(completed.stdout)["omega"] == pytest.approx(-0.5)
