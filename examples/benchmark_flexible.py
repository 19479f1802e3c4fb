"""What a flexible platelet costs: accuracy and wall time of the pieces of one right-hand-side
evaluation, measured side by side in one run.

Case: single-layer graphene, a/b = 10, no slip, rigidity 1, phi = 0.3 (a tumbling platelet mid-turn).
For each discretisation, with the whole system and with the system folded onto the left half (the bent
body's symmetry x -> -x, the default), side by side: the coupled map (bend the surface, assemble,
factor, solve, beam), one JVP of it, and the flexible right-hand side from a shape predicted one step
of 0.01 in phi earlier (what a trajectory's stages see), with its shape rate by differences of the map
(the default) and by forward-mode derivatives ("rhs fwd"), all warm (compiled once before timing); and
the error of Omega and of the deflection n0(-1) at the quasi-static state against the finest
discretisation. Run:
    .venv/bin/python examples/benchmark_flexible.py
"""

import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import dynplate as dp
from dynplate.coupled.coupling import CoupledProblem, coupled_map
from dynplate.dynamics.vector_field import FlexibleField, FlexibleState, flexible_rate

# the flexible ladder's rungs (dynplate.core.accuracy: 8 nodes per panel) and the old 16-node paper grid
CASES = (
    dp.Discretization(resolution=2, joint_levels=0, nodes_per_panel=8),
    dp.Discretization(resolution=3, joint_levels=1, nodes_per_panel=8),
    dp.Discretization(resolution=4, joint_levels=2, nodes_per_panel=8),
    dp.Discretization(resolution=6, joint_levels=4, nodes_per_panel=8),
    dp.Discretization(resolution=4, joint_levels=2),
)
REFERENCE = dp.Discretization(resolution=10, joint_levels=6, nodes_per_panel=8)
PLATELET = dp.Platelet("graphene", 10.0)
RIGIDITY, PHI, STEP = 1.0, 0.3, 0.01


def warm_seconds(function, *args, repeats: int = 3) -> float:
    jax.block_until_ready(function(*args))
    start = time.perf_counter()
    for _ in range(repeats):
        jax.block_until_ready(function(*args))
    return (time.perf_counter() - start) / repeats


def measure(discretization: dp.Discretization, symmetric: bool = True) -> dict:
    problem = CoupledProblem(PLATELET, discretization, dp.BeamModel(), symmetric=symmetric)
    zero = np.zeros(problem.grid.size)
    before = problem.solve(RIGIDITY, zero, PHI - STEP, find_phi=False, omega_slope=1.0)
    state = problem.solve(RIGIDITY, before.theta, PHI, find_phi=False, omega_slope=1.0)
    args = (jnp.asarray(0.0), jnp.asarray(RIGIDITY))
    theta, phi = jnp.asarray(state.theta), jnp.asarray(PHI)
    body = problem.body
    field = FlexibleField(body)
    forward = FlexibleField(body, sensitivity_tolerance=1e-7, shape_rate="forward")
    jvp = eqx.filter_jit(lambda body, th: jax.jvp(lambda t: coupled_map(body, t, phi, *args)[0], (th,), (th,)))
    rate = flexible_rate(field, FlexibleState(jnp.asarray(PHI - STEP), jnp.asarray(before.theta)), args)
    predicted = FlexibleState(phi, jnp.asarray(before.theta) + STEP * rate.theta / rate.phi)
    return {
        "surface nodes": problem.shape.node_count,
        "beam nodes": problem.grid.size,
        "near panels": problem.body.near_panels,
        "map ms": 1e3 * warm_seconds(coupled_map, body, theta, phi, *args),
        "jvp ms": 1e3 * warm_seconds(jvp, body, theta),
        "rhs ms": 1e3 * warm_seconds(flexible_rate, field, predicted, args),
        "rhs fwd ms": 1e3 * warm_seconds(flexible_rate, forward, predicted, args),
        "omega": state.omega,
        "deflection": state.deflection,
    }


def main() -> None:
    dp.enable_float64()
    print(
        f"JAX {jax.__version__} on {jax.devices()[0].platform}; a/b = 10, no slip, rigidity {RIGIDITY:g}, "
        f"phi = {PHI}; errors against resolution {REFERENCE.resolution}, joint_levels "
        f"{REFERENCE.joint_levels}"
    )
    reference = measure(REFERENCE)
    print(
        f"{'res':>4} {'p':>3} {'jl':>3} {'nodes':>6} {'beam':>5} {'K':>3} {'|err Omega|':>12} "
        f"{'|err n0(-1)|':>13} {'system':>6} {'map ms':>8} {'jvp ms':>8} {'rhs ms':>8} {'rhs fwd ms':>10}"
        f" {'rhs/map':>8}"
        f" {'rhs full/half':>13}"
    )
    for discretization in CASES + (REFERENCE,):
        half = reference if discretization is REFERENCE else measure(discretization)
        full = measure(discretization, symmetric=False)
        jax.clear_caches()  # one layout's programs at a time (a run keeping all of them ran out of memory)
        for label, row in (("full", full), ("half", half)):
            ratio = f"{full['rhs ms'] / half['rhs ms']:>13.1f}" if label == "half" else ""
            print(
                f"{discretization.resolution:>4d} {discretization.nodes_per_panel:>3d} "
                f"{discretization.joint_levels:>3d} {row['surface nodes']:>6d} {row['beam nodes']:>5d} "
                f"{row['near panels']:>3d} {abs(row['omega'] - reference['omega']):>12.2e} "
                f"{abs(row['deflection'] - reference['deflection']):>13.2e} {label:>6} "
                f"{row['map ms']:>8.1f} {row['jvp ms']:>8.1f} {row['rhs ms']:>8.1f} {row['rhs fwd ms']:>10.1f} "
                f"{row['rhs ms'] / row['map ms']:>8.1f} {ratio}"
            )


if __name__ == "__main__":
    main()
