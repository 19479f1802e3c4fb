"""A run's preparation: the system to integrate and its initial state, built from a scene (the flat
body solved and its health recorded; for a flexible body the coupled problem built on the second core
meanwhile, and the quasi-static table made, or the start shape solved and the orbit checked), with
the attributes that describe it.
"""

import json
from concurrent.futures import Future, ThreadPoolExecutor

import jax.numpy as jnp
import numpy as np

from dynplate.core.flow import SHEAR
from dynplate.core.scene import Scene
from dynplate.core.validation import ComputationError
from dynplate.coupled.coupling import CoupledProblem
from dynplate.dynamics.phase_line import phase_line_outcome
from dynplate.dynamics.tabulation import (
    QuasiStaticSampler,
    tabulated_observation,
    tabulated_rhs,
)
from dynplate.dynamics.trajectory_table import MARCH_STEP, trajectory_table
from dynplate.dynamics.vector_field import (
    EQUILIBRIUM_TOLERANCE,
    FlexibleField,
    FlexibleState,
    observe_flexible,
    rigid_observation,
    rigid_rhs,
)
from dynplate.stokes.rigid_body import FlatBody, solve_flat_body
from integrators.segment import run_segment
from integrators.system import Progress, System, scalar


def prepare(scene: Scene, progress: Progress | None = None) -> tuple[System, object, dict]:
    """The system to integrate, its initial state and the attributes that describe it.

    Raises ComputationError when a flexible platelet has no quasi-static shape at run.phi0 or loses it
    on its way from there (direct mode), or its quasi-static table cannot be made to tolerance
    (tabulated mode).
    """
    platelet = scene.platelet.platelet()
    discretization = scene.numerics.discretization()
    # a flexible scene's coupled problem is built on the second core while the flat body is solved,
    # and in the direct mode the trajectory's programs are loaded there next
    background = ThreadPoolExecutor(max_workers=1)
    coupled = warm = None
    if not scene.platelet.is_rigid:
        coupled = background.submit(CoupledProblem, platelet, discretization, scene.model, flow=scene.flow)
        if scene.numerics.quasi_static == "direct":
            warm = background.submit(lambda: warm_direct(scene, coupled.result()))
    background.shutdown(wait=False)
    try:
        return _prepared(scene, progress, solve_flat_body(platelet, discretization, scene.numerics.tolerance), coupled)
    except BaseException:
        if warm is not None:
            warm.cancel()  # the run stops before it starts
        raise


def _prepared(
    scene: Scene, progress: Progress | None, flat: FlatBody, coupled: Future | None
) -> tuple[System, object, dict]:
    """:func:`prepare` once the flat body is solved (``coupled``: the future coupled problem of a
    flexible scene, else None)."""
    attributes = {"bretherton": flat.law.bretherton, **flat.health, "warnings": json.dumps(flat.health["warnings"])}
    if scene.flow != SHEAR:
        attributes["flow"] = scene.flow.describe()
    if coupled is None:
        return (
            System(
                rigid_rhs, rigid_observation, flat.body.field(flat.factorization).in_flow(scene.flow.weights()), False
            ),
            scalar(scene.run.phi0),
            attributes,
        )
    problem = coupled.result()
    attributes["beam_nodes"] = problem.grid.size
    if scene.numerics.quasi_static == "tabulated":
        report = None if progress is None else (lambda fraction, text: progress(0.0, text))
        table = trajectory_table(scene, problem, report)
        system = System(
            tabulated_rhs,
            tabulated_observation,
            table.omega_interpolant(),
            False,
            table.theta_interpolant(),
            scalar(table.theta_error_estimate),
        )
        return system, scalar(scene.run.phi0), {**attributes, **table.record(), "_grid": problem.grid, "_table": table}
    start = problem.solve(
        scene.platelet.rigidity, np.zeros(problem.grid.size), scene.run.phi0, find_phi=False, omega_slope=1.0
    )
    if not start.converged:
        raise ComputationError(
            f"no quasi-static shape at run.phi0 = {scene.run.phi0:g} for rigidity "
            f"{scene.platelet.rigidity:g}: {start.status}"
        )
    check_orbit(scene, problem, progress)
    system, y0 = direct_system(scene, problem, start.theta)
    return system, y0, {**attributes, "_grid": problem.grid, "quasi_static": "direct"}


def check_orbit(scene: Scene, problem: CoupledProblem, progress: Progress | None = None) -> None:
    """Before a direct run: march the quasi-static phase line from run.phi0 in the direction the
    platelet turns (steps of ``MARCH_STEP``, each shape continued from the last, as the tabulated mode
    marches) to its stable state or over a half turn. Where the quasi-static shape is lost on the way,
    the run could not pass that angle: raise ComputationError with the angle and the reason before any
    step, instead of after the hours a run may take to reach it."""
    if progress is not None:
        progress(0.0, "marching the quasi-static phase line")
    rigidity, slip_length = scene.platelet.rigidity, problem.platelet.slip_length
    # the run's own equilibrium tolerance: the march and the run's observations share one program
    sampler = QuasiStaticSampler(problem, rigidity, slip_length, EQUILIBRIUM_TOLERANCE)
    march = phase_line_outcome(
        problem, rigidity, slip_length, phi0=scene.run.phi0, step=MARCH_STEP, root_tolerance=MARCH_STEP, sampler=sampler
    )
    if march.outcome == "failed":
        raise ComputationError(
            f"the quasi-static orbit ends before the run could pass it: {march.message} (rigidity "
            f"{rigidity:g}); the platelet loses its quasi-static shape there (a flexible body compressed "
            "in the compressional quadrant buckles), which the quasi-static model cannot follow: run "
            'it with model.shape_dynamics = "dynamic" (the shape a state of its own, seeded with '
            "run.perturbation_mode), or a stiffer platelet, more slip or a start beyond that angle"
        )


def direct_system(scene: Scene, problem: CoupledProblem, theta0: np.ndarray) -> tuple[System, FlexibleState]:
    """The direct mode's system and its state at run.phi0 with the shape ``theta0``."""
    flexible = FlexibleField(problem.body)
    args = (scalar(problem.platelet.slip_length), scalar(scene.platelet.rigidity))
    return System(flexible, flexible.observe, args, True), FlexibleState(scalar(scene.run.phi0), jnp.asarray(theta0))


def warm_direct(scene: Scene, problem: CoupledProblem) -> None:
    """Load the direct mode's programs, in the order the run needs them: the coupled map (the start
    shape), the observation (the first row), the segment."""
    problem.warm()
    system, y = direct_system(scene, problem, np.zeros(problem.grid.size))
    observe_flexible.warm(system.rhs, y, system.args)
    zero = scalar(0.0)
    run_segment.warm(system, zero, y, zero, zero, zero, np.asarray(1), np.asarray(0), zero, zero, zero)
