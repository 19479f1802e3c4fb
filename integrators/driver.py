"""``simulate``: the diffrax driver for a platelet's orientation phi(t), dphi/dt = Omega(phi).

Phases, each in a module of its own: prepare (:mod:`integrators.preparation`: assemble and factor the
body once, the system to integrate), integrate (:mod:`integrators.loop`, segment after segment,
:mod:`integrators.segment`, their rows observed, checked and written by :mod:`integrators.rows`,
branch jumps of a flexible shape flagged by :mod:`integrators.branch_jumps`), classify and finish the
file (here); a run continued from its file is checked and positioned by :mod:`integrators.resume`.
The run advances in segments that end at the next time chunk (so the file and the progress bar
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
``System.segment_steps`` steps (:mod:`integrators.system`) (a fixed, static size, so the step buffers stay small and one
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
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from dynplate.core.platelet import require_float64
from dynplate.core.scene import Scene, scene_to_toml
from dynplate.core.validation import ParameterError
from dynplate.dynamics.scene_discretization import resolve_discretization
from dynplate.dynamics.vector_field import (
    FlexibleState,
)
from dynplate.io.trajectory import Trajectory, read_trajectory
from dynplate.io.trajectory_file import OUTCOME_ATTRIBUTES, SavedState, TrajectoryWriter
from dynplate.runtime.signals import interruption_name, terminate_as_interrupt
from dynplate.runtime.versions import versions
from integrators.branch_jumps import jump_warning
from integrators.loop import RunState, integrate, revolutions_so_far, statistics
from integrators.preparation import prepare
from integrators.resume import check_resumable, check_same_scene, resumed_position
from integrators.rows import append_shapes
from integrators.segment import INITIAL_STEP
from integrators.system import Progress, System, observe, scalar


def simulate(scene: Scene, path: str | Path, *, progress: Progress | None = None, resume: bool = False) -> Trajectory:
    """Integrate the scene's platelet from phi0, writing the trajectory to ``path`` (HDF5) as it goes.

    Returns the :class:`~dynplate.io.trajectory.Trajectory` read back from the finished file. Raises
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
        raise ParameterError(
            f"platelet.rigidity = {scene.platelet.rigidity:g} needs shape 'graphene' "
            f"(a slender region to bend); got {scene.platelet.shape!r}"
        )
    scene, accuracy = resolve_discretization(scene, tabulated=scene.numerics.quasi_static == "tabulated")
    if resume:
        check_same_scene(path, scene)
    system, y0, described = prepare(scene, progress)
    phi0 = scene.run.phi0
    if scene.physical is not None:  # the inputs in physical units and what they resolved to
        accuracy = {**accuracy, "physical": json.dumps(scene.physical.record())}
    attributes = {
        "scene_toml": scene_to_toml(scene),
        **versions(),
        **accuracy,
        **{k: v for k, v in described.items() if not k.startswith("_")},
    }
    state = RunState(t=0.0, y=y0, level=phi0)
    grid, table = described.get("_grid"), described.get("_table")
    if resume:
        writer = TrajectoryWriter.resume(path)
        saved = writer.saved_state()
        state = _resumed_state(system, saved, phi0)
        state.jumps = json.loads(writer.attribute("branch_jumps", "[]"))
        start -= saved.wall_time_s
        resumed_at = json.loads(writer.attribute("resumed_at", "[]")) + [saved.t]
        writer.set_attributes(
            {
                **{key: None for key in OUTCOME_ATTRIBUTES},
                "outcome": "running",
                "message": f"run in progress (resumed at t = {saved.t:g})",
                "scene_toml": attributes["scene_toml"],
                "resumed_at": json.dumps(resumed_at),
            }
        )
    else:
        writer = TrajectoryWriter(path, attributes, beam_s=None if grid is None else np.asarray(grid.s))
    with writer, terminate_as_interrupt():
        if not resume:
            _, omega0, diagnostics0 = observe(system, y0)
            writer.append_steps(np.array([0.0]), np.array([phi0]), np.array([float(omega0)]))
            append_shapes(
                writer,
                system,
                grid,
                np.array([phi0]),
                *jax.tree_util.tree_map(lambda leaf: np.asarray(leaf)[None], (y0, diagnostics0)),
            )
            if table is not None:
                writer.write_table(table.angles, table.omega, table.theta, table.deflection)
        writer.commit()

        def finish(outcome: dict) -> None:
            if state.jumps:  # labelled wherever the run ends: outcome message, warnings, the list
                outcome = {
                    **outcome,
                    "branch_jumps": json.dumps(state.jumps),
                    "warnings": json.dumps(json.loads(attributes["warnings"]) + [jump_warning(state.jumps)]),
                    "message": f"{outcome['message']}; {len(state.jumps)} branch jump(s) of the "
                    "quasi-static shape (see warnings and branch_jumps)",
                }
            writer.set_attributes(
                {
                    **outcome,
                    **statistics(state),
                    "time_error_estimate": state.time_error,
                    "next_step": state.dt,
                    "wall_time_s": time.perf_counter() - start,
                }
            )

        try:
            outcome = integrate(system, scene, writer, state, progress, grid)
        except KeyboardInterrupt as error:
            finish(
                {
                    "outcome": "interrupted",
                    "message": f"{interruption_name(error)} at t = {state.t:g}",
                    **revolutions_so_far(state),
                }
            )
            raise
        except Exception as error:
            finish(
                {
                    "outcome": "failed",
                    "message": f"{type(error).__name__} at t = {state.t:g}: {error}",
                    **revolutions_so_far(state),
                }
            )
            raise
        finish(outcome)
    return read_trajectory(path)


def _resumed_state(system: System, saved: SavedState, phi0: float) -> RunState:
    """The run state at the file's last committed row (:func:`integrators.resume.resumed_position`)."""
    level, offset, phi = resumed_position(saved, phi0)
    y = FlexibleState(scalar(phi), jnp.asarray(saved.theta)) if system.flexible else scalar(phi)
    return RunState(
        t=saved.t,
        y=y,
        level=level,
        half_turns=list(saved.half_turn_times),
        half_turn_errors=list(saved.half_turn_time_error),
        time_error=saved.time_error,
        steps=saved.steps,
        offset=offset,
        dt=INITIAL_STEP if saved.next_step is None else saved.next_step,
    )
