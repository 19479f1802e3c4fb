"""GMRES for the shape sensitivity (I - dG/dtheta) v = dG/dphi: dynplate's own solver
(dynplate.numerics.krylov) against lineax.GMRES and jax.scipy.sparse.linalg.gmres, side by side in one run
(keep a library where it is not slower).

The system is the one every flexible right-hand side solves: at the paper's case (a/b 10, lambda/a 0.8,
rigidity 0.1, its stable state) on 96 and 640 surface nodes, the products JVPs of the coupled map.
Each solver runs compiled (one program: the JVP operator and the solver), warm, best of three; the
printed residual |b - A x| / |b| is recomputed outside the solvers. jax.scipy's gmres cannot take this
operator: it wraps the solve in lax.custom_linear_solve, which transposes the operator, and the coupled
map's JVP holds while loops (the beam's iteration) that JAX cannot transpose; the script says so.

    .venv/bin/python examples/benchmark_krylov.py
"""

import time

import dynplate

dynplate.enable_float64()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import lineax as lx  # noqa: E402
import numpy as np  # noqa: E402

from dynplate import Discretization, Platelet  # noqa: E402
from dynplate.coupled.coupling import BeamModel, CoupledProblem, coupled_map  # noqa: E402
from dynplate.numerics.krylov import gmres  # noqa: E402

TOLERANCE = 1e-7  # FlexibleField.sensitivity_tolerance
GRIDS = {
    "96 nodes": Discretization(resolution=2, joint_levels=0, nodes_per_panel=8),
    "640 nodes": Discretization(resolution=4, joint_levels=2),
}


def system(problem, theta, phi, slip, rigidity):
    def mapped(th, ph):
        return coupled_map(problem.body, th, ph, slip, rigidity)[0]

    def operator(v):
        return v - jax.jvp(lambda th: mapped(th, phi), (theta,), (v,))[1]

    rhs = jax.jvp(lambda ph: mapped(theta, ph), (phi,), (jnp.ones_like(phi),))[1]
    return operator, rhs


def solvers(size: int):
    steps = min(size, 40)

    def ours(operator, rhs):
        solution = gmres(operator, rhs, tolerance=TOLERANCE, max_iterations=steps)
        return solution.x, solution.iterations

    def with_lineax(operator, rhs):
        linear = lx.FunctionLinearOperator(operator, jax.eval_shape(lambda: rhs))
        solution = lx.linear_solve(
            linear, rhs, lx.GMRES(rtol=TOLERANCE, atol=0.0, restart=steps, max_steps=steps), throw=False
        )
        return solution.value, solution.stats["num_steps"]

    def with_jax_scipy(operator, rhs):
        x, _ = jax.scipy.sparse.linalg.gmres(
            operator, rhs, tol=TOLERANCE, atol=0.0, restart=steps, maxiter=1, solve_method="incremental"
        )
        return x, jnp.asarray(-1)

    return {
        "dynplate.numerics.krylov.gmres": ours,
        "lineax.GMRES": with_lineax,
        "jax.scipy.sparse.linalg.gmres": with_jax_scipy,
    }


def main() -> None:
    print(f"{'grid':>10} | {'solver':<30} | {'best of 3 (s)':>13} | {'products':>8} | {'residual':>9}")
    print("-" * 84)
    for name, discretization in GRIDS.items():
        problem = CoupledProblem(Platelet("graphene", 10.0, slip_length=0.8), discretization, BeamModel())
        state = problem.solve(0.1, np.zeros(problem.grid.size), 0.27, find_phi=True, omega_slope=-0.6)
        theta, phi = jnp.asarray(state.theta), jnp.asarray(state.phi)
        slip, rigidity = jnp.asarray(0.8), jnp.asarray(0.1)
        times = {}
        for label, solve in solvers(problem.grid.size).items():

            @jax.jit
            def run(theta, phi, slip, rigidity, solve=solve):
                operator, rhs = system(problem, theta, phi, slip, rigidity)
                x, products = solve(operator, rhs)
                return x, products, jnp.linalg.norm(rhs - operator(x)) / jnp.linalg.norm(rhs)

            try:
                jax.block_until_ready(run(theta, phi, slip, rigidity))
            except ValueError as error:  # jax.scipy's gmres transposes the operator (custom_linear_solve)
                print(f"{name:>10} | {label:<30} | cannot run: {str(error).splitlines()[0][:80]}")
                continue
            best = np.inf
            for _ in range(3):
                start = time.perf_counter()
                x, products, residual = jax.block_until_ready(run(theta, phi, slip, rigidity))
                best = min(best, time.perf_counter() - start)
            times[label] = best
            shown = "-" if int(products) < 0 else str(int(products))
            print(f"{name:>10} | {label:<30} | {best:13.4f} | {shown:>8} | {float(residual):9.2e}")
        ours = times["dynplate.numerics.krylov.gmres"]
        print(
            f"{'':>10} | time / dynplate.numerics.krylov.gmres: "
            + ", ".join(f"{k} {v / ours:.2f}" for k, v in times.items())
        )


if __name__ == "__main__":
    main()
