"""``simulate``: the diffrax driver for a platelet's orientation phi(t), dphi/dt = Omega(phi).

Phases: prepare (assemble and factor the body once), integrate (segments), classify and finish the
file. The run advances in segments that end at the next time chunk (so the file and the progress bar
follow the run) or at a half-turn crossing, each a fresh ``diffeqsolve`` continued from where the last
one ended:

- half-turn crossing: phi reaches the last crossing level -+ pi (continuous events located by a Newton
  root find on the dense solution); the crossing time is recorded and the level moves on;
- steady state: |Omega| < steady_tolerance at the last step of a segment (checked on the observed
  Omega, so the step program holds no equilibrium beyond its right-hand side); the root is confirmed
  stable when dOmega/dphi < 0 there (a central difference of the observed Omega, which for a
  flexible body re-equilibrates the shape at each of the two angles).

Each segment runs on its own time from 0 (the run's time is the segments' starts plus it), so
neither the step control nor the crossing's root find loses digits as t grows, and may take at most
``System.segment_steps`` steps (a fixed, static size, so the step buffers stay small and one
compilation serves every segment), and never more than what is left of ``numerics.max_steps``, which
bounds the accepted and rejected steps of the whole run (a traced budget in the step-size
controller, :mod:`integrators.controller`, which also carries the proposed step size from one
segment to the next, measures each step's error in phi as a time shift and sums those shifts into
the time error estimate). Every segment's saved rows are checked before they are written or used: a
non-finite Omega or shape ends the run (outcome ``failed``) with the rows before it kept.

Outcomes: ``aligned`` (with phi_c), ``tumbling`` (with the full-revolution period, after
``max_revolutions`` turns or at t_end with at least one), ``incomplete`` (t_end without a verdict),
``failed`` (solver failure, step budget exhausted, a non-finite value, or steps rejected down to
``MIN_STEP_FRACTION`` of t_end, with diffrax's message; for a flexible body what failed just beyond the
last accepted phi) and ``interrupted``. Failed and interrupted runs still report the revolutions done
and, after at least one, the period so far, with its error estimate. Steps are sized on phi alone: a
flexible body's carried shape is only the starting point of each evaluation's equilibrium and is
re-equilibrated at every saved row, so its integration error never reaches the results.

The file is written by the commit protocol of :mod:`dynplate.io.run_file`: rows are appended to a
working file and published at each chunk boundary (``numerics.chunks``; at most a tenth of the run
spent on it) and at least every second, so a kill loses at most the rows since the last commit and
leaves a file every HDF5 tool opens; SIGTERM (a batch scheduler's time limit) ends a run as Ctrl-C
does (outcome ``interrupted``).
"""

import json
import math
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from dynplate.coupled.coupling import COUPLING_MESSAGES, CoupledProblem
from dynplate.elastic.deformation import centerline
from dynplate.io.trajectory_file import (
    OUTCOME_ATTRIBUTES,
    SavedState,
    Trajectory,
    TrajectoryWriter,
    read_trajectory,
    revolutions_summary,
)
from dynplate.core.orientation import wrap_orientation
from dynplate.core.platelet import require_float64
from dynplate.runtime.program_cache import persistent_filter_jit
from dynplate.stokes.rigid_body import FlatBody, solve_flat_body
from dynplate.core.scene import Scene, scene_to_toml
from dynplate.dynamics.scene_discretization import resolve_discretization
from dynplate.numerics.chebyshev import ChebyshevInterpolant
from dynplate.dynamics.tabulation import tabulated_observation, tabulated_rhs
from dynplate.dynamics.trajectory_table import trajectory_table
from dynplate.numerics.trigonometric import TrigInterpolant
from dynplate.core.validation import ComputationError, ParameterError
from dynplate.dynamics.vector_field import (
    FlexibleField,
    FlexibleState,
    rigid_observation,
    observe_flexible,
    rigid_rhs,
)
from dynplate.runtime.signals import interruption_name, terminate_as_interrupt
from dynplate.runtime.versions import versions
from integrators.controller import RunController
from integrators.resume import check_resumable, check_same_scene, resumed_position

