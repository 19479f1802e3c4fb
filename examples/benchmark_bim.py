"""What accuracy costs in time: error of Omega(0) and wall time per evaluation of the rigid BIM.

For graphene-like platelets with a/b = 10, 100 and 1000 at lambda = b (near the critical slip), each
discretisation is timed twice in one run: the first evaluation (including JIT compilation for that
panel layout) and a warm one (same layout, compiled). An evaluation is the whole job for a new body:
assemble the layer potentials, factor the system, solve for Omega(0). The error is against a much finer
discretisation (resolution 16, joint_levels 9). Run:  .venv/bin/python examples/benchmark_bim.py
"""

import time

import jax

import dynplate as dp
from dynplate.geometry import build_shape

CASES = (
    dp.Discretization(resolution=2, joint_levels=0),
    dp.Discretization(resolution=4, joint_levels=2),
    dp.Discretization(),  # the default
    dp.Discretization(resolution=8, joint_levels=6),
)
REFERENCE = dp.Discretization(resolution=16, joint_levels=9)


def evaluate(platelet: dp.Platelet, discretization: dp.Discretization) -> tuple[float, float]:
    """(Omega(0), wall seconds) for one complete evaluation."""
    start = time.perf_counter()
    body = dp.assemble_rigid_body(platelet, discretization)
    omega = float(body.free_motion(body.factor(platelet.slip_length), 0.0).omega)
    return omega, time.perf_counter() - start


def main() -> None:
    dp.enable_float64()
    print(
        f"JAX {jax.__version__} on {jax.devices()[0].platform}; lambda = b; "
        f"reference resolution {REFERENCE.resolution}, joint_levels {REFERENCE.joint_levels}"
    )
    header = (
        f"{'a/b':>6} {'resolution':>10} {'joint_lv':>8} {'nodes':>6} {'|error Omega(0)|':>16} "
        f"{'first s':>8} {'warm s':>7} {'first/warm':>10}"
    )
    print(header)
    for aspect_ratio in (10.0, 100.0, 1000.0):
        platelet = dp.Platelet("graphene", aspect_ratio, slip_length=1.0 / aspect_ratio)
        reference, _ = evaluate(platelet, REFERENCE)
        for discretization in CASES:
            jax.clear_caches()  # so that "first" always includes compiling this panel layout
            omega, first = evaluate(platelet, discretization)
            _, warm = evaluate(platelet, discretization)
            nodes = build_shape(platelet, discretization).node_count
            print(
                f"{aspect_ratio:>6g} {discretization.resolution:>10d} {discretization.joint_levels:>8d} "
                f"{nodes:>6d} {abs(omega - reference):>16.2e} {first:>8.2f} {warm:>7.2f} "
                f"{first / warm:>10.1f}"
            )


if __name__ == "__main__":
    main()
