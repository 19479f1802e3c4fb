"""The tumbling period of a flexible platelet from its quasi-static states, without a trajectory.

:func:`quasi_static_period`: T = 2 int_0^pi dphi / |Omega(phi)| (a full turn; the body is symmetric
under phi -> phi + pi) by the trapezoidal rule on a uniform grid of quasi-static states, refined until
its error estimate meets the requested tolerance (:mod:`dynplate.numerics.periodic`: near the critical
slip a fixed grid can be off by per cent), each state solved ten times tighter than that tolerance
(:func:`dynplate.dynamics.tabulation.sample_tolerance`; the samples' own error is the floor of the
estimate). It is what a trajectory of the same scene must reproduce, at a fraction of the cost.
"""

import math
import time

import numpy as np

from dynplate.core.accuracy import FLEXIBLE_LADDER, refine
from dynplate.core.limits import DEFAULT_PERIOD_TOLERANCE
from dynplate.core.scene import Scene, with_discretization, with_tolerance
from dynplate.core.validation import ParameterError, check_integer, check_period_options
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.stable_state import fixed_fields, scene_problem
from dynplate.dynamics.tabulation import NoQuasiStaticState, QuasiStaticSampler, sample_tolerance
from dynplate.numerics.periodic import periodic_mean


def quasi_static_period(
    scene: Scene,
    *,
    points: int = 32,
    tolerance: float | None = None,
    max_points: int = 2048,
    kept: dict | None = None,
) -> dict:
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
    ``deflection`` samples. ``kept`` (a dict) receives, by discretisation, the coupled problem, the
    quasi-static states and the quadrature's angles: what the period's derivatives are taken from
    (:func:`dynplate.sensitivity.tasks.period_with_sensitivities`).
    """
    began = time.perf_counter()
    scene = with_tolerance(scene, tolerance)
    tolerance = scene.numerics.tolerance
    if not scene.numerics.refines:
        return {
            **fixed_fields(scene),
            **_period_on_grid(scene, points, tolerance or DEFAULT_PERIOD_TOLERANCE, max_points, kept=kept),
        }
    check_period_options(points, tolerance)
    _check_flexible(scene)
    quadrature = tolerance / 4
    refinement = refine(
        lambda problem: _period_on_grid(
            with_discretization(scene, problem.discretization), points, quadrature, max_points, problem, kept
        ),
        lambda r: (r["period"],) if r["converged"] else None,
        FLEXIBLE_LADDER,
        "period",
        tolerance - quadrature,
        scene.platelet.platelet().aspect_ratio,
        prepare=lambda d: _warm_problem(with_discretization(scene, d)),
    )
    result = refinement.result
    estimate = (
        None
        if None in (refinement.error_estimate, result["error_estimate"])
        else refinement.error_estimate + result["error_estimate"]
    )
    return {
        **result,
        **refinement.record(),
        "error_estimate": estimate,
        "quadrature_error_estimate": result["error_estimate"],
        "tolerance": tolerance,
        "converged": result["converged"] and refinement.converged,
        "wall_time_s": time.perf_counter() - began,
    }


def _check_flexible(scene: Scene) -> None:
    if scene.platelet.is_rigid:
        raise ParameterError(
            "platelet.rigidity = inf: use the rigid period 4 pi / sqrt(1 - B^2) (dynplate omega) for a rigid scene"
        )


def _warm_problem(scene: Scene) -> CoupledProblem:
    """The scene's coupled problem with its map loaded (a rung prepared in the background)."""
    problem = scene_problem(scene)
    problem.warm()
    return problem


def _period_on_grid(
    scene: Scene,
    points: int,
    tolerance: float,
    max_points: int,
    problem: CoupledProblem | None = None,
    kept: dict | None = None,
) -> dict:
    """The period on the scene's discretisation (``problem``: its coupled problem, if already built),
    the quadrature to ``tolerance``; ``kept`` (by discretisation) receives the problem, the states and
    the quadrature's angles, for the period's derivatives."""
    points, tolerance = check_period_options(points, tolerance)
    max_points = check_integer("max_points", max_points, minimum=points, maximum=1 << 16)
    _check_flexible(scene)
    start = time.perf_counter()
    platelet = scene.platelet.platelet()
    rigidity = scene.platelet.rigidity
    if problem is None:
        problem = scene_problem(scene)
    record = {"rigidity": rigidity, "slip_length": platelet.slip_length}
    period, estimate, status, converged, used, sampler = None, None, "converged", False, 0, None
    try:
        sampler = QuasiStaticSampler(problem, rigidity, platelet.slip_length, sample_tolerance(tolerance))
        mean = periodic_mean(
            lambda angles: 1.0 / np.abs(sampler.sample(angles)),
            math.pi,
            initial_points=points,
            tolerance=tolerance,
            max_points=max_points,
        )
    except NoQuasiStaticState as error:
        status = str(error)
    else:
        omegas = sampler.sample(mean.angles)
        if not (np.all(omegas < 0) or np.all(omegas > 0)):
            status = "Omega changes sign: the platelet aligns (see dynplate equilibrium); no period"
        else:
            period, estimate, used, converged = (
                2.0 * math.pi * mean.value,
                mean.error_estimate / mean.value,
                mean.points,
                mean.converged,
            )
            if kept is not None:
                kept[problem.discretization] = (problem, sampler, mean.angles)
            if not converged:
                status = (
                    f"quadrature not converged: estimated relative error {estimate:.2g} > tolerance "
                    f"{tolerance:g} with {used} points (max_points {max_points})"
                )
    phis = np.array(sorted(sampler.found) if sampler is not None else [])
    return {
        "converged": converged,
        "period": period,
        "error_estimate": estimate,
        "points": used,
        "quadrature_tolerance": tolerance,
        "status": status,
        **record,
        "phi": phis.tolist(),
        "omega": sampler.sample(phis).tolist() if phis.size else [],
        "deflection": sampler.deflections(phis).tolist() if phis.size else [],
        "wall_time_s": time.perf_counter() - start,
    }
