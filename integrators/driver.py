"""``simulate``: the diffrax driver for a platelet's orientation phi(t), dphi/dt = Omega(phi).

Phases: prepare (assemble and factor the body once), integrate (segments), classify and finish the
file. The run advances in segments that end at the next time chunk (so the file and the progress bar
follow the run) or at an event, each a fresh ``diffeqsolve`` continued from where the last one ended:

- half-turn crossing: phi reaches the last crossing level -+ pi (continuous events located by a Newton
  root find on the dense solution); the crossing time is recorded and the level moves on;
- steady state: |Omega| < steady_tolerance (a boolean event); the root is confirmed stable when
  dOmega/dphi < 0 there (computed by forward-mode differentiation of the right-hand side).

Outcomes: ``aligned`` (with phi_c), ``tumbling`` (with the full-revolution period, after
``max_revolutions`` turns or at t_end with at least one), ``incomplete`` (t_end without a verdict),
``failed`` (solver failure or step budget exhausted, with diffrax's message) and ``interrupted``.
"""

import importlib.metadata
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import diffrax
import equinox as eqx
import h5py
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

import dynplate
from dynplate.hdf5 import Trajectory, TrajectoryWriter, read_trajectory
from dynplate.platelet import require_float64
from dynplate.rigid import assemble_rigid_body
from dynplate.scene import Scene, scene_to_toml
from dynplate.validation import ParameterError
from dynplate.vector_field import RigidField, rigid_field, rigid_rhs

Progress = Callable[[float, str], None]
ROOT_TOLERANCE = 1e-13


class SegmentResult(eqx.Module):
    ts: jax.Array
    phis: jax.Array
    omegas: jax.Array
    result: diffrax.RESULTS
    crossed_down: jax.Array
    crossed_up: jax.Array
    steady: jax.Array
    num_steps: jax.Array
    num_accepted_steps: jax.Array
    num_rejected_steps: jax.Array


@eqx.filter_jit
def _segment(field_: RigidField, t0, t1, phi0, level_down, level_up, steady_tolerance, rtol, atol,
             max_steps: int) -> SegmentResult:
    """One diffeqsolve from (t0, phi0) to t1 or to the first event."""
    def crossing_down(t, y, args, **kwargs):
        return y - level_down

    def crossing_up(t, y, args, **kwargs):
        return y - level_up

    def steady(t, y, args, **kwargs):
        return jnp.abs(rigid_rhs(t, y, args)) < steady_tolerance

    event = diffrax.Event((crossing_down, crossing_up, steady),
                          optx.Newton(rtol=ROOT_TOLERANCE, atol=ROOT_TOLERANCE))
    solution = diffrax.diffeqsolve(
        diffrax.ODETerm(rigid_rhs), diffrax.Tsit5(), t0, t1, None, phi0, args=field_,
        saveat=diffrax.SaveAt(steps=True, fn=lambda t, y, args: (y, rigid_rhs(t, y, args))),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol, pcoeff=0.3, icoeff=0.4),
        event=event, max_steps=max_steps, throw=False,
    )
    # Omega is saved with each step (SaveAt fn), so it is computed only for real steps; the rows past
    # the last step are padding (inf) that the caller drops (STYLE.md, known traps).
    phis, omegas = solution.ys
    down, up, steady_hit = solution.event_mask
    return SegmentResult(solution.ts, phis, omegas, solution.result,
                         down, up, steady_hit, solution.stats["num_steps"],
                         solution.stats["num_accepted_steps"], solution.stats["num_rejected_steps"])


@eqx.filter_jit
def _slope(field_: RigidField, phi) -> jax.Array:
    """dOmega/dphi at phi."""
    return jax.jvp(lambda y: rigid_rhs(0.0, y, field_), (phi,), (jnp.ones_like(phi),))[1]


@dataclass
class _RunState:
    t: float
    phi: float
    level: float
    half_turns: list[float] = field(default_factory=list)
    steps: int = 0
    accepted: int = 0
    rejected: int = 0
    segments: int = 0


def _versions() -> dict:
    return {"dynplate_version": dynplate.__version__, "jax_version": jax.__version__,
            "diffrax_version": importlib.metadata.version("diffrax"),
            "h5py_version": h5py.__version__}


def _prepare(scene: Scene) -> tuple[RigidField, float]:
    if not scene.platelet.is_rigid:
        raise ParameterError(f"platelet.rigidity = {scene.platelet.rigidity:g}: flexible platelets are not "
                             "simulated yet; use rigidity = \"inf\"")
    platelet = scene.platelet.platelet()
    body = assemble_rigid_body(platelet, scene.numerics.discretization())
    factorization = body.factor(platelet.slip_length)
    field_ = rigid_field(body.surface, factorization)
    bretherton = 1.0 + 2.0 * float(rigid_rhs(0.0, jnp.asarray(0.0), field_))
    return field_, bretherton


def _wrap_angle(phi: float) -> float:
    """phi modulo pi into [-pi/2, pi/2) (an orientation: the body is symmetric under phi -> phi + pi)."""
    return (phi + math.pi / 2) % math.pi - math.pi / 2


def _tumbling_summary(state: _RunState) -> dict:
    full_turn_times = [0.0] + state.half_turns[1::2]
    periods = np.diff(full_turn_times)
    return {"period": float(periods.mean()), "period_spread": float(np.ptp(periods)),
            "revolutions": int(periods.size)}


