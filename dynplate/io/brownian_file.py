"""HDF5 files of Brownian orientation paths (:mod:`integrators.langevin`): written as the paths advance,
by the same commit protocol as trajectory files (:mod:`dynplate.io.run_file`), and read back.

Schema::

    /brownian/t            (n,)    float64  saved times (1 / shear rate), a dimension scale
    /brownian/realisation  (r,)    int64    realisation index, a dimension scale
    /brownian/phi          (n, r)  float64  phi of each realisation at those times (unwrapped, radians)
    attributes of /: outcome ("running", then "finished", or "interrupted" / "failed"), message,
        peclet, realisations, dt, seed, phi0, t_end, solver, drift_cosines, drift_sines (Omega(phi) =
        sum a_m cos 2m phi + b_m sin 2m phi), bretherton (rigid), scene_toml, the versions,
        wall_time_s

Every dataset has ``units`` and ``long_name``; ``xarray.open_dataset(path, group="brownian",
engine="h5netcdf")`` is a Dataset indexed by t and realisation. Rows are whole saved times: a run cut
off keeps every time committed before it.
"""

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dynplate.io.run_file import CommittedFile, WriterStatus, open_for_reading, writer_status

GROUP = "brownian"
# Values of phi read or written at a time (256 MB): a million realisations are streamed in blocks of
# rows, never loaded whole.
BLOCK_VALUES = 1 << 25
DESCRIPTIONS = {
    "t": ("1", "time t times the shear rate"),
    "realisation": ("1", "index of the Langevin realisation"),
    "phi": ("rad", "orientation phi (unwrapped) of each realisation"),
}


