"""``simulate`` in the dynamic shape mode: the shape c(t) (:mod:`dynplate.coupled.dynamic_shape`)
integrated by diffrax's Kvaerno5 (an implicit, L-stable, adaptive ESDIRK method: the bending term is
stiff, its fastest rate ~ B (pi a / ds)^3 / 4, so explicit steps are not an option), with the
Jacobian of :func:`~dynplate.coupled.dynamic_shape.stepped_shape_rates`.

The run advances in chunks (``numerics.chunks`` over ``run.t_end``), each one ``diffeqsolve`` from where
the last ended, carrying the step size, with ``SAVES_PER_CHUNK`` saved states; one compiled program
serves every chunk. Each saved state is observed (:func:`~dynplate.coupled.shape_observation.observe_shape`),
checked (finite, quadrature resolved) and appended to the file, which is committed as it goes
(:mod:`dynplate.io.shape_file`), so a failed or interrupted run keeps every chunk it completed.

Outcomes: ``aligned`` (the shape and the orientation at rest: max |dc/dt| below
``run.steady_tolerance``), ``tumbling`` (``run.max_revolutions`` full turns, or at least one by t_end;
the period is the mean full-turn time between the half-turn crossings, located by cubic Hermite
interpolation of the saved phi and Omega; its error estimate the time shifts of phi's step errors summed
to the last full turn, :mod:`integrators.shape_controller`, over the turns), ``incomplete`` (t_end
without a verdict), ``failed`` (the solver failed, the step budget ``numerics.max_steps`` ran out, a
value was not finite, or the bent surface left the quadrature's resolution) and ``interrupted`` (Ctrl-C
or SIGTERM).
"""

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from dynplate.core.scene import Scene, scene_to_toml
from dynplate.core.validation import ParameterError
from dynplate.coupled.dynamic_shape import dynamic_body, stepped_shape_rates
from dynplate.coupled.shape_observation import observe_shape, seed_coefficients, shape_sampler
from dynplate.coupled.slaved_shape import slaved_shape
from dynplate.geometry.body import rigid_surface
from dynplate.geometry.panels import enclosed_area
from dynplate.geometry.shapes import build_shape
from dynplate.io.shape_file import ShapeWriter, read_shape_run
from dynplate.runtime.signals import interruption_name, terminate_as_interrupt
from dynplate.runtime.versions import versions
from dynplate.stokes.assembly import FAR_FIELD_MARGIN
from integrators.resume import check_resumable, check_same_scene
from integrators.shape_controller import ShapeStepController

SAVES_PER_CHUNK = 20
INITIAL_STEP = 1e-3


@dataclass
class ShapeRunSummary:
    """What a dynamic-shape run reports (``to_dict``: what ``simulate`` prints)."""

    outcome: str
    message: str
    t_final: float
    saved: int
    revolutions: int
    period: float | None
    period_error_estimate: float | None
    phi_final: float
    deflection_final: float
    steps: int
    rejected_steps: int
    wall_time_s: float

    def to_dict(self) -> dict:
        return {**self.__dict__, "shape_dynamics": "dynamic"}


@eqx.filter_jit
def _chunk(body, sampler, y0, t0, t1, dt0, slip_length, rigidity, time_error, rtol, atol, max_steps):
    """One chunk: diffeqsolve from t0 to t1 (Kvaerno5, PID on rtol/atol summing the time shifts of
    phi's step errors from ``time_error`` on, :mod:`integrators.shape_controller`), its states at
    SAVES_PER_CHUNK equally spaced times after t0, each observed, and the time error at t1."""
    term = diffrax.ODETerm(lambda t, y, args: stepped_shape_rates(body, y, args[0], args[1]))
    # the last save is t1 itself (the fraction's rounding may not land on it)
    fractions = jnp.arange(1, SAVES_PER_CHUNK, dtype=float) / SAVES_PER_CHUNK
    ts = jnp.concatenate([jnp.minimum(t0 + (t1 - t0) * fractions, t1), t1[None]])
    solution = diffrax.diffeqsolve(
        term,
        diffrax.Kvaerno5(),
        t0,
        t1,
        dt0,
        y0,
        args=(slip_length, rigidity),
        saveat=diffrax.SaveAt(ts=ts, controller_state=True),
        stepsize_controller=ShapeStepController(
            diffrax.PIDController(rtol=rtol, atol=atol), jnp.asarray(body.span.centre), time_error
        ),
        max_steps=max_steps,
        throw=False,
    )
    rows = jax.vmap(lambda c: observe_shape(body, sampler, c, slip_length, rigidity))(solution.ys)
    ok = solution.result == diffrax.RESULTS.successful
    return ts, solution.ys, rows, ok, solution.stats, solution.controller_state.time_error


