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


@pytest.mark.slow  # about 2 minutes: a scheduler and two worker processes started as a user would
def test_the_atlas_on_a_real_cluster_equals_the_local_run(tmp_path):
    """`dask scheduler` and two `dask worker` processes on this machine; the atlas's first 200 points
    (a/b 5 to 10.5 x 40 slip lengths, one layer) through --scheduler, equal to the serial run: the
    outcomes exactly, the numbers to rounding (a worker runs the stored, exported programs; this process
    compiles its own, which may round differently)."""
    import os
    import subprocess
    import sys
    import time
    from pathlib import Path

    import numpy as np
    import xarray as xr

    root = Path(__file__).resolve().parents[1]
    text = (root / "examples" / "sweeps" / "atlas.toml").read_text()
    text = text.replace("geomspace = [5, 5000, 25]", "geomspace = [5, 10.541873698945357, 5]")
    text = text.replace('"platelet.layers" = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]', '"platelet.layers" = [1]')
    sweep = tmp_path / "first200.toml"
    sweep.write_text(text)
    assert np.prod(load_sweep(sweep).shape) == 200
    dask = str(Path(sys.executable).parent / "dask")
    address_file = tmp_path / "scheduler.json"
    environment = {**os.environ, "PYTHONPATH": str(root)}
    processes = [
        subprocess.Popen(
            [dask, "scheduler", "--scheduler-file", str(address_file), "--no-dashboard", "--port", "0"],
            env=environment,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        deadline = time.time() + 60
        while not address_file.exists() and time.time() < deadline:
            time.sleep(0.2)
        address = json.loads(address_file.read_text())["address"]
        for _ in range(2):
            processes.append(
                subprocess.Popen(
                    [dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                    env=environment,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        assert main(["sweep", str(sweep), "-o", str(tmp_path / "cluster.nc"), "--scheduler", address]) == 0
    finally:
        for process in reversed(processes):
            process.terminate()
            process.wait(timeout=30)
    assert main(["sweep", str(sweep), "-o", str(tmp_path / "local.nc"), "--workers", "0"]) == 0
    with (
        xr.open_dataset(tmp_path / "cluster.nc", engine="h5netcdf") as cluster,
        xr.open_dataset(tmp_path / "local.nc", engine="h5netcdf") as local,
    ):
        np.testing.assert_array_equal(cluster.outcome.values, local.outcome.values)
        for name in ("bretherton", "omega", "phi_c", "period"):
            np.testing.assert_allclose(cluster[name].values, local[name].values, rtol=1e-12, atol=1e-15)
        assert set(cluster.outcome.values.ravel().astype(str)) == {"aligned", "tumbling"}


def test_the_flexible_atlas_is_a_tabulated_sweep_of_500_points():
    from pathlib import Path

    sweep = load_sweep(Path(__file__).resolve().parents[1] / "examples" / "sweeps" / "flexible_atlas.toml")
    assert sweep.task == "simulate" and sweep.shape == (5, 10, 10)
    assert list(sweep.axes) == ["platelet.aspect_ratio", "platelet.slip_over_b", "platelet.rigidity"]
    assert sweep.base["numerics"]["quasi_static"] == "tabulated"


def test_a_rigidity_facet_draws_the_one_rigid_curve_once(tmp_path, capsys, monkeypatch):
    """A flexible sweep faceted by rigidity (outcomes filled in, nothing solved): every panel shows the
    rigid critical curve of its base, computed once and labelled rigid; failed cells (no quasi-static
    shape) are drawn apart from the aligned and tumbling ones."""
    import numpy as np

    import dynplate.plots.sweep as sweep_plot
    from dynplate.sweeps.dataset import empty_results, results_dataset, write_results

    path = tmp_path / "flexible.toml"
    path.write_text(
        'task = "simulate"\n[base.platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.0\n'
        f'rigidity = 1.0\n[base.run]\nt_end = 1.0\n[base.numerics]\n{TINY}quasi_static = "tabulated"\n[axes]\n'
        '"platelet.aspect_ratio" = [5.0, 10.0, 20.0]\n"platelet.slip_over_b" = [0.1, 1.0, 10.0]\n'
        '"platelet.rigidity" = [0.1, 1.0]\n'
    )
    sweep = load_sweep(path)
    arrays = empty_results(sweep)
    slip = np.asarray(sweep.axes["platelet.slip_over_b"])[None, :, None] * np.ones(sweep.shape)
    arrays["outcome"][...] = np.where(slip > 0.5, "aligned", "tumbling")
    arrays["outcome"][0, 0, 0] = "failed"
    arrays["phi_c"][...] = np.where(slip > 0.5, 0.1, np.nan)
    arrays["period"][...] = np.where(slip > 0.5, np.nan, 30.0 + slip)
    write_results(results_dataset(sweep, arrays), tmp_path / "flexible.nc")
    calls = []

    def counted(base, aspects, slip_axis):  # the curve's own solves are tested above
        calls.append(base)
        return 0.8 - 0.01 * np.log(aspects)

    monkeypatch.setattr(sweep_plot, "critical_curve", counted)
    figure, record = sweep_plot.sweep_figure(tmp_path / "flexible.nc")
    assert len(calls) == 1 and "rigidity" not in calls[0]["platelet"]
    assert set(record["critical_curves"]) == {"0.1", "1"}
    assert record["critical_curves"]["0.1"] == record["critical_curves"]["1"]
    labels = [line.get_label() for ax in figure.axes for line in ax.get_lines()]
    assert "rigid critical slip lambda_c (critical-slip)" in labels
