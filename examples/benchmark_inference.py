"""Cost of exact sensitivities and of a fit (part of ``make bench``), measured side by side in one run:

1. Sensitivities against the plain solve: each command's API call with and without
   ``sensitivities=True``, in one process after a first call of each (compilation), timed alternately
   (median of 3): their ratio, and the derivatives' own cost (the difference) against the plain solve
   (target: at most 3).
2. A one-parameter rigid fit from phi_c, as a whole ``dynplate infer`` process (target: within 10 s):
   the first run with an empty compilation cache (everything traced and compiled), then the median of 3
   runs with that cache warm (what a user's second fit costs).

Prints both tables and writes them to docs/generated/inference_performance.md."""

import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

from dynplate.api.flexible import equilibrium, period  # noqa: E402
from dynplate.api.rigid import omega  # noqa: E402
from dynplate.api.suspension import brownian, rheology  # noqa: E402
from dynplate.core.platelet import Platelet  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "examples" / "scenes"
TABLE = ROOT / "docs" / "generated" / "inference_performance.md"
CASES = [
    ("omega, rigid a/b 10, slip 8", lambda s: omega(Platelet("graphene", 10.0, 1, 8.0), 0.3, sensitivities=s)),
    ("equilibrium, rigid a/b 10, slip 8", lambda s: equilibrium(SCENES / "aligned_graphene.toml", sensitivities=s)),
    ("equilibrium, paper case (flexible)", lambda s: equilibrium(SCENES / "flexible_graphene.toml", sensitivities=s)),
    ("period, flexible tumbling", lambda s: period(SCENES / "flexible_tumbling.toml", sensitivities=s)),
    ("brownian, graphene in NMP", lambda s: brownian(SCENES / "graphene_in_nmp.toml", sensitivities=s)),
    ("rheology, rigid a/b 10, slip 8", lambda s: rheology(SCENES / "aligned_graphene.toml", sensitivities=s)),
    ("rheology, flexible tumbling", lambda s: rheology(SCENES / "flexible_tumbling.toml", sensitivities=s)),
]
FIT = [
    "infer",
    str(SCENES / "aligned_graphene.toml"),
    "--observe",
    "phi_c_deg=10.0+-0.3",
    "--fit",
    "platelet.slip_length",
    "--json",
]


def sensitivity_rows() -> list[str]:
    rows = []
    for name, call in CASES:
        call(False), call(True)  # compile both
        plain, exact = [], []
        for _ in range(3):
            for flag, times in ((False, plain), (True, exact)):
                start = time.perf_counter()
                call(flag)
                times.append(time.perf_counter() - start)
        a, b = statistics.median(plain), statistics.median(exact)
        rows.append(f"| {name} | {a:.2f} | {b:.2f} | {b / a:.2f} | {(b - a) / a:.2f} |")
    return rows


def fit_seconds(environment: dict) -> float:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "dynplate.cli", *FIT], env=environment, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    return time.perf_counter() - start


def main() -> None:
    lines = [
        f"Exact sensitivities and a fit, {os.cpu_count()} cores ({platform.machine()}), written by `make bench`.",
        "",
        "| command | plain s | with sensitivities s | ratio | derivatives alone / plain |",
        "|---|---|---|---|---|",
        *sensitivity_rows(),
        "",
    ]
    with tempfile.TemporaryDirectory() as cache:
        environment = {**os.environ, "DYNPLATE_CACHE_DIR": cache}
        cold = fit_seconds(environment)
        warm = statistics.median(fit_seconds(environment) for _ in range(3))
    lines += [
        "| `dynplate infer` aligned_graphene.toml, phi_c_deg = 10 +- 0.3, fit platelet.slip_length | whole process s |",
        "|---|---|",
        f"| first run, empty compilation cache | {cold:.1f} |",
        f"| cache warm (median of 3) | {warm:.1f} |",
    ]
    print("\n".join(lines))
    TABLE.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