@eqx.filter_jit
def _observe(body, sampler, c, slip_length, rigidity):
    return observe_shape(body, sampler, c, slip_length, rigidity)


def shape_atol(numerics) -> float:
    """The absolute tolerance on the shape's coefficients (radians of tangent angle): numerics.atol, but
    not below numerics.rtol. The high Chebyshev modes are small (their size falls with k), so an
    absolute tolerance far below the relative one asks each of them for more digits than the shape
    has, and the steps shrink to resolve rounding (a tumbling run took 12x the steps at atol 1e-9 as
    at 1e-6 for rtol 1e-6, to the same phi within 6e-8)."""
    return max(numerics.atol, numerics.rtol)


def _check_scene(scene: Scene) -> None:
    if scene.model.shape_dynamics != "dynamic":
        raise ParameterError('simulate_shape: the scene is not in model.shape_dynamics = "dynamic"')
    if scene.numerics.tolerance is not None and not scene.numerics.explicit_discretization:
        raise ParameterError(
            f"numerics.tolerance = {scene.numerics.tolerance:g}: the dynamic shape mode has no accuracy "
            "selection yet; give numerics.resolution, joint_levels and nodes_per_panel (or the defaults)"
        )


def half_turn_crossings(t: np.ndarray, phi: np.ndarray, omega: np.ndarray, phi0: float) -> list[float]:
    """Times at which phi crosses phi0 - k pi (k = 1, 2, ... in the direction it turns), by cubic
    Hermite interpolation of the saved phi and Omega = dphi/dt on the interval that brackets each."""
    if t.size < 2:
        return []
    direction = -1.0 if phi[-1] < phi0 else 1.0
    turned = direction * (phi - phi0) / math.pi  # increasing for a tumbling run
    times = []
    for k in range(1, int(np.floor(np.max(turned))) + 1):
        index = int(np.argmax(turned >= k))
        if index == 0:
            continue
        t_a, t_b = t[index - 1], t[index]
        h = t_b - t_a
        p_a, p_b = turned[index - 1] - k, turned[index] - k
        m_a, m_b = direction * omega[index - 1] * h / math.pi, direction * omega[index] * h / math.pi
        low, high = 0.0, 1.0
        for _ in range(60):  # bisection on the monotone bracket of the Hermite cubic
            u = 0.5 * (low + high)
            value = (
                (2 * u**3 - 3 * u**2 + 1) * p_a
                + (u**3 - 2 * u**2 + u) * m_a
                + (-2 * u**3 + 3 * u**2) * p_b
                + (u**3 - u**2) * m_b
            )
            low, high = (u, high) if value < 0 else (low, u)
        times.append(float(t_a + h * 0.5 * (low + high)))
    return times


@dataclass
class _Position:
    """Where a run stands: the last state c at time t, the next step, the steps and rejected steps,
    the time error, the wall seconds of the runs it resumes, the saved t, phi, Omega and time error
    (for the half turns and the period) and the times it was resumed at."""

    t: float
    c: jnp.ndarray
    dt: float
    steps: int
    rejected: int
    time_error: float
    earlier_wall: float
    deflection: float
    t_saved: list = field(default_factory=list)
    phi_saved: list = field(default_factory=list)
    omega_saved: list = field(default_factory=list)
    time_error_saved: list = field(default_factory=list)
    resumed_at: list = field(default_factory=list)

    def crossings(self, phi0: float) -> list[float]:
        return half_turn_crossings(np.array(self.t_saved), np.array(self.phi_saved), np.array(self.omega_saved), phi0)


