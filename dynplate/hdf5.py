"""HDF5 trajectory files: written as the run goes, read back into what ``simulate`` returns.

Files are written in SWMR mode (HDF5 single writer, multiple readers: ``libver="latest"``), so a run's
file can be opened at any instant while the run goes, and after a kill; read them with
:func:`read_trajectory` (which opens with ``swmr=True``; plain ``h5py.File(path)`` refuses a file whose
writer is running or was killed). Schema (all arrays with time as the leading axis, resizable, flushed
after every append)::

    /trajectory/t        (n,)  float64   time (1 / shear rate)
    /trajectory/phi      (n,)  float64   orientation angle phi (radians, anticlockwise from e_x)
    /trajectory/omega    (n,)  float64   Omega = dphi/dt at those times
    /trajectory/theta       (n, M)     flexible bodies: theta at the M beam nodes (left half, s < 0)
    /trajectory/centerline  (n, 2M, 2) flexible bodies: centerline x0 at the beam nodes of both halves,
                                       body frame (e_s0, e_n0)
    /trajectory/coupling_iterations (n,) int64    flexible: coupled maps (fixed point) or Newton
                                                  steps that found the shape at that step
    /trajectory/coupling_residual   (n,) float64  flexible: last change of theta in that equilibrium
    /trajectory/coupling_newton     (n,) bool     flexible: Newton-Krylov took over from the fixed point
    /trajectory/s, centerline_s, component  flexible: the node coordinates of theta (M beam nodes, s <
                                       0) and of the centerline (2M: s, then -s reversed; components
                                       0 = e_s0, 1 = e_n0)
    /events/half_turn_times   (k,) float64   times at which phi crossed phi0 -+ j pi
    /quasi_static_table/phi, omega, theta, deflection   tabulated flexible runs only: the table the run
                                       interpolated (angles k pi / N over every orientation, or the
                                       Chebyshev points of an aligning run's swept interval;
                                       Omega*, theta* (N, M), n0(-1));
                                       the shapes' coupling_residual is then the table's theta error
                                       estimate and coupling_iterations 0
    attributes of /:
        outcome          "running" while the run goes; then "aligned", "tumbling", "incomplete"
                         (t_end reached without a verdict), "failed" or "interrupted"
        message          what happened, in words
        phi_c            stable angle (outcome aligned), else absent
        period           full-revolution period (outcome tumbling), else absent
        revolutions      full revolutions completed
        bretherton       B of the rigid body (Omega = -1/2 + (B/2) cos 2 phi)
        quasi_static     flexible runs: "direct" or "tabulated" (then also table_kind: "periodic"
                         or "interval", with table_lower, table_upper for an interval, table_points,
                         table_tolerance, table_error_estimate (Omega, absolute),
                         table_shape_error_estimate (theta, radians), table_wall_time_s)
        scene_toml       the fully resolved scene (dynplate.scene.scene_to_toml)
        dynplate_version, jax_version, diffrax_version, h5py_version
        num_steps, num_accepted_steps, num_rejected_steps, segments   solver statistics
        wall_time_s
        resumed_at       JSON list of the times at which ``simulate --resume`` continued the run
        solve_residual, condition_estimate, rounding_error_estimate, warnings (JSON list)   the
                         flat body's BIM health (:mod:`dynplate.stokes.health`)
        branch_jumps     flexible direct runs whose shape jumped to another branch: JSON list of
                         {t, phi, shape_jump, step_change} (:func:`integrators.driver.branch_jumps`)
Every dataset has ``units`` (CF style; "1": nondimensional, CONVENTIONS.md) and ``long_name``; ``t``,
``half_turn_times``, the node coordinates and the table's ``phi`` are HDF5 dimension scales attached to
the datasets they index, so netCDF readers name every axis:
``xarray.open_dataset(path, group="trajectory", engine="h5netcdf")`` is a Dataset indexed by t.
Files written before the scales (no ``s``, no ``units``) read back the same.
A file whose outcome is still "running" was cut off (the process was killed): every step up to the last
flush is there, and ``dynplate simulate SCENE --resume FILE`` continues it (:meth:`TrajectoryWriter.reopen`
drops a row that a kill left half written, so every per-step dataset has the same length again).
"""

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

