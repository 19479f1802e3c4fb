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
