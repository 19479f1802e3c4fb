"""Orbits of a platelet found directly (no time integration), with the coupled quasi-static shape.

:func:`stable_state`: the root of Omega(phi), on the branch that starts at the rigid body. For a
rigid scene this is the rigid phi_c (B > 1). For a finite rigidity the branch is tracked by
pseudo-arclength continuation from rigidity 10 down to the scene's value (:mod:`dynplate.coupled.branch`;
paper Sec. III continues in rigidity too), on the coarse grid with the final state corrected on the
scene's (:mod:`dynplate.coupled.two_grid`): a state on another branch is never returned, and where the
branch folds before the requested rigidity the record says so, with the fold's rigidity (sigma_c),
phi_c and n0(-1).

:func:`flexible_critical_slip_length`: the slip at which Omega(phi = 0) = 0 with the quasi-static shape.

:func:`quasi_static_period`: the tumbling period T = 2 int_0^pi dphi / |Omega(phi)| (a full turn; the
body is symmetric under phi -> phi + pi) by the trapezoidal rule on a uniform grid of quasi-static
states, refined until its error estimate meets the requested tolerance (:mod:`dynplate.numerics.periodic`:
near the critical slip a fixed grid can be off by per cent), each state solved ten times tighter than
that tolerance (:func:`dynplate.dynamics.tabulation.sample_tolerance`; the samples' own error is the floor of
the estimate). It is what a trajectory of the same scene
must reproduce, at a fraction of the cost.
"""

import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from dynplate.core.accuracy import FLEXIBLE_LADDER, RIGID_LADDER, Refinement, discretization_fields, fixed_record, refine
from dynplate.stokes.rotation import CriticalSlip, critical_slip_length, rotation_rate
from dynplate.coupled.branch import BranchPoint, track_branch
from dynplate.stokes.bretherton import BrethertonLaw
from dynplate.coupled.coupled_health import coupled_health
from dynplate.coupled.coupling import CONTINUATION_START, CoupledProblem
from dynplate.core.limits import DEFAULT_PERIOD_TOLERANCE
from dynplate.core.model import BeamModel
from dynplate.core.platelet import Discretization, Platelet
from dynplate.numerics.periodic import periodic_mean
from dynplate.stokes.rigid_body import solve_flat_body
from dynplate.core.scene import Scene, with_discretization, with_tolerance
from dynplate.core.validation import ParameterError, check_integer, check_period_options, check_real
from dynplate.dynamics.tabulation import NoQuasiStaticState, QuasiStaticSampler, sample_tolerance
from dynplate.coupled.two_grid import coarse_problem, track_two_grid


def stable_state(scene: Scene, *, progress: Callable | None = None) -> dict:
    """phi_c, deflection n0(-1) and status of the scene's platelet, as a JSON-ready dict.

    With ``numerics.tolerance`` set (and no explicit discretisation), on the cheapest rung of the
    ladder (:mod:`dynplate.core.accuracy`) at which phi_c and n0(-1) are estimated to be within it
    (relative); the record then carries ``error_estimate``, the discretisation chosen and the rungs.
    The rungs share one coarse branch (:func:`dynplate.coupled.two_grid.track_two_grid`), the second rung's
    flat body and coupled map are prepared in the background while the first is solved, and the
    coupled health is that of the rung reported alone.
    """
    start = time.perf_counter()
    if not scene.numerics.refines:
        state = _equilibrium(_flat_start(scene), progress)
        return {**_with_health(state, scene), **_fixed(scene), "wall_time_s": time.perf_counter() - start}
    tolerance = scene.numerics.tolerance
    ladder, quantity = ((RIGID_LADDER, "critical_slip") if scene.platelet.is_rigid else
                        (FLEXIBLE_LADDER, "equilibrium"))
    coarse_tracks: dict = {}
    refinement = refine(lambda flat: _equilibrium(flat, progress, coarse_tracks),
                        lambda r: (r.record["phi_c"], r.record["deflection"]) if r.record["converged"] else None,
                        ladder, quantity, tolerance, scene.platelet.platelet().aspect_ratio,
                        prepare=lambda d: _flat_start(with_discretization(scene, d)))
    record = _with_health(refinement.result, scene)
    return {**record, **refinement.record(), "tolerance": tolerance,
            "converged": record["converged"] and refinement.converged,
            "wall_time_s": time.perf_counter() - start}