Progress = Callable[[float, str], None]
ROOT_TOLERANCE = 1e-13
# A step rejected down to this fraction of t_end ends the run (outcome failed): for a flexible body it
# means that no quasi-static shape was found ahead of the last accepted step.
MIN_STEP_FRACTION = 1e-10
# Most steps (accepted and rejected) of one segment: the static size of its step buffers (a direct
# flexible run's, whose steps each cost several equilibria, is the second).
SEGMENT_STEPS = 4096
DIRECT_SEGMENT_STEPS = 1
# First step size of a run (in 1/shear rate); the controller adapts it within a few steps. Later
# segments start from the step the controller last proposed.
INITIAL_STEP = 1e-3
# A saved flexible row lies on another branch of quasi-static shapes than the one integrated to it
# (a branch jump) when its re-equilibrated shape differs from the integrated one by more than
# JUMP_FRACTION of the shape's change over the step and by more than a floor, JUMP_FLOOR or
# JUMP_RTOL_FACTOR x rtol if larger (both relative to 1 + max |theta|). The floor sits above the
# equilibrium tolerance 1e-9, so a shape that stops changing at a steady state is not one (its
# difference over change reached 0.49 there, at 6e-9), and above the integration error (measured at
# most 9.8e-6 at rtol 1e-4, 4.2e-9 at rtol 1e-7, at most 0.025 of the step's change).
JUMP_FRACTION = 0.5
JUMP_FLOOR = 1e-6
JUMP_RTOL_FACTOR = 10.0
# The carried shape moves at the differenced shape rate, solved to a relative residual of
# FlexibleField.sensitivity_tolerance (1e-3; its error measured at 1e-3 and below), so within a segment
# it drifts from the manifold by up to about that fraction of the shape's path since the segment
# began: a defect below JUMP_DRIFT_FACTOR x tolerance x that path is drift, not a jump. (Without this
# allowance the paper case's slow approach to its stable state, rigidity 0.1 on 96 nodes, reported a
# jump: defect 2.1e-5 against a step change of 4.2e-5, after a path of ~0.02.)
JUMP_DRIFT_FACTOR = 10.0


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


def _rigid_phi(y):
    return y


def _flexible_phi(y):
    return y.phi


class System(eqx.Module):
    """What is integrated (final class): the right-hand side, its arguments and how to read phi.

    rhs : (t, y, args) -> dy/dt; y is phi (rigid) or a FlexibleState (flexible).
    observe : (t, y, args) -> (y, Omega, diagnostics): for a flexible body y with the shape
        re-equilibrated at its phi and the coupling diagnostics of that equilibrium, without the shape
        sensitivity that only the time step needs, so saved output, events and the stability check
        cost one equilibrium each (rigid: diagnostics None).
    flexible : y is a FlexibleState (the direct quasi-static mode).
    shapes, shape_error : the tabulated quasi-static mode's theta*(phi) interpolant (y is then phi,
        integrated with the table's Omega*(phi) as args; trigonometric over every orientation, or
        Chebyshev on an aligning run's swept interval, :mod:`dynplate.dynamics.trajectory_table`) and its error
        estimate; None otherwise.
    The rigid functions are module-level and the flexible ones a pytree holding the body
    (:class:`~dynplate.dynamics.vector_field.FlexibleField`), so compilations are keyed on the problem's sizes
    and switches: a second run of the same scene compiles nothing.
    """

    rhs: Callable
    observe: Callable
    args: object
    flexible: bool = eqx.field(static=True)
    shapes: TrigInterpolant | ChebyshevInterpolant | None = None
    shape_error: jax.Array | None = None

    def phi(self, y):
        return self.phi_of(y)

    @property
    def phi_of(self) -> Callable:
        """y -> phi as a module-level function (hashable: a static argument of the controller)."""
        return _flexible_phi if self.flexible else _rigid_phi

    def omega(self, t, y):
        return self.observe(t, y, self.args)[1]

    @property
    def segment_steps(self) -> int:
        """The static size of a segment's step buffers: a direct flexible step costs several
        equilibria (up to tens of seconds on a fine grid), so its segments are one step each and the
        file and the progress bar follow the run step by step."""
        return DIRECT_SEGMENT_STEPS if self.flexible else SEGMENT_STEPS

    def with_phi(self, y, phi):
        return eqx.tree_at(lambda s: s.phi, y, phi) if self.flexible else phi


