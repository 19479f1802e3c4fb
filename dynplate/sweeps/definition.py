"""Parameter sweeps: a base scene, axes over scene keys (their product), one task per point, run on
Dask, gathered into one xarray Dataset written as NetCDF (h5netcdf).

Sweep file (TOML)::

    task = "omega"                 # omega | critical-slip | equilibrium | simulate
    base = "scene.toml"            # or a [base] table holding the scene's sections
    [axes]                         # each "section.key" over a list or a spacing; several: their product
    "platelet.aspect_ratio" = { geomspace = [5, 1000, 8] }
    "platelet.slip_over_b" = [0.1, 1.0, 10.0]   # lambda/b: sets platelet.slip_length = value / (a/b)

Tasks, per point (variables NaN where they do not apply):

    omega          the flat rigid body's Bretherton law (:mod:`dynplate.stokes.bretherton`): omega at run.phi0,
                   bretherton, outcome aligned/tumbling, phi_c or period from the law
    critical-slip  critical_slip (lambda_c / a) and critical_slip_over_b (rigid, or flexible at the
                   scene's rigidity)
    equilibrium    dynplate.coupled.stable_state.stable_state: phi_c, deflection, bretherton (of the rigid body)
    simulate       integrators.simulate, one trajectory file per point in OUT's ``.points`` folder:
                   outcome, phi_c, period, revolutions

Every point also records outcome, message, wall_time_s and ``point_key``; a point that raises (its
scene included: the axes' values are checked one by one when the file is read, their combinations as
each point runs) is recorded as ``failed`` with its message and the others go on. The Dataset has one
dimension per axis (named by the key, its values the coordinate) and the sweep's TOML, its base
scene, task and versions as attributes. OUT is rewritten (atomically, from a temporary file unique to
the process) as points finish, so a sweep killed part way keeps what it finished; run again with the
same sweep file, a point is skipped when it is done and its ``point_key`` (a hash of the task, the
point's scene tables with the base scene file's contents, and dynplate's version) is unchanged: a
changed base scene or version computes the points again. One process at a time writes OUT (a lock
beside it, :mod:`dynplate.io.run_file`). A sweep of more than ``MAX_POINTS`` points is refused; the
points are made one at a time as they run.

``numerics.tolerance`` in the base scene chooses each point's discretisation for the omega and
critical-slip tasks as it does for the commands (:mod:`dynplate.dynamics.scene_discretization`,
:mod:`dynplate.core.accuracy`), with ``error_estimate`` recorded.

Execution: ``workers = 0`` runs the points in this process one after another; otherwise on a
``distributed`` cluster, a ``LocalCluster`` of ``workers`` single-threaded processes by default, or
the running scheduler at ``scheduler`` (an address such as ``tcp://host:8786``, started with
``dask scheduler`` and ``dask worker tcp://host:8786`` on each machine that has dynplate installed).
Both cluster kinds take the same path: futures submitted for the points not done, results as they
complete, a tqdm bar over points.
"""

import copy
import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from dynplate.core.flow import require_shear
from dynplate.core.validation import ParameterError, check_integer

TASKS = ("omega", "critical-slip", "equilibrium", "simulate")
SPACINGS = ("geomspace", "linspace")
# An axis that sets another key: platelet.slip_over_b sets platelet.slip_length = value / aspect_ratio.
DERIVED_KEYS = {"platelet.slip_over_b": "platelet.slip_length"}
MAX_POINTS = 1_000_000  # a sweep's product of axis lengths (its arrays take ~100 bytes a point)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the task, the base scene's tables, the axes (key -> values, in order) and
    the sweep file's text (recorded in OUT, and what a re-run must match)."""

    task: str
    base: dict
    axes: dict[str, list]
    definition: str

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(values) for values in self.axes.values())

    def indices(self) -> Iterator[tuple[int, ...]]:
        """Every point's index, C order over the axes."""
        return itertools.product(*(range(n) for n in self.shape))

    def tables(self, index: tuple[int, ...]) -> dict:
        """The scene tables of the point at ``index``."""
        return point_tables(self.base, {key: self.axes[key][i] for key, i in zip(self.axes, index)})

    def points(self) -> Iterator[tuple[tuple[int, ...], dict]]:
        """(index, scene tables) of every point, C order over the axes, made one at a time."""
        return ((index, self.tables(index)) for index in self.indices())

    @cached_property
    def base_key(self) -> str:
        """What every point's key shares: the task, the base scene's tables and dynplate's version."""
        from dynplate.runtime.versions import dynplate_version

        return hashlib.sha256(
            json.dumps([self.task, self.base, dynplate_version()], sort_keys=True, default=str).encode()
        ).hexdigest()

    def point_key(self, index: tuple[int, ...]) -> str:
        """The point's key: the base key and the point's axis values (module docstring)."""
        values = [[key, self.axes[key][i]] for key, i in zip(self.axes, index)]
        return hashlib.sha256((self.base_key + json.dumps(values)).encode()).hexdigest()[:32]