def _fixed(scene: Scene) -> dict:
    """The accuracy fields of a record computed on the scene's own discretisation."""
    numerics = scene.numerics
    return {**fixed_record(numerics.discretization(), numerics.explicit_discretization),
            "tolerance": numerics.tolerance}


@dataclass(frozen=True)
class _FlatStart:
    """A grid's starting point: the flat (rigid) body's Bretherton law and health and, for a flexible
    scene whose flat body aligns, the coupled problem (the coarse grid's map loaded, its own loading)."""

    scene: Scene
    law: BrethertonLaw
    health: dict
    problem: CoupledProblem | None


def _flat_start(scene: Scene) -> _FlatStart:
    """The flat body solved while, for a flexible scene, a background thread builds the coupled
    problems of the scene's grid and of the coarse grid and loads the coarse map (what the branch
    tracking needs first), then goes on to load the scene grid's map while the coarse branch is
    tracked (its corrections need it next). The problem is kept only where the flat body aligns."""
    coupled = fine_map = problem = None
    if not scene.platelet.is_rigid:
        background = ThreadPoolExecutor(max_workers=1)
        coupled = background.submit(_coupled_problem, scene)
        fine_map = background.submit(lambda: coupled.result().warm())  # queued behind it
        background.shutdown(wait=False)
    flat = solve_flat_body(scene.platelet.platelet(), scene.numerics.discretization(),
                           scene.numerics.tolerance)
    if coupled is not None and flat.law.aligns:
        problem = coupled.result()
    elif fine_map is not None:
        fine_map.cancel()
    return _FlatStart(scene, flat.law, flat.health, problem)


def _scene_problem(scene: Scene) -> CoupledProblem:
    """The coupled problem of the scene's platelet, grid and beam model."""
    return CoupledProblem(scene.platelet.platelet(), scene.numerics.discretization(), scene.model)


def _coupled_problem(scene: Scene) -> CoupledProblem:
    """The scene's coupled problem with the coarse grid's map loaded (the two-grid tracking's first),
    or its own where it has no coarse grid."""
    problem = _scene_problem(scene)
    coarse = coarse_problem(problem)
    (problem if coarse is None else coarse).warm()
    return problem


@dataclass(frozen=True)
class _Equilibrium:
    """A stable state without its coupled health: the JSON-ready ``record``, and the ``problem`` and
    ``final`` branch state the health is computed from (None where there is none)."""

    record: dict
    problem: CoupledProblem | None = None
    final: BranchPoint | None = None


def _equilibrium(start: _FlatStart, progress: Callable | None, coarse_tracks: dict | None = None
                 ) -> _Equilibrium:
    scene, law = start.scene, start.law
    platelet = scene.platelet.platelet()
    record = {"rigidity": scene.platelet.rigidity, "slip_length": platelet.slip_length,
              "aspect_ratio": platelet.aspect_ratio, "layers": platelet.layers,
              "rigid_bretherton": law.bretherton, **start.health}
    if not law.aligns:
        return _Equilibrium({**record, "converged": False, "phi_c": None, "deflection": None,
                             "status": f"no stable state: the rigid body tumbles (B = {law.bretherton:.6g} "
                                       "<= 1), so the flexible one has no branch to continue from"})
    rigid_phi = law.aligned_angle
    if start.problem is None:
        return _Equilibrium({**record, "converged": True, "phi_c": rigid_phi, "deflection": 0.0,
                             "status": "rigid"})
    branch = track_two_grid(start.problem, [scene.platelet.rigidity], rigid_phi, law.slope_at_aligned_angle,
                            progress=progress, coarse_tracks=coarse_tracks)
    final = branch.final
    record = {
        **record,
        "converged": branch.reached,
        "phi_c": final.phi if final else None,
        "deflection": final.deflection if final else None,
        "status": "converged" if branch.reached else branch.message,
        "branch_status": branch.status,
        "rigid_phi_c": rigid_phi,
        "branch": [{"rigidity": p.rigidity, "phi_c": p.phi, "deflection": p.deflection,
                    "arclength": p.arclength, "iterations": p.iterations} for p in branch.points],
        "rejected_steps": branch.rejected_steps,
        "branch_tracked_on": None if branch.tracked_on is None else discretization_fields(branch.tracked_on),
        "lowest_rigidity_reached": min(p.rigidity for p in branch.points) if branch.points else None,
    }
    if branch.fold is not None:
        record.update(fold_rigidity=branch.fold.rigidity, fold_phi_c=branch.fold.phi,
                      fold_deflection=branch.fold.deflection)
    return _Equilibrium(record, start.problem, final)


