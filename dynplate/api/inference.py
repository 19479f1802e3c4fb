"""``sensitivities`` and ``infer``: the exact derivatives of a scene's results in its parameters, and
the parameters that explain measured orientations, periods or viscosities (``dynplate infer``)."""

import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from dynplate.api.result import Result
from dynplate.api.scenes import SceneLike, as_scene
from dynplate.core.validation import ParameterError, check_real

SENSITIVITY_TASKS = ("equilibrium", "brownian", "rheology")
ObservationsLike = Mapping[str, tuple[float, float]] | Sequence[str]


def sensitivities(
    scene: SceneLike, task: str = "equilibrium", *, overrides: Sequence[str] = (), peclet: float | None = None
) -> Result:
    """The derivatives of ``task``'s headline results (equilibrium: phi_c, n0(-1); brownian: the
    moments; rheology: [eta], N1) in the scene's continuous parameters, exactly (the ``sensitivities``
    field of that command with ``--sensitivities``), with the results themselves."""
    if task not in SENSITIVITY_TASKS:
        raise ParameterError(f"task = {task!r}: choose one of {', '.join(SENSITIVITY_TASKS)}")
    from dynplate.api import flexible, suspension

    headline: tuple[str, ...]
    if task == "equilibrium":
        result = flexible.equilibrium(scene, overrides=overrides, sensitivities=True)
        headline = ("phi_c", "deflection")
    elif task == "brownian":
        result = suspension.brownian(scene, overrides=overrides, peclet=peclet, sensitivities=True)
        headline = ("mean_cos_2phi", "order_parameter", "mean_rotation_rate")
    else:
        result = suspension.rheology(scene, overrides=overrides, peclet=peclet, sensitivities=True)
        headline = ("intrinsic_viscosity", "normal_stress_coefficient")
    values = {name: result.get(name) for name in headline}
    found = result.get("sensitivities")
    return Result(
        "sensitivities",
        {
            "task": task,
            **values,
            "converged": found is not None and result.get("converged", True) is not False,
            **(found or {"message": f"no {task} result to differentiate: {result.get('status')}"}),
        },
    )


def _observations(observations: ObservationsLike):
    from dynplate.inference.observations import observation, parse_observation

    if isinstance(observations, Mapping):
        return [observation(name, *pair) for name, pair in observations.items()]
    return [parse_observation(text) for text in observations]


def infer(
    scene: SceneLike,
    observations: ObservationsLike,
    fit: Sequence[str],
    *,
    overrides: Sequence[str] = (),
    peclet: float | None = None,
    profile: str | None = None,
    output: str | Path | None = None,
    before_work: Callable[[], None] | None = None,
) -> Result:
    """Fit the scene parameters ``fit`` (keys such as ``platelet.slip_length`` or
    ``physical.slip_length``, started at the scene's values) to ``observations`` ({name: (value,
    sigma)} or ["NAME=VALUE+-SIGMA", ...]; names in :data:`dynplate.inference.observations.OBSERVABLES`)
    by weighted least squares with the exact Jacobian (``dynplate infer``): the best fit, standard
    errors and correlations, residuals and model values, ``converged`` and a message; ``profile``
    (one of ``fit``) adds chi^2 along it, drawn to ``output``. ``peclet``: for Brownian observables
    where the scene gives none. ``before_work``: called once the input is checked (the command line
    switches on float64 and its caches there)."""
    from dynplate.inference.observations import check_observations
    from dynplate.inference.parameters import fit_parameter

    scene = as_scene(scene, overrides)
    found = _observations(observations)
    if not fit:
        raise ParameterError("no parameter to fit: give at least one --fit KEY (e.g. platelet.slip_length)")
    if len(set(fit)) != len(fit):
        raise ParameterError(f"--fit {sorted(k for k in fit if list(fit).count(k) > 1)[0]!r} given twice")
    parameters = [fit_parameter(scene, key) for key in fit]
    if peclet is not None:
        peclet = check_real("peclet", peclet, minimum=1e-4, maximum=1e9)
    check_observations(scene, found, peclet)
    if profile is not None and profile not in fit:
        raise ParameterError(f"--profile {profile!r}: profile one of the fitted parameters ({', '.join(fit)})")
    if profile is not None and output is None:
        raise ParameterError("--profile needs -o FIGURE.png for its plot")
    if before_work is not None:
        before_work()
    from dynplate.api.preflight import before_computing

    before_computing()
    from dynplate.inference.report import run_fit

    start = time.perf_counter()
    record = run_fit(scene, parameters, found, peclet=peclet, profile=profile, output=output)
    return Result("infer", {**record, "wall_time_s": time.perf_counter() - start})
