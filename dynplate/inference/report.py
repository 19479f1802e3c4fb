"""A fit from start to record: the discretisation fixed once, the starting point checked (the model
gives every observed value and the data determine every parameter), the least-squares fit, its
uncertainty, what the best fit leaves unexplained, and the profile of chi^2 along one parameter."""

import math
from pathlib import Path

import numpy as np

from dynplate.core.scene import Scene
from dynplate.inference.fit import RESIDUAL_WARNING, determination, least_squares, uncertainty
from dynplate.inference.forward import ForwardModel
from dynplate.inference.observations import Observation
from dynplate.inference.parameters import FitParameter, current_value

PROFILE_POINTS = 21
PROFILE_WIDTH = 3.0  # the profile spans the best fit +- this many standard errors ...
PROFILE_SPAN = 4.0  # ... but at most this far in the free coordinate u
LINEAR_LIMIT = 0.3  # a standard error above this share of its value: the linearised interval is not to be trusted
EDGE = 30.0  # |u| beyond which a fitted parameter sits at the edge of its range (e^30 ~ 1e13)
FLAT = 1e-3  # a parameter whose change by one unit of u (a factor e) moves no prediction by this many sigma


def _fixed_grid(scene: Scene) -> tuple[Scene, dict]:
    """The scene on one discretisation for the whole fit: its own, or the one its tolerance calls for
    at the starting values (a fit on a grid that changed with the parameters would not be smooth)."""
    from dynplate.core.accuracy import discretization_fields
    from dynplate.dynamics.scene_discretization import resolve_discretization

    if not scene.numerics.refines:
        return scene, {**discretization_fields(scene.numerics.discretization()), "discretization_choice": "scene"}
    fixed, accuracy = resolve_discretization(scene, tabulated=False)
    return fixed, {**discretization_fields(fixed.numerics.discretization()), "discretization_choice": "tolerance"}


def _by_key(parameters: list[FitParameter], values) -> dict:
    return {p.key: (None if not math.isfinite(float(v)) else float(v)) for p, v in zip(parameters, values)}


def _summary(parameter: FitParameter, value: float, error: float) -> str:
    """A line a person reads: the value +- its standard error, lengths in nm."""
    scale, unit = (1e9, "nm") if parameter.unit == "m" else (1.0, parameter.unit or "")
    if not math.isfinite(error):
        return f"{parameter.key} = {value * scale:.6g} {unit} (not determined)".rstrip()
    return f"{parameter.key} = {value * scale:.6g} +- {error * scale:.3g} {unit}".rstrip()