@persistent_filter_jit
def _segment(system: System, duration, y0, dt0, level_down, level_up, budget, nonfinite, rtol, atol,
             dtmin) -> SegmentResult:
    """One diffeqsolve from y0 over at most ``duration`` or to the first half-turn crossing.

    Time runs from 0 in each segment (the right-hand side does not depend on t): the step control
    and the crossing's root find work on the segment's own time, whose float spacing does not grow
    with the run's (the caller adds the segment's start). Only what the step needs is in this
    program: the right-hand side (traced for the solver's first evaluation and for its stages) and
    events on phi alone; ``dt0`` is given, so no initial step selection traces it again; ``budget``
    (traced) ends the solve after that many steps (:class:`~integrators.controller.RunController`).
    The saved rows are the integrated states; their observation (Omega, and for a flexible body the
    re-equilibrated shape) is computed after the segment by :func:`_observe`, compiled once for the
    whole run.
    """
    def crossing_down(t, y, args, **kwargs):
        return system.phi(y) - level_down

    def crossing_up(t, y, args, **kwargs):
        return system.phi(y) - level_up

    # the levels are phi0 -+ pi (phi is shifted back each half turn), so phi - level keeps its digits
    event = diffrax.Event((crossing_down, crossing_up), optx.Newton(rtol=ROOT_TOLERANCE, atol=ROOT_TOLERANCE))
    controller = RunController(
        diffrax.PIDController(rtol=0.0, atol=1.0, pcoeff=0.3, icoeff=0.4, norm=jnp.abs, dtmin=dtmin,
                              force_dtmin=False), (rtol, atol), budget, nonfinite, system.phi_of)
    solution = diffrax.diffeqsolve(
        diffrax.ODETerm(system.rhs), diffrax.Tsit5(), jnp.zeros_like(duration), duration, dt0, y0,
        args=system.args, saveat=diffrax.SaveAt(steps=True, controller_state=True),
        stepsize_controller=controller, event=event, max_steps=system.segment_steps, throw=False,
    )
    # Rows past the last step are padding (inf) that the caller drops (STYLE.md, known traps).
    down, up = solution.event_mask
    state = solution.controller_state
    # Omega of every saved row, where it is the right-hand side itself (a flexible body's rows are
    # re-equilibrated after the segment instead, :func:`_observe_rows`)
    omegas = None if system.flexible else jax.vmap(lambda y: system.observe(0.0, y, system.args)[1])(solution.ys)
    results = diffrax.RESULTS
    ending = jnp.select([solution.result == results.successful, solution.result == results.event_occurred,
                         solution.result == results.max_steps_reached, solution.result == results.dt_min_reached],
                        [ENDED_OK, ENDED_AT_EVENT, ENDED_BUFFER_FULL, ENDED_AT_MIN_STEP], ENDED_OTHERWISE)
    return SegmentResult(solution.ts, solution.ys, omegas, ending, solution.result, down, up,
                         solution.stats["num_steps"], solution.stats["num_accepted_steps"],
                         solution.stats["num_rejected_steps"], state.next_step, state.time_error,
                         state.nonfinite)


@eqx.filter_jit
def _diagnose(field: FlexibleField, y, args):
    return field.diagnose(y, args)


@eqx.filter_jit
def _observe_rigid(system: System, y):
    return system.observe(0.0, y, system.args)


def _observe(system: System, y):
    """(y, Omega, diagnostics) at one state, compiled once per problem (for a flexible body shared
    with :func:`dynplate.coupled.equilibrium.quasi_static_period`)."""
    if system.flexible:
        return observe_flexible(system.rhs, y, system.args)
    return _observe_rigid(system, y)


def _slope(system: System, y) -> float:
    """dOmega/dphi along the quasi-static states, by a central difference of the observed Omega (for
    a flexible body each side re-equilibrates the shape); uses the run's one compiled observation."""
    step = 1e-5
    phi = float(system.phi(y))
    above = float(_observe(system, system.with_phi(y, _scalar(phi + step)))[1])
    below = float(_observe(system, system.with_phi(y, _scalar(phi - step)))[1])
    return (above - below) / (2 * step)


def _observe_rows(system: System, segment: SegmentResult, keep: np.ndarray):
    """(states, Omega, diagnostics) of the saved rows ``keep`` of a segment: for a flexible body the
    shape re-equilibrated at the row's phi from the integrated one (NaN where none is found), one row
    after another; otherwise the states and the Omega the segment computed for its whole buffer."""
    if not system.flexible:
        return np.asarray(segment.states)[keep], np.asarray(segment.omegas)[keep], None
    states = jax.tree_util.tree_map(lambda leaf: np.asarray(leaf)[keep], segment.states)
    rows = [_observe(system, jax.tree_util.tree_map(lambda leaf: jnp.asarray(leaf[k]), states))
            for k in range(int(np.count_nonzero(keep)))]
    if not rows:
        return states, np.zeros(0), None
    observed, omegas, diagnostics = (jax.tree_util.tree_map(lambda *leaves: np.stack(leaves), *part)
                                     for part in zip(*rows))
    return observed, np.asarray(omegas), diagnostics


@dataclass
class _RunState:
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


def _statistics(state: _RunState) -> dict:
    """The solver statistics so far (recorded at every segment, so a killed run's file has them)."""
    return {"num_steps": state.steps, "num_accepted_steps": state.accepted,
            "num_rejected_steps": state.rejected, "segments": state.segments}


