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
    equilibrium    dynplate.coupled.equilibrium.stable_state: phi_c, deflection, bretherton (of the rigid body)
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
import os
import time
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from dynplate.io.run_file import WriterLock
from dynplate.runtime.signals import terminate_as_interrupt
from dynplate.core.validation import ParameterError, check_integer

TASKS = ("omega", "critical-slip", "equilibrium", "simulate")
FLOAT_VARIABLES = ("phi_c", "period", "bretherton", "omega", "deflection", "critical_slip",
                   "critical_slip_over_b", "revolutions", "error_estimate", "wall_time_s")
STRING_VARIABLES = ("outcome", "message", "point_key")
SPACINGS = ("geomspace", "linspace")
# An axis that sets another key: platelet.slip_over_b sets platelet.slip_length = value / aspect_ratio.
DERIVED_KEYS = {"platelet.slip_over_b": "platelet.slip_length"}
WRITE_INTERVAL_S = 1.0  # OUT is rewritten at most this often while points finish (and at the end)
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
        from dynplate import __version__

        return hashlib.sha256(json.dumps([self.task, self.base, __version__], sort_keys=True,
                                         default=str).encode()).hexdigest()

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
            raise ParameterError("axes: platelet.slip_over_b needs a numeric platelet.aspect_ratio (base or "
                                 "axis)")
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
        (kind, args), = spec.items()
        if not (isinstance(args, list) and len(args) == 3
                and all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in args)):
            raise ParameterError(f"{name} = {spec!r}: {kind} takes [start, stop, count]")
        start, stop, count = args
        count = check_integer(f"{name}.{kind} count", count, minimum=1, maximum=10000)
        if kind == "geomspace" and not (start > 0 and stop > 0):
            raise ParameterError(f"{name} = {spec!r}: geomspace needs start and stop > 0")
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ParameterError(f"{name} = {spec!r}: start and stop must be finite")
        spacing = np.geomspace if kind == "geomspace" else np.linspace
        return [float(v) for v in spacing(start, stop, count)]
    raise ParameterError(f"{name} = {spec!r}: give a list of values or {{ geomspace = [a, b, n] }} / "
                         "{ linspace = [a, b, n] }")


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file: every point's scene is checked before any work."""
    from dynplate.core.scene import scene_from_dict

    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"sweep file {str(path)!r} does not exist" if not path.is_dir() else
                             f"sweep file {str(path)!r} is a directory; give a TOML file")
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
        raise ParameterError("[axes] is missing or empty: give at least one \"section.key\" = [values]")
    axes = {}
    for key, spec in axes_table.items():
        if "." not in key:
            raise ParameterError(f"axes.{key!r}: name a scene key as \"section.key\", e.g. "
                                 "\"platelet.slip_length\"")
        axes[key] = _axis_values(key, spec)
    for derived, target in DERIVED_KEYS.items():
        if derived in axes and target in axes:
            raise ParameterError(f"axes {derived!r} and {target!r} both given: {derived} sets {target}, so "
                                 "every point would appear once per value of the other; give one of them")
    points = math.prod(len(values) for values in axes.values())
    if points > MAX_POINTS:
        raise ParameterError(f"[axes]: {' x '.join(str(len(v)) for v in axes.values())} = {points} points, "
                             f"more than MAX_POINTS = {MAX_POINTS}; sweep fewer values (or split the sweep)")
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
            index = first[:axis] + (i,) + first[axis + 1:]
            try:
                scene_from_dict(sweep.tables(index))
            except ParameterError as error:
                where = ", ".join(f"{k} = {sweep.axes[k][j]!r}" for k, j in zip(sweep.axes, index))
                raise ParameterError(f"sweep point ({where}): {error}") from None


def run_point(task: str, tables: dict, trajectory_path: str | None = None) -> dict:
    """One point's results (module docstring), run where it is called (a Dask worker or here)."""
    from dynplate.runtime.compilation_cache import enable_compilation_cache
    from dynplate.core.platelet import enable_float64

    enable_float64()
    enable_compilation_cache()  # a worker process loads what an earlier one compiled
    start = time.perf_counter()
    try:
        result = _TASK_FUNCTIONS[task](tables, trajectory_path)
    except ParameterError as error:  # a combination of axis values that the scene refuses
        result = {"outcome": "failed", "message": f"scene: {error}"}
    except Exception as error:  # recorded, never fatal to the sweep (module docstring)
        result = {"outcome": "failed", "message": f"{type(error).__name__}: {error}"}
    return {**result, "wall_time_s": time.perf_counter() - start}


