"""``make bench``: every benchmark script run in turn, side by side in one sitting, its tables printed and
gathered into docs/generated/performance.md with the machine they were measured on (the performance
page of the documentation includes it; accuracy_cost.py also draws docs/generated/accuracy_cost.png).

Run:  .venv/bin/python examples/bench_report.py [--quick]
"""

import argparse
import importlib.metadata
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = (
    "benchmark_bim.py",
    "benchmark_flexible.py",
    "benchmark_speed.py",
    "accuracy_cost.py",
    "benchmark_dynamic.py",
    "benchmark_inference.py",
    "benchmark_sweeps.py",
    "benchmark_targets.py",
    "benchmark_compiler.py",
)
REPORT = ROOT / "docs" / "generated" / "performance.md"


def machine() -> str:
    """The processor, cores, memory and library versions, as the report's first lines."""
    model = (
        next(
            (
                line.split(":", 1)[1].strip()
                for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")
            ),
            platform.processor(),
        )
        if Path("/proc/cpuinfo").exists()
        else ""
    )
    memory = ""
    if Path("/proc/meminfo").exists():
        total = int(Path("/proc/meminfo").read_text().split()[1])
        memory = f", {total / 2**20:.0f} GiB memory"
    versions = ", ".join(f"{name} {importlib.metadata.version(name)}" for name in ("dynplate", "jax", "diffrax"))
    return (
        f"Measured on {time.strftime('%Y-%m-%d')}: {model or platform.machine()}, {os.cpu_count()} cores"
        f"{memory}; Python {platform.python_version()}, {versions}."
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="benchmark_speed's fast jobs only")
    args = parser.parse_args()
    sections = [machine(), ""]
    for script in SCRIPTS:
        command = [sys.executable, str(ROOT / "examples" / script)]
        if script == "benchmark_speed.py" and args.quick:
            command.append("--quick")
        start = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
        sys.stdout.write(done.stdout)
        sys.stderr.write(done.stderr[-4000:] if done.returncode else "")
        title = script.removesuffix(".py")
        sections += [
            f"### {title} ({time.perf_counter() - start:.0f} s)",
            "",
            "```text",
            done.stdout.strip() or f"(failed: exit {done.returncode})",
            "```",
            "",
        ]
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text("\n".join(sections))
    print(f"wrote {REPORT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
