"""``equilibrium`` and ``period``: the stable state of a platelet (flexible or rigid) found directly,
and the tumbling period of a flexible one from its quasi-static states, neither by time stepping."""

from collections.abc import Callable, Sequence

from dynplate.api.result import Result
from dynplate.api.scenes import SceneLike, as_scene, with_sensitivities
from dynplate.core.flow import require_shear
from dynplate.core.limits import DEFAULT_PERIOD_TOLERANCE
from dynplate.core.validation import check_period_options


def equilibrium(
    scene: SceneLike,
    *,
    overrides: Sequence[str] = (),
    tolerance: float | None = None,
    progress: Callable[[float, str], None] | None = None,
    sensitivities: bool | None = None,
) -> Result:
    """phi_c, the deflection n0(-1) and the branch followed to them (``dynplate equilibrium``), with
    the accuracy and health fields; ``tolerance`` (relative, phi_c and n0(-1)) overrides the scene's
    ``numerics.tolerance``. A scene in physical units adds ``physical`` (phi_c in degrees, the
    deflection in nm). ``sensitivities`` (default: the scene's ``numerics.sensitivities``) adds the
    exact derivatives of phi_c and n0(-1) (:mod:`dynplate.sensitivity.tasks`)."""
    scene = with_sensitivities(as_scene(scene, overrides, tolerance), sensitivities)
    require_shear(scene.flow, "equilibrium")
    from dynplate.api.preflight import before_computing

    before_computing()
    if scene.numerics.sensitivities:
        from dynplate.sensitivity.tasks import equilibrium_with_sensitivities

        record = equilibrium_with_sensitivities(scene, progress=progress)
    else:
        from dynplate.coupled.stable_state import stable_state

        record = stable_state(scene, progress=progress)
    if scene.physical is not None:
        record["physical"] = scene.physical.results(phi_c=record.get("phi_c"), deflection=record.get("deflection"))
    return Result("equilibrium", record)


def period(
    scene: SceneLike,
    *,
    overrides: Sequence[str] = (),
    points: int = 32,
    tolerance: float | None = None,
    sensitivities: bool | None = None,
) -> Result:
    """The tumbling period of a flexible platelet, 2 int_0^pi dphi / |Omega|, from ``points``
    quasi-static states doubled until ``tolerance`` (relative) is met (``dynplate period``).
    ``sensitivities`` (default: the scene's ``numerics.sensitivities``) adds the period's exact
    derivatives in the slip, the rigidity and a/b (:mod:`dynplate.sensitivity.quasi_static`)."""
    scene = with_sensitivities(as_scene(scene, overrides, tolerance), sensitivities)
    require_shear(scene.flow, "period")
    check_period_options(points, tolerance or DEFAULT_PERIOD_TOLERANCE)
    from dynplate.api.preflight import before_computing

    before_computing()
    if scene.numerics.sensitivities:
        from dynplate.sensitivity.tasks import period_with_sensitivities

        record = period_with_sensitivities(scene, points=points)
    else:
        from dynplate.dynamics.period import quasi_static_period

        record = quasi_static_period(scene, points=points)
    if scene.physical is not None:
        record["physical"] = scene.physical.results(period=record.get("period"))
    return Result("period", record)