def _resumed(path: Path) -> _Position:
    saved = read_shape_run(path)
    attributes = saved.attributes
    return _Position(
        t=float(saved["t"][-1]),
        c=jnp.asarray(saved["coefficients"][-1]),
        dt=float(attributes.get("next_step", INITIAL_STEP)),
        steps=int(attributes.get("steps", 0)),
        rejected=int(attributes.get("rejected_steps", 0)),
        time_error=float(saved["time_error"][-1]),
        earlier_wall=float(attributes.get("wall_time_s", 0.0)),
        deflection=float(saved["deflection"][-1, 0]),
        t_saved=list(saved["t"]),
        phi_saved=list(saved["phi"]),
        omega_saved=list(saved["omega"]),
        time_error_saved=list(saved["time_error"]),
        resumed_at=[*json.loads(str(attributes.get("resumed_at", "[]"))), float(saved["t"][-1])],
    )


def _started(c, first: dict) -> _Position:
    return _Position(
        t=0.0,
        c=c,
        dt=INITIAL_STEP,
        steps=0,
        rejected=0,
        time_error=0.0,
        earlier_wall=0.0,
        deflection=float(first["deflection"][0]),
        t_saved=[0.0],
        phi_saved=[float(first["phi"])],
        omega_saved=[float(first["omega"])],
        time_error_saved=[0.0],
    )


def _initial_state(body, run, slip_length: float, rigidity: float) -> np.ndarray:
    """The run's first state: the straight plate at phi0 or, with ``run.initial_shape = "quasi_static"``,
    the quasi-static shape there (:func:`~dynplate.coupled.slaved_shape.slaved_shape`), the seed's
    deflection added. A quasi-static shape that does not exist at phi0 is refused before any work."""
    if run.initial_shape == "straight":
        return seed_coefficients(body.span, run.phi0, run.perturbation_mode, run.perturbation_amplitude)
    start = slaved_shape(body, run.phi0, slip_length, rigidity)
    if not start.converged:
        raise ParameterError(
            f'run.initial_shape = "quasi_static": no quasi-static shape found at run.phi0 = {run.phi0:g} '
            f'({start.message}); start "straight" or from another phi0'
        )
    return start.coefficients + seed_coefficients(body.span, 0.0, run.perturbation_mode, run.perturbation_amplitude)


