"""Weighted least squares for scene parameters: Levenberg-Marquardt (optimistix) on the residuals
r_i = (model_i - observed_i) / sigma_i with the exact Jacobian, in each parameter's unconstrained
coordinate (:mod:`dynplate.inference.parameters`), then the Gauss-Newton covariance
C = (J^T W J)^-1 (W = diag 1/sigma^2) at the fit: standard errors sqrt(C_ii), correlations
C_ij / sqrt(C_ii C_jj).

The forward model is a host computation (the BIM, the beam, the root finds), joined to optimistix's
compiled loop by ``jax.pure_callback`` under a ``jax.custom_jvp`` whose tangent is the exact Jacobian:
each step evaluates the model once at a new point. A model value that does not exist at a trial point
(NaN) makes the step fail, and the damping shrinks it. What the data cannot determine is said, not
fitted: a Jacobian column of zeros (the observations do not depend on the parameter), fewer
observations than parameters, or a Gauss-Newton matrix whose condition number exceeds
``IDENTIFIABILITY`` (chi^2 flat along a combination).
"""

import math
from dataclasses import dataclass

import numpy as np

from dynplate.inference.forward import ForwardModel, Prediction

IDENTIFIABILITY = 1e10  # largest condition number of J^T W J for the parameters to count as determined
RTOL, ATOL = 1e-10, 1e-12  # optimistix's Levenberg-Marquardt stopping tolerances (on u and on the residuals)
MAX_STEPS = 100
RESIDUAL_WARNING = 3.0  # a best fit leaving |r_i| above this many sigma is not a description of the data


@dataclass(frozen=True)
class LeastSquares:
    """The fitted values, their residuals and Jacobian there, whether the solver converged, its steps."""

    values: np.ndarray
    prediction: Prediction
    residuals: np.ndarray
    converged: bool
    steps: int
    message: str


def _weighted(model: ForwardModel, values: np.ndarray) -> tuple[Prediction, np.ndarray]:
    prediction = model(values)
    observed = np.array([o.value for o in model.observations])
    sigma = np.array([o.sigma for o in model.observations])
    return prediction, (prediction.values - observed) / sigma


def least_squares(model: ForwardModel, start: np.ndarray, free: list[int] | None = None) -> LeastSquares:
    """Minimise chi^2 over the parameters ``free`` (indices; default all), the others held at ``start``."""
    import jax
    import jax.numpy as jnp
    import optimistix as optx

    parameters = model.parameters
    free = list(range(len(parameters))) if free is None else free
    observations = len(model.observations)
    cache: dict = {}

    def values_of(u: np.ndarray) -> np.ndarray:
        values = np.array(start, dtype=float)
        for index, k in enumerate(free):
            values[k] = parameters[k].from_free(float(u[index]))
        return values

    def evaluate(u) -> tuple[np.ndarray, np.ndarray]:
        u = np.asarray(u, dtype=float)
        key = u.tobytes()
        if key not in cache:
            try:
                prediction, residuals = _weighted(model, values_of(u))
                sigma = np.array([o.sigma for o in model.observations])
                slopes = np.array([parameters[k].slope(float(u[i])) for i, k in enumerate(free)])
                jacobian = prediction.jacobian[:, free] * slopes[None, :] / sigma[:, None]
            except Exception:  # an unusable trial point (a scene value out of range, no solution): a failed step
                residuals, jacobian = np.full(observations, np.nan), np.full((observations, len(free)), np.nan)
            cache.clear()
            cache[key] = (residuals, jacobian)
        return cache[key]

    shapes = (
        jax.ShapeDtypeStruct((observations,), jnp.float64),
        jax.ShapeDtypeStruct((observations, len(free)), jnp.float64),
    )

    @jax.custom_jvp
    def residual(u):
        return jax.pure_callback(lambda v: evaluate(v)[0], shapes[0], u)

    @residual.defjvp
    def residual_jvp(primals, tangents):
        (u,), (du,) = primals, tangents
        value, jacobian = jax.pure_callback(evaluate, shapes, u)
        return value, jacobian @ du

    u0 = jnp.array([parameters[k].to_free(float(start[k])) for k in free])
    solution = optx.least_squares(
        lambda u, _: residual(u),
        optx.LevenbergMarquardt(rtol=RTOL, atol=ATOL),
        u0,
        max_steps=MAX_STEPS,
        throw=False,
    )
    values = values_of(np.asarray(solution.value))
    prediction, residuals = _weighted(model, values)
    converged = bool(solution.result == optx.RESULTS.successful) and bool(np.all(np.isfinite(residuals)))
    message = "converged" if converged else f"least squares stopped: {optx.RESULTS[solution.result] or 'no value'}"
    if prediction.message and not np.all(np.isfinite(residuals)):
        message = f"least squares stopped where the model gives no value: {prediction.message}"
    return LeastSquares(values, prediction, residuals, converged, int(solution.stats["num_steps"]), message)


@dataclass(frozen=True)
class Uncertainty:
    """Standard errors, correlations and the covariance in the parameters' own units; ``determined``
    False (with the reason in ``message``) where the data do not fix every parameter."""

    standard_errors: np.ndarray
    correlations: np.ndarray
    covariance: np.ndarray
    condition: float
    determined: bool
    message: str


def determination(model: ForwardModel, jacobian: np.ndarray) -> tuple[bool, str, float]:
    """Whether the observations determine every parameter at a point with this Jacobian (observations
    x parameters, unweighted): (determined, why not, condition number of J^T W J in relative units)."""
    keys = [p.key for p in model.parameters]
    if len(model.observations) < len(keys):
        return False, f"{len(model.observations)} observation(s) cannot determine {len(keys)} parameters", math.inf
    sigma = np.array([o.sigma for o in model.observations])
    if not np.all(np.isfinite(jacobian)):
        return False, "the model gives no derivative here", math.inf
    weighted = jacobian / sigma[:, None]
    norms = np.linalg.norm(weighted, axis=0)
    scale = max(float(norms.max()), 1e-300)
    zero = [key for key, n in zip(keys, norms) if n <= 1e-12 * scale or n == 0.0]
    if zero:
        return False, f"the observations do not depend on {', '.join(zero)} (a zero column of the Jacobian)", math.inf
    singular = np.linalg.svd(weighted / norms[None, :], compute_uv=False)
    condition = float((singular[0] / singular[-1]) ** 2) if singular[-1] > 0 else math.inf
    if condition > IDENTIFIABILITY:
        return (
            False,
            f"chi^2 is flat along a combination of {', '.join(keys)} (condition number {condition:.3g} of J^T W J): "
            "the observations cannot separate them",
            condition,
        )
    return True, "", condition


def uncertainty(model: ForwardModel, jacobian: np.ndarray) -> Uncertainty:
    """The Gauss-Newton covariance (J^T W J)^-1 at the fit (module docstring)."""
    determined, message, condition = determination(model, jacobian)
    count = len(model.parameters)
    if not determined:
        nan = np.full(count, np.nan)
        return Uncertainty(
            nan, np.full((count, count), np.nan), np.full((count, count), np.nan), condition, False, message
        )
    sigma = np.array([o.sigma for o in model.observations])
    weighted = jacobian / sigma[:, None]
    covariance = np.linalg.inv(weighted.T @ weighted)
    errors = np.sqrt(np.diag(covariance))
    return Uncertainty(errors, covariance / np.outer(errors, errors), covariance, condition, True, "determined")