def _with_health(state: _Equilibrium, scene: Scene) -> dict:
    """The state's record with the coupled health of its final state, where it has one."""
    if state.final is None:
        return state.record
    final = state.final
    coupled = coupled_health(state.problem, final.rigidity, final.theta, final.phi,
                             tolerance=scene.numerics.tolerance).record()
    return {**state.record, **coupled, "warnings": state.record["warnings"] + coupled["warnings"]}


class _NoShape(Exception):
    """No quasi-static shape at phi = 0 for a slip length of the root solve (message carried)."""


def quasi_static_period(scene: Scene, *, points: int = 32, tolerance: float | None = None,
                        max_points: int = 2048) -> dict:
    """Full-turn tumbling period of the scene's flexible platelet from the quasi-static Omega(phi).

    The trapezoidal rule starts on ``points`` orientations in [0, pi) and doubles them (each new shape
    started from its left neighbour's) until the estimated relative error of the quadrature is at most
    its tolerance or ``max_points`` would be exceeded.

    ``tolerance`` (else ``numerics.tolerance``) is the requested relative accuracy of the period. When
    the scene fixes its discretisation (or gives no tolerance) it applies to the quadrature alone
    (default 1e-8); otherwise the discretisation is chosen on the flexible ladder
    (:mod:`dynplate.core.accuracy`) with the quadrature held to a quarter of it, and ``error_estimate`` is
    the sum of the two estimates.

    Returns a JSON-ready dict: ``converged`` (the error estimate met the tolerance with every state
    found and Omega of one sign), ``period`` (None where there is none), ``error_estimate``
    (relative), ``points`` used, ``status``, the discretisation, and the ``phi``, ``omega`` and
    ``deflection`` samples.
    """
    began = time.perf_counter()
    scene = with_tolerance(scene, tolerance)
    tolerance = scene.numerics.tolerance
    if not scene.numerics.refines:
        return {**_fixed(scene), **_period_on_grid(scene, points, tolerance or DEFAULT_PERIOD_TOLERANCE,
                                                    max_points)}
    check_period_options(points, tolerance)
    _check_flexible(scene)
    quadrature = tolerance / 4
    refinement = refine(lambda problem: _period_on_grid(with_discretization(scene, problem.discretization),
                                                        points, quadrature, max_points, problem),
                        lambda r: (r["period"],) if r["converged"] else None,
                        FLEXIBLE_LADDER, "period", tolerance - quadrature,
                        scene.platelet.platelet().aspect_ratio,
                        prepare=lambda d: _warm_problem(with_discretization(scene, d)))
    result = refinement.result
    estimate = None if None in (refinement.error_estimate, result["error_estimate"]) else \
        refinement.error_estimate + result["error_estimate"]
    return {**result, **refinement.record(), "error_estimate": estimate,
            "quadrature_error_estimate": result["error_estimate"], "tolerance": tolerance,
            "converged": result["converged"] and refinement.converged,
            "wall_time_s": time.perf_counter() - began}


def _check_flexible(scene: Scene) -> None:
    if scene.platelet.is_rigid:
        raise ParameterError("platelet.rigidity = inf: use the rigid period 4 pi / sqrt(1 - B^2) "
                             "(dynplate omega) for a rigid scene")