def point_tables(base: dict, values: dict) -> dict:
    """The base scene's tables with the axis ``values`` set (``platelet.slip_over_b`` converted)."""
    tables = copy.deepcopy(base)
    for key, value in values.items():
        section, name = key.split(".", 1)
        if key == "platelet.slip_over_b":
            continue
        tables.setdefault(section, {})[name] = value
    if "platelet.slip_over_b" in values:
        platelet = tables.setdefault("platelet", {})
        aspect = platelet.get("aspect_ratio")
        if not isinstance(aspect, (int, float)) or isinstance(aspect, bool):
            raise ParameterError("axes: platelet.slip_over_b needs a numeric platelet.aspect_ratio (base or axis)")
        platelet["slip_length"] = values["platelet.slip_over_b"] / aspect
    return tables


def _axis_values(key: str, spec: object) -> list:
    name = f"axes.{key!r}"
    values = _spec_values(name, spec)
    seen = set()
    for value in values:
        marker = json.dumps(value, sort_keys=True)
        if marker in seen:
            raise ParameterError(f"{name}: the value {value!r} appears twice (a point would run twice)")
        seen.add(marker)
    return values


def _spec_values(name: str, spec: object) -> list:
    if isinstance(spec, list):
        if not spec:
            raise ParameterError(f"{name} = []: give at least one value")
        return spec
    if isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in SPACINGS:
        ((kind, args),) = spec.items()
        if not (
            isinstance(args, list)
            and len(args) == 3
            and all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in args)
        ):
            raise ParameterError(f"{name} = {spec!r}: {kind} takes [start, stop, count]")
        start, stop, count = args
        count = check_integer(f"{name}.{kind} count", count, minimum=1, maximum=10000)
        if kind == "geomspace" and not (start > 0 and stop > 0):
            raise ParameterError(f"{name} = {spec!r}: geomspace needs start and stop > 0")
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ParameterError(f"{name} = {spec!r}: start and stop must be finite")
        spacing = np.geomspace if kind == "geomspace" else np.linspace
        return [float(v) for v in spacing(start, stop, count)]
    raise ParameterError(
        f"{name} = {spec!r}: give a list of values or {{ geomspace = [a, b, n] }} / {{ linspace = [a, b, n] }}"
    )


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file: every point's scene is checked before any work."""
    from dynplate.core.scene import scene_from_dict

    path = Path(path)
    if not path.is_file():
        raise ParameterError(
            f"sweep file {str(path)!r} does not exist"
            if not path.is_dir()
            else f"sweep file {str(path)!r} is a directory; give a TOML file"
        )
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"sweep file {str(path)!r} is not valid TOML: {error}") from None
    unknown = sorted(set(data) - {"task", "base", "axes"})
    if unknown:
        raise ParameterError(f"unknown key(s) {', '.join(unknown)} in the sweep file; valid: task, base, axes")
    task = data.get("task")
    if task not in TASKS:
        raise ParameterError(f"task = {task!r}: choose one of {', '.join(repr(t) for t in TASKS)}")
    base = data.get("base")
    if isinstance(base, str):
        scene_path = (path.parent / base) if not Path(base).is_absolute() else Path(base)
        if not scene_path.is_file():
            raise ParameterError(f"base = {base!r}: no such scene file (relative to the sweep file)")
        try:
            base = tomllib.loads(scene_path.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as error:
            raise ParameterError(f"base = {base!r} is not valid TOML: {error}") from None
    if not isinstance(base, dict):
        raise ParameterError(f"base = {base!r}: give a scene file path or a [base] table of scene sections")
    axes_table = data.get("axes")
    if not isinstance(axes_table, dict) or not axes_table:
        raise ParameterError('[axes] is missing or empty: give at least one "section.key" = [values]')
    axes = {}
    for key, spec in axes_table.items():
        if "." not in key:
            raise ParameterError(f'axes.{key!r}: name a scene key as "section.key", e.g. "platelet.slip_length"')
        axes[key] = _axis_values(key, spec)
    for derived, target in DERIVED_KEYS.items():
        if derived in axes and target in axes:
            raise ParameterError(
                f"axes {derived!r} and {target!r} both given: {derived} sets {target}, so "
                "every point would appear once per value of the other; give one of them"
            )
    points = math.prod(len(values) for values in axes.values())
    if points > MAX_POINTS:
        raise ParameterError(
            f"[axes]: {' x '.join(str(len(v)) for v in axes.values())} = {points} points, "
            f"more than MAX_POINTS = {MAX_POINTS}; sweep fewer values (or split the sweep)"
        )
    sweep = Sweep(task, base, axes, text)
    _check_axis_values(sweep, scene_from_dict)
    return sweep


def _check_axis_values(sweep: Sweep, scene_from_dict: Callable) -> None:
    """Each value of each axis, with the first value of every other axis: a bad value is named before
    any work at the cost of one scene per value, not per point (a combination that only fails
    together is recorded as failed when its point runs)."""
    first = tuple(0 for _ in sweep.axes)
    for axis, key in enumerate(sweep.axes):
        for i in range(len(sweep.axes[key])):
            index = first[:axis] + (i,) + first[axis + 1 :]
            try:
                scene = scene_from_dict(sweep.tables(index))
                if sweep.task != "simulate":
                    require_shear(scene.flow, f"the sweep's {sweep.task} task")
            except ParameterError as error:
                where = ", ".join(f"{k} = {sweep.axes[k][j]!r}" for k, j in zip(sweep.axes, index))
                raise ParameterError(f"sweep point ({where}): {error}") from None
