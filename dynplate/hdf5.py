"""HDF5 trajectory files: written as the run goes, read back into what ``simulate`` returns.

Schema (all arrays with time as the leading axis, resizable, flushed after every append)::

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
    /events/half_turn_times   (k,) float64   times at which phi crossed phi0 -+ j pi
    /quasi_static_table/phi, omega, theta, deflection   tabulated flexible runs only: the table the run
                                       interpolated (angles k pi / N; Omega*, theta* (N, M), n0(-1));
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
        quasi_static     flexible runs: "direct" or "tabulated" (then also table_points,
                         table_tolerance, table_error_estimate (Omega, absolute),
                         table_shape_error_estimate (theta, radians), table_wall_time_s)
        scene_toml       the fully resolved scene (dynplate.scene.scene_to_toml)
        dynplate_version, jax_version, diffrax_version, h5py_version
        num_steps, num_accepted_steps, num_rejected_steps, segments   solver statistics
        wall_time_s
A file whose outcome is still "running" was cut off (the process was killed): every step up to the last
flush is there.
"""

from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

TRAJECTORY_FIELDS = ("t", "phi", "omega")
COUPLING_FIELDS = {"coupling_iterations": "i8", "coupling_residual": "f8", "coupling_newton": "?"}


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


class TrajectoryWriter:
    """Append-as-you-go writer. Use as a context manager; never overwrites an existing file."""

    def __init__(self, path: str | Path, attributes: dict, *, beam_nodes: int | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = h5py.File(self.path, "w-")
        group = self._file.create_group("trajectory")
        for name in TRAJECTORY_FIELDS:
            group.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(1024,))
        if beam_nodes is not None:
            group.create_dataset("theta", shape=(0, beam_nodes), maxshape=(None, beam_nodes), dtype="f8",
                                 chunks=(64, beam_nodes))
            group.create_dataset("centerline", shape=(0, 2 * beam_nodes, 2),
                                 maxshape=(None, 2 * beam_nodes, 2), dtype="f8",
                                 chunks=(64, 2 * beam_nodes, 2))
            for name, dtype in COUPLING_FIELDS.items():
                group.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(1024,))
        self._file.create_group("events").create_dataset(
            "half_turn_times", shape=(0,), maxshape=(None,), dtype="f8", chunks=(64,))
        self.set_attributes({"outcome": "running", "message": "run in progress", **attributes})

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
                             ("deflection", deflection)):
            group.create_dataset(name, data=np.asarray(values, dtype=float))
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


def _plain(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory file written by :class:`TrajectoryWriter` (complete or cut off)."""
    with h5py.File(path, "r") as file:
        arrays = {name: file["trajectory"][name][...] for name in TRAJECTORY_FIELDS}
        half_turns = file["events/half_turn_times"][...]
        attributes = {key: _plain(value) for key, value in file.attrs.items()}
        shapes = {name: file["trajectory"][name][...] if name in file["trajectory"] else None
                  for name in ("theta", "centerline", *COUPLING_FIELDS)}
    return Trajectory(arrays["t"], arrays["phi"], arrays["omega"], half_turns, attributes, **shapes)
