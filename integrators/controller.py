"""The step-size controller of one segment: PID control of the error in phi measured as a time shift,
with a step budget, a time-error estimate and a stop when the right-hand side fails at every step
size; it carries its proposed next step into the next segment.

Error measure. For dphi/dt = Omega (a rigid body, or a flexible one on its quasi-static manifold) an
error e made in phi where the body turns at Omega shifts the rest of the trajectory in time by
e / |Omega|, and such shifts add up. A step is accepted when

    |e| <= atol + rtol |Omega|        (Omega = the step's change of phi over its length),

so each step shifts the time by at most atol / |Omega| + rtol (in units of 1 / shear rate): the crossing times
and the period stay accurate where the body turns slowly (near the critical slip length, the turn through the
bottleneck), and the measure does not depend on where phi's origin lies. Where the body comes to rest (an
aligning run, Omega -> 0) the bound becomes atol, an absolute error in phi. The time shifts of the accepted
steps, |e| / |Omega| (at most the step's length), are summed (``time_error``): the estimated error of the
run's time, from which the period's error estimate follows
(:func:`dynplate.io.trajectory.revolutions_summary`). The embedded error estimate belongs to the lower-order
solution, so this sum overestimates the propagated solution's error (measured 1.1-450x on Jeffery orbits, rtol
1e-6 to 1e-10).

Across segments (a run is a sequence of ``diffeqsolve`` calls):

- the budget: ``numerics.max_steps`` bounds the accepted and rejected steps of the whole run, but
  diffrax's ``max_steps`` is static (it sizes the saved-step buffers), so passing the steps left would
  compile a new program for every segment. The budget is instead a traced number held here: once that
  many steps are taken, the solve ends with ``RESULTS.max_steps_reached`` (the step that used the last
  of the budget is kept if it was accepted).
- the step size: the next segment starts with the step this controller last proposed (saved with the
  final controller state), so it neither restarts from a guess nor traces diffrax's initial step
  selection (which evaluates the right-hand side twice more).

A step whose error is not finite (the right-hand side failed: for a flexible body, no quasi-static
shape at some stage) is rejected and the next one tried ``NONFINITE_SHRINK`` times shorter;
``NONFINITE_LIMIT`` such steps in a row (counted across segments) end the segment with
``RESULTS.dt_min_reached`` (no step size advances the run), so the driver can say where and why
within a few failed steps instead of shrinking to the minimum step.
"""

from collections.abc import Callable

import diffrax
import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array

NONFINITE_SHRINK = 0.1
NONFINITE_LIMIT = 4


class ControllerState(eqx.Module):
    """The state carried from step to step: the PID's own, the steps taken in this segment, the next
    proposed step, the time shifts of the accepted steps summed, and the run of consecutive steps
    with a non-finite error."""

    inner: object
    steps: Array
    next_step: Array
    time_error: Array
    nonfinite: Array


class RunController(diffrax.AbstractAdaptiveStepSizeController):
    """diffrax's PID control on the error of ``phi(y)`` scaled by ``atol + rtol |Omega|`` (module
    docstring), stopping after ``budget`` steps (final class). ``phi``: the orientation of a state
    (static). ``nonfinite`` carries the count of consecutive non-finite steps across segments.
    """

    pid: diffrax.PIDController
    tolerances: tuple[Array, Array]
    budget: Array
    nonfinite: Array  # the run of non-finite steps that ended the previous segment
    phi: Callable = eqx.field(static=True)

    @property
    def rtol(self):
        return self.tolerances[0]

    @property
    def atol(self):
        return self.tolerances[1]

    @property
    def norm(self):  # pyright: ignore[reportIncompatibleMethodOverride]
        return self.pid.norm

    def wrap(self, direction):
        return eqx.tree_at(lambda s: s.pid, self, self.pid.wrap(direction))

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        next_t1, inner = self.pid.init(terms, t0, t1, self.phi(y0), dt0, args, func, error_order)
        zero = jnp.zeros((), dtype=jnp.result_type(float))
        return next_t1, ControllerState(
            inner, jnp.asarray(0), jnp.asarray(next_t1 - t0), zero, jnp.asarray(self.nonfinite)
        )

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state):
        rtol, atol = self.tolerances
        phi0, phi1 = self.phi(y0), self.phi(y1_candidate)
        error = jnp.abs(self.phi(y_error))
        rate = jnp.abs(phi1 - phi0) / (t1 - t0)
        finite = jnp.isfinite(error) & jnp.isfinite(rate)
        # a non-finite error is an infinite one to the PID (it then shrinks by its factormin)
        scaled = jnp.where(finite, error / (atol + rtol * rate), jnp.inf)
        keep_step, next_t0, next_t1, made_jump, inner, result = self.pid.adapt_step_size(
            t0, t1, phi0, jnp.where(finite, phi1, phi0), args, scaled, error_order, controller_state.inner
        )
        nonfinite = jnp.where(finite, 0, controller_state.nonfinite + 1)
        next_t1 = jnp.where(finite, next_t1, next_t0 + NONFINITE_SHRINK * (t1 - t0))
        steps = controller_state.steps + 1
        successful = result == diffrax.RESULTS.successful
        result = diffrax.RESULTS.where(
            successful & (nonfinite >= NONFINITE_LIMIT), diffrax.RESULTS.dt_min_reached, result
        )
        result = diffrax.RESULTS.where(
            (result == diffrax.RESULTS.successful) & (steps >= self.budget), diffrax.RESULTS.max_steps_reached, result
        )
        # a step's time shift, at most its own length (where the body comes to rest the shift of an
        # error in phi has no meaning: phi_c, not a time, is the result there)
        shift = jnp.where(
            keep_step & finite, jnp.minimum(error, rate * (t1 - t0)) / jnp.where(rate > 0, rate, 1.0), 0.0
        )
        return (
            keep_step,
            next_t0,
            next_t1,
            made_jump,
            ControllerState(inner, steps, next_t1 - next_t0, controller_state.time_error + shift, nonfinite),
            result,
        )
