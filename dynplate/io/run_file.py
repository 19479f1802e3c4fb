"""Output files that a run writes as it goes and that every tool can open at any moment, killed or not.

The protocol (one writer per output path ``OUT``; what a reader finds at ``OUT`` is always a complete,
closed HDF5 file):

- ``OUT.lock``: created and locked (``fcntl.flock``, exclusive) by the writer for its whole life, and
  holding its pid, host and start time. The kernel drops the lock when the writer dies, however it
  dies (SIGKILL included), so a lock file that another process can lock is stale: its writer is gone.
  A second writer (a second run, or ``--resume`` of a file whose run is alive) is refused.
- ``OUT.writing``: the working HDF5 file, open in the writer alone; appends go there.
- ``OUT``: the committed copy. A commit flushes the working file, copies it to a temporary name unique
  to the writer beside ``OUT`` and renames that onto ``OUT`` (atomic on POSIX). A reader opening
  ``OUT`` at any instant (plain ``h5py.File(OUT, "r")``, ``xarray.open_dataset(..., engine="h5netcdf")``,
  HDFView) gets the last commit: every row before it, nothing half written.
- When the run ends (finished, failed, interrupted), the working file is closed and renamed onto
  ``OUT`` and the lock file removed. A killed run leaves ``OUT`` (its last commit), ``OUT.writing``
  and a stale ``OUT.lock``; resuming it starts a new working file from ``OUT``.

Commits come when the writer asks for them (:meth:`CommittedFile.commit`), at most about every
``COMMIT_INTERVAL_S`` and never more often than ``1 / COMMIT_SHARE`` times the last commit's own
duration, so copying costs at most about that share of the run however large the file grows.
"""

import errno
import fcntl
import json
import os
import shutil
import socket
import time
from dataclasses import dataclass
from pathlib import Path

import h5py

from dynplate.core.validation import ParameterError

COMMIT_INTERVAL_S = 1.0  # a commit that is not due is made once this long has passed since the last
COMMIT_SHARE = 0.1  # ... and a due one once 1 / COMMIT_SHARE times the last commit's duration has


def lock_path(path: Path) -> Path:
    return path.with_name(path.name + ".lock")


def working_path(path: Path) -> Path:
    return path.with_name(path.name + ".writing")


@dataclass(frozen=True)
class WriterStatus:
    """Who writes ``OUT``: ``state`` "alive" (a process holds its lock), "gone" (a lock file is left
    but nobody holds it: the writer was killed) or "none" (no lock file: the run ended, or the file
    was never written by a run); the pid, host and start time the lock file records."""

    state: str
    pid: int | None = None
    host: str | None = None
    started: str | None = None

    def describe(self) -> str:
        where = f"pid {self.pid} on {self.host}" if self.pid is not None else "a process"
        if self.state == "alive":
            return f"its writer ({where}, started {self.started}) is still running"
        if self.state == "gone":
            return f"its writer ({where}, started {self.started}) is gone: it stopped without finishing"
        return "no writer holds it"


def _lock_record(handle) -> dict:
    handle.seek(0)
    try:
        return json.loads(handle.read() or "{}")
    except ValueError:
        return {}


