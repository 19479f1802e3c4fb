"""GMRES for small linear systems given only as a matrix-vector product (jit-able).

Used for the shape sensitivity of a flexible platelet, (I - dG/dtheta) v = dG/dphi, where each product
is a forward-mode derivative (JVP) of the coupled map: the dimension is the number of beam nodes (tens
to a few hundred), so the Krylov basis is kept whole (no restarts) and the iteration stops as soon as
the residual is small. Unlike ``jax.scipy.sparse.linalg.gmres`` it returns the residual it reached, so
the caller can tell a converged solve from one that is not.

Why not a library (measured by ``examples/benchmark_krylov.py`` on the sensitivity system of the
paper's case, side by side, 2026-12-15): ``lineax.GMRES`` (restart 40) took 7.0 times as long on 96
surface nodes and 16.4 times on 640 (1.43 against 0.20 s, 50.3 against 3.07 s): it runs whole restart
cycles of products where this one stops after the 4 that reach the tolerance. ``jax.scipy``'s gmres
cannot take the operator at all: it transposes it (``lax.custom_linear_solve``), and the coupled map's
JVP holds while loops that JAX cannot transpose.
"""

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int


class KrylovSolution(eqx.Module):
    """x, the relative residual |b - A x| / |b| reached and the number of products used."""

    x: Float[Array, " M"]
    relative_residual: Float[Array, ""]
    iterations: Int[Array, ""]


def gmres(matvec: Callable, b: Float[Array, " M"], *, tolerance: float, max_iterations: int) -> KrylovSolution:
    """Solve A x = b from x0 = 0 with at most ``max_iterations`` products ``matvec``.

    Arnoldi with modified Gram-Schmidt; the small least-squares problem is re-solved after every step
    (its size is at most max_iterations + 1), which gives the true GMRES residual in exact arithmetic.
    """
    size = b.shape[0]
    m = max_iterations
    beta = jnp.linalg.norm(b)
    safe_beta = jnp.where(beta > 0, beta, 1.0)
    basis = jnp.zeros((m + 1, size)).at[0].set(b / safe_beta)
    hessenberg = jnp.zeros((m + 1, m))
    rhs = jnp.zeros(m + 1).at[0].set(beta)

    def least_squares(hessenberg):
        y = jnp.linalg.lstsq(hessenberg, rhs)[0]
        return y, jnp.linalg.norm(rhs - hessenberg @ y)

    def step(carry):
        basis, hessenberg, k, _ = carry
        w = matvec(basis[k])

        def orthogonalise(j, state):
            w, column = state
            coefficient = jnp.where(j <= k, basis[j] @ w, 0.0)
            return w - coefficient * basis[j], column.at[j].set(coefficient)

        w, column = jax.lax.fori_loop(0, m, orthogonalise, (w, jnp.zeros(m + 1)))
        norm = jnp.linalg.norm(w)
        column = column.at[k + 1].set(norm)
        basis = basis.at[k + 1].set(w / jnp.where(norm > 0, norm, 1.0))
        hessenberg = hessenberg.at[:, k].set(column)
        _, residual = least_squares(hessenberg)
        # A zero new direction (happy breakdown) means the Krylov space holds the exact solution.
        residual = jnp.where(norm <= 1e-14 * beta, 0.0, residual)
        return basis, hessenberg, k + 1, residual

    def unfinished(carry):
        _, _, k, residual = carry
        return (k < m) & (residual > tolerance * beta)

    basis, hessenberg, iterations, residual = jax.lax.while_loop(
        unfinished, step, (basis, hessenberg, jnp.asarray(0), beta)
    )
    y, _ = least_squares(hessenberg)
    x = y @ basis[:m]
    return KrylovSolution(x, residual / safe_beta, iterations)