def _warm_problem(scene: Scene) -> CoupledProblem:
    """The scene's coupled problem with its map loaded (a rung prepared in the background)."""
    problem = _scene_problem(scene)
    problem.warm()
    return problem


def _period_on_grid(scene: Scene, points: int, tolerance: float, max_points: int,
                    problem: CoupledProblem | None = None) -> dict:
    """The period on the scene's discretisation (``problem``: its coupled problem, if already built),
    the quadrature to ``tolerance``."""
    points, tolerance = check_period_options(points, tolerance)
    max_points = check_integer("max_points", max_points, minimum=points, maximum=1 << 16)
    _check_flexible(scene)
    start = time.perf_counter()
    platelet = scene.platelet.platelet()
    rigidity = scene.platelet.rigidity
    if problem is None:
        problem = _scene_problem(scene)
    record = {"rigidity": rigidity, "slip_length": platelet.slip_length}
    period, estimate, status, converged, used, sampler = None, None, "converged", False, 0, None
    try:
        sampler = QuasiStaticSampler(problem, rigidity, platelet.slip_length, sample_tolerance(tolerance))
        mean = periodic_mean(lambda angles: 1.0 / np.abs(sampler.sample(angles)), math.pi,
                             initial_points=points, tolerance=tolerance, max_points=max_points)
    except NoQuasiStaticState as error:
        status = str(error)
    else:
        omegas = sampler.sample(mean.angles)
        if not (np.all(omegas < 0) or np.all(omegas > 0)):
            status = "Omega changes sign: the platelet aligns (see dynplate equilibrium); no period"
        else:
            period, estimate, used, converged = (2.0 * math.pi * mean.value, mean.error_estimate / mean.value,
                                                 mean.points, mean.converged)
            if not converged:
                status = (f"quadrature not converged: estimated relative error {estimate:.2g} > tolerance "
                          f"{tolerance:g} with {used} points (max_points {max_points})")
    phis = np.array(sorted(sampler.found) if sampler is not None else [])
    return {"converged": converged, "period": period, "error_estimate": estimate, "points": used,
            "quadrature_tolerance": tolerance, "status": status, **record,
            "phi": phis.tolist(), "omega": sampler.sample(phis).tolist() if phis.size else [],
            "deflection": sampler.deflections(phis).tolist() if phis.size else [],
            "wall_time_s": time.perf_counter() - start}


