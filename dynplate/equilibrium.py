"""The stable aligned state of a platelet found directly (no time integration): the root of
Omega(phi) with the coupled quasi-static shape, by continuation in rigidity from the rigid body.

For a rigid scene this is the rigid phi_c (B > 1). For a finite rigidity the continuation runs through
rigidities spaced geometrically (4 per decade) from 10 down to the scene's value (paper Sec. III), each
started from the extrapolated previous solutions.
"""

import math
import time
from collections.abc import Callable

import numpy as np

from .analysis import aligned_angle
from .coupling import CoupledProblem, continuation
from .rigid import assemble_rigid_body
from .scene import Scene

CONTINUATION_START = 10.0
STEPS_PER_DECADE = 4


def rigidity_ladder(target: float) -> list[float]:
    """Rigidities from 10 down to ``target`` (just ``target`` when it is 10 or more)."""
    if target >= CONTINUATION_START:
        return [target]
    count = max(2, math.ceil(STEPS_PER_DECADE * math.log10(CONTINUATION_START / target)) + 1)
    return [float(value) for value in np.geomspace(CONTINUATION_START, target, count)]


def stable_state(scene: Scene, *, progress: Callable | None = None) -> dict:
    """phi_c, deflection n0(-1) and status of the scene's platelet, as a JSON-ready dict."""
    start = time.perf_counter()
    platelet = scene.platelet.platelet()
    discretization = scene.numerics.discretization()
    body = assemble_rigid_body(platelet, discretization)
    factorization = body.factor(platelet.slip_length)
    bretherton = 1.0 + 2.0 * float(body.free_motion(factorization, 0.0).omega)
    record = {"rigidity": scene.platelet.rigidity, "slip_length": platelet.slip_length,
              "aspect_ratio": platelet.aspect_ratio, "layers": platelet.layers,
              "rigid_bretherton": bretherton}
    if bretherton <= 1.0:
        return {**record, "converged": False, "phi_c": None, "deflection": None,
                "status": f"no stable state: the rigid body tumbles (B = {bretherton:.6g} <= 1), so the "
                          "flexible one has no branch to continue from",
                "wall_time_s": time.perf_counter() - start}
    rigid_phi = aligned_angle(bretherton)
    if scene.platelet.is_rigid:
        return {**record, "converged": True, "phi_c": rigid_phi, "deflection": 0.0, "status": "rigid",
                "wall_time_s": time.perf_counter() - start}
    problem = CoupledProblem(platelet, discretization, scene.model.beam_model())
    slope = -bretherton * math.sin(2.0 * rigid_phi)
    history = continuation(problem, rigidity_ladder(scene.platelet.rigidity), rigid_phi, slope,
                           progress=progress)
    final = history[-1]
    reached = final.converged and final.rigidity == scene.platelet.rigidity
    converged = [state for state in history if state.converged]
    return {
        **record,
        "converged": reached,
        "phi_c": final.phi if reached else None,
        "deflection": final.deflection if reached else None,
        "status": final.status,
        "rigid_phi_c": rigid_phi,
        "continuation": [{"rigidity": s.rigidity, "phi_c": s.phi, "deflection": s.deflection,
                          "iterations": s.iterations} for s in converged],
        "last_converged_rigidity": converged[-1].rigidity if converged else None,
        "wall_time_s": time.perf_counter() - start,
    }