def writer_status(path: str | Path) -> WriterStatus:
    """Whether a writer holds ``path`` (module docstring), without disturbing it."""
    lock = lock_path(Path(path))
    try:
        handle = open(lock, encoding="utf-8")
    except FileNotFoundError:
        return WriterStatus("none")
    with handle:
        record = _lock_record(handle)
        try:
            fcntl.flock(handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as error:
            if error.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            state = "alive"
        else:
            fcntl.flock(handle, fcntl.LOCK_UN)
            state = "gone"
    return WriterStatus(state, record.get("pid"), record.get("host"), record.get("started"))


class WriterLock:
    """The exclusive lock of one output path for this process (module docstring). Raises
    :class:`~dynplate.core.validation.ParameterError` when another live process holds it."""

    def __init__(self, path: Path):
        self.path = lock_path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        handle = open(self.path, "a+", encoding="utf-8")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            record = _lock_record(handle)
            handle.close()
            if error.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            raise ParameterError(
                f"output {str(path)!r} is being written by another run (pid {record.get('pid')} on "
                f"{record.get('host')}, started {record.get('started')}); wait for it to end, or stop "
                "it (Ctrl-C or SIGTERM keeps every step so far) and then resume"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(
            json.dumps(
                {"pid": os.getpid(), "host": socket.gethostname(), "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            )
        )
        handle.flush()
        self._handle = handle

    def release(self) -> None:
        if self._handle.closed:
            return
        self.path.unlink(missing_ok=True)
        fcntl.flock(self._handle, fcntl.LOCK_UN)
        self._handle.close()


class CommittedFile:
    """The working HDF5 file of one output path, committed to the path as the writer asks (module
    docstring). ``create=True`` starts a new file (``path`` must not exist); ``create=False``
    continues the committed file at ``path`` (a resumed run). ``file`` is the open working file."""

    def __init__(self, path: str | Path, *, create: bool):
        self.path = Path(path)
        self._lock = WriterLock(self.path)
        try:
            for stale in self.path.parent.iterdir():  # a commit that a kill cut short
                if stale.name.startswith(f".{self.path.name}.") and stale.name.endswith(".commit"):
                    stale.unlink(missing_ok=True)
            working = working_path(self.path)
            if create:
                if self.path.exists():
                    raise FileExistsError(f"output file {str(self.path)!r} exists; choose another path or remove it")
                self.file = h5py.File(working, "w")
            else:
                copy_committed(self.path, working)
                self.file = h5py.File(working, "r+")
        except BaseException:
            self._lock.release()
            raise
        self._last_commit = -float("inf")
        self._commit_duration = 0.0

    def commit_is_due(self, *, due: bool = True) -> bool:
        """Whether :meth:`commit` would publish now: a ``due`` commit (the writer reached one of its
        own checkpoints) once 1 / COMMIT_SHARE times the last commit's duration has passed, any other
        once COMMIT_INTERVAL_S has."""
        elapsed = time.perf_counter() - self._last_commit
        return elapsed >= (
            self._commit_duration / COMMIT_SHARE
            if due
            else max(COMMIT_INTERVAL_S, self._commit_duration / COMMIT_SHARE)
        )

    def commit(self, *, due: bool = True) -> bool:
        """Publish the working file at ``path`` if it is time (:meth:`commit_is_due`). Returns whether
        it committed."""
        if not self.commit_is_due(due=due):
            return False
        start = time.perf_counter()
        self.file.flush()
        staged = self.path.with_name(f".{self.path.name}.{os.getpid()}.commit")
        shutil.copyfile(working_path(self.path), staged)
        os.replace(staged, self.path)
        self._last_commit = time.perf_counter()
        self._commit_duration = self._last_commit - start
        return True

    def close(self) -> None:
        """The last commit: the working file closed and renamed onto ``path``, the lock released."""
        if not self.file.id.valid:
            return
        try:
            self.file.close()
            os.replace(working_path(self.path), self.path)
        finally:
            self._lock.release()

    def __enter__(self) -> "CommittedFile":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def copy_committed(path: Path, target: Path) -> None:
    """A working copy of the committed file ``path``. A file written by an older dynplate in HDF5's
    single-writer mode and killed is marked open for writing (only ``swmr=True`` opens it): its
    groups and attributes are copied into a fresh file instead of its bytes."""
    try:
        with h5py.File(path, "r"):
            pass
    except OSError:
        with h5py.File(path, "r", swmr=True) as source, h5py.File(target, "w") as copy:
            for name in source:  # without the attributes: dimension-scale references point into the
                source.copy(source[name], copy, name, without_attrs=True)  # source file
            for key, value in source.attrs.items():
                copy.attrs[key] = value
        return
    shutil.copyfile(path, target)


def open_for_reading(path: str | Path) -> h5py.File:
    """A committed run file, or a killed one written by an older dynplate in single-writer mode."""
    try:
        return h5py.File(path, "r")
    except (OSError, RuntimeError) as error:
        try:
            return h5py.File(path, "r", swmr=True)
        except (OSError, RuntimeError):
            raise error from None


FILE_KINDS = ("trajectory", "brownian", "shape_dynamics")


def file_kind(path: str | Path, command: str) -> str:
    """What a file given to ``command`` (analyze, plot) holds: "trajectory", "brownian" or
    "shape_dynamics" (a dynamic-shape run, :mod:`dynplate.io.shape_file`); raises
    :class:`~dynplate.core.validation.ParameterError` naming what it is otherwise (missing, not HDF5, a
    sweep's NetCDF, another HDF5 file)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(
            f"{command}: file {str(path)!r} does not exist"
            if not path.is_dir()
            else f"{command}: {str(path)!r} is a directory; give a file written by dynplate simulate"
        )
    try:
        is_hdf5 = h5py.is_hdf5(path)
    except (OSError, RuntimeError):  # a header too short to tell
        is_hdf5 = False
    if not is_hdf5:
        raise ParameterError(f"{command}: {str(path)!r} is not an HDF5 file; give a file written by dynplate simulate")
    try:
        with open_for_reading(path) as file:
            groups, attributes = set(file), set(file.attrs)
    except (OSError, RuntimeError) as error:  # h5py raises both for a damaged file
        raise ParameterError(f"{command}: {str(path)!r} cannot be opened ({error})") from None
    if "trajectory" in groups:
        return "trajectory"
    if "brownian" in groups:
        return "brownian"
    if "shape_dynamics" in groups:
        return "shape_dynamics"
    if "sweep_toml" in attributes:
        raise ParameterError(
            f"{command}: {str(path)!r} is a sweep file (written by dynplate sweep); use "
            "dynplate plot-sweep, or open it with xarray"
        )
    raise ParameterError(
        f"{command}: {str(path)!r} is an HDF5 file but not one dynplate simulate wrote "
        f"(groups: {', '.join(sorted(groups)) or 'none'})"
    )