TRAJECTORY_FIELDS = ("t", "phi", "omega")
COUPLING_FIELDS = {"coupling_iterations": "i8", "coupling_residual": "f8", "coupling_newton": "?"}
SHAPE_FIELDS = ("theta", "centerline", *COUPLING_FIELDS)
# Outcomes of a run that ended by itself: a file holding one of them cannot be resumed.
FINISHED_OUTCOMES = ("aligned", "tumbling", "incomplete")
# Attributes that describe one outcome; cleared when a run is resumed.
OUTCOME_ATTRIBUTES = ("phi_c", "period", "omega_slope", "revolutions")
# (units, long_name) of every dataset, CF style (units "1": nondimensional, CONVENTIONS.md: lengths by
# the half-length a, times by 1 / shear rate, rates by the shear rate).
DESCRIPTIONS = {
    "t": ("1", "time t times the shear rate"),
    "phi": ("rad", "orientation phi of the body axis, anticlockwise from the flow direction e_x"),
    "omega": ("1", "rotation rate Omega = dphi/dt over the shear rate"),
    "theta": ("rad", "tangent angle theta of the centerline at the beam nodes (clockwise from e_s0)"),
    "centerline": ("1", "centerline x0 = (s0, n0) in units of the half-length a, body frame"),
    "coupling_iterations": ("1", "coupled maps or Newton steps of the quasi-static equilibrium"),
    "coupling_residual": ("rad", "last change of theta in the quasi-static equilibrium"),
    "coupling_newton": ("1", "1 where Newton-Krylov took over from the fixed point"),
    "s": ("1", "arclength s of the beam nodes (left half, s < 0) in units of a"),
    "centerline_s": ("1", "arclength s of the centerline nodes (both halves) in units of a"),
    "component": ("1", "body-frame component: 0 along e_s0, 1 along e_n0"),
    "half_turn_times": ("1", "times (times the shear rate) at which phi crossed phi0 -+ j pi"),
    "deflection": ("1", "deflection n0(-1) of the tabulated shape in units of a"),
}
# Dimensions of the per-step datasets after the leading time axis (their coordinates are datasets
# of the same group, HDF5 dimension scales, so that netCDF readers name every axis).
TRAILING_DIMENSIONS = {"theta": ("s",), "centerline": ("centerline_s", "component")}


@dataclass
class SavedState:
    """The last complete row of a trajectory file, where a resumed run continues: time, phi, the
    shape (flexible direct runs), the half-turn times so far and the steps taken (from the file's
    statistics where the run ended by itself, else the rows saved)."""

    t: float
    phi: float
    theta: np.ndarray | None
    half_turn_times: list[float]
    phi_at_last_half_turn: float | None
    steps: int
    wall_time_s: float


@dataclass
class Trajectory:
    """What a run produced, from memory or from a file (the reader rebuilds what the writer wrote)."""

    t: np.ndarray
    phi: np.ndarray
    omega: np.ndarray
    half_turn_times: np.ndarray
    attributes: dict = field(default_factory=dict)
    theta: np.ndarray | None = None
    centerline: np.ndarray | None = None
    coupling_iterations: np.ndarray | None = None
    coupling_residual: np.ndarray | None = None
    coupling_newton: np.ndarray | None = None

    @property
    def outcome(self) -> str:
        return str(self.attributes.get("outcome", "running"))

    @property
    def phi_c(self) -> float | None:
        return self.attributes.get("phi_c")

    @property
    def period(self) -> float | None:
        return self.attributes.get("period")

    @property
    def revolutions(self) -> int:
        return int(self.attributes.get("revolutions", 0))

    @property
    def message(self) -> str:
        return str(self.attributes.get("message", ""))

    @property
    def branch_jumps(self) -> list[dict]:
        """Where a flexible run's quasi-static shape jumped to another branch (t, phi, shape_jump,
        step_change; empty when it stayed on one)."""
        return json.loads(self.attributes.get("branch_jumps", "[]"))

    @property
    def warnings(self) -> list[str]:
        return json.loads(self.attributes.get("warnings", "[]"))


