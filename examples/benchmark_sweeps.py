"""Throughput of sweeps (part of ``make bench``): the 192-point phase diagram
(examples/sweeps/phase_diagram.toml) run in this process by blocks that share an assembly (what
``dynplate sweep`` does) and point by point (one assembly each), side by side after a first pass that
compiles every panel layout, in points per core-second; and the whole ``dynplate sweep`` command on
the 2-worker local cluster. Prints the table and writes docs/generated/sweep_performance.md."""

import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

from dynplate.sweeps.blocks import blocks, run_block  # noqa: E402
from dynplate.sweeps.definition import load_sweep  # noqa: E402
from dynplate.sweeps.tasks import run_point  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "examples" / "sweeps" / "phase_diagram.toml"
TABLE = ROOT / "docs" / "generated" / "sweep_performance.md"


def by_blocks(sweep) -> float:
    start = time.perf_counter()
    for block in blocks(sweep.task, list(sweep.indices()), sweep.tables):
        run_block(sweep.task, [sweep.tables(i) for i in block], [None] * len(block))
    return time.perf_counter() - start


def point_by_point(sweep) -> float:
    start = time.perf_counter()
    for index in sweep.indices():
        run_point(sweep.task, sweep.tables(index))
    return time.perf_counter() - start


def whole_command() -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "dynplate.cli", "sweep", str(SWEEP), "-o", f"{folder}/out.nc", "--workers", "2"],
            check=True,
            capture_output=True,
        )
        return time.perf_counter() - start


def main() -> None:
    sweep = load_sweep(SWEEP)
    points = len(list(sweep.indices()))
    by_blocks(sweep), point_by_point(sweep)  # compile every layout, both paths
    shared, single = by_blocks(sweep), point_by_point(sweep)
    command = whole_command()
    lines = [
        f"The {points}-point rigid phase diagram, {os.cpu_count()} cores ({platform.machine()}), written by "
        "`make bench`.",
        "",
        "| path | seconds | points per core-second | ratio |",
        "|---|---|---|---|",
        f"| blocks sharing an assembly, one process | {shared:.2f} | {points / shared:.0f} | 1.00 |",
        f"| point by point, one process | {single:.2f} | {points / single:.0f} | {single / shared:.2f} |",
        f"| `dynplate sweep --workers 2`, whole process | {command:.1f} | {points / (2 * command):.0f} | "
        f"{command / shared:.2f} |",
    ]
    print("\n".join(lines))
    TABLE.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
