"""HDF5 trajectory files: written as the run goes, read back into what ``simulate`` returns.

Files are written by the commit protocol of :mod:`dynplate.io.run_file`: the file at the output path is
always a complete, closed HDF5 file holding the run's last commit, so plain ``h5py.File(path, "r")``,
xarray and HDFView open it at any instant while the run goes and after a kill. Schema (all arrays with
time as the leading axis, resizable)::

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
    /events/half_turn_time_error (k,) float64  the estimated error of those times: the step errors of
                                       phi accumulated as time shifts (:mod:`integrators.controller`)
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
        period_error_estimate, period_spread   its estimated error and the spread of the revolutions'
                         periods
        revolutions      full revolutions completed
        bretherton       B of the rigid body (Omega = -1/2 + (B/2) cos 2 phi)
        quasi_static     flexible runs: "direct" or "tabulated" (then also table_kind: "periodic"
                         or "interval", with table_lower, table_upper for an interval, table_points,
                         table_tolerance, table_error_estimate (Omega, absolute),
                         table_shape_error_estimate (theta, radians), table_wall_time_s)
        scene_toml       the fully resolved scene (dynplate.core.scene.scene_to_toml)
        dynplate_version, jax_version, diffrax_version, h5py_version
        num_steps, num_accepted_steps, num_rejected_steps, segments   solver statistics
        wall_time_s
        time_error_estimate  the estimated error of t at the last row; next_step the step size the
                         controller proposed there (where a resumed run continues)
        resumed_at       JSON list of the times at which ``simulate --resume`` continued the run
        solve_residual, condition_estimate, rounding_error_estimate, warnings (JSON list)   the
                         flat body's BIM health (:mod:`dynplate.stokes.health`)
        branch_jumps     flexible direct runs whose shape jumped to another branch: JSON list of
                         {t, phi, shape_jump, step_change} (:func:`integrators.branch_jumps.branch_jumps`)
Every dataset has ``units`` (CF style; "1": nondimensional, CONVENTIONS.md) and ``long_name``; ``t``,
``half_turn_times``, the node coordinates and the table's ``phi`` are HDF5 dimension scales attached to
the datasets they index, so netCDF readers name every axis:
``xarray.open_dataset(path, group="trajectory", engine="h5netcdf")`` is a Dataset indexed by t.
Files written before the scales (no ``s``, no ``units``) read back the same.
A file whose outcome is still "running" while no process holds its lock was cut off (the writer was
killed; :attr:`Trajectory.outcome` reads "killed"): every step up to the last commit is there, and
``dynplate simulate SCENE --resume FILE`` continues it. Files of older versions, whose rows a kill may
have left half written, read back cut to the rows every per-step dataset holds.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dynplate.io.run_file import CommittedFile

TRAJECTORY_FIELDS = ("t", "phi", "omega")
COUPLING_FIELDS = {"coupling_iterations": "i8", "coupling_residual": "f8", "coupling_newton": "?"}
SHAPE_FIELDS = ("theta", "centerline", *COUPLING_FIELDS)
EVENT_FIELDS = ("half_turn_times", "half_turn_time_error")
# Outcomes of a run that ended by itself: resumed only to go further (a larger max_revolutions or
# t_end; never an aligned one).
FINISHED_OUTCOMES = ("aligned", "tumbling", "incomplete")
# Attributes that describe one outcome; cleared when a run is resumed.
OUTCOME_ATTRIBUTES = ("phi_c", "period", "period_error_estimate", "period_spread", "omega_slope", "revolutions")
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
    "half_turn_time_error": ("1", "estimated error of the half-turn time (accumulated step errors)"),
    "deflection": ("1", "deflection n0(-1) of the tabulated shape in units of a"),
}
# Dimensions of the per-step datasets after the leading time axis (their coordinates are datasets
# of the same group, HDF5 dimension scales, so that netCDF readers name every axis).
TRAILING_DIMENSIONS = {"theta": ("s",), "centerline": ("centerline_s", "component")}


@dataclass
class SavedState:
    """The last complete row of a trajectory file, where a resumed run continues: time, phi, the
    shape (flexible direct runs), the half-turn times and their error estimates so far, the steps
    taken (the file's statistics where recorded, else the rows saved), the time error estimate and
    the step size proposed at the last row (None where not recorded)."""

    t: float
    phi: float
    theta: np.ndarray | None
    half_turn_times: list[float]
    half_turn_time_error: list[float]
    phi_at_last_half_turn: float | None
    steps: int
    wall_time_s: float
    time_error: float
    next_step: float | None


class TrajectoryWriter:
    """Append-as-you-go writer (:mod:`dynplate.io.run_file`'s protocol). Use as a context manager;
    never overwrites an existing file. Appends and attributes are queued and written to the working
    file when :meth:`commit` publishes (or at :meth:`close`)."""

    def __init__(self, path: str | Path, attributes: dict, *, beam_s: np.ndarray | None = None):
        """``beam_s``: the beam nodes' arclength s (flexible bodies; None for a rigid one)."""
        self.path = Path(path)
        self._committed = CommittedFile(self.path, create=True)
        self._file = self._committed.file
        self._pending: dict[str, list[np.ndarray]] = {}
        self._pending_attributes: dict = {}
        group = self._file.create_group("trajectory")
        for name in TRAJECTORY_FIELDS:
            group.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
        if beam_s is not None:
            beam_s = np.asarray(beam_s, dtype=float)
            beam_nodes = beam_s.size
            group.create_dataset("s", data=beam_s)
            group.create_dataset("centerline_s", data=np.concatenate([beam_s, -beam_s[::-1]]))
            group.create_dataset("component", data=np.array([0, 1], dtype="i8"))
            group.create_dataset(
                "theta", shape=(0, beam_nodes), maxshape=(None, beam_nodes), dtype="f8", chunks=(64, beam_nodes)
            )
            group.create_dataset(
                "centerline",
                shape=(0, 2 * beam_nodes, 2),
                maxshape=(None, 2 * beam_nodes, 2),
                dtype="f8",
                chunks=(64, 2 * beam_nodes, 2),
            )
            for name, dtype in COUPLING_FIELDS.items():
                group.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(1024,))
        events = self._file.create_group("events")
        for name in EVENT_FIELDS:
            events.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(64,))
        _describe(self._file)
        self.set_attributes({"outcome": "running", "message": "run in progress", **attributes})

    @classmethod
    def resume(cls, path: str | Path) -> "TrajectoryWriter":
        """Continue the committed trajectory file at ``path`` in a new working file: every per-step
        dataset cut to the rows all of them hold (a file of an older version may hold a row half
        written) and half turns after the last kept time dropped. Raises ParameterError while
        another process writes it."""
        writer = cls.__new__(cls)
        writer.path = Path(path)
        writer._committed = CommittedFile(writer.path, create=False)
        writer._file = writer._committed.file
        writer._pending, writer._pending_attributes = {}, {}
        events = writer._file["events"]
        if "half_turn_time_error" not in events:  # written before the time error estimates
            events.create_dataset(
                "half_turn_time_error",
                data=np.zeros(events["half_turn_times"].shape[0]),
                maxshape=(None,),
                chunks=(64,),
            )
        _describe(writer._file)
        group = writer._file["trajectory"]
        names = [n for n in (*TRAJECTORY_FIELDS, *SHAPE_FIELDS) if n in group]
        rows = min(group[n].shape[0] for n in names)
        for name in names:
            group[name].resize((rows,) + group[name].shape[1:])
        last_t = float(group["t"][rows - 1]) if rows else -np.inf
        kept = int(np.sum(events["half_turn_times"][...] <= last_t))
        for name in EVENT_FIELDS:
            events[name].resize((min(kept, events[name].shape[0]),))
        return writer

    def saved_state(self) -> SavedState:
        """Where the run in the file stands (the working file, with what is queued written first)."""
        self._write_pending()
        group, events = self._file["trajectory"], self._file["events"]
        rows = group["t"].shape[0]
        attributes = self._file.attrs
        steps = int(attributes["num_steps"]) if "num_steps" in attributes else max(rows - 1, 0)
        t = group["t"][...]
        half_turns = [float(x) for x in events["half_turn_times"][...]]
        errors = [float(x) for x in events["half_turn_time_error"][...]]
        crossing = float(group["phi"][int(np.argmin(np.abs(t - half_turns[-1])))]) if half_turns else None
        next_step = attributes.get("next_step")
        return SavedState(
            float(t[-1]),
            float(group["phi"][rows - 1]),
            group["theta"][rows - 1] if "theta" in group else None,
            half_turns,
            errors,
            crossing,
            steps,
            float(attributes.get("wall_time_s", 0.0)),
            float(attributes.get("time_error_estimate", errors[-1] if errors else 0.0)),
            None if next_step is None else float(next_step),
        )

    def attribute(self, name: str, default=None):
        if name in self._pending_attributes:
            return plain_value(self._pending_attributes[name])
        return plain_value(self._file.attrs.get(name, default))

    def commit(self, *, due: bool = True) -> bool:
        """Publish what was appended (:meth:`dynplate.io.run_file.CommittedFile.commit`)."""
        if not self._committed.commit_is_due(due=due):
            return False
        self._write_pending()
        return self._committed.commit(due=due)

    def __enter__(self) -> "TrajectoryWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _queue(self, path: str, values: np.ndarray) -> None:
        """Rows for ``path`` (group/dataset), written to the working file at the next commit: a run's
        many small appends become one resize and one write per dataset."""
        self._pending.setdefault(path, []).append(values)

    def _write_pending(self) -> None:
        for path, parts in self._pending.items():
            dataset = self._file[path]
            values = np.concatenate(parts)
            start = dataset.shape[0]
            dataset.resize((start + values.shape[0],) + dataset.shape[1:])
            dataset[start:] = values
        self._pending.clear()
        for key, value in self._pending_attributes.items():
            if value is None:
                self._file.attrs.pop(key, None)
            else:
                self._file.attrs[key] = value
        self._pending_attributes.clear()

    def append_shapes(
        self,
        theta: np.ndarray,
        centerline: np.ndarray,
        iterations: np.ndarray,
        residual: np.ndarray,
        newton: np.ndarray,
    ) -> None:
        """Shapes and the coupling diagnostics of the equilibrium behind each (see COUPLING_FIELDS)."""
        self._queue("trajectory/theta", np.asarray(theta, dtype=float))
        self._queue("trajectory/centerline", np.asarray(centerline, dtype=float))
        for name, values in zip(COUPLING_FIELDS, (iterations, residual, newton)):
            self._queue(f"trajectory/{name}", np.asarray(values, dtype=COUPLING_FIELDS[name]))

    def append_steps(self, t: np.ndarray, phi: np.ndarray, omega: np.ndarray) -> None:
        for name, values in zip(TRAJECTORY_FIELDS, (t, phi, omega)):
            self._queue(f"trajectory/{name}", np.asarray(values, dtype=float))

    def append_half_turn(self, time: float, time_error: float) -> None:
        """A half-turn crossing at ``time``, with the estimated error of that time."""
        for name, value in zip(EVENT_FIELDS, (time, time_error)):
            self._queue(f"events/{name}", np.asarray([value], dtype=float))

    def write_table(self, angles: np.ndarray, omega: np.ndarray, theta: np.ndarray, deflection: np.ndarray) -> None:
        """The quasi-static table of a tabulated run (written once, before the steps)."""
        group = self._file.create_group("quasi_static_table")
        for name, values in (
            ("phi", angles),
            ("omega", omega),
            ("theta", theta),
            ("deflection", deflection),
            ("s", self._file["trajectory/s"][...]),
        ):
            group.create_dataset(name, data=np.asarray(values, dtype=float))
        _describe(self._file)

    def set_attributes(self, attributes: dict) -> None:
        """Root attributes (None removes one), written with the rows at the next commit."""
        self._pending_attributes.update(attributes)

    def close(self) -> None:
        """The last commit: every row and attribute written, the file published."""
        if self._file.id.valid:
            self._write_pending()
        self._committed.close()


def _describe(file) -> None:
    """Units, long names and dimension scales (time, beam nodes, components; the table's angles),
    so that netCDF readers (h5netcdf, xarray) see named, labelled dimensions. Idempotent: also run on
    a copied file, whose copies carry no scale references."""
    for group_name, coordinate in (("trajectory", "t"), ("events", "half_turn_times"), ("quasi_static_table", "phi")):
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


def plain_value(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value
