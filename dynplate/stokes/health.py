"""Health of a factored linear solve A z = b: how many digits of the headline result rounding has left.

Three numbers, each from the LU factors already in hand (a few triangular solves, no new factorisation):

    residual            |A z - b|_inf / (|A|_inf |z|_inf + |b|_inf), the normwise backward error of z
                        (rounding level, ~1e-16, for a backward-stable solve);
    condition_estimate  kappa_1(A) = |A|_1 |A^-1|_1 with |A^-1|_1 by the Hager-Higham estimator (LAPACK's
                        xGECON: a few solves with A and A^T; a lower bound, usually within a factor 3);
    rounding_error      the rounding error of the headline value c . z (Omega: c = e_Omega), at first order
                        ROUNDING_SAFETY u |A^-T c| . (|A| |z| + |b|): Skeel's componentwise condition of the
                        functional times the unit roundoff u = 2^-53.

The normwise condition of these boundary-integral systems is large (1e7 at a/b = 10 on the default grid,
1e10 at a/b = 5000) only through the scales of their rows and columns (edge panels, weights); it says
little about Omega, which keeps 16 digits there. The componentwise estimate follows what is lost:
checked against the error of Omega measured by refining the solve with residuals in extended precision,
it was within a factor 3 below and 30 above the true error, 1e-16 in ordinary cases and 1.6e-8 at a slip
length of 1e8 (true error 6e-10), where the slip term outweighs the single layer by 1e8
(``tests/test_health.py``). ROUNDING_SAFETY covers the factor below.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl
from jaxtyping import Array, Float

from dynplate.stokes.solve import Factorization

UNIT_ROUNDOFF = 2.0**-53
ROUNDING_SAFETY = 8.0
HAGER_ITERATIONS = 5
DEFAULT_DIGITS_TOLERANCE = 1e-10  # warn below ten digits when no tolerance is asked


class SolveHealth(eqx.Module):
    """Residual, condition estimate and rounding error of the headline value of one solve (final
    class; see the module docstring)."""

    residual: Float[Array, ""]
    condition_estimate: Float[Array, ""]
    rounding_error: Float[Array, ""]


def _inverse_norm_estimate(factorization: Factorization) -> Float[Array, ""]:
    """|A^-1|_1 by Hager's power method on the unit ball of the 1-norm (Higham 1988, Alg. 2.1)."""
    lu_and_pivots = (factorization.lu, factorization.pivots)
    size = factorization.lu.shape[0]

    def step(_, carry):
        x, estimate = carry
        y = jsl.lu_solve(lu_and_pivots, x)
        z = jsl.lu_solve(lu_and_pivots, jnp.where(y >= 0.0, 1.0, -1.0), trans=1)
        return jax.nn.one_hot(jnp.argmax(jnp.abs(z)), size, dtype=x.dtype), jnp.maximum(estimate, jnp.sum(jnp.abs(y)))

    start = jnp.full(size, 1.0 / size)
    _, estimate = jax.lax.fori_loop(0, HAGER_ITERATIONS, step, (start, jnp.asarray(0.0)))
    return estimate


def solve_health(
    matrix: Float[Array, "M M"], factorization: Factorization, rhs: Float[Array, " M"], headline: Float[Array, " M"]
) -> SolveHealth:
    """Health of z = A^-1 b (``factorization`` of ``matrix``) for the headline value ``headline`` . z."""
    solution = factorization.solve(rhs)
    magnitude = jnp.abs(matrix) @ jnp.abs(solution) + jnp.abs(rhs)
    residual = jnp.max(jnp.abs(matrix @ solution - rhs)) / (
        jnp.max(jnp.sum(jnp.abs(matrix), axis=1)) * jnp.max(jnp.abs(solution)) + jnp.max(jnp.abs(rhs))
    )
    condition = jnp.max(jnp.sum(jnp.abs(matrix), axis=0)) * _inverse_norm_estimate(factorization)
    sensitivity = jsl.lu_solve((factorization.lu, factorization.pivots), headline, trans=1)
    rounding = ROUNDING_SAFETY * jnp.maximum(UNIT_ROUNDOFF, residual) * (jnp.abs(sensitivity) @ magnitude)
    return SolveHealth(residual, condition, rounding)


def rounding_warnings(rounding_error: float, tolerance: float | None, quantity: str) -> list[str]:
    """A warning when rounding leaves ``quantity`` fewer digits than ``tolerance`` asks (without one,
    than DEFAULT_DIGITS_TOLERANCE); a non-finite estimate is a warning too."""
    allowed = DEFAULT_DIGITS_TOLERANCE if tolerance is None else tolerance
    if not math.isfinite(rounding_error):
        return [
            f"the rounding error of {quantity} could not be estimated (non-finite): the solve is "
            "singular to working precision"
        ]
    if rounding_error > allowed:
        return [
            f"ill-conditioned: rounding alone may change {quantity} by {rounding_error:.1e}, more than "
            f"the {'requested tolerance' if tolerance is not None else 'default health threshold'} "
            f"{allowed:.1e}"
        ]
    return []


def health_record(
    health: SolveHealth, tolerance: float | None, quantity: str, rounding_error: float | None = None
) -> dict:
    """The JSON / HDF5 fields of one solve's health: ``solve_residual``, ``condition_estimate``,
    ``rounding_error_estimate`` (of ``quantity``; ``rounding_error`` overrides the solve's, for a value
    derived from it) and ``warnings``."""
    rounding = float(health.rounding_error) if rounding_error is None else float(rounding_error)
    return {
        "solve_residual": float(health.residual),
        "condition_estimate": float(health.condition_estimate),
        "rounding_error_estimate": rounding,
        "warnings": rounding_warnings(rounding, tolerance, quantity),
    }