def _omega(tables: dict, _: str | None) -> dict:
    from dynplate.stokes.rigid_body import assemble_rigid_body
    from dynplate.core.scene import scene_from_dict
    from dynplate.dynamics.scene_discretization import resolve_discretization

    scene, accuracy = resolve_discretization(scene_from_dict(tables), tabulated=False)
    platelet = scene.platelet.platelet()
    body = assemble_rigid_body(platelet, scene.numerics.discretization())
    law = body.law(body.factor(platelet.slip_length))
    aligned = law.aligns
    return {"outcome": "aligned" if aligned else "tumbling", "message": "Bretherton law of the flat body",
            "bretherton": law.bretherton, "omega": float(law.omega(scene.run.phi0)),
            "phi_c": law.aligned_angle if aligned else None, "period": None if aligned else law.period,
            "error_estimate": accuracy.get("error_estimate")}


def _critical_slip(tables: dict, _: str | None) -> dict:
    from dynplate.stokes.rotation import critical_slip_length, critical_slip_to_tolerance
    from dynplate.coupled.equilibrium import flexible_critical_slip_length, flexible_critical_slip_to_tolerance
    from dynplate.core.scene import scene_from_dict

    scene = scene_from_dict(tables)
    platelet, discretization = scene.platelet.platelet(), scene.numerics.discretization()
    estimate = None
    if scene.numerics.refines:
        tolerance = scene.numerics.tolerance
        refinement = (critical_slip_to_tolerance(platelet, tolerance) if scene.platelet.is_rigid else
                      flexible_critical_slip_to_tolerance(platelet, scene.platelet.rigidity, tolerance,
                                                          model=scene.model))
        result, estimate = refinement.result, refinement.error_estimate
        if not refinement.converged:
            return {"outcome": "failed", "message": f"numerics.tolerance = {tolerance:g}: {refinement.message}",
                    "error_estimate": estimate}
    else:
        result = (critical_slip_length(platelet, discretization) if scene.platelet.is_rigid else
                  flexible_critical_slip_length(platelet, scene.platelet.rigidity, discretization,
                                                model=scene.model))
    return {"outcome": "converged" if result.converged else "failed", "message": result.message,
            "critical_slip": result.slip_length, "critical_slip_over_b": result.slip_over_b,
            "error_estimate": estimate}


def _equilibrium(tables: dict, _: str | None) -> dict:
    from dynplate.coupled.equilibrium import stable_state
    from dynplate.core.scene import scene_from_dict

    record = stable_state(scene_from_dict(tables))
    return {"outcome": "aligned" if record["converged"] else "failed", "message": record["status"],
            "phi_c": record.get("phi_c"), "deflection": record.get("deflection"),
            "bretherton": record.get("rigid_bretherton"), "error_estimate": record.get("error_estimate")}


def _simulate(tables: dict, trajectory_path: str | None) -> dict:
    from integrators import simulate

    from dynplate.core.scene import scene_from_dict

    path = Path(trajectory_path)
    path.unlink(missing_ok=True)  # a file left by a killed sweep: the point was not recorded as done
    trajectory = simulate(scene_from_dict(tables), path)
    attributes = trajectory.attributes
    return {"outcome": trajectory.outcome, "message": trajectory.message, "phi_c": trajectory.phi_c,
            "period": trajectory.period, "revolutions": trajectory.revolutions,
            "bretherton": attributes.get("bretherton"), "error_estimate": attributes.get("error_estimate")}


_TASK_FUNCTIONS: dict[str, Callable] = {"omega": _omega, "critical-slip": _critical_slip,
                                        "equilibrium": _equilibrium, "simulate": _simulate}


def _empty(sweep: Sweep) -> dict:
    shape = sweep.shape
    return {**{name: np.full(shape, np.nan) for name in FLOAT_VARIABLES},
            **{name: np.full(shape, "", dtype=object) for name in STRING_VARIABLES}}


def _dataset(sweep: Sweep, arrays: dict):
    import xarray as xr

    from dynplate import __version__

    dims = list(sweep.axes)
    coords = {key: np.asarray(values) for key, values in sweep.axes.items()}
    data_vars = {name: (dims, values) for name, values in arrays.items()}
    attrs = {"sweep_toml": sweep.definition, "base_scene": json.dumps(sweep.base), "task": sweep.task,
             "dynplate_version": __version__,
             "axes": json.dumps(dims), "Conventions": "CF-1.8",
             "title": f"dynplate sweep ({sweep.task}) over {', '.join(dims)}"}
    dataset = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    for name, (units, long_name) in _DESCRIPTIONS.items():
        if name in dataset:
            dataset[name].attrs.update(units=units, long_name=long_name)
    return dataset


_DESCRIPTIONS = {
    "phi_c": ("rad", "stable angle phi_c"), "period": ("1", "full-revolution period times the shear rate"),
    "bretherton": ("1", "effective Bretherton parameter B of the flat rigid body"),
    "omega": ("1", "Omega at run.phi0 over the shear rate"),
    "deflection": ("1", "deflection n0(-1) in units of a"),
    "critical_slip": ("1", "critical slip length lambda_c / a"),
    "critical_slip_over_b": ("1", "critical slip length lambda_c / b"),
    "revolutions": ("1", "full revolutions completed"),
    "error_estimate": ("1", "estimated relative error of the headline result"),
    "wall_time_s": ("s", "wall time of the point"),
    "outcome": ("", "aligned, tumbling, converged, incomplete or failed ('' = not run)"),
    "message": ("", "what happened at the point"),
    "point_key": ("", "hash of the point's task, scene and dynplate version (what a re-run compares)"),
}


