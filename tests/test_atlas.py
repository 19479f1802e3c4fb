"""A sweep of three axes (a/b x lambda/b x layers, the atlas's layout at a few points): one block per
flake, and plot-sweep draws one phase diagram per layer count with the critical curve of each."""

import json

import pytest

from dynplate.cli import main
from dynplate.sweeps.definition import load_sweep
from dynplate.sweeps.runner import run_sweep

TINY = "resolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"


def test_three_axes_are_drawn_as_one_phase_diagram_per_layer_count(tmp_path, capsys, monkeypatch):
    import dynplate.plots.sweep as sweep_plot

    monkeypatch.setattr(sweep_plot, "CRITICAL_POINTS", 4)  # the curves' points: 4 a panel are enough here
    path = tmp_path / "atlas.toml"
    path.write_text(
        'task = "omega"\n[base.platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.0\n'
        f"[base.run]\nt_end = 1.0\n[base.numerics]\n{TINY}[axes]\n"
        '"platelet.aspect_ratio" = [8.0, 30.0]\n"platelet.slip_over_b" = [0.3, 1.0, 3.0]\n"platelet.layers" = [1, 3]\n'
    )
    summary = run_sweep(load_sweep(path), tmp_path / "atlas.nc", workers=0, progress=False)
    assert summary["computed"] == 12 and summary["failed"] == 0
    assert main(["plot-sweep", str(tmp_path / "atlas.nc"), "-o", str(tmp_path / "atlas.png"), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    curves = record["critical_curves"]
    assert set(curves) == {"1", "3"}
    # more layers: a thicker flake of the same a/b, a different edge and another critical slip
    assert curves["1"]["platelet.slip_over_b"] != pytest.approx(curves["3"]["platelet.slip_over_b"], rel=1e-3)
    assert len(curves["1"]["aspect_ratio"]) == 4
    assert (tmp_path / "atlas.png").stat().st_size > 20_000
