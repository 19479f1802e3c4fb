"""Running a sweep: the points not yet done in OUT (by their keys), in blocks that share work
(:mod:`dynplate.sweeps.blocks`), serially or on a Dask cluster (local or at a scheduler's address; a
run of neighbouring blocks is one task), OUT rewritten as they finish, one process at a time (a lock).
"""

import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from dynplate.io.run_file import WriterLock
from dynplate.runtime.signals import terminate_as_interrupt
from dynplate.sweeps.blocks import blocks, run_block, run_blocks, runs
from dynplate.sweeps.dataset import STRING_VARIABLES, results_dataset, results_so_far, write_results
from dynplate.sweeps.definition import Sweep

WRITE_INTERVAL_S = 1.0  # OUT is rewritten at most this often while points finish (and at the end)


def run_sweep(
    sweep: Sweep, out: str | Path, *, workers: int = 2, scheduler: str | None = None, progress: bool = True
) -> dict:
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


def _run_locked(sweep: Sweep, out: Path, workers: int, scheduler: str | None, progress: bool, start: float) -> dict:
    arrays = results_so_far(sweep, out)
    keys = arrays["point_key"]
    todo = [
        index
        for index in sweep.indices()
        if arrays["outcome"][index] in ("", "failed") or keys[index] != sweep.point_key(index)
    ]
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
            arrays[name][index] = (
                ("" if value is None else str(value))
                if name in STRING_VARIABLES
                else (np.nan if value is None else float(value))
            )
        arrays["point_key"][index] = sweep.point_key(index)
        bar.update(1)
        if time.perf_counter() - last_write >= WRITE_INTERVAL_S:
            write_results(results_dataset(sweep, arrays), out)
            last_write = time.perf_counter()

    grouped = blocks(sweep.task, todo, sweep.tables)
    try:
        if workers == 0 and scheduler is None:
            for block in grouped:
                results = run_block(sweep.task, [sweep.tables(i) for i in block], [trajectory_path(i) for i in block])
                for index, result in zip(block, results):
                    record(index, result)
        else:
            _run_on_dask(sweep, grouped, trajectory_path, record, workers, scheduler)
    finally:
        bar.close()
        write_results(results_dataset(sweep, arrays), out)
    failed = int(np.sum(arrays["outcome"] == "failed"))
    return {
        "file": str(out),
        "task": sweep.task,
        "points": int(np.prod(sweep.shape)),
        "computed": len(todo),
        "skipped": int(np.prod(sweep.shape)) - len(todo),
        "failed": failed,
        "wall_time_s": time.perf_counter() - start,
    }


def _run_on_dask(
    sweep: Sweep, grouped: list, trajectory_path: Callable, record: Callable, workers: int, scheduler: str | None
) -> None:
    from distributed import Client, LocalCluster, as_completed

    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        cluster, client = None, Client(scheduler)
    try:
        futures = {
            client.submit(
                run_blocks,
                sweep.task,
                [[sweep.tables(index) for index in block] for block in run],
                [[trajectory_path(index) for index in block] for block in run],
                pure=False,
            ): run
            for run in runs(sweep.task, grouped, len(client.scheduler_info()["workers"]) if scheduler else workers)
        }
        for future in as_completed(futures):
            run = futures[future]
            try:
                results = future.result()
            except Exception as error:  # the worker died or the task raised what run_point does not catch
                failed = {"outcome": "failed", "message": f"{type(error).__name__}: {error}"}
                results = [[failed] * len(block) for block in run]
            for block, block_results in zip(run, results):
                for index, result in zip(block, block_results):
                    record(index, result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
