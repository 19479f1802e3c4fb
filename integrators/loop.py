"""The segment loop of a run: segments one after another until the run has an outcome, each segment's
rows observed, checked and written, the half-turn crossings counted and the state shifted back by
each half turn, the file committed at chunk boundaries; and the run's state carried between them.
"""

import math
from dataclasses import dataclass, field

import diffrax
import jax
import numpy as np

from dynplate.core.orientation import wrap_orientation
from dynplate.core.scene import Scene
from dynplate.coupled.coupling import COUPLING_MESSAGES
from dynplate.io.trajectory import revolutions_summary
from dynplate.io.trajectory_file import TrajectoryWriter
from integrators.branch_jumps import JUMP_DRIFT_FACTOR, JUMP_FLOOR, JUMP_RTOL_FACTOR, branch_jumps
from integrators.rows import append_shapes, first_unusable_row, observe_rows
from integrators.segment import (
    ENDED_AT_EVENT,
    ENDED_AT_MIN_STEP,
    ENDED_BUFFER_FULL,
    ENDED_OK,
    INITIAL_STEP,
    run_segment,
)
from integrators.system import Progress, System, diagnose, observe, omega_slope, scalar

# A step rejected down to this fraction of t_end ends the run (outcome failed): for a flexible body it
# means that no quasi-static shape was found ahead of the last accepted step.
MIN_STEP_FRACTION = 1e-10


@dataclass
class RunState:
    t: float
    y: object
    level: float
    half_turns: list[float] = field(default_factory=list)
    # the estimated error of t at each half turn and now (the controller's time shifts summed)
    half_turn_errors: list[float] = field(default_factory=list)
    time_error: float = 0.0
    nonfinite: int = 0  # consecutive steps whose error was not finite (integrators.controller)
    steps: int = 0
    accepted: int = 0
    rejected: int = 0
    segments: int = 0
    dt: float = INITIAL_STEP
    # the integrated state's phi is the run's phi minus this (a whole number of half turns)
    offset: float = 0.0
    # branch jumps of a flexible run's quasi-static shape (:func:`branch_jumps`)
    jumps: list[dict] = field(default_factory=list)

    def phi(self, system: "System") -> float:
        return float(system.phi(self.y)) + self.offset


def statistics(state: RunState) -> dict:
    """The solver statistics so far (recorded at every segment, so a killed run's file has them)."""
    return {
        "num_steps": state.steps,
        "num_accepted_steps": state.accepted,
        "num_rejected_steps": state.rejected,
        "segments": state.segments,
    }


def revolutions_so_far(state: RunState) -> dict:
    """Revolutions completed and, after at least one, the mean period, its spread and its error
    estimate (the same for a finished tumbling run and for one that failed or was interrupted)."""
    return revolutions_summary(np.asarray(state.half_turns), np.asarray(state.half_turn_errors))


def flexible_failure(system: System, y, step: float, offset: float) -> str:
    """Why no step beyond the flexible state ``y`` (phi - ``offset``) was accepted: the right-hand
    side's diagnosis a little beyond its phi (``step`` in time, in the direction it rotates)."""
    phi = float(system.phi(y))
    omega = float(observe(system, y)[1])
    ahead = system.with_phi(y, scalar(phi + (omega if np.isfinite(omega) else 0.0) * step))
    diagnosis = diagnose(system.rhs, ahead, system.args)
    if not bool(diagnosis.found):
        code = int(diagnosis.diagnostics.status)
        reason = COUPLING_MESSAGES.get(code, "the coupled iteration did not converge")
        return (
            f"no quasi-static shape was found just beyond phi = {phi + offset:.6g} ({reason}): the "
            "equilibrium ceases to exist there or the coupled iteration cannot reach it "
            "(continuation in rigidity with `dynplate equilibrium` tells which)"
        )
    residual = float(diagnosis.sensitivity_residual)
    if not np.isfinite(residual) or residual > system.rhs.sensitivity_tolerance:
        return (
            f"the shape sensitivity solve (GMRES on (I - dG/dtheta) v = dG/dphi) did not converge "
            f"just beyond phi = {phi + offset:.6g} (relative residual {residual:.3g}, tolerance "
            f"{system.rhs.sensitivity_tolerance:g}); the quasi-static shape itself was found"
        )
    return (
        f"steps were rejected down to the minimum just beyond phi = {phi + offset:.6g}, where the quasi-static "
        "shape and its sensitivity are both found: the right-hand side failed within the minimum "
        "step of it"
    )