def run_fit(
    scene: Scene,
    parameters: list[FitParameter],
    observations: list[Observation],
    *,
    peclet: float | None,
    profile: str | None,
    output: str | Path | None,
) -> dict:
    """The ``infer`` record (fields documented in the guide's commands page)."""
    scene, grid = _fixed_grid(scene)
    model = ForwardModel(scene, parameters, observations, peclet)
    start = np.array([current_value(scene, p) for p in parameters])
    base = {
        "parameters": [p.key for p in parameters],
        "units": {p.key: p.unit for p in parameters},
        "start": _by_key(parameters, start),
        "discretization": grid,
    }
    first = model(start)
    if not np.all(np.isfinite(first.values)):
        missing = [o.name for o, v in zip(observations, first.values) if not math.isfinite(v)]
        return {
            **base,
            "converged": False,
            "message": f"at the starting values the model gives no {', '.join(missing)}: {first.message}; "
            "start from values where it does",
            "evaluations": model.evaluations,
        }
    determined, why, _ = determination(model, first.jacobian)
    if not determined:
        return {
            **base,
            "converged": False,
            "determined": False,
            "message": f"not fitted: {why}",
            "evaluations": model.evaluations,
        }
    fitted = least_squares(model, start)
    spread = uncertainty(model, fitted.prediction.jacobian)
    residuals = fitted.residuals
    chi2 = float(np.sum(residuals**2)) if np.all(np.isfinite(residuals)) else math.nan
    u = [p.to_free(float(v)) for p, v in zip(parameters, fitted.values)]
    at_edge = [p.key for p, value in zip(parameters, u) if abs(value) > EDGE]
    sigma = np.array([o.sigma for o in observations])
    moves = [
        float(np.max(np.abs(fitted.prediction.jacobian[:, k]) * p.slope(u[k]) / sigma))
        for k, p in enumerate(parameters)
    ]
    flat = [p.key for p, move in zip(parameters, moves) if not move >= FLAT]
    closest = ", ".join(
        f"{o.name} = {m:.6g} ({r:+.2g} sigma)" for o, m, r in zip(observations, fitted.prediction.values, residuals)
    )
    unexplained = [o.name for o, r in zip(observations, residuals) if not abs(r) <= RESIDUAL_WARNING]
    message = fitted.message
    converged = fitted.converged and spread.determined
    if not spread.determined:
        message = f"not determined at the fit: {spread.message}"
    if unexplained:
        converged = False
        message = (
            f"the model cannot produce {', '.join(unexplained)} as observed: the best fit leaves "
            f"{', '.join(f'{r:+.3g} sigma' for o, r in zip(observations, residuals) if o.name in unexplained)}"
            + (f", with {', '.join(at_edge)} at the edge of its range" if at_edge else "")
        )
    elif at_edge or flat:
        converged = False
        running = at_edge or flat
        where = ", ".join(f"{p.key} = {v:.3g}" for p, v in zip(parameters, fitted.values) if p.key in running)
        message = (
            f"{', '.join(running)} ran to {where}"
            ", where the observations no longer depend on it: they bound it from one side only (the profile, "
            f"--profile, shows which); the closest the model comes: {closest}"
        )
    warnings = [
        f"{p.key}: the standard error is {e / abs(v):.0%} of the value, too wide for the linearised interval "
        "(Gauss-Newton) to hold; the profile (--profile) shows the interval chi^2 gives"
        for p, v, e in zip(parameters, fitted.values, spread.standard_errors)
        if math.isfinite(e) and v != 0.0 and e > LINEAR_LIMIT * abs(v)
    ]
    record = {
        **base,
        "fit": _by_key(parameters, fitted.values),
        "standard_errors": _by_key(parameters, spread.standard_errors),
        "correlations": {p.key: _by_key(parameters, row) for p, row in zip(parameters, spread.correlations)},
        "summary": [_summary(p, v, e) for p, v, e in zip(parameters, fitted.values, spread.standard_errors)],
        "observations": [
            {"name": o.name, "value": o.value, "sigma": o.sigma, "model": float(m), "residual": float(r)}
            for o, m, r in zip(observations, fitted.prediction.values, residuals)
        ],
        "chi2": chi2,
        "degrees_of_freedom": len(observations) - len(parameters),
        "condition_number": spread.condition,
        "converged": converged,
        "determined": spread.determined,
        "message": message,
        "steps": fitted.steps,
        "evaluations": model.evaluations,
        "warnings": warnings,
    }
    if profile is not None and converged:
        record["profile"] = chi2_profile(model, fitted.values, spread.standard_errors, profile, chi2, output)
    return record


def chi2_profile(model: ForwardModel, best: np.ndarray, errors: np.ndarray, key: str, chi2: float, output) -> dict:
    """chi^2 minimised over the other parameters at PROFILE_POINTS values of ``key``, spaced evenly in
    its free coordinate u across u* +- PROFILE_WIDTH standard errors (at most +- PROFILE_SPAN: a factor
    e^4 for a parameter moved in its logarithm), drawn to ``output``; with the interval where
    Delta chi^2 <= 1 (an end None where the profile stays below 1: the data do not bound that side)."""
    from dynplate.plots.inference import plot_profile

    index = [p.key for p in model.parameters].index(key)
    parameter = model.parameters[index]
    centre = parameter.to_free(float(best[index]))
    half = min(PROFILE_WIDTH * errors[index] / parameter.slope(centre), PROFILE_SPAN)
    grid = np.array([parameter.from_free(u) for u in np.linspace(centre - half, centre + half, PROFILE_POINTS)])
    others = [k for k in range(len(model.parameters)) if k != index]
    observed = np.array([o.value for o in model.observations])
    sigma = np.array([o.sigma for o in model.observations])
    values = []
    for x in grid:
        start = np.array(best, dtype=float)
        start[index] = x
        if others:
            values.append(float(np.sum(least_squares(model, start, others).residuals ** 2)))
        else:
            values.append(float(np.sum(((model(start).values - observed) / sigma) ** 2)))
    delta = np.array(values) - chi2
    interval = [
        _crossing(grid[: PROFILE_POINTS // 2 + 1][::-1], delta[: PROFILE_POINTS // 2 + 1][::-1]),
        _crossing(grid[PROFILE_POINTS // 2 :], delta[PROFILE_POINTS // 2 :]),
    ]
    figure = plot_profile(grid, delta, key, parameter.unit, best[index], errors[index], interval, output)
    return {
        "parameter": key,
        "values": [float(x) for x in grid],
        "chi2": values,
        "delta_chi2": [float(d) for d in delta],
        "interval": interval,
        "figure": figure,
    }


def _crossing(values: np.ndarray, delta: np.ndarray) -> float | None:
    """Where Delta chi^2 first reaches 1 going out from the best fit (linear between samples), or None."""
    for k in range(1, values.size):
        if delta[k] >= 1.0:
            share = (1.0 - delta[k - 1]) / (delta[k] - delta[k - 1])
            return float(values[k - 1] + share * (values[k] - values[k - 1]))
    return None