def simulate_shape(scene: Scene, path: str | Path, *, progress=None, resume: bool = False) -> ShapeRunSummary:
    """Integrate the scene's platelet in the dynamic shape mode into the new file ``path``, or with
    ``resume`` continue the run in ``path`` from its last saved state (the scene the file's, but for
    :data:`integrators.resume.RESUMABLE_CHANGES`; the time error, the steps, the half turns and the
    next step size carried on, so it ends where an uninterrupted run would)."""
    start = time.perf_counter()
    _check_scene(scene)
    path = Path(path)
    if resume:
        check_resumable(path, scene)
        check_same_scene(path, scene)
    elif path.exists():
        raise FileExistsError(f"output file {str(path)!r} exists; choose another path or remove it")
    platelet, run, numerics = scene.platelet, scene.run, scene.numerics
    shape = build_shape(platelet.platelet(), numerics.discretization())
    body = dynamic_body(shape, scene.flow.weights(), slip=platelet.platelet().has_slip, modes=numerics.shape_modes)
    sampler = shape_sampler(body.span, shape)
    slip, rigidity = jnp.asarray(platelet.slip_length), jnp.asarray(platelet.rigidity)
    if resume:
        at = _resumed(path)
        writer = ShapeWriter.resume(path)
        writer.set_attributes(
            {
                "scene_toml": scene_to_toml(scene),
                "outcome": "running",
                "message": f"run in progress (resumed at t = {at.t:g})",
                "resumed_at": json.dumps(at.resumed_at),
            }
        )
        writer.committed.commit()
    else:
        c = jnp.asarray(_initial_state(body, run, float(platelet.slip_length), float(platelet.rigidity)))
        first = jax.tree_util.tree_map(np.asarray, _observe(body, sampler, c, slip, rigidity))
        first["time_error"] = np.zeros(())
        at = _started(c, first)
        writer = ShapeWriter(path, _attributes(scene, shape), sampler, numerics.shape_modes)
        writer.append(np.array([0.0]), {key: np.asarray(value)[None] for key, value in first.items()})
    chunk_length = run.t_end / numerics.chunks
    outcome, message = "incomplete", f"t_end = {run.t_end:g} reached without a verdict"
    try:
        with terminate_as_interrupt():
            while at.t < run.t_end * (1 - 1e-12):
                t1 = min(at.t + chunk_length, run.t_end)
                ts, ys, rows, ok, stats, chunk_time_error = _chunk(
                    body,
                    sampler,
                    at.c,
                    jnp.asarray(at.t),
                    jnp.asarray(t1),
                    jnp.asarray(at.dt),
                    slip,
                    rigidity,
                    jnp.asarray(at.time_error),
                    numerics.rtol,
                    shape_atol(numerics),
                    numerics.max_steps,
                )
                rows = jax.tree_util.tree_map(np.asarray, rows)
                # the chunk's saves carry its end's time error (the sum only grows: an upper bound)
                rows["time_error"] = np.full(SAVES_PER_CHUNK, float(chunk_time_error))
                at.steps += int(stats["num_accepted_steps"])
                at.rejected += int(stats["num_rejected_steps"])
                ts = np.asarray(ts)
                good = np.all(np.isfinite(np.asarray(ys)), axis=1) & np.isfinite(rows["power_residual"])
                good &= rows["margin"] >= FAR_FIELD_MARGIN
                keep = int(np.argmin(good)) if not np.all(good) else ts.size
                if not bool(ok):
                    keep = 0  # the solver stopped inside the chunk: its saves past the stop are not states
                next_step = (t1 - at.t) / max(int(stats["num_accepted_steps"]), 1)  # the chunk's mean step
                # committed with the states: what a resumed run carries on from
                writer.set_attributes(
                    {
                        "steps": at.steps,
                        "rejected_steps": at.rejected,
                        "wall_time_s": _wall(start, at.earlier_wall),
                        "next_step": next_step,
                    }
                )
                writer.append(ts[:keep], {key: value[:keep] for key, value in rows.items()})
                at.t_saved += list(ts[:keep])
                at.phi_saved += list(rows["phi"][:keep])
                at.omega_saved += list(rows["omega"][:keep])
                at.time_error_saved += list(rows["time_error"][:keep])
                if keep < ts.size:
                    outcome, message = "failed", _failure(ok, stats, numerics, rows, ts, keep, at.t_saved[-1])
                    break
                at.c, at.time_error, at.dt, at.t = ys[-1], float(chunk_time_error), next_step, t1
                at.deflection = float(rows["deflection"][-1, 0])
                if at.steps + at.rejected >= numerics.max_steps:
                    outcome = "failed"
                    message = f"the step budget numerics.max_steps = {numerics.max_steps} is spent at t = {at.t:g}"
                    break
                crossings = at.crossings(run.phi0)
                if progress is not None:
                    progress(
                        at.t / run.t_end,
                        f"t = {at.t:.4g}, half turns {len(crossings)}, n0(-1) = {rows['deflection'][-1, 0]:.3g}",
                    )
                if rows["shape_rate"][-1] < run.steady_tolerance and abs(rows["omega"][-1]) < run.steady_tolerance:
                    outcome, message = "aligned", f"at rest: |dc/dt| and |Omega| below {run.steady_tolerance:g}"
                    break
                if len(crossings) >= 2 * run.max_revolutions:
                    outcome, message = "tumbling", f"{run.max_revolutions} revolutions"
                    break
    except BaseException as error:
        interrupted = isinstance(error, KeyboardInterrupt)
        writer.finish(
            {
                "outcome": "interrupted" if interrupted else "failed",
                "message": f"{interruption_name(error)} at t = {at.t:g}"
                if interrupted
                else f"{type(error).__name__}: {error}",
            }
        )
        raise
    crossings = at.crossings(run.phi0)
    revolutions = len(crossings) // 2
    if outcome == "incomplete" and revolutions >= 1:
        outcome, message = "tumbling", f"t_end reached after {revolutions} revolutions"
    # a run that starts on a crossing level (phi(0) = phi0: a straight or C-seeded start) counts from t = 0
    levels = [0.0, *crossings] if abs(at.phi_saved[0] - run.phi0) < 1e-12 else crossings
    period = 2.0 * (levels[-1] - levels[0]) / (len(levels) - 1) if len(levels) >= 3 else None
    period_error = None
    if period is not None:  # the shifts summed up to the last level (the first save at or after it)
        last = min(int(np.searchsorted(np.array(at.t_saved), levels[-1])), len(at.t_saved) - 1)
        period_error = 2.0 * at.time_error_saved[last] / (len(levels) - 1)
    wall = _wall(start, at.earlier_wall)
    summary = ShapeRunSummary(
        outcome=outcome,
        message=message,
        t_final=float(at.t_saved[-1]),
        saved=len(at.t_saved),
        revolutions=revolutions,
        period=period,
        period_error_estimate=period_error,
        phi_final=float(at.phi_saved[-1]),
        deflection_final=at.deflection,
        steps=at.steps,
        rejected_steps=at.rejected,
        wall_time_s=wall,
    )
    writer.finish(
        {
            "outcome": outcome,
            "message": message,
            "revolutions": revolutions,
            "period": period if period is not None else float("nan"),
            "period_error_estimate": period_error if period_error is not None else float("nan"),
            "half_turn_times": json.dumps(crossings),
            "turn_levels": json.dumps(levels),
            "steps": at.steps,
            "rejected_steps": at.rejected,
            "wall_time_s": wall,
        }
    )
    return summary


