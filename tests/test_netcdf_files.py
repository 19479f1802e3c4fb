"""Trajectory files that the ecosystem reads (issue 11, item 2): xarray opens every group dynplate
writes (h5netcdf engine) with time as an indexed coordinate, named node dimensions and units; a file
continued by ``--resume`` keeps them; files written by the earlier schema still read back."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from dynplate.core.scene import scene_from_dict
from dynplate.io.trajectory import read_trajectory
from dynplate.io.trajectory_file import TrajectoryWriter
from integrators import simulate

DATA = Path(__file__).parent / "data"


def open_group(path, group):
    return xr.open_dataset(path, group=group, engine="h5netcdf")


def test_rigid_file_opens_in_xarray_indexed_by_time(tmp_path):
    scene = scene_from_dict(
        {
            "platelet": {"shape": "ellipse", "aspect_ratio": 5.0, "slip_length": 0.0},
            "run": {"t_end": 80.0, "max_revolutions": 1},
            "numerics": {"resolution": 2, "joint_levels": 0},
        }
    )
    trajectory = simulate(scene, tmp_path / "rigid.h5")
    with open_group(tmp_path / "rigid.h5", "trajectory") as steps:
        assert list(steps.indexes) == ["t"] and set(steps.data_vars) == {"phi", "omega"}
        np.testing.assert_array_equal(steps.t.values, trajectory.t)
        np.testing.assert_array_equal(steps.phi.values, trajectory.phi)
        assert steps.phi.attrs["units"] == "rad" and steps.t.attrs["units"] == "1"
        assert "shear rate" in steps.omega.attrs["long_name"]
    with open_group(tmp_path / "rigid.h5", "events") as events:
        np.testing.assert_array_equal(events.half_turn_times.values, trajectory.half_turn_times)


def write_flexible(path, rows, beam_s, *, start=0.0):
    """Rows of a synthetic flexible trajectory appended by the writer (no simulation)."""
    m = beam_s.size
    t = start + np.arange(1.0, rows + 1.0)
    return t, lambda writer: (
        writer.append_steps(t, -0.1 * t, -0.1 * np.ones(rows)),
        writer.append_shapes(
            np.outer(t, beam_s),
            np.zeros((rows, 2 * m, 2)),
            np.ones(rows, dtype=int),
            np.full(rows, 1e-10),
            np.zeros(rows, dtype=bool),
        ),
    )


def test_flexible_file_and_its_resumed_copy_keep_named_dimensions(tmp_path):
    """The shapes' node axes are coordinates (s, centerline_s, component), also after
    :meth:`TrajectoryWriter.resume` continues the file in a new working copy, and the rows appended
    after it extend the time coordinate."""
    path, beam_s = tmp_path / "flexible.h5", np.linspace(-0.9, -0.05, 6)
    first, append = write_flexible(path, 3, beam_s)
    with TrajectoryWriter(path, {"scene_toml": ""}, beam_s=beam_s) as writer:
        append(writer)
    second, append = write_flexible(path, 2, beam_s, start=3.0)
    with TrajectoryWriter.resume(path) as writer:
        append(writer)
    with open_group(path, "trajectory") as steps:
        assert dict(steps.sizes) == {"t": 5, "s": 6, "centerline_s": 12, "component": 2}
        assert steps.theta.dims == ("t", "s") and steps.centerline.dims == ("t", "centerline_s", "component")
        np.testing.assert_array_equal(steps.t.values, np.concatenate([first, second]))
        np.testing.assert_array_equal(steps.s.values, beam_s)
        np.testing.assert_array_equal(steps.centerline_s.values, np.concatenate([beam_s, -beam_s[::-1]]))
        assert steps.theta.attrs["units"] == "rad"
        np.testing.assert_array_equal(steps.theta.values, read_trajectory(path).theta)


def test_quasi_static_table_group_opens_with_its_angles(tmp_path):
    path, beam_s = tmp_path / "table.h5", np.linspace(-0.9, -0.05, 4)
    angles = np.arange(8) * np.pi / 8
    with TrajectoryWriter(path, {}, beam_s=beam_s) as writer:
        writer.write_table(angles, -np.ones(8), np.outer(angles, beam_s), 0.01 * angles)
    with open_group(path, "quasi_static_table") as table:
        assert table.theta.dims == ("phi", "s") and table.deflection.dims == ("phi",)
        np.testing.assert_array_equal(table.phi.values, angles)


@pytest.mark.parametrize("name", ["rigid", "flexible"])
def test_files_of_the_earlier_schema_still_read_back(name):
    """Written by dynplate at 53fd4bd (before dimension scales): an r = 5 Jeffery ellipse (two
    revolutions) and six steps of a flexible platelet on 16 beam nodes."""
    trajectory = read_trajectory(DATA / f"schema_v1_{name}.h5")
    assert np.all(np.diff(trajectory.t) > 0) and trajectory.t.size == trajectory.phi.size
    if name == "rigid":
        assert trajectory.outcome == "tumbling" and trajectory.revolutions == 2
        assert trajectory.period == pytest.approx(2 * np.pi * (5.0 + 1 / 5.0), rel=1e-6)
        assert trajectory.theta is None and trajectory.branch_jumps == []
    else:
        assert trajectory.outcome == "incomplete" and trajectory.theta.shape == (trajectory.t.size, 16)
        assert np.all(np.isfinite(trajectory.centerline))