def flexible_critical_slip_length(
    platelet: Platelet,
    rigidity: float,
    discretization: Discretization = Discretization(),
    *,
    model: BeamModel | None = None,
    relative_tolerance: float = 1e-10,
) -> CriticalSlip:
    """Critical slip length of a flexible platelet: the slip at which Omega(phi = 0) = 0 with the
    quasi-static shape at phi = 0 (paper Sec. IV A, Fig. 9a).

    For a rigid body the two roots +-phi_c of Omega merge at phi = 0 when the slip reaches lambda_c, so
    this criterion is exact; for a flexible body Omega(phi) is even only to first order in the
    deflection, so it locates the fold to that order (the paper finds lambda_c by bisecting on the
    outcome of trajectories instead). Each root-solve step is one coupled fixed point at phi = 0, warm
    started from the previous shape (by tracking the branch in rigidity from 10 at phi = 0 where that
    fails, :func:`dynplate.coupled.branch.track_branch`);
    one compilation serves all slip lengths.
    """
    rigidity = check_real("rigidity", rigidity, minimum=0.0, minimum_inclusive=False)
    start = time.perf_counter()
    b = platelet.half_thickness
    problem = CoupledProblem(replace(platelet, slip_length=b), discretization, model or BeamModel())
    shape_guess = np.zeros(problem.grid.size)
    evaluations = 0

    def omega_at_zero(slip_length: float) -> float:
        nonlocal evaluations, shape_guess
        evaluations += 1
        state = problem.solve(rigidity, shape_guess, 0.0, find_phi=False, omega_slope=1.0,
                              slip_length=slip_length)
        if not state.converged and rigidity < CONTINUATION_START:
            # Low rigidity: reach the shape by tracking its branch in rigidity at phi = 0 (Sec. III).
            branch = track_branch(problem, [rigidity], 0.0, 1.0, find_phi=False, slip_length=slip_length)
            if not branch.reached:
                raise _NoShape(f"no quasi-static shape at phi = 0, slip_length = {slip_length:g}: "
                               f"{branch.message}")
            state = branch.final
        elif not state.converged:
            raise _NoShape(f"no quasi-static shape at phi = 0, slip_length = {slip_length:g}: "
                           f"{state.status}")
        shape_guess = state.theta
        return state.omega

    def result(value: float, converged: bool, residual: float, message: str) -> CriticalSlip:
        return CriticalSlip(value, value / b, converged, evaluations, residual, message,
                            time.perf_counter() - start)

    from scipy.optimize import brentq  # here: 0.2 s of imports stable_state and the period skip

    rigid = critical_slip_length(platelet, discretization)
    if not rigid.converged or rigid.slip_length <= 0.0:
        return result(float("nan"), False, float("nan"), f"rigid critical slip: {rigid.message}")
    try:
        # Bracket around the rigid value (flexibility shifts lambda_c by a few per cent), widening
        # geometrically; the coupled iteration is hardest without slip, so the bracket stays away
        # from slip_length = 0.
        low, high = 0.95 * rigid.slip_length, 1.05 * rigid.slip_length
        omega_low, omega_high = omega_at_zero(low), omega_at_zero(high)
        expansions = 0
        while omega_low > 0.0 or omega_high < 0.0:
            if expansions == 12:
                return result(float("nan"), False, max(omega_low, -omega_high),
                              f"no sign change of Omega(0) in [{low:g}, {high:g}]")
            if omega_low > 0.0:
                low, omega_low = 0.8 * low, omega_at_zero(0.8 * low)
            if omega_high < 0.0:
                high, omega_high = 1.25 * high, omega_at_zero(1.25 * high)
            expansions += 1
        root, info = brentq(omega_at_zero, low, high, xtol=1e-15 * high, rtol=relative_tolerance,
                            full_output=True, disp=False)
        residual = omega_at_zero(root)
    except _NoShape as error:
        return result(float("nan"), False, float("nan"), str(error))
    message = "converged" if info.converged else f"Brent root solve stopped: {info.flag}"
    return result(float(root), bool(info.converged), residual, message)


def flexible_critical_slip_to_tolerance(platelet: Platelet, rigidity: float, tolerance: float, *,
                                        model: BeamModel | None = None) -> Refinement[CriticalSlip]:
    """:func:`flexible_critical_slip_length` on the cheapest rung of the flexible ladder whose lambda_c
    is estimated to be within ``tolerance`` (relative)."""
    return refine(lambda d: flexible_critical_slip_length(platelet, rigidity, d, model=model),
                  lambda r: (r.slip_over_b,) if r.converged else None,
                  FLEXIBLE_LADDER, "critical_slip", tolerance, platelet.aspect_ratio)


def initial_rate_to_tolerance(scene: Scene) -> Refinement:
    """The discretisation for a trajectory with ``numerics.tolerance``: the cheapest rung at which
    Omega at ``run.phi0`` (with the quasi-static shape there, for a flexible body) is estimated to be
    within the tolerance (absolute, in units of the shear rate). The result is Omega."""
    platelet, phi0, tolerance = scene.platelet.platelet(), scene.run.phi0, scene.numerics.tolerance
    if scene.platelet.is_rigid:
        return refine(lambda d: rotation_rate(platelet, phi0, d).omega, lambda omega: (omega,),
                      RIGID_LADDER, "omega", tolerance, platelet.aspect_ratio, relative=False)

    def omega(discretization: Discretization) -> float | None:
        problem = CoupledProblem(platelet, discretization, scene.model)
        state = problem.solve(scene.platelet.rigidity, np.zeros(problem.grid.size), phi0, find_phi=False,
                              omega_slope=1.0)
        return state.omega if state.converged else None

    return refine(omega, lambda value: None if value is None else (value,), FLEXIBLE_LADDER, "omega",
                  tolerance, platelet.aspect_ratio, relative=False)
