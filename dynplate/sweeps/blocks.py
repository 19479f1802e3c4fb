"""Sweep points that share work: points whose scenes differ in the slip length alone share one
assembly of the boundary operators (the slip only changes their combination, base + slip x slip part)
and are solved as one batch (one vmapped program: an LU per slip length); its results equal the
point-by-point path's to rounding (tested). A Dask task is a run of neighbouring blocks (:func:`runs`).

Shared: the ``omega`` task on a scene that fixes its discretisation (a tolerance chooses it per point,
from that point's Omega). Every other point is a block of one.
"""

import json
import math
import time
from collections.abc import Callable

from dynplate.core.validation import ParameterError

BLOCK_SIZE = 64  # points per block at most: enough to share an assembly, small enough to spread over workers
RUNS_PER_WORKER = 2  # runs of blocks (Dask tasks) per worker at least
RUN_POINTS = 256  # points per run at most


def block_key(task: str, tables: dict) -> str | None:
    """What a point shares with its block: its scene without the slip length (None: a block of one)."""
    if task != "omega":
        return None
    numerics = tables.get("numerics", {})
    if numerics.get("tolerance") is not None and not {"resolution", "joint_levels", "nodes_per_panel"} & set(numerics):
        return None
    if "physical" in tables:
        return None
    unslipped = {**tables, "platelet": {k: v for k, v in tables.get("platelet", {}).items() if k != "slip_length"}}
    return json.dumps(unslipped, sort_keys=True, default=str)


def blocks(task: str, todo: list, tables: Callable[[tuple], dict]) -> list[list]:
    """The points ``todo`` (indices) grouped into blocks of at most BLOCK_SIZE sharing a
    :func:`block_key`, in order of their first point."""
    groups: dict = {}
    singles = []
    for index in todo:
        key = block_key(task, tables(index))
        if key is None:
            singles.append([index])
        else:
            groups.setdefault(key, []).append(index)
    shared = [members[k : k + BLOCK_SIZE] for members in groups.values() for k in range(0, len(members), BLOCK_SIZE)]
    return shared + singles


def runs(task: str, grouped: list[list], workers: int) -> list[list[list]]:
    """The blocks ``grouped`` in runs of consecutive blocks, what one Dask task computes. For the omega
    task, whose points take milliseconds: neighbours in a sweep mostly share a panel layout, whose
    programs a worker then loads once rather than each worker loading them (measured: 0.3 to 0.6 s a
    layout); at least ``RUNS_PER_WORKER`` runs per worker, so that they spread, and at most
    ``RUN_POINTS`` points a run, so that a sweep killed part way loses little. Every other task's
    points take seconds to minutes: a run of one block each, spread as they finish."""
    if task != "omega":
        return [[block] for block in grouped]
    if not grouped:
        return []
    longest = max(1, RUN_POINTS // max(len(block) for block in grouped))
    length = max(1, min(longest, math.ceil(len(grouped) / (RUNS_PER_WORKER * max(workers, 1)))))
    return [grouped[k : k + length] for k in range(0, len(grouped), length)]


def run_blocks(task: str, tables: list[list[dict]], trajectory_paths: list[list]) -> list[list[dict]]:
    """The results of a run of blocks (:func:`runs`), block by block."""
    return [run_block(task, block_tables, paths) for block_tables, paths in zip(tables, trajectory_paths)]


def run_block(task: str, tables: list[dict], trajectory_paths: list) -> list[dict]:
    """The results of a block's points (on a worker, or here): shared where :func:`block_key` allows."""
    from dynplate.runtime.memory_maps import release_compiled_programs
    from dynplate.sweeps.tasks import run_point

    release_compiled_programs()  # a worker that went through many panel layouts (runtime.memory_maps)
    if len(tables) == 1 or block_key(task, tables[0]) is None:
        return [run_point(task, t, p) for t, p in zip(tables, trajectory_paths)]
    return _omega_block(tables)


def _omega_block(tables: list[dict]) -> list[dict]:
    """The omega task at every slip length of one assembled odd system (module docstring)."""
    from dynplate.core.platelet import enable_float64
    from dynplate.core.scene import scene_from_dict
    from dynplate.runtime.compilation_cache import enable_compilation_cache

    enable_float64()
    enable_compilation_cache()
    start = time.perf_counter()
    scenes, results = [], [None] * len(tables)
    for k, table in enumerate(tables):
        try:
            scenes.append((k, scene_from_dict(table)))
        except ParameterError as error:
            results[k] = {"outcome": "failed", "message": f"scene: {error}"}
    if scenes:
        try:
            laws = _laws([scene for _, scene in scenes])
        except Exception as error:  # recorded, never fatal to the sweep
            laws = [error] * len(scenes)
        for (k, scene), law in zip(scenes, laws):
            results[k] = (
                {"outcome": "failed", "message": f"{type(law).__name__}: {law}"}
                if isinstance(law, Exception)
                else _omega_record(law, scene.run.phi0)
            )
    share = (time.perf_counter() - start) / len(tables)
    return [{**result, "wall_time_s": share} for result in results]


def _laws(scenes: list) -> list:
    """The Bretherton laws of scenes that differ in the slip length alone, from one odd system."""
    import jax.numpy as jnp
    import numpy as np

    from dynplate.stokes.bretherton import BrethertonLaw
    from dynplate.stokes.rigid_body import assemble_odd_body, solve_odd_batch

    body = assemble_odd_body(scenes[0].platelet.platelet(), scenes[0].numerics.discretization())
    slips = jnp.asarray([scene.platelet.slip_length for scene in scenes], dtype=float)
    omega_zero = np.asarray(solve_odd_batch(body.surface, body.symmetry, body.system, slips))
    return [BrethertonLaw(float(w)) for w in omega_zero]


def _omega_record(law, phi0: float) -> dict:
    aligned = law.aligns
    return {
        "outcome": "aligned" if aligned else "tumbling",
        "message": "Bretherton law of the flat body",
        "bretherton": law.bretherton,
        "omega": float(law.omega(phi0)),
        "phi_c": law.aligned_angle if aligned else None,
        "period": None if aligned else law.period,
        "error_estimate": None,
    }
