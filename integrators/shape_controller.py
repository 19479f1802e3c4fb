"""The step-size controller of a dynamic-shape run: diffrax's PID control of the whole state (the shape's
coefficients), which also sums the time shifts that its steps' errors in the orientation make.

An error e made in phi where the body turns at Omega shifts the rest of the trajectory in time by
|e| / |Omega| (:mod:`integrators.controller`, where the orientation is the whole state); the shifts of
the accepted steps, each at most the step's length, add up to ``time_error``, the estimated error of
the run's time, from which the period's error estimate follows. phi = centre . c, so the error in phi
is centre . (the embedded error estimate of the coefficients): that of the lower-order solution, so the
sum overestimates the propagated error.
"""

import diffrax
import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float


class ShapeControllerState(eqx.Module):
    """The PID's own state and the time shifts of the accepted steps summed since the run began."""

    inner: object
    time_error: Array


class ShapeStepController(diffrax.AbstractAdaptiveStepSizeController):
    """PID on the whole state; ``centre`` maps a state to phi; ``time_error`` is the sum carried in from
    the chunks before (final class)."""

    pid: diffrax.PIDController
    centre: Float[Array, " K"]
    time_error: Array

    @property
    def rtol(self):
        return self.pid.rtol

    @property
    def atol(self):
        return self.pid.atol

    @property
    def norm(self):  # pyright: ignore[reportIncompatibleMethodOverride]
        return self.pid.norm

    def wrap(self, direction):
        return eqx.tree_at(lambda s: s.pid, self, self.pid.wrap(direction))

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        next_t1, inner = self.pid.init(terms, t0, t1, y0, dt0, args, func, error_order)
        return next_t1, ShapeControllerState(inner, jnp.asarray(self.time_error, dtype=float))

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state):
        keep_step, next_t0, next_t1, made_jump, inner, result = self.pid.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state.inner
        )
        error = jnp.abs(self.centre @ y_error)
        rate = jnp.abs(self.centre @ (y1_candidate - y0)) / (t1 - t0)
        finite = jnp.isfinite(error) & jnp.isfinite(rate)
        shift = jnp.where(
            keep_step & finite, jnp.minimum(error, rate * (t1 - t0)) / jnp.where(rate > 0, rate, 1.0), 0.0
        )
        state = ShapeControllerState(inner, controller_state.time_error + shift)
        return keep_step, next_t0, next_t1, made_jump, state, result