def _write(dataset, out: Path) -> None:
    """OUT replaced atomically by the dataset, from a temporary name unique to this process."""
    partial = out.with_name(f".{out.name}.{os.getpid()}.writing")
    dataset.to_netcdf(partial, engine="h5netcdf", invalid_netcdf=False)
    os.replace(partial, out)


def _done(sweep: Sweep, out: Path) -> dict:
    """The arrays of the points already in OUT (a re-run of the same sweep file), else empty ones."""
    arrays = _empty(sweep)
    if not out.exists():
        return arrays
    import xarray as xr

    try:
        with xr.open_dataset(out, engine="h5netcdf") as previous:
            recorded = previous.attrs.get("sweep_toml")
            if recorded != sweep.definition:
                raise ParameterError(f"-o {str(out)!r} holds another sweep (its sweep_toml differs); give "
                                     "another output file or remove it")
            for name in arrays:
                if name in previous:
                    arrays[name] = previous[name].values.astype(arrays[name].dtype)
    except (OSError, ValueError) as error:
        raise ParameterError(f"-o {str(out)!r} exists but is not a sweep file ({error})") from None
    return arrays


def run_sweep(sweep: Sweep, out: str | Path, *, workers: int = 2, scheduler: str | None = None,
              progress: bool = True) -> dict:
    """Run the points of ``sweep`` not yet in ``out`` and write ``out`` as they finish (module
    docstring). Returns a summary: points, computed, skipped, failed, file, wall_time_s."""
    start = time.perf_counter()
    out = Path(out)
    lock = WriterLock(out)
    try:
        with terminate_as_interrupt():
            return _run_locked(sweep, out, workers, scheduler, progress, start)
    finally:
        lock.release()


def _run_locked(sweep: Sweep, out: Path, workers: int, scheduler: str | None, progress: bool,
                start: float) -> dict:
    arrays = _done(sweep, out)
    keys = arrays["point_key"]
    todo = [index for index in sweep.indices()
            if arrays["outcome"][index] in ("", "failed") or keys[index] != sweep.point_key(index)]
    points_dir = out.with_name(out.stem + ".points")
    if sweep.task == "simulate":
        points_dir.mkdir(exist_ok=True)

    def trajectory_path(index) -> str | None:
        if sweep.task != "simulate":
            return None
        return str(points_dir / ("point-" + "-".join(str(i) for i in index) + ".h5"))

    from tqdm import tqdm

    bar = tqdm(total=len(todo), desc=f"sweep {sweep.task}", unit="point", disable=not progress)
    last_write = -math.inf

    def record(index, result: dict) -> None:
        nonlocal last_write
        for name in arrays:  # every variable: a point computed again keeps nothing of its last run
            if name == "point_key":
                continue
            value = result.get(name)
            arrays[name][index] = ("" if value is None else str(value)) if name in STRING_VARIABLES else (
                np.nan if value is None else float(value))
        arrays["point_key"][index] = sweep.point_key(index)
        bar.update(1)
        if time.perf_counter() - last_write >= WRITE_INTERVAL_S:
            _write(_dataset(sweep, arrays), out)
            last_write = time.perf_counter()

    try:
        if workers == 0 and scheduler is None:
            for index in todo:
                record(index, run_point(sweep.task, sweep.tables(index), trajectory_path(index)))
        else:
            _run_on_dask(sweep, todo, trajectory_path, record, workers, scheduler)
    finally:
        bar.close()
        _write(_dataset(sweep, arrays), out)
    failed = int(np.sum(arrays["outcome"] == "failed"))
    return {"file": str(out), "task": sweep.task, "points": int(np.prod(sweep.shape)),
            "computed": len(todo), "skipped": int(np.prod(sweep.shape)) - len(todo), "failed": failed,
            "wall_time_s": time.perf_counter() - start}


def _run_on_dask(sweep: Sweep, todo: list, trajectory_path: Callable, record: Callable, workers: int,
                 scheduler: str | None) -> None:
    from distributed import Client, LocalCluster, as_completed

    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        cluster, client = None, Client(scheduler)
    try:
        futures = {client.submit(run_point, sweep.task, sweep.tables(index), trajectory_path(index),
                                 pure=False): index for index in todo}
        for future in as_completed(futures):
            index = futures[future]
            try:
                result = future.result()
            except Exception as error:  # the worker died or the task raised what run_point does not catch
                result = {"outcome": "failed", "message": f"{type(error).__name__}: {error}"}
            record(index, result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