def _scalar(value: float) -> np.ndarray:
    """A strongly typed float64 scalar (a 0-d NumPy array: no device dispatch to make it): a Python
    float would give a weakly typed one, whose different type makes every jitted function compile a
    second time once the values come from arrays."""
    return np.asarray(value, dtype=np.float64)


def _prepare(scene: Scene, progress: Progress | None = None) -> tuple[System, object, dict]:
    """The system to integrate, its initial state and the attributes that describe it.

    Raises ComputationError when a flexible platelet has no quasi-static shape at run.phi0 (direct
    mode) or its quasi-static table cannot be made to tolerance (tabulated mode).
    """
    platelet = scene.platelet.platelet()
    discretization = scene.numerics.discretization()
    # a flexible scene's coupled problem is built on the second core while the flat body is solved,
    # and in the direct mode the trajectory's programs are loaded there next
    background = ThreadPoolExecutor(max_workers=1)
    coupled = warm = None
    if not scene.platelet.is_rigid:
        coupled = background.submit(CoupledProblem, platelet, discretization, scene.model)
        if scene.numerics.quasi_static == "direct":
            warm = background.submit(lambda: _warm_direct(scene, coupled.result()))
    background.shutdown(wait=False)
    try:
        return _prepared(scene, progress, solve_flat_body(platelet, discretization, scene.numerics.tolerance),
                         coupled)
    except BaseException:
        if warm is not None:
            warm.cancel()  # the run stops before it starts
        raise


def _prepared(scene: Scene, progress: Progress | None, flat: FlatBody,
              coupled: Future | None) -> tuple[System, object, dict]:
    """:func:`_prepare` once the flat body is solved (``coupled``: the future coupled problem of a
    flexible scene, else None)."""
    attributes = {"bretherton": flat.law.bretherton, **flat.health,
                  "warnings": json.dumps(flat.health["warnings"])}
    if coupled is None:
        return (System(rigid_rhs, rigid_observation, flat.body.field(flat.factorization), False),
                _scalar(scene.run.phi0), attributes)
    problem = coupled.result()
    attributes["beam_nodes"] = problem.grid.size
    if scene.numerics.quasi_static == "tabulated":
        report = None if progress is None else (lambda fraction, text: progress(0.0, text))
        table = trajectory_table(scene, problem, report)
        system = System(tabulated_rhs, tabulated_observation, table.omega_interpolant(), False,
                        table.theta_interpolant(), _scalar(table.theta_error_estimate))
        return system, _scalar(scene.run.phi0), {**attributes, **table.record(), "_grid": problem.grid,
                                                 "_table": table}
    start = problem.solve(scene.platelet.rigidity, np.zeros(problem.grid.size), scene.run.phi0,
                          find_phi=False, omega_slope=1.0)
    if not start.converged:
        raise ComputationError(f"no quasi-static shape at run.phi0 = {scene.run.phi0:g} for rigidity "
                               f"{scene.platelet.rigidity:g}: {start.status}")
    system, y0 = _direct_system(scene, problem, start.theta)
    return system, y0, {**attributes, "_grid": problem.grid, "quasi_static": "direct"}


def _direct_system(scene: Scene, problem: CoupledProblem, theta0: np.ndarray) -> tuple[System, FlexibleState]:
    """The direct mode's system and its state at run.phi0 with the shape ``theta0``."""
    flexible = FlexibleField(problem.body)
    args = (_scalar(problem.platelet.slip_length), _scalar(scene.platelet.rigidity))
    return System(flexible, flexible.observe, args, True), FlexibleState(_scalar(scene.run.phi0),
                                                                         jnp.asarray(theta0))


def _warm_direct(scene: Scene, problem: CoupledProblem) -> None:
    """Load the direct mode's programs, in the order the run needs them: the coupled map (the start
    shape), the observation (the first row), the segment."""
    problem.warm()
    system, y = _direct_system(scene, problem, np.zeros(problem.grid.size))
    observe_flexible.warm(system.rhs, y, system.args)
    zero = _scalar(0.0)
    _segment.warm(system, zero, y, zero, zero, zero, np.asarray(1), np.asarray(0), zero, zero, zero)


def _centerlines(grid, thetas: np.ndarray) -> np.ndarray:
    """Body-frame centerlines (steps, 2M, 2) from theta at the beam nodes: left half, then the right
    half by symmetry (x0 odd). The rows are padded to a power of two so that the few sizes this
    meets compile once each, not once per segment's row count."""
    count = thetas.shape[0]
    padded = np.zeros((max(8, 1 << (count - 1).bit_length()), thetas.shape[1]))
    padded[:count] = thetas
    left = np.asarray(_centerline_rows(grid, jnp.asarray(padded)))[:count]
    return np.concatenate([left, -left[:, ::-1]], axis=1)


