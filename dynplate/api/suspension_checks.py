"""The checks the brownian and rheology commands make before any work: a Peclet number in range (given,
or the scene's ``run.peclet``, or its [physical] temperature and depth) and a sweep option with a figure
to draw."""

from dynplate.core.scene import Scene
from dynplate.core.validation import ParameterError, check_figure_path, check_integer, check_real
from dynplate.suspension.fokker_planck import PECLET_RANGE
from dynplate.suspension.scene_drift import has_peclet


def check_peclet(scene: Scene, peclet: float | None) -> None:
    """Before any work: ``peclet`` in range, or the scene gives one (:func:`has_peclet`)."""
    if peclet is not None:
        check_real("--peclet", peclet, minimum=PECLET_RANGE[0], maximum=PECLET_RANGE[1])
    elif not has_peclet(scene, None):
        raise ParameterError(
            "--peclet is required unless the scene gives run.peclet or its [physical] "
            "section gives temperature and depth (the body's extent along the "
            "vorticity), from which Pe follows"
        )


def check_sweep(name: str, sweep: list[float] | None, minimum: float, maximum: float, output) -> None:
    """A START STOP COUNT sweep option: START, STOP in range and ascending, COUNT >= 2, a plot file."""
    if sweep is None:
        return
    start, stop, count = sweep
    check_real(f"{name} START", start, minimum=minimum, maximum=maximum)
    check_real(f"{name} STOP", stop, minimum=start, maximum=maximum)
    check_integer(f"{name} COUNT", count, minimum=2, maximum=10000)
    if output is None:
        raise ParameterError(f"{name} needs -o OUT.png for its plot")
    check_figure_path("-o", output)


def check_rheology_options(scene: Scene, peclet: float | None, peclet_sweep, slip_sweep, output) -> bool:
    """The rheology command's options, before any work; returns whether the result is Brownian (a
    Peclet number is given or the scene gives one)."""
    check_sweep("--peclet-sweep", None if peclet_sweep is None else list(peclet_sweep), *PECLET_RANGE, output)
    check_sweep("--slip-sweep", None if slip_sweep is None else list(slip_sweep), 1e-8, 1e8, output)
    if peclet_sweep is not None and slip_sweep is not None:
        raise ParameterError("--peclet-sweep and --slip-sweep: give one sweep per call")
    if slip_sweep is not None and not scene.platelet.is_rigid:
        raise ParameterError(
            f"--slip-sweep with platelet.rigidity = {scene.platelet.rigidity:g}: the slip "
            "sweep is rigid-only (a flexible one needs a quasi-static table per slip "
            "length; run `dynplate rheology` per slip length, or `dynplate sweep`)"
        )
    brownian = has_peclet(scene, peclet)
    if brownian:
        check_peclet(scene, peclet)
    return brownian
