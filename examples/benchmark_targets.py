"""The whole commands that have speed targets, each run as a new process (warm caches: the median of
``--runs`` after one warm-up run) against its target, with its wall time split into stages, side by
side in one run.

Stages (columns): ``start`` the interpreter's, ``jax`` its import, ``dynplate`` the import of
dynplate.cli with what it imports; inside the command JAX's own timers (jax.monitoring): ``trace``
Python into jaxprs, ``lower`` to StableHLO, ``programs`` deserialising stored programs
(dynplate.runtime.program_cache), ``compile`` XLA's compilation or the load from the persistent
compilation cache; ``rest`` the rest of the command (computation, files, Python; a sweep's Dask
workers and what they compile); ``exit`` the interpreter's. A fixed NumPy workload (dense LU solves,
the machine's yardstick: examples/yardstick.py) is timed before and after, and each total is also
given in yardsticks, so that a slow hour shows as a larger yardstick rather than as slower code. The
critical slip length is also computed by the NumPy reference solver (examples/numpy_reference.py) on
the rungs dynplate chose, timed in the same run, beside the floor of any JAX process (the interpreter,
JAX and equinox imported, one operation, the exit): what a whole process cannot go below.

Prints the table and writes it to docs/generated/command_targets.md (all jobs only).

Run:  .venv/bin/python examples/benchmark_targets.py [--runs N] [--only TEXT]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "docs" / "generated" / "command_targets.md"
sys.path.insert(0, str(ROOT / "examples"))

from yardstick import yardstick_seconds  # noqa: E402

TUMBLING = "examples/scenes/flexible_tumbling.toml"
# (name, arguments, target seconds or None); {output} is a fresh path of each run
JOBS = [
    ("omega a/b=1000", ["omega", "--aspect-ratio", "1000", "--slip-length", "0.001", "--json"], None),
    (
        "critical-slip a/b=30 --tolerance 1e-9",
        ["critical-slip", "--aspect-ratio", "30", "--tolerance", "1e-9", "--json"],
        3.0,
    ),
    ("equilibrium, paper case", ["equilibrium", "examples/scenes/flexible_graphene.toml", "--json"], 5.0),
    (
        "simulate tumbling, tabulated, 3 rev, 1e-6",
        ["simulate", TUMBLING, "-o", "{output}.h5", "--set", "numerics.quasi_static=tabulated"]
        + ["--set", "numerics.tolerance=1e-6", "--json"],
        10.0,
    ),
    (
        "sweep: phase diagram, 192 points, 2 workers",
        ["sweep", "examples/sweeps/phase_diagram.toml", "-o", "{output}.nc", "--workers", "2", "--json"],
        10.0,
    ),
    (
        "sweep: rigid atlas, 10^4 points, 2 workers",
        ["sweep", "examples/sweeps/atlas.toml", "-o", "{output}.nc", "--workers", "2", "--json"],
        600.0,
    ),
]
SLOW = {"sweep: rigid atlas, 10^4 points, 2 workers"}  # one measured run (after none: its caches are the phase
# diagram's programs of other layouts, filled by its first run)

# Runs inside the measured process: stage clocks around the imports, JAX's event timers and the
# stored programs' deserialisation summed over the command, printed as the last line of stderr.
DRIVER = r"""
import json, os, sys, time
began = time.time()
import jax
after_jax = time.time()
import dynplate.cli
after_dynplate = time.time()
from jax import monitoring, export
sums = {}
def listen(event, seconds, **_):
    sums[event] = sums.get(event, 0.0) + seconds
monitoring.register_event_duration_secs_listener(listen)
deserialize = export.deserialize
def timed(*args, **kwargs):
    start = time.perf_counter()
    try:
        return deserialize(*args, **kwargs)
    finally:
        sums["stored programs"] = sums.get("stored programs", 0.0) + time.perf_counter() - start
export.deserialize = timed
command = time.time()
try:
    dynplate.cli.main(sys.argv[1:])
except SystemExit:
    pass
ended = time.time()
print(json.dumps({"began": began, "jax": after_jax - began, "dynplate": after_dynplate - after_jax,
                  "command": ended - command, "ended": ended, "events": sums}), file=sys.stderr)