@eqx.filter_jit
def _centerline_rows(grid, thetas):
    return jax.vmap(lambda theta: centerline(grid, theta))(thetas)


def _revolutions_summary(state: _RunState) -> dict:
    """Revolutions completed and, after at least one, the mean period, its spread and its error
    estimate (the same for a finished tumbling run and for one that failed or was interrupted)."""
    return revolutions_summary(np.asarray(state.half_turns), np.asarray(state.half_turn_errors))


def _first_unusable_row(omegas: np.ndarray, states) -> int | None:
    """Index of the first saved row with a non-finite Omega or state (None if all are finite)."""
    if omegas.size == 0:
        return None
    bad = ~np.isfinite(omegas)
    for leaf in jax.tree_util.tree_leaves(states):
        bad |= ~np.all(np.isfinite(np.asarray(leaf).reshape(omegas.size, -1)), axis=1)
    rows = np.flatnonzero(bad)
    return int(rows[0]) if rows.size else None


def branch_jumps(previous: np.ndarray, integrated: np.ndarray, observed: np.ndarray, ts: np.ndarray,
                 phis: np.ndarray, floor: float = JUMP_FLOOR, drift: float = 0.0) -> list[dict]:
    """The branch jumps among a segment's saved flexible rows (see ``JUMP_FRACTION``).

    ``integrated`` (rows, M) are the shapes the integrator carried to the rows, ``observed`` the
    shapes re-equilibrated from them at the rows' phi, ``previous`` the (observed) shape the segment
    started from. Along one branch the two differ by the integration error, a small part of the
    shape's change over the step; a re-equilibration that lands on another branch (the carried one
    folded away, or the iteration was drawn to a neighbour) differs by the distance between the
    branches. The integrated shape then stays that far off for the rest of the segment, so a run of
    flagged rows is one jump, reported at its first row: t, phi, the shape's jump and its change over
    the step (both relative to 1 + max |theta|). ``floor``: the smallest difference that counts;
    ``drift``: the fraction of the shape's path since ``previous`` (summed changes) that the carried
    shape may drift from the manifold (see ``JUMP_DRIFT_FACTOR``), which does not count either.
    """
    if observed.shape[0] == 0:
        return []
    scale = 1.0 + np.max(np.abs(observed), axis=1)
    defect = np.max(np.abs(observed - integrated), axis=1) / scale
    before = np.concatenate([previous[None], observed[:-1]])
    change = np.max(np.abs(observed - before), axis=1) / scale
    flagged = (defect > floor) & (defect > JUMP_FRACTION * change) & (defect > drift * np.cumsum(change))
    first = flagged & ~np.concatenate([[False], flagged[:-1]])
    return [{"t": float(ts[k]), "phi": float(phis[k]), "shape_jump": float(defect[k]),
             "step_change": float(change[k])} for k in np.flatnonzero(first)]


def _jump_warning(jumps: list[dict]) -> str:
    first = jumps[0]
    return (f"{len(jumps)} branch jump(s) of the quasi-static shape, the first at t = {first['t']:.6g}, "
            f"phi = {first['phi']:.6g} (shape jump {first['shape_jump']:.2g} relative to 1 + max |theta|): "
            "the run left the branch it followed there, where that branch folds away or the iteration "
            "was drawn to a neighbouring one; rows after it lie on another branch (branch_jumps lists "
            "them all; check the shapes there, or continue in rigidity with `dynplate equilibrium`)")


def _flexible_failure(system: System, y, step: float, offset: float) -> str:
    """Why no step beyond the flexible state ``y`` (phi - ``offset``) was accepted: the right-hand
    side's diagnosis a little beyond its phi (``step`` in time, in the direction it rotates)."""
    phi = float(system.phi(y))
    omega = float(_observe(system, y)[1])
    ahead = system.with_phi(y, _scalar(phi + (omega if np.isfinite(omega) else 0.0) * step))
    diagnosis = _diagnose(system.rhs, ahead, system.args)
    if not bool(diagnosis.found):
        code = int(diagnosis.diagnostics.status)
        reason = COUPLING_MESSAGES.get(code, "the coupled iteration did not converge")
        return (f"no quasi-static shape was found just beyond phi = {phi + offset:.6g} ({reason}): the "
                "equilibrium ceases to exist there or the coupled iteration cannot reach it "
                "(continuation in rigidity with `dynplate equilibrium` tells which)")
    residual = float(diagnosis.sensitivity_residual)
    if not np.isfinite(residual) or residual > system.rhs.sensitivity_tolerance:
        return (f"the shape sensitivity solve (GMRES on (I - dG/dtheta) v = dG/dphi) did not converge "
                f"just beyond phi = {phi + offset:.6g} (relative residual {residual:.3g}, tolerance "
                f"{system.rhs.sensitivity_tolerance:g}); the quasi-static shape itself was found")
    return (f"steps were rejected down to the minimum just beyond phi = {phi + offset:.6g}, where the quasi-static "
            "shape and its sensitivity are both found: the right-hand side failed within the minimum "
            "step of it")