class TrajectoryWriter:
    """Append-as-you-go writer. Use as a context manager; never overwrites an existing file."""

    def __init__(self, path: str | Path, attributes: dict, *, beam_s: np.ndarray | None = None):
        """``beam_s``: the beam nodes' arclength s (flexible bodies; None for a rigid one)."""
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = h5py.File(self.path, "w-", libver="latest")
        group = self._file.create_group("trajectory")
        for name in TRAJECTORY_FIELDS:
            group.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
        if beam_s is not None:
            beam_s = np.asarray(beam_s, dtype=float)
            beam_nodes = beam_s.size
            group.create_dataset("s", data=beam_s)
            group.create_dataset("centerline_s", data=np.concatenate([beam_s, -beam_s[::-1]]))
            group.create_dataset("component", data=np.array([0, 1], dtype="i8"))
            group.create_dataset("theta", shape=(0, beam_nodes), maxshape=(None, beam_nodes), dtype="f8",
                                 chunks=(64, beam_nodes))
            group.create_dataset("centerline", shape=(0, 2 * beam_nodes, 2),
                                 maxshape=(None, 2 * beam_nodes, 2), dtype="f8",
                                 chunks=(64, 2 * beam_nodes, 2))
            for name, dtype in COUPLING_FIELDS.items():
                group.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(1024,))
        self._file.create_group("events").create_dataset(
            "half_turn_times", shape=(0,), maxshape=(None,), dtype="f8", chunks=(64,))
        _describe(self._file)
        self.set_attributes({"outcome": "running", "message": "run in progress", **attributes})

    @classmethod
    def reopen(cls, path: str | Path) -> "TrajectoryWriter":
        """Continue an existing trajectory file. A killed SWMR writer leaves the file marked open for
        writing (readable with ``swmr=True``, not writable), so its contents are copied into a fresh
        file that replaces it; every per-step dataset is cut to the rows all of them hold (a kill
        between two appends leaves one row half written) and half turns after the last kept time are
        dropped. Call :meth:`stream` once the attributes are set."""
        path = Path(path)
        fresh = path.with_name(path.name + ".resuming")
        with _open_for_reading(path) as source, h5py.File(fresh, "w", libver="latest") as target:
            for name in source:  # without the attributes: the dimension scales' references would
                source.copy(source[name], target, name, without_attrs=True)  # point into the old file
            for key, value in source.attrs.items():
                target.attrs[key] = value
            _describe(target)
        os.replace(fresh, path)
        writer = cls.__new__(cls)
        writer.path = path
        writer._file = h5py.File(path, "r+", libver="latest")
        group = writer._file["trajectory"]
        names = [n for n in (*TRAJECTORY_FIELDS, *SHAPE_FIELDS) if n in group]
        rows = min(group[n].shape[0] for n in names)
        for name in names:
            group[name].resize((rows,) + group[name].shape[1:])
        last_t = float(group["t"][rows - 1]) if rows else -np.inf
        half_turns = writer._file["events/half_turn_times"]
        half_turns.resize((int(np.sum(half_turns[...] <= last_t)),))
        writer._file.flush()
        return writer

    def saved_state(self) -> SavedState:
        group = self._file["trajectory"]
        rows = group["t"].shape[0]
        attributes = self._file.attrs
        steps = int(attributes["num_steps"]) if "num_steps" in attributes else max(rows - 1, 0)
        t = group["t"][...]
        half_turns = [float(x) for x in self._file["events/half_turn_times"][...]]
        crossing = (float(group["phi"][int(np.argmin(np.abs(t - half_turns[-1])))]) if half_turns
                    else None)
        return SavedState(float(t[-1]), float(group["phi"][rows - 1]),
                          group["theta"][rows - 1] if "theta" in group else None, half_turns, crossing,
                          steps, float(attributes.get("wall_time_s", 0.0)))

    def attribute(self, name: str, default=None):
        return _plain(self._file.attrs.get(name, default))

    def stream(self) -> None:
        """Enter SWMR mode (single writer, multiple readers): from here on a reader can open the file
        at any instant, and a killed run leaves it readable. No new dataset or group after this."""
        self._file.swmr_mode = True

    def __enter__(self) -> "TrajectoryWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @staticmethod
    def _append(dataset: h5py.Dataset, values: np.ndarray) -> None:
        start = dataset.shape[0]
        dataset.resize((start + values.shape[0],) + dataset.shape[1:])
        dataset[start:] = values

    def append_shapes(self, theta: np.ndarray, centerline: np.ndarray, iterations: np.ndarray,
                      residual: np.ndarray, newton: np.ndarray) -> None:
        """Shapes and the coupling diagnostics of the equilibrium behind each (see COUPLING_FIELDS)."""
        self._append(self._file["trajectory/theta"], np.asarray(theta, dtype=float))
        self._append(self._file["trajectory/centerline"], np.asarray(centerline, dtype=float))
        for name, values in zip(COUPLING_FIELDS, (iterations, residual, newton)):
            self._append(self._file["trajectory"][name], np.asarray(values, dtype=COUPLING_FIELDS[name]))
        self._file.flush()

    def append_steps(self, t: np.ndarray, phi: np.ndarray, omega: np.ndarray) -> None:
        for name, values in zip(TRAJECTORY_FIELDS, (t, phi, omega)):
            self._append(self._file["trajectory"][name], np.asarray(values, dtype=float))
        self._file.flush()

    def append_half_turn(self, time: float) -> None:
        self._append(self._file["events/half_turn_times"], np.asarray([time], dtype=float))
        self._file.flush()

    def write_table(self, angles: np.ndarray, omega: np.ndarray, theta: np.ndarray,
                    deflection: np.ndarray) -> None:
        """The quasi-static table of a tabulated run (written once, before the steps)."""
        group = self._file.create_group("quasi_static_table")
        for name, values in (("phi", angles), ("omega", omega), ("theta", theta),
                             ("deflection", deflection), ("s", self._file["trajectory/s"][...])):
            group.create_dataset(name, data=np.asarray(values, dtype=float))
        _describe(self._file)
        self._file.flush()

    def set_attributes(self, attributes: dict) -> None:
        for key, value in attributes.items():
            if value is None:
                self._file.attrs.pop(key, None)
            else:
                self._file.attrs[key] = value
        self._file.flush()

    def close(self) -> None:
        if self._file.id.valid:
            self._file.close()


