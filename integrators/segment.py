"""One segment of a run: a ``diffeqsolve`` from the last saved state over at most a time chunk,
ending early at a half-turn crossing.

A segment runs on its own time from 0 (the right-hand side does not depend on t; the caller adds the
segment's start), so neither the step control nor the crossing's root find loses digits as the run's
t grows. Its step buffers have a fixed, static size (``System.segment_steps``), so one compilation
serves every segment of a run; it returns the saved rows, their Omega (where that is the
right-hand side itself), how it ended and the controller's state to continue from.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx

from dynplate.runtime.program_cache import persistent_filter_jit
from integrators.controller import RunController
from integrators.system import System

ROOT_TOLERANCE = 1e-13
# First step size of a run (in 1/shear rate); the controller adapts it within a few steps. Later
# segments start from the step the controller last proposed.
INITIAL_STEP = 1e-3


# How a segment ended (SegmentResult.ending): the cases the segment loop tells apart.
ENDED_OK, ENDED_AT_EVENT, ENDED_BUFFER_FULL, ENDED_AT_MIN_STEP, ENDED_OTHERWISE = range(5)


class SegmentResult(eqx.Module):
    ts: jax.Array
    states: object
    omegas: jax.Array | None
    ending: jax.Array
    result: diffrax.RESULTS
    crossed_down: jax.Array
    crossed_up: jax.Array
    num_steps: jax.Array
    num_accepted_steps: jax.Array
    num_rejected_steps: jax.Array
    next_step: jax.Array
    time_error: jax.Array
    nonfinite: jax.Array


@persistent_filter_jit
def run_segment(
    system: System, duration, y0, dt0, level_down, level_up, budget, nonfinite, rtol, atol, dtmin
) -> SegmentResult:
    """One diffeqsolve from y0 over at most ``duration`` or to the first half-turn crossing.

    Time runs from 0 in each segment (the right-hand side does not depend on t): the step control
    and the crossing's root find work on the segment's own time, whose float spacing does not grow
    with the run's (the caller adds the segment's start). Only what the step needs is in this
    program: the right-hand side (traced for the solver's first evaluation and for its stages) and
    events on phi alone; ``dt0`` is given, so no initial step selection traces it again; ``budget``
    (traced) ends the solve after that many steps (:class:`~integrators.controller.RunController`).
    The saved rows are the integrated states; their observation (Omega, and for a flexible body the
    re-equilibrated shape) is computed after the segment by :func:`observe`, compiled once for the
    whole run.
    """

    def crossing_down(t, y, args, **kwargs):
        return system.phi(y) - level_down

    def crossing_up(t, y, args, **kwargs):
        return system.phi(y) - level_up

    # the levels are phi0 -+ pi (phi is shifted back each half turn), so phi - level keeps its digits
    event = diffrax.Event((crossing_down, crossing_up), optx.Newton(rtol=ROOT_TOLERANCE, atol=ROOT_TOLERANCE))
    controller = RunController(
        diffrax.PIDController(rtol=0.0, atol=1.0, pcoeff=0.3, icoeff=0.4, norm=jnp.abs, dtmin=dtmin, force_dtmin=False),
        (rtol, atol),
        budget,
        nonfinite,
        system.phi_of,
    )
    solution = diffrax.diffeqsolve(
        diffrax.ODETerm(system.rhs),
        diffrax.Tsit5(),
        jnp.zeros_like(duration),
        duration,
        dt0,
        y0,
        args=system.args,
        saveat=diffrax.SaveAt(steps=True, controller_state=True),
        stepsize_controller=controller,
        event=event,
        max_steps=system.segment_steps,
        throw=False,
    )
    # Rows past the last step are padding (inf) that the caller drops (STYLE.md, known traps).
    down, up = solution.event_mask
    state = solution.controller_state
    # Omega of every saved row, where it is the right-hand side itself (a flexible body's rows are
    # re-equilibrated after the segment instead, :func:`observe_rows`)
    omegas = None if system.flexible else jax.vmap(lambda y: system.observe(0.0, y, system.args)[1])(solution.ys)
    results = diffrax.RESULTS
    ending = jnp.select(
        [
            solution.result == results.successful,
            solution.result == results.event_occurred,
            solution.result == results.max_steps_reached,
            solution.result == results.dt_min_reached,
        ],
        [ENDED_OK, ENDED_AT_EVENT, ENDED_BUFFER_FULL, ENDED_AT_MIN_STEP],
        ENDED_OTHERWISE,
    )
    return SegmentResult(
        solution.ts,
        solution.ys,
        omegas,
        ending,
        solution.result,
        down,
        up,
        solution.stats["num_steps"],
        solution.stats["num_accepted_steps"],
        solution.stats["num_rejected_steps"],
        state.next_step,
        state.time_error,
        state.nonfinite,
    )
