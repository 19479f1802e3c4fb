"""What one sweep point computes, by task, run where it is called (a Dask worker or the sweeping
process): its results as a dict of the sweep's variables, or ``failed`` with the message of what
raised (never fatal to the sweep).
"""

import time
from collections.abc import Callable
from pathlib import Path

from dynplate.core.validation import ParameterError


def run_point(task: str, tables: dict, trajectory_path: str | None = None) -> dict:
    """One point's results (module docstring), run where it is called (a Dask worker or here)."""
    from dynplate.core.platelet import enable_float64
    from dynplate.runtime.compilation_cache import enable_compilation_cache

    enable_float64()
    enable_compilation_cache()  # a worker process loads what an earlier one compiled
    start = time.perf_counter()
    try:
        result = TASK_FUNCTIONS[task](tables, trajectory_path)
    except ParameterError as error:  # a combination of axis values that the scene refuses
        result = {"outcome": "failed", "message": f"scene: {error}"}
    except Exception as error:  # recorded, never fatal to the sweep (module docstring)
        result = {"outcome": "failed", "message": f"{type(error).__name__}: {error}"}
    return {**result, "wall_time_s": time.perf_counter() - start}


def _omega(tables: dict, _: str | None) -> dict:
    from dynplate.core.scene import scene_from_dict
    from dynplate.dynamics.scene_discretization import resolve_discretization
    from dynplate.stokes.rigid_body import assemble_rigid_body

    scene, accuracy = resolve_discretization(scene_from_dict(tables), tabulated=False)
    platelet = scene.platelet.platelet()
    body = assemble_rigid_body(platelet, scene.numerics.discretization())
    law = body.law(body.factor(platelet.slip_length))
    aligned = law.aligns
    return {
        "outcome": "aligned" if aligned else "tumbling",
        "message": "Bretherton law of the flat body",
        "bretherton": law.bretherton,
        "omega": float(law.omega(scene.run.phi0)),
        "phi_c": law.aligned_angle if aligned else None,
        "period": None if aligned else law.period,
        "error_estimate": accuracy.get("error_estimate"),
    }


def _critical_slip(tables: dict, _: str | None) -> dict:
    from dynplate.core.scene import scene_from_dict
    from dynplate.coupled.critical_slip import flexible_critical_slip_length, flexible_critical_slip_to_tolerance
    from dynplate.stokes.critical_slip import critical_slip_length, critical_slip_to_tolerance

    scene = scene_from_dict(tables)
    platelet, discretization = scene.platelet.platelet(), scene.numerics.discretization()
    estimate = None
    if scene.numerics.refines:
        tolerance = scene.numerics.tolerance
        refinement = (
            critical_slip_to_tolerance(platelet, tolerance)
            if scene.platelet.is_rigid
            else flexible_critical_slip_to_tolerance(platelet, scene.platelet.rigidity, tolerance, model=scene.model)
        )
        result, estimate = refinement.result, refinement.error_estimate
        if not refinement.converged:
            return {
                "outcome": "failed",
                "message": f"numerics.tolerance = {tolerance:g}: {refinement.message}",
                "error_estimate": estimate,
            }
    else:
        result = (
            critical_slip_length(platelet, discretization)
            if scene.platelet.is_rigid
            else flexible_critical_slip_length(platelet, scene.platelet.rigidity, discretization, model=scene.model)
        )
    return {
        "outcome": "converged" if result.converged else "failed",
        "message": result.message,
        "critical_slip": result.slip_length,
        "critical_slip_over_b": result.slip_over_b,
        "error_estimate": estimate,
    }


def _equilibrium(tables: dict, _: str | None) -> dict:
    from dynplate.core.scene import scene_from_dict
    from dynplate.coupled.stable_state import stable_state

    record = stable_state(scene_from_dict(tables))
    return {
        "outcome": "aligned" if record["converged"] else "failed",
        "message": record["status"],
        "phi_c": record.get("phi_c"),
        "deflection": record.get("deflection"),
        "bretherton": record.get("rigid_bretherton"),
        "error_estimate": record.get("error_estimate"),
    }


def _simulate(tables: dict, trajectory_path: str | None) -> dict:
    from dynplate.core.scene import scene_from_dict
    from integrators import simulate

    path = Path(trajectory_path)
    path.unlink(missing_ok=True)  # a file left by a killed sweep: the point was not recorded as done
    trajectory = simulate(scene_from_dict(tables), path)
    attributes = trajectory.attributes
    return {
        "outcome": trajectory.outcome,
        "message": trajectory.message,
        "phi_c": trajectory.phi_c,
        "period": trajectory.period,
        "revolutions": trajectory.revolutions,
        "bretherton": attributes.get("bretherton"),
        "error_estimate": attributes.get("error_estimate"),
    }


TASK_FUNCTIONS: dict[str, Callable] = {
    "omega": _omega,
    "critical-slip": _critical_slip,
    "equilibrium": _equilibrium,
    "simulate": _simulate,
}