def _append_shapes(writer: TrajectoryWriter, system: System, grid, phis: np.ndarray, states,
                   diagnostics) -> None:
    """The shapes of saved rows, where the body bends: re-equilibrated ones with their coupling
    diagnostics (direct mode), or the table's interpolated ones, with no iterations and the table's
    shape error estimate as the residual (tabulated mode)."""
    if phis.size == 0:
        return
    if system.flexible:
        writer.append_shapes(states.theta, _centerlines(grid, states.theta), diagnostics.iterations,
                             diagnostics.residual, diagnostics.newton)
    elif system.shapes is not None:
        thetas = system.shapes.at(phis)
        count = phis.size
        writer.append_shapes(thetas, _centerlines(grid, thetas), np.zeros(count, dtype=int),
                             np.full(count, float(system.shape_error)), np.zeros(count, dtype=bool))


def _integrate(system: System, scene: Scene, writer: TrajectoryWriter, state: _RunState,
               progress: Progress | None, grid) -> dict:
    """The segment loop. Returns the outcome attributes."""
    run, numerics = scene.run, scene.numerics
    phi0 = run.phi0
    chunk = run.t_end / numerics.chunks
    dtmin = MIN_STEP_FRACTION * run.t_end
    args = dict(rtol=_scalar(numerics.rtol), atol=_scalar(numerics.atol), dtmin=_scalar(dtmin))
    while True:
        boundary = min(run.t_end, (math.floor(state.t / chunk + 1e-9) + 1) * chunk)
        budget = numerics.max_steps - state.steps
        if budget <= 0:
            return {"outcome": "failed", **_revolutions_summary(state),
                    "message": f"step budget numerics.max_steps = {numerics.max_steps} exhausted at "
                               f"t = {state.t:g} (resume with a larger numerics.max_steps to go on)"}
        # state.y holds phi - offset (within a half turn of phi0), so the crossing levels are always
        # phi0 -+ pi in the integrated coordinate
        level = state.level - state.offset
        segment = jax.device_get(_segment(system, _scalar(boundary - state.t), state.y, _scalar(state.dt),
                                          _scalar(level - math.pi), _scalar(level + math.pi),
                                          np.asarray(budget), np.asarray(state.nonfinite), **args))
        # Real steps only: drop the padding (inf) and the zero-length row diffrax repeats at the end
        # when an event is armed but does not occur; then the run's time.
        local = np.asarray(segment.ts)
        finite = np.isfinite(local) & (local > np.concatenate([[0.0], local[:-1]]))
        ts = state.t + local[finite]
        state.dt, state.nonfinite = float(segment.next_step), int(segment.nonfinite)
        states, omegas, diagnostics = _observe_rows(system, segment, finite)
        unusable = _first_unusable_row(omegas, states)
        if unusable is not None:  # keep the rows before it, then stop
            keep = slice(0, unusable)
            ts, omegas = ts[keep], omegas[keep]
            states, diagnostics = (jax.tree_util.tree_map(lambda leaf: leaf[keep], tree)
                                   for tree in (states, diagnostics))
        phis = np.asarray(system.phi(states)) + state.offset
        if system.flexible:
            integrated = np.asarray(segment.states.theta)[finite][: ts.size]
            state.jumps += branch_jumps(np.asarray(state.y.theta), integrated, np.asarray(states.theta),
                                        ts, phis, max(JUMP_FLOOR, JUMP_RTOL_FACTOR * numerics.rtol),
                                        JUMP_DRIFT_FACTOR * system.rhs.sensitivity_tolerance)
        writer.append_steps(ts, phis, omegas)
        _append_shapes(writer, system, grid, phis, states, diagnostics)
        state.segments += 1
        state.steps += int(segment.num_steps)
        state.accepted += int(segment.num_accepted_steps)
        state.rejected += int(segment.num_rejected_steps)
        state.time_error += float(segment.time_error)
        if ts.size:
            state.t = float(ts[-1])
            state.y = jax.tree_util.tree_map(lambda leaf: np.asarray(leaf[-1]), states)
        writer.set_attributes({"time_error_estimate": state.time_error, "next_step": state.dt,
                               **_statistics(state)})
        if unusable is not None:
            return {"outcome": "failed", **_revolutions_summary(state),
                    "message": f"a non-finite Omega or shape was computed for the step after t = "
                               f"{state.t:g} (phi = {state.phi(system):.6g}); the run stops there "
                               "with every step before it kept"}
        ending = int(segment.ending)
        if ending == ENDED_BUFFER_FULL and state.steps < numerics.max_steps:
            ending = ENDED_OK  # only this segment's buffer is full: go on
        if ending == ENDED_BUFFER_FULL:
            return {"outcome": "failed", **_revolutions_summary(state),
                    "message": f"step budget numerics.max_steps = {numerics.max_steps} exhausted at "
                               f"t = {state.t:g} (resume with a larger numerics.max_steps to go on)"}
        if ending == ENDED_AT_MIN_STEP:
            message = (f"no step could advance the run beyond t = {state.t:g}, phi = "
                       f"{state.phi(system):.6g} (steps rejected down to the minimum, or the right-hand "
                       "side failed at every step size tried)")
            if system.flexible:
                message += "; " + _flexible_failure(system, state.y, 10 * dtmin, state.offset)
            return {"outcome": "failed", "message": message, **_revolutions_summary(state)}
        if ending not in (ENDED_OK, ENDED_AT_EVENT):
            message = (f"diffrax stopped at t = {state.t:g}: {diffrax.RESULTS[segment.result]} "
                       f"(numerics.max_steps = {numerics.max_steps})")
            return {"outcome": "failed", "message": message, **_revolutions_summary(state)}
        if bool(segment.crossed_down) or bool(segment.crossed_up):
            state.level += -math.pi if bool(segment.crossed_down) else math.pi
            # Exactly on the level (the root find put it there), shifted back by the half turn just
            # made: Omega and the shape are pi-periodic in phi, and |phi| stays below pi, so the
            # crossing's root find does not lose digits as the turns add up.
            state.offset = state.level - phi0
            state.y = system.with_phi(state.y, _scalar(phi0))
            state.half_turns.append(state.t)
            state.half_turn_errors.append(state.time_error)
            writer.append_half_turn(state.t, state.time_error)
            if len(state.half_turns) >= 2 * run.max_revolutions:
                return {"outcome": "tumbling", "message": f"{run.max_revolutions} full revolutions",
                        **_revolutions_summary(state)}
        elif omegas.size and abs(omegas[-1]) < run.steady_tolerance:
            slope = _slope(system, state.y)
            phi = state.phi(system)
            if not np.isfinite(slope):
                return {"outcome": "failed", **_revolutions_summary(state),
                        "message": f"|Omega| < {run.steady_tolerance:g} at phi = {phi:.6g}, but dOmega/dphi "
                                   "there is not finite (no quasi-static shape beside it): stability "
                                   "unknown"}
            if slope < 0:
                return {"outcome": "aligned", "phi_c": wrap_orientation(phi), "omega_slope": slope,
                        "revolutions": len(state.half_turns) // 2,
                        "message": f"|Omega| < {run.steady_tolerance:g} at a stable root "
                                   f"(dOmega/dphi = {slope:.3g})"}
            return {"outcome": "incomplete", **_revolutions_summary(state),
                    "message": f"stopped at an unstable fixed point phi = {phi:.6g} "
                               f"(dOmega/dphi = {slope:.3g} >= 0)"}
        writer.commit(due=state.t >= boundary * (1 - 1e-12))
        if progress is not None:
            progress(state.t / run.t_end, f"t = {state.t:.4g}, phi = {state.phi(system):.4g}, half turns = "
                                          f"{len(state.half_turns)}")
        if state.t >= run.t_end * (1 - 1e-12):
            if len(state.half_turns) >= 2:
                return {"outcome": "tumbling", "message": f"t_end reached after "
                        f"{len(state.half_turns) // 2} full revolutions", **_revolutions_summary(state)}
            return {"outcome": "incomplete", "revolutions": 0,
                    "message": f"t_end = {run.t_end:g} reached with neither a steady state nor a full "
                               "revolution; increase run.t_end"}