def _failure(ok, stats, numerics, rows: dict, ts: np.ndarray, keep: int, t_last: float) -> str:
    """Why a chunk's states stop at ``keep``: the solver stopped, the quadrature lost the bent surface,
    or a value was not finite."""
    if not bool(ok):
        return f"the solver stopped after t = {t_last:g}: {_solver_message(stats, numerics)}"
    if rows["margin"][keep] < FAR_FIELD_MARGIN:
        return (
            f"at t = {ts[keep]:g} the bent surface brings panels closer than the quadrature resolves: "
            "refine numerics.resolution"
        )
    return f"a non-finite state at t = {ts[keep]:g}"


def _attributes(scene: Scene, shape) -> dict:
    """The new run file's attributes: the scene, the versions, the seed and the numerics."""
    run, numerics = scene.run, scene.numerics
    return {
        "scene_toml": scene_to_toml(scene),
        **versions(),
        "shape_dynamics": "dynamic",
        "perturbation_mode": run.perturbation_mode or "none",
        "perturbation_amplitude": run.perturbation_amplitude if run.perturbation_mode else 0.0,
        "initial_shape": run.initial_shape,
        "surface_nodes": shape.node_count,
        "shape_modes": numerics.shape_modes,
        "flow": json.dumps({"type": scene.flow.type, "rate": scene.flow.rate}),
        "shape_rtol": numerics.rtol,
        "shape_atol": shape_atol(numerics),
        "particle_area": _area(shape),
    }


def _wall(start: float, earlier: float) -> float:
    """Wall seconds of this process's run plus those of the runs it resumes."""
    return earlier + time.perf_counter() - start


def _area(shape) -> float:
    """The flat body's area, 1/2 closed integral of x . n dl: the bent body's too (each cross-section is
    carried rigidly, symmetric about its centreline point, so bending moves area but adds none)."""
    return float(enclosed_area(rigid_surface(shape)))


def _solver_message(stats, numerics) -> str:
    accepted, rejected = int(stats["num_accepted_steps"]), int(stats["num_rejected_steps"])
    return f"{accepted} steps, {rejected} rejected in the chunk (numerics.max_steps = {numerics.max_steps})"
