"""The run file of the dynamic shape mode (group ``shape_dynamics``), written by the commit protocol of
:mod:`dynplate.io.run_file` and read back for ``analyze``, ``plot`` and ``animate``.

Datasets (one row per saved state; units: lengths in a, time in 1/shear rate, energies in eta gdot a^2
per unit depth, powers in eta gdot^2 a^2 per unit depth): t, phi, omega (dphi/dt), coefficients (T, K)
the state, theta (T, S) and centreline (T, S, 2) in the body frame at the points s (S) with quadrature
weights, the axial tension (T, F) at the face nodes s_face (F), deflection (T, 2) = n0(-1), n0(1),
bending_energy, bending_power, fluid_power, power_residual, shape_rate (max |dc_k/dt|, k >= 1),
translation (T, 2), margin, stresslet (T, 3) = the lab-frame S_xx, S_xy, S_yy, time_error (the time
shifts of phi's step errors summed to the end of the state's chunk: the run's time error estimate). Each
per-state dataset carries its unit and is attached to the dimension scale t (and s or s_face), so xarray
and HDFView label them. Attributes: the scene's TOML, the library versions, outcome, message,
revolutions, period and its error estimate, the seed's mode and amplitude, the flat body's area
particle_area (a^2, per unit depth: the area fraction's unit).
"""

from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from dynplate.io.run_file import CommittedFile, open_for_reading, writer_status

GROUP = "shape_dynamics"
UNITS = {
    "t": "1/shear_rate",
    "phi": "rad",
    "omega": "shear_rate",
    "coefficients": "rad",
    "theta": "rad",
    "centreline": "a",
    "deflection": "a",
    "bending_energy": "eta*shear_rate*a^2",
    "bending_power": "eta*shear_rate^2*a^2",
    "fluid_power": "eta*shear_rate^2*a^2",
    "power_residual": "1",
    "shape_rate": "shear_rate",
    "translation": "a*shear_rate",
    "margin": "panel_lengths",
    "tension": "eta*shear_rate*a",
    "stresslet": "eta*shear_rate*a^2",
    "time_error": "1/shear_rate",
}
ROW_FIELDS = tuple(key for key in UNITS if key != "t")


class ShapeWriter:
    """Appends saved states to a new dynamic-shape run file and commits them as it goes."""

    def __init__(self, path: str | Path, attributes: dict, sampler, modes: int):
        s, weights, s_face = sampler.s, sampler.weights, sampler.cut.s
        self.committed = CommittedFile(path, create=True)
        file = self.committed.file
        for key, value in attributes.items():
            file.attrs[key] = value
        file.attrs["outcome"] = "running"
        group = file.create_group(GROUP)
        s_scale = group.create_dataset("s", data=s)
        s_scale.attrs["units"] = "a"
        s_scale.make_scale("s")
        group.create_dataset("s_weights", data=weights)
        face_scale = group.create_dataset("s_face", data=s_face)
        face_scale.attrs["units"] = "a"
        face_scale.make_scale("s_face")
        t = group.create_dataset("t", shape=(0,), maxshape=(None,), dtype=float, chunks=(256,))
        t.attrs["units"] = UNITS["t"]
        t.make_scale("t")
        trailing = {
            "coefficients": (modes,),
            "theta": (s.size,),
            "centreline": (s.size, 2),
            "deflection": (2,),
            "translation": (2,),
            "tension": (s_face.size,),
            "stresslet": (3,),
        }
        for key in ROW_FIELDS:
            shape = trailing.get(key, ())
            dataset = group.create_dataset(
                key, shape=(0, *shape), maxshape=(None, *shape), dtype=float, chunks=(64, *shape)
            )
            dataset.attrs["units"] = UNITS[key]
            dataset.dims[0].attach_scale(t)
            if key in ("theta", "centreline"):
                dataset.dims[1].attach_scale(s_scale)
            if key == "tension":
                dataset.dims[1].attach_scale(face_scale)
        self.group = group
        self.committed.commit()

    @classmethod
    def resume(cls, path: str | Path) -> "ShapeWriter":
        """Continue the committed file at ``path``: its per-state datasets cut to the rows all of them
        hold (a kill between two datasets' appends), new states appended after them."""
        writer = cls.__new__(cls)
        writer.committed = CommittedFile(path, create=False)
        writer.group = writer.committed.file[GROUP]
        count = min(writer.group[key].shape[0] for key in ("t", *ROW_FIELDS))
        for key in ("t", *ROW_FIELDS):
            writer.group[key].resize(count, axis=0)
        return writer

    def set_attributes(self, attributes: dict) -> None:
        for key, value in attributes.items():
            self.committed.file.attrs[key] = value

    def append(self, t: np.ndarray, rows: dict) -> None:
        count = t.size
        start = self.group["t"].shape[0]
        for key in ("t", *ROW_FIELDS):
            dataset = self.group[key]
            dataset.resize(start + count, axis=0)
            dataset[start:] = t if key == "t" else np.asarray(rows[key])
        self.committed.commit(due=False)

    def finish(self, attributes: dict) -> None:
        for key, value in attributes.items():
            self.committed.file.attrs[key] = value
        self.committed.close()

    def close(self) -> None:
        self.committed.close()


@dataclass
class ShapeRun:
    """A dynamic-shape run file read back: its datasets (numpy) and attributes."""

    path: Path
    attributes: dict
    data: dict = field(repr=False)

    @property
    def outcome(self) -> str:
        outcome = str(self.attributes.get("outcome", "unknown"))
        if outcome == "running" and writer_status(self.path).state != "alive":
            return "killed"
        return outcome

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]


def read_shape_run(path: str | Path) -> ShapeRun:
    with open_for_reading(path) as file:
        group = file[GROUP]
        data = {key: np.asarray(group[key]) for key in group}
        rows = [key for key in ("t", *ROW_FIELDS) if key in data]  # a file may predate a field
        count = min(data[key].shape[0] for key in rows)  # a row cut short by a kill
        for key in rows:
            data[key] = data[key][:count]
        attributes = {
            key: (value.item() if isinstance(value, np.generic) else value) for key, value in file.attrs.items()
        }
    return ShapeRun(Path(path), attributes, data)


def is_shape_run(file: h5py.File) -> bool:
    return GROUP in file