@dataclass(frozen=True)
class BrownianPaths:
    """A Brownian file's saved times (n,), attributes and writer; its paths phi (n, realisations) are
    read from ``path`` when asked for: whole (:attr:`phi`) or in blocks of rows (:meth:`blocks`)."""

    t: np.ndarray
    realisations: int
    attributes: dict
    path: Path
    writer: WriterStatus = field(default_factory=lambda: WriterStatus("none"))

    @property
    def phi(self) -> np.ndarray:
        """Every path at every saved time (n, realisations): for files that fit in memory."""
        return self.rows(0, self.t.size)

    def rows(self, start: int, stop: int, columns: slice = slice(None)) -> np.ndarray:
        with open_for_reading(self.path) as file:
            return file[GROUP]["phi"][start:stop, columns]

    def blocks(self, start: int = 0) -> Iterator[tuple[slice, np.ndarray]]:
        """(rows, phi there) from row ``start`` on, BLOCK_VALUES at a time."""
        step = max(1, BLOCK_VALUES // max(1, self.realisations))
        with open_for_reading(self.path) as file:
            dataset = file[GROUP]["phi"]
            for first in range(start, self.t.size, step):
                rows = slice(first, min(first + step, self.t.size))
                yield rows, dataset[rows]

    @property
    def outcome(self) -> str:
        outcome = str(self.attributes.get("outcome", "running"))
        return "killed" if outcome == "running" and self.writer.state != "alive" else outcome

    @property
    def message(self) -> str:
        if self.outcome == "killed":
            return (
                f"the run stopped without finishing ({self.writer.describe()}): the file holds "
                f"{self.t.size} saved times to t = {self.t[-1] if self.t.size else 0.0:.6g}"
            )
        return str(self.attributes.get("message", ""))

    @property
    def drift_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """(cosines, sines) of the drift Omega(phi) the paths followed."""
        return tuple(
            np.asarray(json.loads(value) if isinstance(value, str) else value, dtype=float)
            for value in (self.attributes["drift_cosines"], self.attributes["drift_sines"])
        )


class BrownianWriter:
    """Append saved times of ``realisations`` paths; :meth:`commit` publishes (context manager)."""

    def __init__(self, path: str | Path, attributes: dict, realisations: int):
        self.path = Path(path)
        self._committed = CommittedFile(self.path, create=True)
        file = self._committed.file
        group = file.create_group(GROUP)
        group.create_dataset("t", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
        group.create_dataset("realisation", data=np.arange(realisations))
        group.create_dataset(
            "phi",
            shape=(0, realisations),
            maxshape=(None, realisations),
            dtype="f8",
            chunks=(max(1, min(64, 2**20 // (8 * realisations))), realisations),
        )
        for name, (units, long_name) in DESCRIPTIONS.items():
            group[name].attrs.update(units=units, long_name=long_name)
        group["t"].make_scale("t")
        group["realisation"].make_scale("realisation")
        group["phi"].dims[0].attach_scale(group["t"])
        group["phi"].dims[1].attach_scale(group["realisation"])
        self.set_attributes({"outcome": "running", "message": "run in progress", **attributes})
        self._group = group

    def append(self, t: np.ndarray, phi: np.ndarray) -> None:
        """Saved times ``t`` (k,) and the paths' phi there (k, realisations)."""
        rows = self._group["t"].shape[0]
        self._group["t"].resize((rows + t.size,))
        self._group["t"][rows:] = t
        self._group["phi"].resize((rows + t.size, self._group["phi"].shape[1]))
        self._group["phi"][rows:] = phi

    def set_attributes(self, attributes: dict) -> None:
        """Root attributes: numbers, strings, lists of numbers (as arrays) or JSON-able tables."""
        for key, value in attributes.items():
            if isinstance(value, list) and all(isinstance(v, (int, float)) for v in value):
                value = np.asarray(value, dtype=float)
            elif isinstance(value, (dict, list)):
                value = json.dumps(value)
            self._committed.file.attrs[key] = value

    def commit(self, *, due: bool = True) -> bool:
        return self._committed.commit(due=due)

    def close(self) -> None:
        self._committed.close()

    def __enter__(self) -> "BrownianWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_brownian(path: str | Path) -> BrownianPaths:
    """A Brownian file (finished, cut off or still being written): its times, attributes and writer;
    the paths stay on disk until asked for."""
    with open_for_reading(path) as file:
        group = file[GROUP]
        rows = min(group["t"].shape[0], group["phi"].shape[0])
        attributes = {
            key: (
                value.decode() if isinstance(value, bytes) else value.item() if isinstance(value, np.generic) else value
            )
            for key, value in file.attrs.items()
        }
        return BrownianPaths(group["t"][:rows], int(group["phi"].shape[1]), attributes, Path(path), writer_status(path))


MOMENTS = {
    "mean_cos_2phi": (np.cos, 2),
    "mean_sin_2phi": (np.sin, 2),
    "mean_cos_4phi": (np.cos, 4),
    "mean_sin_4phi": (np.sin, 4),
}


def path_statistics(paths: BrownianPaths, burn_in: float) -> dict:
    """Moments over the saved times after ``burn_in`` and all realisations, with their standard errors
    from the realisations' own means (independent paths), and the mean rotation rate; the paths read
    in blocks of rows (any number of realisations)."""
    first = int(np.searchsorted(paths.t, burn_in, side="left"))
    used = paths.t.size - first
    if used < 2:
        return {"saved_times_used": int(used)}
    sums = {name: np.zeros(paths.realisations) for name in MOMENTS}
    start = end = None
    for rows, phi in paths.blocks(first):
        for name, (function, order) in MOMENTS.items():
            sums[name] += function(order * phi).sum(axis=0)
        start = phi[0] if start is None else start
        end = phi[-1]
    out = {}
    for name, total in sums.items():
        per_path = total / used
        out[name] = float(per_path.mean())
        out[name + "_error"] = float(per_path.std(ddof=1) / math.sqrt(per_path.size))
    rates = (end - start) / (paths.t[-1] - paths.t[first])
    out["mean_rotation_rate"] = float(rates.mean())
    out["mean_rotation_rate_error"] = float(rates.std(ddof=1) / math.sqrt(rates.size))
    out["saved_times_used"] = int(used)
    return out
