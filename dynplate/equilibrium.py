"""Orbits of a platelet found directly (no time integration), with the coupled quasi-static shape.

:func:`stable_state`: the root of Omega(phi), by continuation in rigidity from the rigid body. For a
rigid scene this is the rigid phi_c (B > 1). For a finite rigidity the continuation runs through
rigidities spaced geometrically (4 per decade) from 10 down to the scene's value (paper Sec. III), each
started from the extrapolated previous solutions.

:func:`quasi_static_period`: the tumbling period T = 2 int_0^pi dphi / |Omega(phi)| (a full turn; the
body is symmetric under phi -> phi + pi) by the trapezoidal rule on a uniform grid, which converges
geometrically for the smooth, pi-periodic integrand. It is what a trajectory of the same scene must
reproduce, at a fraction of the cost.
"""

import math
import time
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from .analysis import aligned_angle
from .coupling import CoupledProblem, continuation, rigidity_ladder
from .rigid import assemble_rigid_body
from .scene import Scene
from .validation import ParameterError, check_integer
from .vector_field import FlexibleState, make_flexible_observation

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


def quasi_static_period(scene: Scene, *, points: int = 64) -> dict:
    """Full-turn tumbling period of the scene's flexible platelet from the quasi-static Omega(phi) at
    ``points`` orientations in [0, pi), each shape started from the previous one.

    Returns a JSON-ready dict: ``converged``, ``period`` (None unless every state was found and Omega
    keeps one sign), ``status``, and the ``phi``, ``omega`` and ``deflection`` samples.
    """
    points = check_integer("points", points, minimum=8, maximum=4096)
    if scene.platelet.is_rigid:
        raise ParameterError("platelet.rigidity = inf: use the rigid period 4 pi / sqrt(1 - B^2) "
                             "(dynplate omega) for a rigid scene")
    start = time.perf_counter()
    platelet = scene.platelet.platelet()
    rigidity = scene.platelet.rigidity
    problem = CoupledProblem(platelet, scene.numerics.discretization(), scene.model.beam_model())
    observe = jax.jit(make_flexible_observation(problem.body))
    args = (jnp.asarray(platelet.slip_length), jnp.asarray(rigidity))
    first = problem.solve(rigidity, np.zeros(problem.grid.size), 0.0, find_phi=False, omega_slope=1.0)
    phis = np.arange(points) * math.pi / points
    omegas, deflections = [], []
    theta = jnp.asarray(first.theta)
    status = "converged" if first.converged else f"no quasi-static shape at phi = 0: {first.status}"
    for phi in phis if first.converged else []:
        state, omega, _ = observe(0.0, FlexibleState(jnp.asarray(phi), theta), args)
        if not np.isfinite(float(omega)):
            status = (f"no quasi-static shape found at phi = {phi:.6g} "
                      f"(started from phi = {phi - phis[1]:.6g})")
            break
        theta = state.theta
        omegas.append(float(omega))
        deflections.append(problem.deflection(np.asarray(theta)))
    omega_array = np.array(omegas)
    complete = len(omegas) == points
    one_sign = complete and (np.all(omega_array < 0) or np.all(omega_array > 0))
    if complete and not one_sign:
        status = "Omega changes sign: the platelet aligns (see dynplate equilibrium); no period"
    period = float(2.0 * math.pi * np.mean(1.0 / np.abs(omega_array))) if one_sign else None
    return {"converged": bool(one_sign), "period": period, "status": status, "points": points,
            "rigidity": rigidity, "slip_length": platelet.slip_length,
            "phi": phis[:len(omegas)].tolist(), "omega": omegas, "deflection": deflections,
            "wall_time_s": time.perf_counter() - start}
