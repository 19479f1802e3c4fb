"""The step-size controller of one segment: diffrax's PID control with a step budget, carrying its
proposed next step into the next segment.

A run is a sequence of ``diffeqsolve`` calls (segments). Two things must cross from one to the next:

- the budget: ``numerics.max_steps`` bounds the accepted and rejected steps of the whole run, but
  diffrax's ``max_steps`` is static (it sizes the saved-step buffers), so passing the steps left would
  compile a new program for every segment. The budget is instead a traced number held here: once that
  many steps are taken, the solve ends with ``RESULTS.max_steps_reached`` (the step that used the last
  of the budget is kept if it was accepted).
- the step size: the next segment starts with the step this controller last proposed (saved with the
  final controller state), so it neither restarts from a guess nor traces diffrax's initial step
  selection (which evaluates the right-hand side twice more).
"""

import diffrax
import equinox as eqx
import jax.numpy as jnp
from diffrax._solution import is_okay
from jaxtyping import Array


class BudgetState(eqx.Module):
    """The wrapped controller's state, the steps taken in this segment and the next proposed step."""

    inner: object
    steps: Array
    next_step: Array


class BudgetedController(diffrax.AbstractAdaptiveStepSizeController):
    """``controller`` (an adaptive one, e.g. diffrax.PIDController) that stops after ``budget`` steps
    (final class)."""

    controller: diffrax.AbstractAdaptiveStepSizeController
    budget: Array

    @property
    def rtol(self):
        return self.controller.rtol

    @property
    def atol(self):
        return self.controller.atol

    @property
    def norm(self):  # pyright: ignore[reportIncompatibleMethodOverride]
        return self.controller.norm

    def wrap(self, direction):
        return eqx.tree_at(lambda s: s.controller, self, self.controller.wrap(direction))

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        next_t1, inner = self.controller.init(terms, t0, t1, y0, dt0, args, func, error_order)
        return next_t1, BudgetState(inner, jnp.asarray(0), jnp.asarray(next_t1 - t0))

    def adapt_step_size(self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state):
        keep_step, next_t0, next_t1, made_jump, inner, result = self.controller.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state.inner)
        steps = controller_state.steps + 1
        exhausted = is_okay(result) & (steps >= self.budget)
        result = diffrax.RESULTS.where(exhausted, diffrax.RESULTS.max_steps_reached, result)
        return (keep_step, next_t0, next_t1, made_jump, BudgetState(inner, steps, next_t1 - next_t0),
                result)
