"""``brownian`` and ``rheology``: the steady orientation statistics of a Brownian platelet
(Fokker-Planck) and the dilute suspension's intrinsic viscosity and normal stress coefficient,
deterministic or Brownian, with sweeps in the Peclet number or the slip length drawn to a figure."""

import time
from collections.abc import Sequence
from pathlib import Path

from dynplate.api.result import Result
from dynplate.api.scenes import SceneLike, as_scene, with_sensitivities
from dynplate.api.suspension_checks import check_peclet, check_rheology_options, check_sweep
from dynplate.core.flow import require_shear
from dynplate.suspension.fokker_planck import PECLET_RANGE

Sweep = tuple[float, float, int] | None  # (start, stop, count), geometric


def brownian(
    scene: SceneLike,
    *,
    overrides: Sequence[str] = (),
    peclet: float | None = None,
    peclet_sweep: Sweep = None,
    output: str | Path | None = None,
    sensitivities: bool | None = None,
) -> Result:
    """The steady orientation distribution at ``peclet`` (default: the scene's ``run.peclet``, else its
    [physical] temperature and depth): moments, most probable angle, mean rotation rate, critical Pe
    (``dynplate brownian``); ``peclet_sweep`` adds the order parameter and mean rate over a range of
    Pe, drawn to ``output`` (``to_dataset("peclet_sweep")``). ``sensitivities`` (default: the scene's
    ``numerics.sensitivities``) adds the moments' exact derivatives (:mod:`dynplate.sensitivity.tasks`)."""
    scene = with_sensitivities(as_scene(scene, overrides), sensitivities)
    require_shear(scene.flow, "brownian")
    check_sweep("--peclet-sweep", list(peclet_sweep) if peclet_sweep else None, *PECLET_RANGE, output)
    check_peclet(scene, peclet)
    from dynplate.api.preflight import before_computing

    before_computing()
    import numpy as np

    from dynplate.plots.suspension import plot_peclet_sweep
    from dynplate.suspension.fokker_planck import critical_peclet, fourier_solution, order_parameter
    from dynplate.suspension.fokker_planck import peclet_sweep as sweep_peclet
    from dynplate.suspension.scene_drift import scene_drift, scene_peclet

    start = time.perf_counter()
    drift = scene_drift(scene)
    peclet_from_physical = peclet is None and scene.run.peclet is None
    peclet = scene_peclet(scene, peclet, drift.resistance)
    statistics = fourier_solution(drift.drift, peclet)
    record = {**statistics.record(), **drift.record, "critical_peclet": critical_peclet(drift.drift)}
    record["order_parameter"] = order_parameter(statistics)
    if scene.numerics.sensitivities and statistics.converged:
        from dynplate.sensitivity.tasks import brownian_sensitivities

        record["sensitivities"] = brownian_sensitivities(
            scene, drift, statistics, peclet_from_physical=peclet_from_physical
        )
    if peclet_sweep is not None:
        low, high, count = peclet_sweep
        swept = sweep_peclet(drift.drift, np.geomspace(low, high, int(count)))
        bretherton = drift.record["bretherton"]
        title = (
            f"B = {bretherton:.6g}"
            if bretherton is not None
            else f"rigidity {scene.platelet.rigidity:g} (quasi-static table)"
        )
        record["peclet_sweep"] = {**swept, "figure": plot_peclet_sweep(swept, title, output)}
    if scene.physical is not None:
        record["physical"] = scene.physical.results(phi_c=record["phi_c"], peclet=peclet)
    return Result("brownian", {**record, "wall_time_s": time.perf_counter() - start})


def rheology(
    scene: SceneLike,
    *,
    overrides: Sequence[str] = (),
    peclet: float | None = None,
    peclet_sweep: Sweep = None,
    slip_sweep: Sweep = None,
    output: str | Path | None = None,
    sensitivities: bool | None = None,
) -> Result:
    """The stresslet, intrinsic viscosity and first normal stress coefficient of a dilute suspension of
    the scene's platelets (``dynplate rheology``): Brownian where a Peclet number is given (or the
    scene gives one), deterministic otherwise; ``peclet_sweep`` or ``slip_sweep`` (rigid only) adds
    them over a range, drawn to ``output``. ``sensitivities`` (default: the scene's
    ``numerics.sensitivities``) adds the exact derivatives of [eta] and the normal stress coefficient
    (:mod:`dynplate.sensitivity.tasks`)."""
    scene = with_sensitivities(as_scene(scene, overrides), sensitivities)
    require_shear(scene.flow, "rheology")
    brownian_peclet = check_rheology_options(scene, peclet, peclet_sweep, slip_sweep, output)
    from dynplate.api.preflight import before_computing

    before_computing()
    import numpy as np

    from dynplate.plots.suspension import plot_peclet_rheology, plot_slip_rheology
    from dynplate.suspension.fokker_planck import fourier_solution, order_parameter
    from dynplate.suspension.scene_drift import peclet_rheology_sweep, scene_drift, scene_peclet, slip_rheology_sweep

    start = time.perf_counter()
    drift = scene_drift(scene)
    record = dict(drift.record)
    statistics = None
    peclet_from_physical = peclet is None and scene.run.peclet is None
    if brownian_peclet:
        statistics = fourier_solution(drift.drift, scene_peclet(scene, peclet, drift.resistance))
        record |= {
            "order_parameter": order_parameter(statistics),
            "mean_cos_2phi": statistics.mean_cos_2phi,
            "mean_sin_2phi": statistics.mean_sin_2phi,
            "converged": statistics.converged,
        }
    rheology = drift.rheology(statistics)
    record |= rheology.record()
    if scene.numerics.sensitivities and (statistics is None or statistics.converged):
        from dynplate.sensitivity.tasks import rheology_sensitivities

        record["sensitivities"] = rheology_sensitivities(
            scene, drift, statistics, rheology, peclet_from_physical=peclet_from_physical
        )
    if drift.table is not None:
        record["stresslet_error_estimate"] = drift.bent_stresslets.error_estimate
    title = f"a/b = {record['aspect_ratio']:g}, lambda/a = {record['slip_length']:g}"
    if peclet_sweep is not None:
        low, high, count = peclet_sweep
        swept = peclet_rheology_sweep(drift, np.geomspace(low, high, int(count)))
        record["peclet_sweep"] = {**swept, "figure": plot_peclet_rheology(swept, title, output)}
    if slip_sweep is not None:
        low, high, count = slip_sweep
        swept = slip_rheology_sweep(scene, np.geomspace(low, high, int(count)), rheology.peclet)
        title = f"a/b = {record['aspect_ratio']:g}" + (
            "" if rheology.peclet is None else f", Pe = {rheology.peclet:.3g}"
        )
        record["slip_sweep"] = {**swept, "figure": plot_slip_rheology(swept, title, output)}
    if scene.physical is not None:
        record["physical"] = scene.physical.results(
            phi_c=record["phi_c"],
            peclet=rheology.peclet,
            intrinsic_viscosity=rheology.intrinsic_viscosity,
            normal_stress_coefficient=rheology.normal_stress_coefficient,
        )
    return Result("rheology", {**record, "wall_time_s": time.perf_counter() - start})