sys.stdout.flush()
sys.stderr.flush()
os._exit(0)  # as the dynplate command ends (dynplate.cli.run)
"""
EVENTS = {
    "trace": "/jax/core/compile/jaxpr_trace_duration",
    "lower": "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "compile": "/jax/core/compile/backend_compile_duration",
}
STAGES = ("start", "jax", "dynplate", "trace", "lower", "programs", "compile", "rest", "exit")


def measure(arguments: list[str], folder: Path, run: int, environment: dict | None = None) -> dict:
    """One new process running the command (in ``environment``, by default this process's); its stages in
    seconds, the whole wall time and what it printed."""
    output = folder / f"run{run}"
    arguments = [a.replace("{output}", str(output)) for a in arguments]
    spawned = time.time()
    done = subprocess.run(
        [sys.executable, "-c", DRIVER, *arguments],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=os.environ if environment is None else environment,
    )
    finished = time.time()
    record = json.loads(done.stderr.strip().splitlines()[-1])
    events = record["events"]
    inside = {name: events.get(key, 0.0) for name, key in EVENTS.items()}
    inside["programs"] = events.get("stored programs", 0.0)
    stages = {
        "start": record["began"] - spawned,
        "jax": record["jax"],
        "dynplate": record["dynplate"],
        **inside,
        "rest": record["command"] - sum(inside.values()),
        "exit": finished - record["ended"],
    }
    return {"stages": stages, "total": finished - spawned, "stdout": done.stdout}


REFERENCE_OF = "critical-slip a/b=30 --tolerance 1e-9"  # the job the NumPy reference solver is timed against
# What every JAX process pays before it computes: the interpreter, JAX and equinox (dynplate's arrays are
# equinox modules) imported, the CPU backend started by one operation, the exit.
FLOOR = (
    "import os, jax, equinox; jax.config.update('jax_enable_x64', True); "
    "jax.numpy.zeros(1).block_until_ready(); os._exit(0)"
)


def floor_seconds(runs: int) -> float:
    """The median wall time of ``runs`` new processes doing no more than :data:`FLOOR`."""
    times = []
    for _ in range(runs):
        started = time.time()
        subprocess.run([sys.executable, "-c", FLOOR], cwd=ROOT, check=True)
        times.append(time.time() - started)
    return statistics.median(times)


def reference_line(found: dict, total: float, runs: int, yardstick: float) -> str:
    """The NumPy reference solver (examples/numpy_reference.py) on the rungs dynplate chose, each run a
    new process; its solve (assembly and root, without the surface it is handed) against dynplate's whole
    process, and the two lambda_c."""
    rungs = [f"{r['resolution']},{r['nodes_per_panel']},{r['joint_levels']}" for r in found["rungs"]]
    command = [sys.executable, "examples/numpy_reference.py", "--aspect-ratio", str(found["aspect_ratio"])]
    command += [a for rung in rungs for a in ("--rung", rung)]
    records = []
    for _ in range(runs):
        started = time.time()
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=True)
        records.append({**json.loads(done.stdout), "process": time.time() - started})
    solve = statistics.median(r["stages_s"]["assembly"] + r["stages_s"]["root"] for r in records)
    process = statistics.median(r["process"] for r in records)
    agreement = abs(records[0]["slip_over_b"] - found["slip_over_b"]) / found["slip_over_b"]
    floor = floor_seconds(runs)
    return (
        f"{'  NumPy reference, same rungs (solve)':<44}{'':>{9 * len(STAGES)}}"
        f"{solve:>9.2f}{'':>8}{solve / yardstick:>11.1f}"
        f"\n{'  JAX floor: import jax, equinox, one op':<44}{'':>{9 * len(STAGES)}}"
        f"{floor:>9.2f}{'':>8}{floor / yardstick:>11.1f}"
        f"\n  reference process {process:.2f} s; dynplate's whole process {solve / total:.1f}x ahead of the reference's"
        f" solve alone (target 5x: {solve / 5:.2f} s, {'below' if solve / 5 < floor else 'above'} the floor of any"
        f" JAX process, {floor:.2f} s; at most {solve / floor:.1f}x); lambda_c/b {found['slip_over_b']:.12f},"
        f" the reference's agrees to {agreement:.1e}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="measured runs per command after a warm-up (median)")
    parser.add_argument("--only", action="append", default=[], metavar="TEXT", help="jobs whose name has TEXT")
    options = parser.parse_args()
    jobs = [job for job in JOBS if not options.only or any(text in job[0] for text in options.only)]
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        before = yardstick_seconds()
        lines = [
            f"{os.cpu_count()} CPU cores; seconds per whole process, median of {options.runs} after a warm-up "
            "run (caches filled; the 10^4-point atlas: one run); yardstick: a fixed NumPy workload "
            f"(examples/yardstick.py) timed before and after, {before:.3f} s before",
            f"{'command':<44}" + "".join(f"{s:>9}" for s in STAGES) + f"{'total':>9}{'target':>8}{'/yardstick':>11}",
        ]
        print("\n".join(lines), flush=True)
        for run_index, (name, arguments, target) in enumerate(jobs):
            slow = name in SLOW
            if not slow:
                measure(arguments, folder, 1000 + run_index)  # fills the caches
            runs = [measure(arguments, folder, 10 * run_index + k) for k in range(1 if slow else options.runs)]
            stages = {s: statistics.median(r["stages"][s] for r in runs) for s in STAGES}
            total = statistics.median(r["total"] for r in runs)
            line = (
                f"{name:<44}"
                + "".join(f"{stages[s]:>9.2f}" for s in STAGES)
                + f"{total:>9.2f}{'' if target is None else format(target, '.0f'):>8}{total / before:>11.1f}"
            )
            lines.append(line)
            print(line, flush=True)
            if name == REFERENCE_OF:
                lines.append(reference_line(json.loads(runs[-1]["stdout"]), total, options.runs, before))
                print(lines[-1], flush=True)
        after = yardstick_seconds()
        lines.append(f"yardstick after: {after:.3f} s (before {before:.3f} s)")
        print(lines[-1])
    if not options.only:
        TABLE.write_text("```text\n" + "\n".join(lines) + "\n```\n")


if __name__ == "__main__":
    main()
