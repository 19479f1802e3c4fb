"""What the user waits for: whole `dynplate` commands timed as a new process, now and at a baseline
revision, side by side in one run, with the values they print.

The baseline is checked out into a temporary git worktree and run with the same virtual environment
(run from its folder, so that its package is the one imported); `--tolerance` jobs have no baseline
peer (printed as nan). Each command runs twice in a fresh process: the first call may
fill JAX's persistent compilation cache (this tree only; `dynplate.runtime.compilation_cache`), the second is
what a user sees from then on. The cache of this tree lives in a temporary folder, so the first call
really is the first; with ``--recent`` the baseline (a revision of the speed work) gets its own
temporary cache and runs every job. Run:
    .venv/bin/python examples/benchmark_speed.py [--baseline REV] [--recent] [--quick] [--only TEXT]
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_BASELINE = "v0.2.0"  # the release before this one


def resolved_baseline(name: str) -> tuple[str, str]:
    """(the commit to check out, how it was found) for a git revision; a release tag that this clone
    lacks (a clone made without tags) falls back to the last commit of the release's date in
    CHANGELOG.md, so that ``make bench`` runs in every clone."""
    found = subprocess.run(
        ["git", "rev-parse", "--verify", "--quiet", f"{name}^{{commit}}"], cwd=ROOT, capture_output=True, text=True
    )
    if found.returncode == 0:
        return found.stdout.strip(), name
    release = re.fullmatch(r"v(\d+\.\d+\.\d+)", name)
    dated = release and re.search(
        rf"^## \[{re.escape(release.group(1))}\] - (\d{{4}}-\d{{2}}-\d{{2}})",
        (ROOT / "CHANGELOG.md").read_text(),
        re.MULTILINE,
    )
    if not dated:
        raise SystemExit(f"--baseline {name!r}: no such git revision, and no release of that name in CHANGELOG.md")
    day = dated.group(1)
    commit = subprocess.run(
        ["git", "rev-list", "-1", f"--before={day} 23:59:59 +0000", "HEAD"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not commit:
        raise SystemExit(f"--baseline {name!r}: no commit on or before {day}, the release's date in CHANGELOG.md")
    return commit, f"{name} (no such tag here: the last commit of its release date, {day})"


JOBS = [
    (
        "critical-slip a/b=30 (res 10, jl 6)",
        ["critical-slip", "--aspect-ratio", "30", "--resolution", "10", "--joint-levels", "6", "--json"],
        "slip_over_b",
    ),
    ("critical-slip a/b=100 (default)", ["critical-slip", "--aspect-ratio", "100", "--json"], "slip_over_b"),
    ("critical-slip a/b=1000 (default)", ["critical-slip", "--aspect-ratio", "1000", "--json"], "slip_over_b"),
    (
        "omega a/b=1000, lambda=b (default)",
        ["omega", "--aspect-ratio", "1000", "--slip-length", "0.001", "--phi", "0", "--json"],
        "omega",
    ),
    (
        "equilibrium, paper case (rigidity 0.1)",
        ["equilibrium", "examples/scenes/flexible_graphene.toml", "--json"],
        "deflection",
    ),
    ("period, flexible tumbling", ["period", "examples/scenes/flexible_tumbling.toml", "--json"], "period"),
    *(
        (
            f"critical-slip a/b={a} --tolerance 1e-9",
            ["critical-slip", "--aspect-ratio", str(a), "--tolerance", "1e-9", "--json"],
            "slip_over_b",
        )
        for a in (30, 100, 1000)
    ),
    (
        "simulate flexible tumbling, tabulated, 3 rev",
        [
            "simulate",
            "examples/scenes/flexible_tumbling.toml",
            "-o",
            "{output}",
            "--set",
            "numerics.quasi_static=tabulated",
            "--set",
            "numerics.rtol=1e-10",
            "--set",
            "numerics.atol=1e-12",
            "--json",
        ],
        "period",
    ),
    (
        "simulate flexible tumbling, direct, 1 rev",
        [
            "simulate",
            "examples/scenes/flexible_tumbling.toml",
            "-o",
            "{output}",
            "--set",
            "run.max_revolutions=1",
            "--json",
        ],
        "period",
    ),
    (
        "simulate paper case from phi0=0, rtol 1e-6",
        [
            "simulate",
            "examples/scenes/flexible_graphene.toml",
            "-o",
            "{output}",
            "--set",
            "run.phi0=0",
            "--set",
            "numerics.rtol=1e-6",
            "--set",
            "numerics.atol=1e-9",
            "--json",
        ],
        "phi_c",
    ),
    (
        "simulate paper case from phi0=0, tabulated",
        [
            "simulate",
            "examples/scenes/flexible_graphene.toml",
            "-o",
            "{output}",
            "--set",
            "run.phi0=0",
            "--set",
            "numerics.quasi_static=tabulated",
            "--json",
        ],
        "phi_c",
    ),
    ("--help", ["--help"], None),
    ("bad input (omega --aspect-ratio 1)", ["omega", "--aspect-ratio", "1"], None),
]
# no peer in the baseline: --tolerance and the tabulated mode are newer; the aligning paper case took
# more than 8 minutes a call before the direct mode's speed-ups (interrupted at t = 4 of about 36)
NOW_ONLY = {
    name
    for name, arguments, _ in JOBS
    if "--tolerance" in arguments or "numerics.quasi_static=tabulated" in arguments or "run.phi0=0" in arguments
}
QUICK = {
    "critical-slip a/b=100 (default)",
    "omega a/b=1000, lambda=b (default)",
    "--help",
    "bad input (omega --aspect-ratio 1)",
}


def run(tree: Path, arguments: list[str], environment: dict) -> tuple[float, dict | None]:
    """Wall time of one `python -m dynplate.cli ...` in a new process, and its JSON output if any
    (an argument ``{output}`` becomes a fresh file path in a temporary folder)."""
    with tempfile.TemporaryDirectory() as folder:
        arguments = [a.replace("{output}", str(Path(folder) / "out.h5")) for a in arguments]
        start = time.perf_counter()
        completed = subprocess.run(
            [sys.executable, "-m", "dynplate.cli", *arguments],
            cwd=tree,
            env=environment,
            capture_output=True,
            text=True,
        )
        elapsed = time.perf_counter() - start
    try:
        return elapsed, json.loads(completed.stdout.strip().splitlines()[-1])
    except (json.JSONDecodeError, IndexError):
        return elapsed, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="git revision to compare with")
    parser.add_argument("--quick", action="store_true", help="only the fast jobs")
    parser.add_argument(
        "--recent",
        action="store_true",
        help="the baseline has every job and its own compilation cache (a revision of this "
        "speed work: compare like with like)",
    )
    parser.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="TEXT",
        help="only the jobs whose name contains TEXT (repeatable)",
    )
    options = parser.parse_args()
    jobs = [
        job
        for job in JOBS
        if (not options.quick or job[0] in QUICK) and (not options.only or any(text in job[0] for text in options.only))
    ]
    revision, described = resolved_baseline(options.baseline)
    with tempfile.TemporaryDirectory() as scratch:
        baseline = Path(scratch) / "baseline"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(baseline), revision],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            baseline_cache = str(Path(scratch) / "baseline-cache") if options.recent else "off"
            trees = {
                "baseline": (baseline, {**os.environ, "PYTHONPATH": "", "DYNPLATE_CACHE_DIR": baseline_cache}),
                "now": (ROOT, {**os.environ, "PYTHONPATH": "", "DYNPLATE_CACHE_DIR": str(Path(scratch) / "cache")}),
            }
            print(
                f"baseline {described} against the working tree; {os.cpu_count()} CPU cores; seconds per whole process"
            )
            print(
                f"{'job':<42} {'baseline 1st':>12} {'2nd':>7} {'now 1st':>8} {'2nd':>7} {'2nd ratio':>9}  "
                f"{'value now':>22} {'|now - baseline|':>16}"
            )
            for name, arguments, key in jobs:
                times, values = {}, {}
                for label, (tree, environment) in trees.items():
                    if label == "baseline" and name in NOW_ONLY and not options.recent:
                        times[label], values[label] = (float("nan"), float("nan")), None
                        continue
                    first, record = run(tree, arguments, environment)
                    second, record = run(tree, arguments, environment)
                    times[label] = (first, second)
                    values[label] = None if record is None or key is None else record.get(key)
                now, then = values["now"], values["baseline"]
                difference = abs(now - then) if isinstance(now, float) and isinstance(then, float) else None
                print(
                    f"{name:<42} {times['baseline'][0]:>12.2f} {times['baseline'][1]:>7.2f} "
                    f"{times['now'][0]:>8.2f} {times['now'][1]:>7.2f} "
                    f"{times['baseline'][1] / times['now'][1]:>9.1f}  "
                    f"{'' if now is None else format(now, '.15g'):>22} "
                    f"{'' if difference is None else format(difference, '.1e'):>16}",
                    flush=True,
                )
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(baseline)], cwd=ROOT, capture_output=True)


if __name__ == "__main__":
    main()
