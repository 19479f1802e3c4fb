"""What XLA's CPU fusion emitters cost: whole `dynplate` commands as new processes with the classic
emitters (``--xla_cpu_use_fusion_emitters=false``, what dynplate sets: dynplate.runtime.xla_flags)
and with XLA's default ones (``=true``), side by side in one run, alternating.

For each command and setting: the first run with an empty compilation cache (the whole process, and
the seconds XLA spent compiling in it, by JAX's own timer), then the median of ``--runs`` runs with the
cache warm; and the largest relative difference between the headline results the two settings print
(residuals and error estimates, themselves at rounding level, are left out). Prints the table and
writes it to docs/generated/compiler_performance.md.

Run:  .venv/bin/python examples/benchmark_compiler.py [--runs N]
"""

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

from benchmark_targets import measure  # noqa: E402

TABLE = ROOT / "docs" / "generated" / "compiler_performance.md"
FLAG = "--xla_cpu_use_fusion_emitters"
SETTINGS = {"classic (dynplate)": f"{FLAG}=false", "default": f"{FLAG}=true"}
# (name, arguments, the printed results compared: paths of the JSON record, a prefix taking its parts)
JOBS = [
    (
        "infer: slip from phi_c (rigid)",
        ["infer", "examples/scenes/aligned_graphene.toml", "--observe", "phi_c_deg=10.0+-0.3"]
        + ["--fit", "platelet.slip_length", "--json"],
        (".fit", ".standard_errors", ".observations"),
    ),
    (
        "critical-slip a/b=30 --tolerance 1e-9",
        ["critical-slip", "--aspect-ratio", "30", "--tolerance", "1e-9", "--json"],
        (".slip_length", ".slip_over_b"),
    ),
    (
        "equilibrium, paper case (flexible)",
        ["equilibrium", "examples/scenes/flexible_graphene.toml", "--json"],
        (".phi_c", ".deflection", ".rigid_phi_c", ".branch"),
    ),
]


def run(arguments: list[str], flags: str, cache: str, folder: Path) -> tuple[float, float, dict]:
    """(whole-process seconds, XLA compile seconds, the printed record) of one new process, timed by
    benchmark_targets' stage clocks."""
    environment = {**os.environ, "XLA_FLAGS": flags, "DYNPLATE_CACHE_DIR": cache}
    try:
        measured = measure(arguments, folder, 0, environment)
        return measured["total"], measured["stages"]["compile"], json.loads(measured["stdout"].strip().splitlines()[-1])
    except (ValueError, IndexError) as error:  # no stage record or no JSON line: the command failed
        raise RuntimeError(f"{arguments[0]} failed with {flags}") from error


def numbers(record, path: str = "") -> dict[str, float]:
    """Every finite real number of a printed record by its path."""
    if isinstance(record, dict):
        return {k: v for key, value in record.items() for k, v in numbers(value, f"{path}.{key}").items()}
    if isinstance(record, list):
        return {k: v for i, item in enumerate(record) for k, v in numbers(item, f"{path}[{i}]").items()}
    if isinstance(record, float) and math.isfinite(record):  # counts (steps, evaluations) are ints
        return {path: record}
    return {}


def largest_difference(first: dict, second: dict, results: tuple[str, ...]) -> float:
    """The largest relative difference between two records' ``results`` (inf if they differ in kind)."""
    a, b = ({k: v for k, v in numbers(r).items() if k.startswith(results)} for r in (first, second))
    if a.keys() != b.keys():
        return math.inf
    return max((abs(a[k] - b[k]) / max(abs(a[k]), abs(b[k]), 1e-300) for k in a if a[k] != b[k]), default=0.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="warm runs per command and setting (median)")
    args = parser.parse_args()
    lines = [
        f"XLA's CPU fusion emitters, {os.cpu_count()} cores, written by `make bench`: whole processes, "
        "the first with an empty compilation cache (in brackets its XLA compile seconds, summed over the "
        "threads that compile side by side), then warm "
        f"(median of {args.runs}).",
        "",
        "| command | classic: first s (compile) | default: first s (compile) | first, classic / default "
        "| classic: warm s | default: warm s | results, largest relative difference |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, arguments, results in JOBS:
        first, warm, records = {}, {}, {}
        with tempfile.TemporaryDirectory() as scratch:
            caches = {label: str(Path(scratch) / f"cache{index}") for index, label in enumerate(SETTINGS)}
            for label, flags in SETTINGS.items():
                seconds, compiled, records[label] = run(arguments, flags, caches[label], Path(scratch))
                first[label] = (seconds, compiled)
            times: dict[str, list[float]] = {label: [] for label in SETTINGS}
            for _ in range(args.runs):
                for label, flags in SETTINGS.items():
                    times[label].append(run(arguments, flags, caches[label], Path(scratch))[0])
            warm = {label: statistics.median(values) for label, values in times.items()}
        classic, default = SETTINGS
        difference = largest_difference(records[classic], records[default], results)
        lines.append(
            f"| {name} | {first[classic][0]:.2f} ({first[classic][1]:.2f}) | {first[default][0]:.2f} "
            f"({first[default][1]:.2f}) | {first[classic][0] / first[default][0]:.2f} | {warm[classic]:.2f} "
            f"| {warm[default]:.2f} | {difference:.1e} |"
        )
        print(lines[-1], flush=True)
    print("\n".join(lines))
    TABLE.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
