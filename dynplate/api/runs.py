"""``simulate``, ``analyze`` and ``plot``: a scene's trajectory (or Brownian paths) written to a file
as it goes, what a run file says, and its figure."""

from collections.abc import Callable, Sequence
from pathlib import Path

from dynplate.api.result import Result
from dynplate.api.scenes import SceneLike, as_scene
from dynplate.core.flow import require_shear
from dynplate.core.validation import ParameterError, check_figure_path


def simulate(
    scene: SceneLike,
    output: str | Path | None = None,
    *,
    overrides: Sequence[str] = (),
    resume: bool = False,
    progress: Callable[[float, str], None] | None = None,
):
    """Integrate the scene (``dynplate simulate``) into ``output`` (default: its ``[output] file``);
    ``resume=True`` continues the run already in ``output``. Returns the
    :class:`~dynplate.io.trajectory.Trajectory` (``to_dict()``: what the command prints), or for a
    Brownian scene (``run.peclet``) a :class:`Result` of its paths' statistics. Raises ParameterError
    before any work for a bad scene or output (an existing file without ``resume``, a missing one
    with it)."""
    from dynplate.api.preflight import before_computing

    scene = as_scene(scene, overrides)
    output = Path(output if output is not None else scene.output.file)
    if resume and not output.is_file():
        raise ParameterError(f"--resume {str(output)!r}: no such trajectory file")
    if not resume and output.exists():
        raise ParameterError(
            f"output file {str(output)!r} exists; choose another -o, remove it, or continue it with --resume {output}"
        )
    before_computing()
    if scene.model.shape_dynamics == "dynamic":
        if scene.run.peclet is not None:
            raise ParameterError(
                "run.peclet: Brownian paths are for the rigid and quasi-static modes, not the dynamic shape"
            )
        from integrators.shape_dynamics import simulate_shape

        return simulate_shape(scene, output, progress=progress, resume=resume)
    if scene.run.peclet is not None:  # Brownian: Langevin paths (integrators.langevin)
        require_shear(scene.flow, "a Brownian run (run.peclet)")
        if resume:
            raise ParameterError("--resume: a Brownian run (run.peclet) cannot be continued; run it again")
        from integrators.langevin import simulate_brownian_scene

        return Result("simulate", simulate_brownian_scene(scene, output))
    from integrators import simulate as integrate

    return integrate(scene, output, progress=progress, resume=resume)


def analyze(path: str | Path) -> Result:
    """What a run file says (``dynplate analyze``): a trajectory's outcome, phi_c or period with its
    error estimate, revolutions; for a run that was killed, what the file holds so far; for Brownian
    paths their moments beside the Fokker-Planck values. Raises ParameterError naming what the file
    is when it is not a run file."""
    from dynplate.io.run_file import file_kind

    kind = file_kind(path, "analyze")
    if kind == "shape_dynamics":
        from dynplate.dynamics.shape_analysis import shape_summary
        from dynplate.io.shape_file import read_shape_run

        return Result("analyze", {**shape_summary(read_shape_run(path)), "file": str(path)})
    if kind == "brownian":
        from dynplate.io.brownian_file import read_brownian

        return Result("analyze", {**brownian_summary(read_brownian(path)), "file": str(path)})
    from dynplate.io.trajectory import read_trajectory

    return Result("analyze", {**read_trajectory(path).to_dict(), "file": str(path)})


def brownian_summary(paths) -> dict:
    """A Brownian file's outcome, its paths' moments after a burn-in of a tenth of the time saved,
    with standard errors, beside the Fokker-Planck values of the drift the paths followed."""
    from dynplate.io.brownian_file import path_statistics
    from dynplate.suspension.fokker_planck import Drift, fourier_solution

    attributes = paths.attributes
    statistics = path_statistics(paths, paths.t[-1] / 10 if paths.t.size else 0.0)
    density = fourier_solution(Drift.tabulated(*paths.drift_coefficients), float(attributes["peclet"]))
    return {
        "outcome": paths.outcome,
        "message": paths.message,
        "peclet": attributes.get("peclet"),
        "bretherton": attributes.get("bretherton"),
        "realisations": paths.realisations,
        "saved_times": int(paths.t.size),
        "t_final": float(paths.t[-1]) if paths.t.size else None,
        "seed": attributes.get("seed"),
        **statistics,
        "fokker_planck": {key: value for key, value in density.record().items() if key.startswith("mean_")},
        "wall_time_s": attributes.get("wall_time_s"),
    }


def plot(path: str | Path, output: str | Path) -> Result:
    """The figure of a run file (``dynplate plot``): phi(t) and Omega(phi) of a trajectory, or the
    orientation histogram of Brownian paths against their Fokker-Planck density."""
    check_figure_path("-o", output)
    from dynplate.io.run_file import file_kind

    kind = file_kind(path, "plot")
    if kind == "shape_dynamics":
        from dynplate.io.shape_file import read_shape_run
        from dynplate.plots.shape import plot_shape_run

        return Result("plot", {"figure": str(plot_shape_run(read_shape_run(path), output))})
    if kind == "brownian":
        from dynplate.io.brownian_file import read_brownian
        from dynplate.plots.trajectory import plot_brownian

        return Result("plot", {"figure": str(plot_brownian(read_brownian(path), output))})
    from dynplate.io.trajectory import read_trajectory
    from dynplate.plots.trajectory import plot_trajectory

    return Result("plot", {"figure": str(plot_trajectory(read_trajectory(path), output))})


def animate(path: str | Path, output: str | Path, *, frames: int = 120) -> Result:
    """A GIF of a dynamic-shape run's platelet moving (``dynplate animate``). Raises ParameterError for
    an output that is not .gif, a frame count outside [2, 2000] or a file that is not a dynamic-shape
    run."""
    from dynplate.core.validation import check_integer

    if Path(output).suffix.lower() != ".gif":
        raise ParameterError(f"-o {str(output)!r}: the animation is written as a GIF; give a path ending in .gif")
    check_integer("--frames", frames, minimum=2, maximum=2000)
    from dynplate.io.run_file import file_kind

    kind = file_kind(path, "animate")
    if kind != "shape_dynamics":
        raise ParameterError(
            f"animate: {str(path)!r} is a {kind} file; animate shows the shape of a run with "
            'model.shape_dynamics = "dynamic"'
        )
    from dynplate.io.shape_file import read_shape_run
    from dynplate.plots.shape import animate_shape_run

    return Result("animate", {"animation": str(animate_shape_run(read_shape_run(path), output, frames=frames))})