def simulate(scene: Scene, path: str | Path, *, progress: Progress | None = None,
             resume: bool = False) -> Trajectory:
    """Integrate the scene's platelet from phi0, writing the trajectory to ``path`` (HDF5) as it goes.

    Returns the :class:`~dynplate.io.trajectory_file.Trajectory` read back from the finished file. Raises
    :class:`~dynplate.core.validation.ParameterError` for a scene it cannot run, before any work, and
    ``FileExistsError`` if ``path`` exists, and :class:`~dynplate.core.validation.ComputationError` when a
    flexible platelet has no quasi-static shape at phi0 (nothing is written then). An exception during
    the run, Ctrl-C or SIGTERM is re-raised after the file records outcome ``failed`` (or
    ``interrupted``) with every step so far.

    ``resume=True`` continues the run in the existing ``path`` from its last committed row: same
    time, phi, shape, half turns and step size, the new steps appended (:mod:`integrators.resume`
    says which files and scenes may be resumed). Raises :class:`~dynplate.core.validation.ParameterError`
    if the file does not exist, is being written, was written for another scene, or holds a run with
    nothing left to do.
    """
    start = time.perf_counter()
    require_float64()
    path = Path(path)
    if resume:
        check_resumable(path, scene)
    elif path.exists():
        raise FileExistsError(f"output file {str(path)!r} exists; choose another path or remove it")
    if not scene.platelet.is_rigid and scene.platelet.shape != "graphene":
        raise ParameterError(f"platelet.rigidity = {scene.platelet.rigidity:g} needs shape 'graphene' "
                             f"(a slender region to bend); got {scene.platelet.shape!r}")
    scene, accuracy = resolve_discretization(scene, tabulated=scene.numerics.quasi_static == "tabulated")
    if resume:
        check_same_scene(path, scene)
    system, y0, described = _prepare(scene, progress)
    phi0 = scene.run.phi0
    if scene.physical is not None:  # the inputs in physical units and what they resolved to
        accuracy = {**accuracy, "physical": json.dumps(scene.physical.record())}
    attributes = {"scene_toml": scene_to_toml(scene), **versions(), **accuracy,
                  **{k: v for k, v in described.items() if not k.startswith("_")}}
    state = _RunState(t=0.0, y=y0, level=phi0)
    grid, table = described.get("_grid"), described.get("_table")
    if resume:
        writer = TrajectoryWriter.resume(path)
        saved = writer.saved_state()
        state = _resumed_state(system, saved, phi0)
        state.jumps = json.loads(writer.attribute("branch_jumps", "[]"))
        start -= saved.wall_time_s
        resumed_at = json.loads(writer.attribute("resumed_at", "[]")) + [saved.t]
        writer.set_attributes({**{key: None for key in OUTCOME_ATTRIBUTES}, "outcome": "running",
                               "message": f"run in progress (resumed at t = {saved.t:g})",
                               "scene_toml": attributes["scene_toml"], "resumed_at": json.dumps(resumed_at)})
    else:
        writer = TrajectoryWriter(path, attributes, beam_s=None if grid is None else np.asarray(grid.s))
    with writer, terminate_as_interrupt():
        if not resume:
            _, omega0, diagnostics0 = _observe(system, y0)
            writer.append_steps(np.array([0.0]), np.array([phi0]), np.array([float(omega0)]))
            _append_shapes(writer, system, grid, np.array([phi0]),
                           *jax.tree_util.tree_map(lambda leaf: np.asarray(leaf)[None], (y0, diagnostics0)))
            if table is not None:
                writer.write_table(table.angles, table.omega, table.theta, table.deflection)
        writer.commit()

        def finish(outcome: dict) -> None:
            if state.jumps:  # labelled wherever the run ends: outcome message, warnings, the list
                outcome = {**outcome, "branch_jumps": json.dumps(state.jumps),
                           "warnings": json.dumps(json.loads(attributes["warnings"])
                                                  + [_jump_warning(state.jumps)]),
                           "message": f"{outcome['message']}; {len(state.jumps)} branch jump(s) of the "
                                      "quasi-static shape (see warnings and branch_jumps)"}
            writer.set_attributes({**outcome, **_statistics(state), "time_error_estimate": state.time_error,
                                   "next_step": state.dt, "wall_time_s": time.perf_counter() - start})

        try:
            outcome = _integrate(system, scene, writer, state, progress, grid)
        except KeyboardInterrupt as error:
            finish({"outcome": "interrupted", "message": f"{interruption_name(error)} at t = {state.t:g}",
                    **_revolutions_summary(state)})
            raise
        except Exception as error:
            finish({"outcome": "failed", "message": f"{type(error).__name__} at t = {state.t:g}: {error}",
                    **_revolutions_summary(state)})
            raise
        finish(outcome)
    return read_trajectory(path)


def _resumed_state(system: System, saved: SavedState, phi0: float) -> _RunState:
    """The run state at the file's last committed row (:func:`integrators.resume.resumed_position`)."""
    level, offset, phi = resumed_position(saved, phi0)
    y = FlexibleState(_scalar(phi), jnp.asarray(saved.theta)) if system.flexible else _scalar(phi)
    return _RunState(t=saved.t, y=y, level=level, half_turns=list(saved.half_turn_times),
                     half_turn_errors=list(saved.half_turn_time_error), time_error=saved.time_error,
                     steps=saved.steps, offset=offset,
                     dt=INITIAL_STEP if saved.next_step is None else saved.next_step)
