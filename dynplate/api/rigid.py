"""``omega`` and ``critical_slip``: the rotation rate of a rigid platelet at an orientation, and the
critical slip length of a graphene platelet (rigid, or flexible at a rigidity), at a discretisation or
to a tolerance."""

import math
import time
from collections.abc import Callable
from typing import Any

from dynplate.api.result import Result
from dynplate.core.accuracy import fixed_record
from dynplate.core.limits import CRITICAL_SLIP_METHODS
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.validation import ParameterError, check_real, check_tolerance


def _accuracy_request(discretization: Discretization | None, tolerance: float | None):
    """(discretisation, tolerance to refine to, fields): an explicit discretisation overrides a
    tolerance; neither gives the default discretisation."""
    tolerance = None if tolerance is None else check_tolerance("tolerance", tolerance)
    if discretization is not None or tolerance is None:
        chosen = Discretization() if discretization is None else discretization
        return chosen, None, {**fixed_record(chosen, discretization is not None), "tolerance": tolerance}
    return None, tolerance, {}


def omega(
    platelet: Platelet,
    phi: float = 0.0,
    *,
    discretization: Discretization | None = None,
    tolerance: float | None = None,
    sensitivities: bool = False,
) -> Result:
    """Omega = dphi/dt of the free rigid ``platelet`` at orientation ``phi`` (radians) in u = y e_x,
    with B, the accuracy fields and the solve's health (``dynplate omega``). ``tolerance``: the
    absolute accuracy of Omega asked for (the discretisation is chosen for it); ``discretization``:
    a fixed one instead. ``sensitivities``: add dOmega and dB in a/b and the slip length
    (:mod:`dynplate.sensitivity.tasks`)."""
    from dynplate.api.preflight import before_computing

    phi = check_real("phi", phi)
    fixed, refine_to, accuracy = _accuracy_request(discretization, tolerance)
    before_computing()
    from dynplate.stokes.health import health_record
    from dynplate.stokes.rotation import rotation_rate, rotation_rate_to_tolerance

    start = time.perf_counter()
    if refine_to is None:
        result = rotation_rate(platelet, phi, fixed)
    else:
        refinement = rotation_rate_to_tolerance(platelet, phi, refine_to)
        result = refinement.result
        accuracy = {**refinement.record(), "tolerance": refine_to, "converged": refinement.converged}
    record = {
        "omega": result.omega,
        "bretherton": result.bretherton,
        "phi": phi,
        "shape": platelet.shape,
        "aspect_ratio": platelet.aspect_ratio,
        "layers": platelet.layers,
        "slip_length": platelet.slip_length,
        "slip_over_b": platelet.slip_length * platelet.ratio,
        **accuracy,
        "nodes": int(result.nodes.shape[0]),
        "quadrature_resolved": result.quadrature_resolved,
        **health_record(result.health, refine_to, "Omega"),
        "wall_time_s": time.perf_counter() - start,
    }
    if sensitivities:
        from dynplate.sensitivity.tasks import discretization_of, omega_sensitivities

        record["sensitivities"] = omega_sensitivities(platelet, discretization_of(record), phi)
    return Result("omega", record)


def critical_slip(
    platelet: Platelet,
    *,
    rigidity: float = math.inf,
    method: str = "omega",
    discretization: Discretization | None = None,
    tolerance: float | None = None,
    sensitivities: bool = False,
) -> Result:
    """The critical slip length lambda_c of ``platelet`` (its own slip length is ignored), rigid or at
    ``rigidity`` (``dynplate critical-slip``). ``method``: "omega" (the root of Omega(phi = 0) with
    the shape there) or "trajectory" (the slip separating aligning from tumbling quasi-static
    trajectories from phi0 = 0, the paper's definition). ``tolerance``: the relative accuracy of
    lambda_c asked for; ``discretization``: a fixed one instead. ``sensitivities``: add dlambda_c in
    a/b (rigid) or in the rigidity (flexible, method "omega")."""
    from functools import partial

    from dynplate.api.preflight import before_computing

    rigidity = check_real("rigidity", rigidity, minimum=0.0, minimum_inclusive=False, allow_inf=True)
    if method not in CRITICAL_SLIP_METHODS:
        raise ParameterError(f"method = {method!r}: choose one of {', '.join(CRITICAL_SLIP_METHODS)}")
    if sensitivities and method == "trajectory":
        raise ParameterError(
            "--sensitivities with method = 'trajectory': the bisection on trajectory outcomes has no "
            "derivative; use method 'omega'"
        )
    fixed, refine_to, accuracy = _accuracy_request(discretization, tolerance)
    before_computing()
    from dynplate.stokes.critical_slip import CriticalSlip
    from dynplate.stokes.health import health_record

    start = time.perf_counter()
    at_grid: Callable[[Discretization], Any]
    refined: Callable[[float], Any]
    result: Any  # a CriticalSlip, or an OutcomeCriticalSlip of the trajectory method
    # each method imports only its own solvers (the rigid one needs neither diffrax nor optimistix)
    if method == "trajectory":
        from dynplate.dynamics.phase_line import trajectory_critical_slip_length, trajectory_critical_slip_to_tolerance

        at_grid = partial(trajectory_critical_slip_length, platelet, rigidity)
        refined = partial(trajectory_critical_slip_to_tolerance, platelet, rigidity)
    elif math.isinf(rigidity):
        from dynplate.stokes.critical_slip import critical_slip_length, critical_slip_to_tolerance

        at_grid, refined = partial(critical_slip_length, platelet), partial(critical_slip_to_tolerance, platelet)
    else:
        from dynplate.coupled.critical_slip import flexible_critical_slip_length, flexible_critical_slip_to_tolerance

        at_grid = partial(flexible_critical_slip_length, platelet, rigidity)
        refined = partial(flexible_critical_slip_to_tolerance, platelet, rigidity)
    if refine_to is None:
        result = at_grid(fixed)
        converged = result.converged
    else:
        refinement = refined(refine_to)
        result, accuracy = refinement.result, {**refinement.record(), "tolerance": refine_to}
        converged = result.converged and refinement.converged
    if method == "trajectory":
        details = {
            "bracket": [result.low, result.high],
            "relative_width": result.relative_width,
            "outcomes": [o.record() for o in result.outcomes],
        }
    else:
        details = {"omega_residual": result.omega_residual}
    if isinstance(result, CriticalSlip) and result.health is not None:
        details |= health_record(result.health, refine_to, "lambda_c (relative)", result.rounding_error)
    record = {
        "slip_length": result.slip_length,
        "slip_over_b": result.slip_over_b,
        "converged": converged,
        "message": result.message,
        "method": method,
        **details,
        "evaluations": result.evaluations,
        "aspect_ratio": platelet.aspect_ratio,
        "layers": platelet.layers,
        "rigidity": rigidity,
        **accuracy,
        "wall_time_s": time.perf_counter() - start,
    }
    if sensitivities and converged and result.slip_length > 0.0:
        from dynplate.sensitivity.tasks import critical_slip_sensitivities, discretization_of

        record["sensitivities"] = critical_slip_sensitivities(platelet, discretization_of(record), result, rigidity)
    return Result("critical-slip", record)
