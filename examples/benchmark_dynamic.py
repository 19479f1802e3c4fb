"""Cost of the dynamic shape mode (``make bench-dynamic``, and part of ``make bench``): wall seconds of
one revolution of the buckling case (graphene a/b 10, no slip, rigidity 0.1, C1 seed 1e-3: its first
revolution takes 42.03 shear times) against the surface nodes and the tolerance, measured side by side
in one run, each after its compilation (a first short run).

Prints a table: nodes, shape modes, rtol, accepted and rejected steps, the run's time error estimate
(the summed time shifts of phi's step errors, :mod:`integrators.shape_controller`), wall seconds for
the revolution and the ratio to the cheapest row."""

import os
import platform
import time
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402

from dynplate.core.flow import Flow  # noqa: E402
from dynplate.core.platelet import Discretization, Platelet  # noqa: E402
from dynplate.coupled.dynamic_shape import dynamic_body  # noqa: E402
from dynplate.coupled.shape_observation import seed_coefficients, shape_sampler  # noqa: E402
from dynplate.geometry.shapes import build_shape  # noqa: E402
from integrators.shape_dynamics import _chunk  # noqa: E402

SPAN = 42.03  # one revolution of the buckling case (its first: 42.027 shear times at rtol 1e-4 and 5e-5)
CASES = [  # (discretisation, shape modes, rtol)
    (Discretization(resolution=2, joint_levels=0, nodes_per_panel=8), 16, 1e-4),
    (Discretization(resolution=2, joint_levels=0, nodes_per_panel=8), 16, 1e-5),
    (Discretization(resolution=3, joint_levels=1, nodes_per_panel=8), 24, 1e-4),
]


def measure(discretization: Discretization, modes: int, rtol: float) -> dict:
    platelet = Platelet("graphene", 10.0, 1, 0.0)
    shape = build_shape(platelet, discretization)
    body = dynamic_body(shape, Flow().weights(), slip=False, modes=modes)
    sampler = shape_sampler(body.span, shape)
    c = jnp.asarray(seed_coefficients(body.span, 0.0, "C1", 1e-3))
    args = (jnp.asarray(0.0), jnp.asarray(0.1), jnp.asarray(0.0), rtol, rtol, 100000)

    def run(t1: float):
        return _chunk(body, sampler, c, jnp.asarray(0.0), jnp.asarray(t1), jnp.asarray(1e-3), *args)

    jax.block_until_ready(run(0.01))  # compile
    start = time.perf_counter()
    _, _, _, ok, stats, time_error = jax.block_until_ready(run(SPAN))
    wall = time.perf_counter() - start
    return {
        "nodes": shape.node_count,
        "modes": modes,
        "rtol": rtol,
        "ok": bool(ok),
        "steps": int(stats["num_accepted_steps"]),
        "rejected": int(stats["num_rejected_steps"]),
        "time_error": float(time_error),
        "seconds": wall,
    }


TABLE = Path(__file__).resolve().parents[1] / "docs" / "generated" / "dynamic_performance.md"


def main() -> None:
    rows = [measure(*case) for case in CASES]
    cheapest = min(row["seconds"] for row in rows)
    lines = [
        f"Buckling case, one revolution ({SPAN:g} shear times), {os.cpu_count()} cores ({platform.machine()}), "
        "written by `make bench-dynamic` (and `make bench`).",
        "",
        "| surface nodes | shape modes | rtol | steps | rejected | time error estimate | wall s per revolution "
        "| ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['nodes']} | {row['modes']} | {row['rtol']:.0e} | {row['steps']} | {row['rejected']} | "
            f"{row['time_error']:.1e} | {row['seconds']:.1f} | {row['seconds'] / cheapest:.2f} |"
        )
    print("\n".join(lines))
    assert all(row["ok"] for row in rows), "a benchmark run failed"
    TABLE.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
