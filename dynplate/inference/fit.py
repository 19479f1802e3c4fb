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
RTOL, ATOL = 1e-9, 1e-11  # optimistix's Levenberg-Marquardt stopping tolerances (on u and on the residuals)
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
    import jax.numpy as jnp
    import optimistix as optx

    parameters = model.parameters
    free = list(range(len(parameters))) if free is None else free
    u0 = jnp.array([parameters[k].to_free(float(start[k])) for k in free])
    solution = _solver(model, tuple(free))(u0, jnp.asarray(start, dtype=float), _observed(model))
    values = _values(model, free, np.asarray(solution.value), np.asarray(start, dtype=float))
    prediction, residuals = _weighted(model, values)
    converged = bool(solution.result == optx.RESULTS.successful) and bool(np.all(np.isfinite(residuals)))
    message = "converged" if converged else "least squares stopped before converging"
    if solution.result != optx.RESULTS.successful:
        message += f" ({solution.result})"
    if prediction.message and not np.all(np.isfinite(residuals)):
        message = f"least squares stopped where the model gives no value: {prediction.message}"
    return LeastSquares(values, prediction, residuals, converged, int(solution.stats["num_steps"]), message)


def _observed(model: ForwardModel):
    import jax.numpy as jnp

    return jnp.array([[o.value, o.sigma] for o in model.observations])


def _values(model: ForwardModel, free: list[int], u: np.ndarray, start: np.ndarray) -> np.ndarray:
    values = np.array(start, dtype=float)
    for index, k in enumerate(free):
        values[k] = model.parameters[k].from_free(float(u[index]))
    return values


def _solver(model: ForwardModel, free: tuple[int, ...]):
    """The compiled Levenberg-Marquardt solve over ``free`` of this model, (u0, start, observed) ->
    solution, built once per model and set of free parameters (a refit with new observed values, or a
    profile's next point, compiles nothing)."""
    if free in model.solvers:
        return model.solvers[free]
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import optimistix as optx

    parameters, observations = model.parameters, len(model.observations)
    cache: dict = {}

    def evaluate(u, start, observed) -> tuple[np.ndarray, np.ndarray]:
        u, start, observed = (np.asarray(a, dtype=float) for a in (u, start, observed))
        key = u.tobytes() + start.tobytes() + observed.tobytes()
        if key not in cache:
            try:
                prediction = model(_values(model, list(free), u, start))
                residuals = (prediction.values - observed[:, 0]) / observed[:, 1]
                slopes = np.array([parameters[k].slope(float(u[i])) for i, k in enumerate(free)])
                jacobian = prediction.jacobian[:, list(free)] * slopes[None, :] / observed[:, 1:2]
            except Exception:  # an unusable trial point (a value out of range, no solution): a failed step
                residuals, jacobian = np.full(observations, np.nan), np.full((observations, len(free)), np.nan)
            cache.clear()
            cache[key] = (residuals, jacobian)
        return cache[key]

    shapes = (
        jax.ShapeDtypeStruct((observations,), jnp.float64),
        jax.ShapeDtypeStruct((observations, len(free)), jnp.float64),
    )

    @jax.custom_jvp
    def residual(u, start, observed):
        return jax.pure_callback(lambda *a: evaluate(*a)[0], shapes[0], u, start, observed)

    @residual.defjvp
    def residual_jvp(primals, tangents):
        value, jacobian = jax.pure_callback(evaluate, shapes, *primals)
        return value, jacobian @ tangents[0]

    @eqx.filter_jit
    def solve(u0, start, observed):
        return optx.least_squares(
            lambda u, args: residual(u, *args),
            optx.LevenbergMarquardt(rtol=RTOL, atol=ATOL),
            u0,
            args=(start, observed),
            max_steps=MAX_STEPS,
            throw=False,
        )

    model.solvers[free] = solve
    return solve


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
