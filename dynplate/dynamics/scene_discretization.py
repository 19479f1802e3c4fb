"""The discretisation that a scene's ``numerics.tolerance`` calls for, shared by every command that takes
a scene (trajectories, Brownian statistics, rheology, sweeps).

Where the scene fixes a discretisation (any of resolution, joint_levels, nodes_per_panel) or gives no
tolerance, its own (or the default) is used. Otherwise the rung of the accuracy ladder
(:mod:`dynplate.core.accuracy`) at which Omega at ``run.phi0`` (with the quasi-static shape there, for a
flexible body) is estimated to be within the tolerance, in units of the shear rate: the rotation rate
is what a trajectory, the drift of the orientation statistics and the stresslet's orientation all
follow from. A flexible scene whose quasi-static table is also made (tabulated trajectories,
statistics, rheology) leaves ``TABLE_SHARE`` of the tolerance to the table.
"""

import json

import numpy as np

from dynplate.core.accuracy import (
    FLEXIBLE_LADDER,
    RIGID_LADDER,
    Refinement,
    discretization_fields,
    fixed_record,
    refine,
)
from dynplate.core.platelet import Discretization
from dynplate.core.scene import Scene, with_discretization, with_tolerance
from dynplate.core.validation import ComputationError
from dynplate.coupled.coupling import CoupledProblem
from dynplate.dynamics.tabulation import TABLE_SHARE
from dynplate.stokes.rotation import rotation_rate


def resolve_discretization(scene: Scene, *, tabulated: bool) -> tuple[Scene, dict]:
    """The scene with the discretisation its tolerance calls for (module docstring) and the fields
    that record the choice (``discretization_choice``, ``tolerance``, ``error_estimate`` of Omega at
    phi0, the discretisation, ``tolerance_rungs`` as JSON). ``tabulated``: a flexible scene's table is
    made too. Raises ComputationError where no rung meets the tolerance."""
    numerics = scene.numerics
    if not numerics.refines:
        fixed = fixed_record(numerics.discretization(), numerics.explicit_discretization)
        return scene, {k: v for k, v in fixed.items() if v is not None}
    shared = tabulated and not scene.platelet.is_rigid
    refinement = initial_rate_to_tolerance(
        with_tolerance(scene, (1 - TABLE_SHARE) * numerics.tolerance) if shared else scene
    )
    if not refinement.converged:
        raise ComputationError(f"numerics.tolerance = {numerics.tolerance:g}: {refinement.message}")
    return with_discretization(scene, refinement.discretization), {
        "discretization_choice": "tolerance",
        "tolerance": numerics.tolerance,
        "error_estimate": refinement.error_estimate,
        **discretization_fields(refinement.discretization),
        "tolerance_rungs": json.dumps(refinement.rungs),
    }


def initial_rate_to_tolerance(scene: Scene) -> Refinement:
    """The discretisation for a trajectory with ``numerics.tolerance``: the cheapest rung at which
    Omega at ``run.phi0`` (with the quasi-static shape there, for a flexible body) is estimated to be
    within the tolerance (absolute, in units of the shear rate). The result is Omega."""
    platelet, phi0, tolerance = scene.platelet.platelet(), scene.run.phi0, scene.numerics.tolerance
    if scene.platelet.is_rigid:  # Omega in shear: in any flow Omega is made of the same responses (B)
        return refine(
            lambda d: rotation_rate(platelet, phi0, d).omega,
            lambda omega: (omega,),
            RIGID_LADDER,
            "omega",
            tolerance,
            platelet.aspect_ratio,
            relative=False,
        )

    def omega(discretization: Discretization) -> float | None:
        problem = CoupledProblem(platelet, discretization, scene.model, flow=scene.flow)
        state = problem.solve(
            scene.platelet.rigidity, np.zeros(problem.grid.size), phi0, find_phi=False, omega_slope=1.0
        )
        return state.omega if state.converged else None

    return refine(
        omega,
        lambda value: None if value is None else (value,),
        FLEXIBLE_LADDER,
        "omega",
        tolerance,
        platelet.aspect_ratio,
        relative=False,
    )
