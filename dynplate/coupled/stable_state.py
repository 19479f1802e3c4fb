"""The stable state of a platelet found directly (no time integration), with the coupled
quasi-static shape (``dynplate equilibrium``).

:func:`stable_state`: the root of Omega(phi), on the branch that starts at the rigid body. For a
rigid scene this is the rigid phi_c (B > 1). For a finite rigidity the branch is tracked by
pseudo-arclength continuation from rigidity 10 down to the scene's value (:mod:`dynplate.coupled.branch`;
paper Sec. III continues in rigidity too), on the coarse grid with the final state corrected on the
scene's (:mod:`dynplate.coupled.two_grid`): a state on another branch is never returned, and where the
branch folds before the requested rigidity the record says so, with the fold's rigidity (sigma_c),
phi_c and n0(-1). The critical slip and the tumbling period of a flexible platelet are
:mod:`dynplate.coupled.critical_slip` and :mod:`dynplate.dynamics.period`.
"""

import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from dynplate.core.accuracy import FLEXIBLE_LADDER, RIGID_LADDER, discretization_fields, fixed_record, refine
from dynplate.core.scene import Scene, with_discretization
from dynplate.coupled.branch import BranchPoint
from dynplate.coupled.coupled_health import coupled_health
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.two_grid import coarse_problem, track_two_grid
from dynplate.stokes.bretherton import BrethertonLaw
from dynplate.stokes.rigid_body import solve_flat_body


def stable_state(scene: Scene, *, progress: Callable | None = None, kept: dict | None = None) -> dict:
    """phi_c, deflection n0(-1) and status of the scene's platelet, as a JSON-ready dict; ``kept``
    (where given) receives what the record was computed from (:func:`keep_solution`), for its
    derivatives (:func:`dynplate.sensitivity.tasks.equilibrium_with_sensitivities`).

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
        keep_solution(state, kept)
        return {**_with_health(state, scene), **fixed_fields(scene), "wall_time_s": time.perf_counter() - start}
    tolerance = scene.numerics.tolerance
    ladder, quantity = (RIGID_LADDER, "critical_slip") if scene.platelet.is_rigid else (FLEXIBLE_LADDER, "equilibrium")
    coarse_tracks: dict = {}
    refinement = refine(
        lambda flat: _equilibrium(flat, progress, coarse_tracks),
        lambda r: (r.record["phi_c"], r.record["deflection"]) if r.record["converged"] else None,
        ladder,
        quantity,
        tolerance,
        scene.platelet.platelet().aspect_ratio,
        prepare=lambda d: _flat_start(with_discretization(scene, d)),
    )
    record = _with_health(refinement.result, scene)
    keep_solution(refinement.result, kept)
    return {
        **record,
        **refinement.record(),
        "tolerance": tolerance,
        "converged": record["converged"] and refinement.converged,
        "wall_time_s": time.perf_counter() - start,
    }


def stable_state_on_grid(scene: Scene) -> tuple[dict, CoupledProblem | None, BranchPoint | None]:
    """The stable state on the scene's own grid (no tolerance ladder), with the coupled problem and
    the final branch state (None for a rigid scene or where there is none): what a fit starts its
    next evaluation from (:mod:`dynplate.inference.forward`)."""
    state = _equilibrium(_flat_start(scene), None)
    return {**_with_health(state, scene), **fixed_fields(scene)}, state.problem, state.final


def fixed_fields(scene: Scene) -> dict:
    """The accuracy fields of a record computed on the scene's own discretisation."""
    numerics = scene.numerics
    return {
        **fixed_record(numerics.discretization(), numerics.explicit_discretization),
        "tolerance": numerics.tolerance,
    }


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
    flat = solve_flat_body(scene.platelet.platelet(), scene.numerics.discretization(), scene.numerics.tolerance)
    if coupled is not None and flat.law.aligns:
        problem = coupled.result()
    elif fine_map is not None:
        fine_map.cancel()
    return _FlatStart(scene, flat.law, flat.health, problem)


