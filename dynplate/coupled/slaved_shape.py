"""The quasi-static shape in the dynamic mode's own discretisation: at orientation phi, the shape c whose
deformation rates vanish, dc_k/dt = 0 for k >= 1 (the body turns rigidly at dc_0/dt = Omega, the
quasi-static model's motion), with phi = alpha(0) = centre . c.

Newton on F(c) = [centre . c - phi, dc_1/dt, ..., dc_{K-1}/dt] with the exact Jacobian
(:func:`~dynplate.coupled.dynamic_shape.shape_rates` differentiated through the quadrature's
assembly, ~12 right-hand sides a step, once per run). The integrator's cheaper Jacobian, which leaves
out the hydrodynamic operators' change with the shape, does not do here: for a soft slippery plate
(the paper case, slip 8, rigidity 0.1) its iteration came down to 3e-8 and then diverged.

The starting state of a dynamic run that should begin without the straight plate's transient
(``run.initial_shape = "quasi_static"``), and the reference of the quasi-static limit (the dynamic
shape lags it by O(rigidity^-2)).
"""

from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from dynplate.coupled.dynamic_shape import DynamicBody, shape_rates


@dataclass(frozen=True)
class SlavedShape:
    """The shape's coefficients, max |F| at them, the Newton steps taken and whether max |F| fell
    below the tolerance (``message`` says why not)."""

    coefficients: np.ndarray
    residual: float
    iterations: int
    converged: bool
    message: str


@eqx.filter_jit
def _newton_step(body: DynamicBody, c, phi, slip_length, rigidity):
    centre = jnp.asarray(body.span.centre)

    def equations(x):
        return jnp.concatenate([(centre @ x - phi)[None], shape_rates(body, x, slip_length, rigidity)[1:]])

    residual = equations(c)
    return c - jnp.linalg.solve(jax.jacfwd(equations)(c), residual), jnp.max(jnp.abs(residual))


def slaved_shape(
    body: DynamicBody, phi: float, slip_length: float, rigidity: float, *, tolerance=1e-12, max_iterations=30
) -> SlavedShape:
    """The quasi-static shape at ``phi`` (module docstring), from the straight plate there."""
    c = jnp.zeros(body.span.modes).at[0].set(phi)
    arguments = (
        jnp.asarray(phi, dtype=float),
        jnp.asarray(slip_length, dtype=float),
        jnp.asarray(rigidity, dtype=float),
    )
    residual = np.inf
    for iteration in range(max_iterations + 1):
        candidate, size = _newton_step(body, c, *arguments)
        residual = float(size)  # of c, before the step
        if not np.isfinite(residual):
            return SlavedShape(np.asarray(c), residual, iteration, False, "a non-finite residual")
        if residual < tolerance:
            return SlavedShape(np.asarray(c), residual, iteration, True, "converged")
        c = candidate
    return SlavedShape(
        np.asarray(c), residual, max_iterations, False, f"max |F| = {residual:.3g} after {max_iterations} Newton steps"
    )
