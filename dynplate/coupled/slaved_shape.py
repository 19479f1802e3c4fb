"""The quasi-static shape in the dynamic mode's own discretisation: at orientation phi, the shape c whose
deformation rates vanish, dc_k/dt = 0 for k >= 1 (the body turns rigidly at dc_0/dt = Omega, the
quasi-static model's motion), with phi = alpha(0) = centre . c.

Newton on F(c) = [centre . c - phi, dc_1/dt, ..., dc_{K-1}/dt] with the integrator's Jacobian
(:func:`~dynplate.coupled.dynamic_shape.stepped_shape_rates`: exact but for the hydrodynamic operators'
change with the shape, so it converges linearly, by a factor ~1 / rigidity a step where the bending
dominates). The starting state of a dynamic run that should begin without the straight plate's
transient, and the reference of the quasi-static limit (the dynamic shape lags it by O(rigidity^-2)).
"""

from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from dynplate.coupled.dynamic_shape import DynamicBody, stepped_shape_rates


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
        return jnp.concatenate([(centre @ x - phi)[None], stepped_shape_rates(body, x, slip_length, rigidity)[1:]])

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