def scene_problem(scene: Scene) -> CoupledProblem:
    """The coupled problem of the scene's platelet, grid and beam model."""
    return CoupledProblem(scene.platelet.platelet(), scene.numerics.discretization(), scene.model)


def _coupled_problem(scene: Scene) -> CoupledProblem:
    """The scene's coupled problem with the coarse grid's map loaded (the two-grid tracking's first),
    or its own where it has no coarse grid."""
    problem = scene_problem(scene)
    coarse = coarse_problem(problem)
    (problem if coarse is None else coarse).warm()
    return problem


@dataclass(frozen=True)
class _Equilibrium:
    """A stable state without its coupled health: the JSON-ready ``record``, and the ``problem`` and
    ``final`` branch state the health is computed from (None where there is none), on the grid of
    ``scene``."""

    record: dict
    scene: Scene
    problem: CoupledProblem | None = None
    final: BranchPoint | None = None


def _equilibrium(start: _FlatStart, progress: Callable | None, coarse_tracks: dict | None = None) -> _Equilibrium:
    scene, law = start.scene, start.law
    platelet = scene.platelet.platelet()
    record = {
        "rigidity": scene.platelet.rigidity,
        "slip_length": platelet.slip_length,
        "aspect_ratio": platelet.aspect_ratio,
        "layers": platelet.layers,
        "rigid_bretherton": law.bretherton,
        **start.health,
    }
    if not law.aligns:
        return _Equilibrium(
            {
                **record,
                "converged": False,
                "phi_c": None,
                "deflection": None,
                "status": f"no stable state: the rigid body tumbles (B = {law.bretherton:.6g} "
                "<= 1), so the flexible one has no branch to continue from",
            },
            scene,
        )
    rigid_phi = law.aligned_angle
    if start.problem is None:
        return _Equilibrium(
            {**record, "converged": True, "phi_c": rigid_phi, "deflection": 0.0, "status": "rigid"}, scene
        )
    branch = track_two_grid(
        start.problem,
        [scene.platelet.rigidity],
        rigid_phi,
        law.slope_at_aligned_angle,
        progress=progress,
        coarse_tracks=coarse_tracks,
    )
    final = branch.final
    record = {
        **record,
        "converged": branch.reached,
        "phi_c": final.phi if final else None,
        "deflection": final.deflection if final else None,
        "status": "converged" if branch.reached else branch.message,
        "branch_status": branch.status,
        "rigid_phi_c": rigid_phi,
        "branch": [
            {
                "rigidity": p.rigidity,
                "phi_c": p.phi,
                "deflection": p.deflection,
                "arclength": p.arclength,
                "iterations": p.iterations,
            }
            for p in branch.points
        ],
        "rejected_steps": branch.rejected_steps,
        "branch_tracked_on": None if branch.tracked_on is None else discretization_fields(branch.tracked_on),
        "lowest_rigidity_reached": min(p.rigidity for p in branch.points) if branch.points else None,
    }
    if branch.fold is not None:
        record.update(
            fold_rigidity=branch.fold.rigidity, fold_phi_c=branch.fold.phi, fold_deflection=branch.fold.deflection
        )
    return _Equilibrium(record, scene, start.problem, final)


def _with_health(state: _Equilibrium, scene: Scene) -> dict:
    """The state's record with the coupled health of its final state, where it has one."""
    record = state.record
    if state.final is not None:
        final = state.final
        coupled = coupled_health(
            state.problem, final.rigidity, final.theta, final.phi, tolerance=scene.numerics.tolerance
        ).record()
        record = {**record, **coupled, "warnings": record["warnings"] + coupled["warnings"]}
    return record


def keep_solution(state: _Equilibrium, kept: dict | None) -> None:
    """Into ``kept`` (where given): ``converged``, the ``discretization`` the record was computed on,
    its coupled ``problem`` and ``final`` branch state (both None for a rigid scene)."""
    if kept is not None:
        kept.update(
            converged=state.record["converged"],
            discretization=state.scene.numerics.discretization(),
            problem=state.problem,
            final=state.final,
        )