def integrate(
    system: System, scene: Scene, writer: TrajectoryWriter, state: RunState, progress: Progress | None, grid
) -> dict:
    """The segment loop. Returns the outcome attributes."""
    run, numerics = scene.run, scene.numerics
    phi0 = run.phi0
    chunk = run.t_end / numerics.chunks
    dtmin = MIN_STEP_FRACTION * run.t_end
    args = dict(rtol=scalar(numerics.rtol), atol=scalar(numerics.atol), dtmin=scalar(dtmin))
    while True:
        boundary = min(run.t_end, (math.floor(state.t / chunk + 1e-9) + 1) * chunk)
        budget = numerics.max_steps - state.steps
        if budget <= 0:
            return {
                "outcome": "failed",
                **revolutions_so_far(state),
                "message": f"step budget numerics.max_steps = {numerics.max_steps} exhausted at "
                f"t = {state.t:g} (resume with a larger numerics.max_steps to go on)",
            }
        # state.y holds phi - offset (within a half turn of phi0), so the crossing levels are always
        # phi0 -+ pi in the integrated coordinate
        level = state.level - state.offset
        segment = jax.device_get(
            run_segment(
                system,
                scalar(boundary - state.t),
                state.y,
                scalar(state.dt),
                scalar(level - math.pi),
                scalar(level + math.pi),
                np.asarray(budget),
                np.asarray(state.nonfinite),
                **args,
            )
        )
        # Real steps only: drop the padding (inf) and the zero-length row diffrax repeats at the end
        # when an event is armed but does not occur; then the run's time.
        local = np.asarray(segment.ts)
        finite = np.isfinite(local) & (local > np.concatenate([[0.0], local[:-1]]))
        ts = state.t + local[finite]
        state.dt, state.nonfinite = float(segment.next_step), int(segment.nonfinite)
        states, omegas, diagnostics = observe_rows(system, segment, finite)
        unusable = first_unusable_row(omegas, states)
        if unusable is not None:  # keep the rows before it, then stop
            keep = slice(0, unusable)
            ts, omegas = ts[keep], omegas[keep]
            states, diagnostics = (
                jax.tree_util.tree_map(lambda leaf: leaf[keep], tree) for tree in (states, diagnostics)
            )
        phis = np.asarray(system.phi(states)) + state.offset
        if system.flexible:
            integrated = np.asarray(segment.states.theta)[finite][: ts.size]
            state.jumps += branch_jumps(
                np.asarray(state.y.theta),
                integrated,
                np.asarray(states.theta),
                ts,
                phis,
                max(JUMP_FLOOR, JUMP_RTOL_FACTOR * numerics.rtol),
                JUMP_DRIFT_FACTOR * system.rhs.sensitivity_tolerance,
            )
        writer.append_steps(ts, phis, omegas)
        append_shapes(writer, system, grid, phis, states, diagnostics)
        state.segments += 1
        state.steps += int(segment.num_steps)
        state.accepted += int(segment.num_accepted_steps)
        state.rejected += int(segment.num_rejected_steps)
        state.time_error += float(segment.time_error)
        if ts.size:
            state.t = float(ts[-1])
            state.y = jax.tree_util.tree_map(lambda leaf: np.asarray(leaf[-1]), states)
        writer.set_attributes({"time_error_estimate": state.time_error, "next_step": state.dt, **statistics(state)})
        if unusable is not None:
            return {
                "outcome": "failed",
                **revolutions_so_far(state),
                "message": f"a non-finite Omega or shape was computed for the step after t = "
                f"{state.t:g} (phi = {state.phi(system):.6g}); the run stops there "
                "with every step before it kept",
            }
        ending = int(segment.ending)
        if ending == ENDED_BUFFER_FULL and state.steps < numerics.max_steps:
            ending = ENDED_OK  # only this segment's buffer is full: go on
        if ending == ENDED_BUFFER_FULL:
            return {
                "outcome": "failed",
                **revolutions_so_far(state),
                "message": f"step budget numerics.max_steps = {numerics.max_steps} exhausted at "
                f"t = {state.t:g} (resume with a larger numerics.max_steps to go on)",
            }
        if ending == ENDED_AT_MIN_STEP:
            message = (
                f"no step could advance the run beyond t = {state.t:g}, phi = "
                f"{state.phi(system):.6g} (steps rejected down to the minimum, or the right-hand "
                "side failed at every step size tried)"
            )
            if system.flexible:
                message += "; " + flexible_failure(system, state.y, 10 * dtmin, state.offset)
            return {"outcome": "failed", "message": message, **revolutions_so_far(state)}
        if ending not in (ENDED_OK, ENDED_AT_EVENT):
            message = (
                f"diffrax stopped at t = {state.t:g}: {diffrax.RESULTS[segment.result]} "
                f"(numerics.max_steps = {numerics.max_steps})"
            )
            return {"outcome": "failed", "message": message, **revolutions_so_far(state)}
        if bool(segment.crossed_down) or bool(segment.crossed_up):
            state.level += -math.pi if bool(segment.crossed_down) else math.pi
            # Exactly on the level (the root find put it there), shifted back by the half turn just
            # made: Omega and the shape are pi-periodic in phi, and |phi| stays below pi, so the
            # crossing's root find does not lose digits as the turns add up.
            state.offset = state.level - phi0
            state.y = system.with_phi(state.y, scalar(phi0))
            state.half_turns.append(state.t)
            state.half_turn_errors.append(state.time_error)
            writer.append_half_turn(state.t, state.time_error)
            if len(state.half_turns) >= 2 * run.max_revolutions:
                return {
                    "outcome": "tumbling",
                    "message": f"{run.max_revolutions} full revolutions",
                    **revolutions_so_far(state),
                }
        elif omegas.size and abs(omegas[-1]) < run.steady_tolerance:
            slope = omega_slope(system, state.y)
            phi = state.phi(system)
            if not np.isfinite(slope):
                return {
                    "outcome": "failed",
                    **revolutions_so_far(state),
                    "message": f"|Omega| < {run.steady_tolerance:g} at phi = {phi:.6g}, but dOmega/dphi "
                    "there is not finite (no quasi-static shape beside it): stability "
                    "unknown",
                }
            if slope < 0:
                return {
                    "outcome": "aligned",
                    "phi_c": wrap_orientation(phi),
                    "omega_slope": slope,
                    "revolutions": len(state.half_turns) // 2,
                    "message": f"|Omega| < {run.steady_tolerance:g} at a stable root (dOmega/dphi = {slope:.3g})",
                }
            if abs(slope) < run.steady_tolerance:  # Omega = 0 about phi too: nothing turns the body
                message = (
                    f"at rest at phi = {phi:.6g}: Omega and dOmega/dphi vanish there (a platelet in "
                    "quiescent fluid does not turn)"
                )
            else:
                message = f"stopped at an unstable fixed point phi = {phi:.6g} (dOmega/dphi = {slope:.3g} >= 0)"
            return {"outcome": "incomplete", **revolutions_so_far(state), "message": message}
        writer.commit(due=state.t >= boundary * (1 - 1e-12))
        if progress is not None:
            progress(
                state.t / run.t_end,
                f"t = {state.t:.4g}, phi = {state.phi(system):.4g}, half turns = {len(state.half_turns)}",
            )
        if state.t >= run.t_end * (1 - 1e-12):
            if len(state.half_turns) >= 2:
                return {
                    "outcome": "tumbling",
                    "message": f"t_end reached after {len(state.half_turns) // 2} full revolutions",
                    **revolutions_so_far(state),
                }
            return {
                "outcome": "incomplete",
                "revolutions": 0,
                "message": f"t_end = {run.t_end:g} reached with neither a steady state nor a full "
                "revolution; increase run.t_end",
            }