def _integrate(field_: RigidField, scene: Scene, writer: TrajectoryWriter, state: _RunState,
               progress: Progress | None) -> dict:
    """The segment loop. Returns the outcome attributes."""
    run, numerics = scene.run, scene.numerics
    chunk = run.t_end / numerics.chunks
    args = dict(steady_tolerance=jnp.asarray(run.steady_tolerance), rtol=jnp.asarray(numerics.rtol),
                atol=jnp.asarray(numerics.atol))
    while True:
        boundary = min(run.t_end, (math.floor(state.t / chunk + 1e-9) + 1) * chunk)
        budget = numerics.max_steps - state.steps
        if budget <= 0:
            return {"outcome": "failed", "message": f"step budget numerics.max_steps = "
                    f"{numerics.max_steps} exhausted at t = {state.t:g}"}
        segment = _segment(field_, jnp.asarray(state.t), jnp.asarray(boundary), jnp.asarray(state.phi),
                           jnp.asarray(state.level - math.pi), jnp.asarray(state.level + math.pi),
                           max_steps=numerics.max_steps, **args)
        finite = np.isfinite(np.asarray(segment.ts))
        ts, phis = np.asarray(segment.ts)[finite], np.asarray(segment.phis)[finite]
        writer.append_steps(ts, phis, np.asarray(segment.omegas)[finite])
        state.segments += 1
        state.steps += int(segment.num_steps)
        state.accepted += int(segment.num_accepted_steps)
        state.rejected += int(segment.num_rejected_steps)
        result = segment.result
        if result != diffrax.RESULTS.successful and result != diffrax.RESULTS.event_occurred:
            return {"outcome": "failed", "message": f"diffrax stopped at t = {state.t:g}: "
                    f"{diffrax.RESULTS[result]} (numerics.max_steps = {numerics.max_steps})"}
        if ts.size:
            state.t, state.phi = float(ts[-1]), float(phis[-1])
        if bool(segment.crossed_down) or bool(segment.crossed_up):
            state.level += -math.pi if bool(segment.crossed_down) else math.pi
            state.phi = state.level  # exactly on the level (the root find put it there)
            state.half_turns.append(state.t)
            writer.append_half_turn(state.t)
            if len(state.half_turns) >= 2 * run.max_revolutions:
                return {"outcome": "tumbling", "message": f"{run.max_revolutions} full revolutions",
                        **_tumbling_summary(state)}
        elif bool(segment.steady):
            slope = float(_slope(field_, jnp.asarray(state.phi)))
            if slope < 0:
                return {"outcome": "aligned", "phi_c": _wrap_angle(state.phi), "omega_slope": slope,
                        "revolutions": len(state.half_turns) // 2,
                        "message": f"|Omega| < {run.steady_tolerance:g} at a stable root "
                                   f"(dOmega/dphi = {slope:.3g})"}
            return {"outcome": "incomplete", "revolutions": len(state.half_turns) // 2,
                    "message": f"stopped at an unstable fixed point phi = {state.phi:.6g} "
                               f"(dOmega/dphi = {slope:.3g} >= 0)"}
        if progress is not None:
            progress(state.t / run.t_end, f"t = {state.t:.4g}, half turns = {len(state.half_turns)}")
        if state.t >= run.t_end * (1 - 1e-12):
            if len(state.half_turns) >= 2:
                return {"outcome": "tumbling", "message": f"t_end reached after "
                        f"{len(state.half_turns) // 2} full revolutions", **_tumbling_summary(state)}
            return {"outcome": "incomplete", "revolutions": 0,
                    "message": f"t_end = {run.t_end:g} reached with neither a steady state nor a full "
                               "revolution; increase run.t_end"}


def simulate(scene: Scene, path: str | Path, *, progress: Progress | None = None) -> Trajectory:
    """Integrate the scene's platelet from phi0, writing the trajectory to ``path`` (HDF5) as it goes.

    Returns the :class:`~dynplate.hdf5.Trajectory` read back from the finished file. Raises
    :class:`~dynplate.validation.ParameterError` for a scene it cannot run, before any work, and
    ``FileExistsError`` if ``path`` exists. An exception during the run (or Ctrl-C) is re-raised after
    the file records outcome ``failed`` (or ``interrupted``) with every step so far.
    """
    start = time.perf_counter()
    require_float64()
    path = Path(path)
    if path.exists():
        raise FileExistsError(f"output file {str(path)!r} exists; choose another path or remove it")
    field_, bretherton = _prepare(scene)
    phi0 = scene.run.phi0
    attributes = {"scene_toml": scene_to_toml(scene), "bretherton": bretherton, **_versions()}
    state = _RunState(t=0.0, phi=phi0, level=phi0)
    with TrajectoryWriter(path, attributes) as writer:
        omega0 = float(rigid_rhs(0.0, jnp.asarray(phi0), field_))
        writer.append_steps(np.array([0.0]), np.array([phi0]), np.array([omega0]))

        def finish(outcome: dict) -> None:
            writer.set_attributes({**outcome, "num_steps": state.steps,
                                   "num_accepted_steps": state.accepted,
                                   "num_rejected_steps": state.rejected, "segments": state.segments,
                                   "wall_time_s": time.perf_counter() - start})

        try:
            outcome = _integrate(field_, scene, writer, state, progress)
        except KeyboardInterrupt:
            finish({"outcome": "interrupted", "message": f"interrupted at t = {state.t:g}",
                    "revolutions": len(state.half_turns) // 2})
            raise
        except Exception as error:
            finish({"outcome": "failed", "message": f"{type(error).__name__} at t = {state.t:g}: {error}",
                    "revolutions": len(state.half_turns) // 2})
            raise
        finish(outcome)
    return read_trajectory(path)