def _describe(file: h5py.File) -> None:
    """Units, long names and dimension scales (time, beam nodes, components; the table's angles),
    so that netCDF readers (h5netcdf, xarray) see named, labelled dimensions. Idempotent: also run on
    a copied file, whose copies carry no scale references."""
    for group_name, coordinate in (("trajectory", "t"), ("events", "half_turn_times"),
                                   ("quasi_static_table", "phi")):
        if group_name not in file:
            continue
        group = file[group_name]
        for name, dataset in group.items():
            units, long_name = DESCRIPTIONS.get(name, ("1", name))
            dataset.attrs["units"], dataset.attrs["long_name"] = units, long_name
        scales = [coordinate, *(n for n in ("s", "centerline_s", "component") if n in group)]
        for name in scales:
            if not group[name].is_scale:
                group[name].make_scale(name)
        for name, dataset in group.items():
            if name in scales:
                continue
            trailing = TRAILING_DIMENSIONS.get(name, ("s",) if group_name == "quasi_static_table" else ())
            axes = (coordinate, *trailing)[: dataset.ndim]
            for axis, scale in enumerate(axes):
                if not dataset.dims[axis]:
                    dataset.dims[axis].attach_scale(group[scale])


def _plain(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _open_for_reading(path: str | Path) -> h5py.File:
    """A trajectory file opened for reading while a run may still write it (SWMR), or one written
    before files were SWMR (plain)."""
    try:
        return h5py.File(path, "r", swmr=True)
    except OSError:
        return h5py.File(path, "r")


def read_attributes(path: str | Path) -> tuple[dict, int]:
    """The root attributes of a trajectory file and the number of steps it holds (cheap: no arrays)."""
    with _open_for_reading(path) as file:
        rows = file["trajectory/t"].shape[0] if "trajectory/t" in file else 0
        return {key: _plain(value) for key, value in file.attrs.items()}, rows


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory file written by :class:`TrajectoryWriter` (complete, cut off, or still being
    written)."""
    with _open_for_reading(path) as file:
        arrays = {name: file["trajectory"][name][...] for name in TRAJECTORY_FIELDS}
        half_turns = file["events/half_turn_times"][...]
        attributes = {key: _plain(value) for key, value in file.attrs.items()}
        shapes = {name: file["trajectory"][name][...] if name in file["trajectory"] else None
                  for name in SHAPE_FIELDS}
    return Trajectory(arrays["t"], arrays["phi"], arrays["omega"], half_turns, attributes, **shapes)
