"""Continuing a trajectory file or a dynamic-shape run file: what may be resumed, with which scene, and
the run state at its last row.

A run may be continued when it was interrupted (Ctrl-C, SIGTERM), failed, or killed (its file says
"running" and no process holds its lock, :mod:`dynplate.io.run_file`), and also when it ended by itself
short of what the new scene asks for: a tumbling or incomplete run whose ``run.max_revolutions`` or
``run.t_end`` is now larger. An aligned run has nothing to continue, and a file whose writer is alive
is refused (a second writer would fork it). The scene must be the one that wrote the file, except for
the settings that bound or pace a run without changing its model (``RESUMABLE_CHANGES``).
"""

import math
from dataclasses import replace
from pathlib import Path

from dynplate.core.scene import Scene, scene_from_toml, scene_to_toml
from dynplate.core.validation import ParameterError
from dynplate.io.run_file import open_for_reading, writer_status
from dynplate.io.shape_file import is_shape_run, read_shape_run
from dynplate.io.trajectory import read_attributes, read_last_time
from dynplate.io.trajectory_file import FINISHED_OUTCOMES, SavedState

# Scene settings a resumed run may change: how long it may go and how often it is written.
RESUMABLE_CHANGES = ("run.t_end", "run.max_revolutions", "numerics.max_steps", "numerics.chunks")


def check_resumable(path: Path, scene: Scene) -> None:
    """Refuse, before any work, a file that is missing, unreadable, empty, written by a live run, or
    holding a run that has nothing left to do under ``scene``'s limits."""
    name = f"--resume {str(path)!r}"
    if not path.is_file():
        raise ParameterError(f"{name}: no such trajectory file")
    try:
        attributes, rows, t_last = _saved_rows(path)
    except (OSError, KeyError) as error:
        raise ParameterError(f"{name}: not a readable dynplate trajectory file ({error})") from None
    if rows == 0:
        raise ParameterError(f"{name}: the file holds no saved step to continue from")
    writer = writer_status(path)
    if writer.state == "alive":
        raise ParameterError(
            f"{name}: {writer.describe()}; resuming now would fork the file (its later "
            "rows would be lost). Wait for it to end, or stop it first"
        )
    outcome = attributes.get("outcome", "")
    if outcome not in FINISHED_OUTCOMES:
        return
    finished = f"{name}: its run has finished (outcome {outcome!r}: {attributes.get('message', '')})"
    if outcome == "aligned":
        raise ParameterError(f"{finished}; nothing to continue")
    run = scene.run
    try:
        recorded_end = scene_from_toml(str(attributes.get("scene_toml", ""))).run.t_end
    except (ParameterError, ValueError):
        recorded_end = math.inf
    if outcome == "incomplete" and t_last < recorded_end * (1 - 1e-12):
        raise ParameterError(f"{finished}; nothing to continue")  # it stopped at an unstable fixed point
    if t_last >= run.t_end * (1 - 1e-12):
        raise ParameterError(f"{finished}; raise run.t_end above {t_last:g} (--set run.t_end=...) to go further")
    revolutions = int(attributes.get("revolutions", 0))
    if outcome == "tumbling" and revolutions >= run.max_revolutions:
        raise ParameterError(
            f"{finished}; raise run.max_revolutions above {revolutions} (--set run.max_revolutions=...) to go further"
        )


def _saved_rows(path: Path) -> tuple[dict, int, float]:
    """The root attributes, the rows every per-step dataset holds and the last row's time, of a
    trajectory file or a dynamic-shape run file."""
    with open_for_reading(path) as file:
        shape_run = is_shape_run(file)
    if shape_run:
        run = read_shape_run(path)
        return run.attributes, int(run["t"].size), float(run["t"][-1]) if run["t"].size else 0.0
    attributes, rows = read_attributes(path)
    return attributes, rows, read_last_time(path) if rows else 0.0


def _with_limits(scene: Scene, limits: Scene) -> Scene:
    """``scene`` with the RESUMABLE_CHANGES settings of ``limits``."""
    return replace(
        scene,
        run=replace(scene.run, t_end=limits.run.t_end, max_revolutions=limits.run.max_revolutions),
        numerics=replace(scene.numerics, max_steps=limits.numerics.max_steps, chunks=limits.numerics.chunks),
    )


def check_same_scene(path: Path, scene: Scene) -> None:
    """Refuse a scene other than the file's, apart from the settings in RESUMABLE_CHANGES."""
    recorded = str(read_attributes(path)[0].get("scene_toml", ""))
    try:
        recorded = scene_to_toml(_with_limits(scene_from_toml(recorded), scene))
    except (ParameterError, ValueError):
        pass  # a file of an older schema: compared as written
    now = scene_to_toml(scene)
    if recorded != now:
        first = next(
            (f"{a!r} in the file, {b!r} now" for a, b in zip(recorded.splitlines(), now.splitlines()) if a != b),
            "different length",
        )
        raise ParameterError(
            f"--resume {str(path)!r}: the file was written for another scene "
            f"(first difference: {first}); resume with the scene that wrote it (only "
            f"{', '.join(RESUMABLE_CHANGES)} may change)"
        )


def resumed_position(saved: SavedState, phi0: float) -> tuple[float, float, float]:
    """(level, offset, integrated phi) at the file's last complete row. The half-turn level is the
    last crossing (phi0 + j pi, j from the row saved at that crossing), or phi0 before any; the
    integrated coordinate is phi - offset (within a half turn of phi0), as in an uninterrupted run."""
    level = phi0
    if saved.phi_at_last_half_turn is not None:  # the row at a crossing lies on its level
        level = phi0 + math.pi * round((saved.phi_at_last_half_turn - phi0) / math.pi)
    offset = level - phi0
    return level, offset, saved.phi - offset
