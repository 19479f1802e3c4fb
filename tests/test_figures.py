"""Figures hold what they say: the axes, the artists and the data ranges of each plot, not just a file
of some size (an empty plot must fail these)."""

import json

import numpy as np
import pytest
import xarray as xr

from dynplate.cli import main
from dynplate.io.trajectory import Trajectory
from dynplate.plots.suspension import peclet_rheology_figure, peclet_sweep_figure
from dynplate.plots.sweep import sweep_figure
from dynplate.plots.trajectory import trajectory_figure


def line_data(axis):
    return [
        (np.asarray(line.get_xdata(), dtype=float), np.asarray(line.get_ydata(), dtype=float))
        for line in axis.get_lines()
    ]


def test_the_trajectory_figure_draws_the_run_and_the_law():
    """phi(t) with the run's own data and phi_c marked; Omega(phi mod pi) with the Bretherton law."""
    t = np.linspace(0.0, 10.0, 50)
    phi = 0.2 * (1 - np.exp(-t))
    trajectory = Trajectory(
        t, phi, -0.5 + 0.5 * 1.2 * np.cos(2 * phi), np.zeros(0), {"outcome": "aligned", "phi_c": 0.2, "bretherton": 1.2}
    )
    figure = trajectory_figure(trajectory)
    left, right = figure.axes
    (x, y), (_, level) = line_data(left)[:2]
    np.testing.assert_array_equal(x, t) and np.testing.assert_array_equal(y, phi)
    assert np.all(level == 0.2) and left.get_title() == "aligned"
    dots, law = line_data(right)[:2]
    assert dots[0].size == 50 and law[0].min() == pytest.approx(-np.pi / 2)
    np.testing.assert_allclose(law[1], -0.5 + 0.6 * np.cos(2 * law[0]))
    assert "Omega" in right.get_ylabel() and right.get_legend() is not None


SWEEP = {
    "peclet": [1.0, 10.0, 100.0],
    "intrinsic_viscosity": [2.0, 2.1, 2.2],
    "brownian_intrinsic_viscosity": [0.1, 0.05, 0.01],
    "normal_stress_coefficient": [0.5, 0.4, 0.3],
    "deterministic_intrinsic_viscosity": 2.3,
    "deterministic_normal_stress_coefficient": 0.2,
    "order_parameter": [0.1, 0.5, 0.9],
    "mean_cos_2phi": [0.1, 0.5, 0.9],
    "mean_rotation_rate": [-0.4, -0.2, -0.01],
    "deterministic_rate": 0.0,
}


def spans(figure) -> int:
    return sum(1 for axis in figure.axes for patch in axis.patches)


@pytest.mark.parametrize("draw", [peclet_rheology_figure, peclet_sweep_figure])
def test_the_aligned_region_is_shaded_only_inside_the_sweep(draw):
    """Critical Pe inside the sweep: both panels shade [critical, max]; above the sweep: nothing is
    shaded and the legend says where it lies (before: the region below it was shaded and labelled
    aligned); below: nothing shaded, all aligned."""
    inside = draw({**SWEEP, "critical_peclet": 30.0}, "test")
    assert spans(inside) == 2
    for axis in inside.axes:
        (patch,) = axis.patches  # axvspan's rectangle: x in data, y in axes units
        assert patch.get_x() == pytest.approx(30.0) and patch.get_x() + patch.get_width() == pytest.approx(100.0)
    above = draw({**SWEEP, "critical_peclet": 1e4}, "test")
    assert spans(above) == 0
    labels = [text.get_text() for axis in above.axes for text in axis.get_legend().get_texts()]
    assert any("above the sweep" in label for label in labels)
    assert spans(draw({**SWEEP, "critical_peclet": 0.1}, "test")) == 0


@pytest.fixture(scope="module")
def critical_slip_sweep(tmp_path_factory):
    """A one-axis critical-slip sweep over a/b (three points)."""
    folder = tmp_path_factory.mktemp("sweep")
    path = folder / "critical.toml"
    path.write_text(
        'task = "critical-slip"\n[base.platelet]\nshape = "graphene"\naspect_ratio = 10.0\n'
        "slip_length = 0.0\n[base.run]\nt_end = 1.0\n[base.numerics]\nresolution = 2\n"
        'joint_levels = 0\nnodes_per_panel = 8\n[axes]\n"platelet.aspect_ratio" = [10.0, 30.0, 100.0]\n'
    )
    out = folder / "critical.nc"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "0"]) == 0
    return out


def test_a_one_axis_critical_slip_sweep_draws_its_curves(critical_slip_sweep, tmp_path, capsys):
    """Its figure shows lambda_c / b and lambda_c / a against a/b (before: two empty panels of phi_c
    and the period, exit 0)."""
    figure, _ = sweep_figure(critical_slip_sweep)
    with xr.open_dataset(critical_slip_sweep, engine="h5netcdf") as sweep:
        expected = sweep.critical_slip_over_b.values
    top, bottom = figure.axes
    ((x, y),) = line_data(top)
    np.testing.assert_array_equal(x, [10.0, 30.0, 100.0])
    np.testing.assert_array_equal(y, expected)
    assert "lambda_c / b" in top.get_ylabel() and "lambda_c / a" in bottom.get_ylabel()
    assert main(["plot-sweep", str(critical_slip_sweep), "-o", str(tmp_path / "c.png"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["figure"].endswith("c.png")


def test_a_sweep_with_nothing_to_draw_is_refused(critical_slip_sweep, tmp_path, capsys):
    with xr.open_dataset(critical_slip_sweep, engine="h5netcdf") as sweep:
        failed = sweep.load()
    for name in ("critical_slip", "critical_slip_over_b"):
        failed[name].values[:] = np.nan
    failed["outcome"].values[:] = "failed"
    path = tmp_path / "failed.nc"
    failed.to_netcdf(path, engine="h5netcdf")
    assert main(["plot-sweep", str(path), "-o", str(tmp_path / "f.png")]) == 1
    assert "holds no critical_slip_over_b" in capsys.readouterr().err
    assert not (tmp_path / "f.png").exists()
