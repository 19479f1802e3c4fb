"""Command line: ``dynplate omega | critical-slip | simulate | analyze | plot | equilibrium | period |
brownian | rheology | sweep | plot-sweep``.

Each subcommand prints a readable table, or with ``--json`` one JSON object on one line (valid JSON:
NaN as null, infinities as "inf"; the machine-readable contract documented in docs/guide/commands.md). Bad input
exits with status 2 and a message naming the parameter and its allowed range, before any computation
(and before JAX is imported: the modules imported here are light). A computation that cannot produce
its result exits with status 1 and says why; a result with ``converged`` false or a failed run exits 1
too. Ctrl-C exits 130 and SIGTERM 143, a run's file keeping every step so far.
"""

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from dynplate.core.limits import (
    CRITICAL_SLIP_METHODS,
    DEFAULT_JOINT_LEVELS,
    DEFAULT_NODES_PER_PANEL,
    DEFAULT_PERIOD_TOLERANCE,
    DEFAULT_RESOLUTION,
)
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.platelet import enable_float64 as _float64_only
from dynplate.core.validation import ComputationError, ParameterError, check_period_options, check_real
from dynplate.io.json_records import json_safe


def _add_discretization(parser: argparse.ArgumentParser, headline: str) -> None:
    parser.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help=f"requested accuracy of {headline}: dynplate chooses the cheapest "
        "discretisation that meets it and reports error_estimate (an explicit "
        "--resolution, --nodes-per-panel or --joint-levels overrides it)",
    )
    parser.add_argument(
        "--resolution",
        type=float,
        default=None,
        help=f"panels per half face (graded to the edges); default {DEFAULT_RESOLUTION}",
    )
    parser.add_argument(
        "--nodes-per-panel",
        type=float,
        default=None,
        help=f"Gauss-Legendre nodes per panel; default {DEFAULT_NODES_PER_PANEL}",
    )
    parser.add_argument(
        "--joint-levels",
        type=float,
        default=None,
        help=f"dyadic panel refinements at the curvature jumps of the graphene edge; default {DEFAULT_JOINT_LEVELS}",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _add_scene_tolerance(parser: argparse.ArgumentParser, headline: str) -> None:
    parser.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help=f"requested relative accuracy of {headline} (overrides numerics.tolerance); "
        "the discretisation is chosen to meet it unless the scene fixes it",
    )


def _add_sweep(command: argparse.ArgumentParser, option: str, text: str) -> None:
    command.add_argument(
        option,
        type=float,
        nargs=3,
        default=None,
        metavar=("START", "STOP", "COUNT"),
        help=f"also {text} (geometric), plotted to -o",
    )


def _add_overrides(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scene value, e.g. --set platelet.slip_length=0.5 (repeatable)",
    )


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dynplate",
        description="Thin slippery platelets in shear flow u = y e_x (nondimensional: a = 1, shear rate 1).",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    omega = commands.add_parser("omega", help="rotation rate Omega = dphi/dt of a rigid platelet")
    omega.add_argument("--shape", default="graphene", help="graphene | ellipse | circle")
    omega.add_argument(
        "--aspect-ratio",
        type=float,
        default=None,
        help="a/b (ellipse: semi-axes 1 and 1/A); 1 or omitted for the circle",
    )
    omega.add_argument("--layers", type=float, default=1, help="graphene layers n >= 1")
    omega.add_argument("--slip-length", type=float, default=0.0, help="lambda/a >= 0")
    omega.add_argument("--phi", type=float, default=0.0, help="orientation angle (radians)")
    _add_discretization(omega, "Omega (absolute, in units of the shear rate)")

    critical = commands.add_parser(
        "critical-slip",
        help="critical slip length lambda_c of graphene: rigid (Omega(0) = 0) or flexible "
        "(--rigidity; --method omega or trajectory)",
    )
    critical.add_argument("--aspect-ratio", type=float, required=True, help="a/b > 1")
    critical.add_argument("--layers", type=float, default=1, help="graphene layers n >= 1")
    critical.add_argument(
        "--rigidity",
        type=float,
        default=float("inf"),
        help="sigma-tilde > 0 for a flexible platelet (default inf: rigid)",
    )
    critical.add_argument(
        "--method",
        choices=CRITICAL_SLIP_METHODS,
        default="omega",
        help="omega (default): root of Omega(phi = 0) with the shape at phi = 0; "
        "trajectory: the slip separating aligning from non-aligning "
        "quasi-static trajectories from phi0 = 0 (the paper's definition; "
        "bisection to --tolerance/4, default width 1e-4)",
    )
    _add_discretization(critical, "lambda_c (relative)")

    simulate = commands.add_parser("simulate", help="integrate phi(t) for a scene, write an HDF5 trajectory")
    simulate.add_argument("scene", help="scene file (TOML), see examples/scenes/")
    simulate.add_argument("-o", "--output", default=None, help="HDF5 file to create (default: [output] file)")
    simulate.add_argument(
        "--resume",
        default=None,
        metavar="OUT.h5",
        help="continue the interrupted, failed or killed run in this file (same scene)",
    )
    _add_overrides(simulate)
    simulate.add_argument("--json", action="store_true", help="print the outcome as one JSON object")

    analyze = commands.add_parser("analyze", help="outcome, phi_c or period of a trajectory file")
    analyze.add_argument("trajectory", help="HDF5 file written by dynplate simulate")
    analyze.add_argument("--json", action="store_true", help="print one JSON object")

    equilibrium = commands.add_parser(
        "equilibrium", help="stable state of a (flexible) platelet: phi_c, shape and deflection"
    )
    equilibrium.add_argument("scene", help="scene file (TOML) with a finite platelet.rigidity")
    _add_overrides(equilibrium)
    _add_scene_tolerance(equilibrium, "phi_c and n0(-1)")
    equilibrium.add_argument("--json", action="store_true", help="print one JSON object")

    period = commands.add_parser(
        "period", help="tumbling period of a flexible platelet from its quasi-static states (no trajectory)"
    )
    period.add_argument("scene", help="scene file (TOML) with a finite platelet.rigidity")
    period.add_argument(
        "--points",
        type=int,
        default=32,
        help="initial orientations in [0, pi), doubled until --tolerance is met (default 32)",
    )
    period.add_argument(
        "--tolerance",
        type=float,
        default=None,
        help="requested relative accuracy of the period (overrides numerics.tolerance): "
        "quadrature and, unless the scene fixes it, discretisation; without it, "
        f"the quadrature alone to {DEFAULT_PERIOD_TOLERANCE:g} on the scene's grid",
    )
    _add_overrides(period)
    period.add_argument("--json", action="store_true", help="print one JSON object")

    plot = commands.add_parser(
        "plot", help="plot phi(t) and Omega(phi) of a trajectory file, or the orientation histogram of a Brownian one"
    )
    plot.add_argument("trajectory", help="HDF5 file written by dynplate simulate")
    plot.add_argument("-o", "--output", required=True, help="figure to write (.png, .pdf, .svg, ...)")
    plot.add_argument("--json", action="store_true", help="print one JSON object")

    brownian = commands.add_parser(
        "brownian", help="steady orientation distribution of a Brownian platelet (Fokker-Planck)"
    )
    brownian.add_argument(
        "scene", help="scene file (TOML); a flexible platelet's drift is its quasi-static table's Omega*(phi)"
    )
    brownian.add_argument(
        "--peclet",
        type=float,
        default=None,
        help="rotary Peclet number shear rate / D_r (default: from the scene's [physical] temperature and depth)",
    )
    _add_sweep(brownian, "--peclet-sweep", "the order parameter and mean rotation rate at COUNT Pe from START to STOP")
    brownian.add_argument("-o", "--output", default=None, help="PNG of the Pe sweep")
    _add_overrides(brownian)
    brownian.add_argument("--json", action="store_true", help="print one JSON object")

    rheology = commands.add_parser(
        "rheology",
        help="stresslet, intrinsic viscosity and normal stress coefficient of a dilute suspension "
        "of platelets, deterministic or Brownian",
    )
    rheology.add_argument(
        "scene",
        help="scene file (TOML); a flexible platelet's stresslets are those of its quasi-static table's bent shapes",
    )
    rheology.add_argument(
        "--peclet",
        type=float,
        default=None,
        help="Brownian: average over the Fokker-Planck density at this Pe, with the "
        "Brownian stress (default: deterministic, or from [physical] temperature "
        "and depth where the scene gives them)",
    )
    _add_sweep(rheology, "--peclet-sweep", "[eta] and the normal stress coefficient at COUNT Pe")
    _add_sweep(
        rheology,
        "--slip-sweep",
        "[eta] and the normal stress coefficient at COUNT slip lengths lambda/a (Brownian too with a Pe)",
    )
    rheology.add_argument("-o", "--output", default=None, help="PNG of the sweep")
    _add_overrides(rheology)
    rheology.add_argument("--json", action="store_true", help="print one JSON object")

    sweep = commands.add_parser("sweep", help="run a task over a grid of scene values on Dask, write NetCDF")
    sweep.add_argument("sweep", help="sweep file (TOML): task, base scene, [axes]; see examples/sweeps/")
    sweep.add_argument(
        "-o", "--output", required=True, help="NetCDF file to write (continued if it holds the same sweep)"
    )
    sweep.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a running distributed scheduler, e.g. tcp://host:8786 (default: a local cluster)",
    )
    sweep.add_argument(
        "--workers",
        type=int,
        default=2,
        help="local cluster worker processes (default 2; 0: run the points in this process)",
    )
    sweep.add_argument("--json", action="store_true", help="print the summary as one JSON object")

    plot_sweep = commands.add_parser("plot-sweep", help="phase diagram (two axes) or curves (one) of a sweep")
    plot_sweep.add_argument("sweep_file", help="NetCDF file written by dynplate sweep")
    plot_sweep.add_argument("-o", "--output", required=True, help="PNG file to write")
    plot_sweep.add_argument(
        "--no-critical-curve", action="store_true", help="skip the critical slip curve lambda_c(a/b) on a phase diagram"
    )
    plot_sweep.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def enable_float64() -> None:
    """What every computing command does first: float64, and JAX's persistent compilation cache
    (:mod:`dynplate.runtime.compilation_cache`), so that a second call in a new process loads its compiled
    programs instead of compiling them."""
    from dynplate.runtime.compilation_cache import enable_compilation_cache

    _float64_only()
    enable_compilation_cache()


def _integer(value: float) -> int | float:
    return int(value) if float(value).is_integer() else value


def _discretization(args: argparse.Namespace) -> Discretization | None:
    """The discretisation the command line fixes (defaults for the values not given), or None."""
    if all(getattr(args, key) is None for key in ("resolution", "nodes_per_panel", "joint_levels")):
        return None
    return Discretization(
        DEFAULT_RESOLUTION if args.resolution is None else _integer(args.resolution),
        DEFAULT_NODES_PER_PANEL if args.nodes_per_panel is None else _integer(args.nodes_per_panel),
        DEFAULT_JOINT_LEVELS if args.joint_levels is None else _integer(args.joint_levels),
    )


def _emit(record: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(json_safe(record), allow_nan=False))
        return
    width = max(len(key) for key in record)
    for key, value in record.items():
        text = f"{value:.12g}" if isinstance(value, float) else str(value)
        print(f"{key:<{width}}  {text}")


def _omega(args: argparse.Namespace) -> dict:
    from dynplate.api.rigid import omega

    aspect = 1.0 if args.shape == "circle" and args.aspect_ratio is None else args.aspect_ratio
    platelet = Platelet(args.shape, aspect, _integer(args.layers), args.slip_length)
    discretization = _discretization(args)
    check_real("phi", args.phi)
    enable_float64()
    return omega(platelet, args.phi, discretization=discretization, tolerance=args.tolerance).to_dict()


def _critical_slip(args: argparse.Namespace) -> dict:
    from dynplate.api.rigid import critical_slip

    platelet = Platelet("graphene", args.aspect_ratio, _integer(args.layers), 0.0)
    discretization = _discretization(args)
    check_real("rigidity", args.rigidity, minimum=0.0, minimum_inclusive=False, allow_inf=True)
    enable_float64()
    return critical_slip(
        platelet, rigidity=args.rigidity, method=args.method, discretization=discretization, tolerance=args.tolerance
    ).to_dict()


def _simulate(args: argparse.Namespace) -> dict:
    from dynplate.api.runs import simulate
    from dynplate.api.scenes import as_scene

    scene = as_scene(args.scene, args.set)
    if args.resume is not None and args.output is not None:
        raise ParameterError(
            f"--resume {args.resume!r} and -o {args.output!r}: a resumed run continues "
            "in its own file; give one of them"
        )
    output = args.resume or args.output or scene.output.file
    if args.resume is not None and not Path(output).is_file():
        raise ParameterError(f"--resume {output!r}: no such trajectory file")
    if args.resume is None and Path(output).exists():
        raise ParameterError(
            f"output file {output!r} exists; choose another -o, remove it, or continue it with --resume {output}"
        )
    enable_float64()
    from dynplate.runtime.progress import ProgressBar

    bar = ProgressBar(f"simulate {Path(args.scene).name}")
    try:
        result = simulate(scene, output, resume=args.resume is not None, progress=bar)
    finally:
        bar.close()
    return {**result.to_dict(), "file": str(output)}


def _analyze(args: argparse.Namespace) -> dict:
    from dynplate.api.runs import analyze

    return analyze(args.trajectory).to_dict()


def _plot(args: argparse.Namespace) -> dict:
    from dynplate.api.runs import plot

    return plot(args.trajectory, args.output).to_dict()


def _equilibrium(args: argparse.Namespace) -> dict:
    from dynplate.api.flexible import equilibrium
    from dynplate.api.scenes import as_scene

    scene = as_scene(args.scene, args.set, args.tolerance)
    enable_float64()
    from dynplate.runtime.progress import ProgressBar

    bar = ProgressBar(f"equilibrium {Path(args.scene).name}")
    try:
        return equilibrium(scene, progress=bar).to_dict()
    finally:
        bar.close()


def _period(args: argparse.Namespace) -> dict:
    from dynplate.api.flexible import period
    from dynplate.api.scenes import as_scene

    scene = as_scene(args.scene, args.set, args.tolerance)
    check_period_options(args.points, args.tolerance or DEFAULT_PERIOD_TOLERANCE)
    enable_float64()
    return period(scene, points=args.points).to_dict()


def _brownian(args: argparse.Namespace) -> dict:
    from dynplate.api.scenes import as_scene
    from dynplate.api.suspension import brownian
    from dynplate.api.suspension_checks import check_peclet, check_sweep
    from dynplate.suspension.fokker_planck import PECLET_RANGE

    scene = as_scene(args.scene, args.set)
    check_sweep("--peclet-sweep", args.peclet_sweep, *PECLET_RANGE, args.output)
    check_peclet(scene, args.peclet)
    enable_float64()
    return brownian(
        scene, peclet=args.peclet, peclet_sweep=_sweep_option(args.peclet_sweep), output=args.output
    ).to_dict()


def _sweep_option(values: list[float] | None) -> tuple[float, float, int] | None:
    return None if values is None else (values[0], values[1], int(values[2]))


def _rheology(args: argparse.Namespace) -> dict:
    from dynplate.api.scenes import as_scene
    from dynplate.api.suspension import rheology
    from dynplate.api.suspension_checks import check_rheology_options

    scene = as_scene(args.scene, args.set)
    check_rheology_options(scene, args.peclet, args.peclet_sweep, args.slip_sweep, args.output)
    enable_float64()
    return rheology(
        scene,
        peclet=args.peclet,
        peclet_sweep=_sweep_option(args.peclet_sweep),
        slip_sweep=_sweep_option(args.slip_sweep),
        output=args.output,
    ).to_dict()


def _sweep(args: argparse.Namespace) -> dict:
    from dynplate.api.sweeps import check_sweep_options, sweep

    check_sweep_options(args.sweep, args.workers, args.scheduler)
    enable_float64()
    return sweep(
        args.sweep, args.output, workers=args.workers, scheduler=args.scheduler, progress=sys.stderr.isatty()
    ).to_dict()


def _plot_sweep(args: argparse.Namespace) -> dict:
    from dynplate.api.sweeps import check_plot_sweep_options, plot_sweep

    check_plot_sweep_options(args.sweep_file, args.output)
    enable_float64()
    return plot_sweep(args.sweep_file, args.output, critical_curve=not args.no_critical_curve).to_dict()


COMMANDS = {
    "omega": _omega,
    "critical-slip": _critical_slip,
    "simulate": _simulate,
    "analyze": _analyze,
    "plot": _plot,
    "equilibrium": _equilibrium,
    "period": _period,
    "sweep": _sweep,
    "plot-sweep": _plot_sweep,
    "brownian": _brownian,
    "rheology": _rheology,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dynplate`` command; returns the exit status."""
    from dynplate.runtime.signals import TERMINATED_EXIT_STATUS, Terminated, terminate_as_interrupt

    args = _parser().parse_args(argv)
    try:
        with terminate_as_interrupt():
            record = COMMANDS[args.command](args)
    except ParameterError as error:
        print(f"dynplate {args.command}: error: {error}", file=sys.stderr)
        return 2
    except ComputationError as error:
        print(f"dynplate {args.command}: failed: {error}", file=sys.stderr)
        if getattr(args, "json", False):
            _emit({"converged": False, "outcome": "failed", "message": str(error)}, True)
        return 1
    except Terminated:
        print(
            f"dynplate {args.command}: terminated (SIGTERM); what was written keeps every step so far "
            "(continue a trajectory with simulate --resume)",
            file=sys.stderr,
        )
        return TERMINATED_EXIT_STATUS
    except KeyboardInterrupt:
        print(
            f"dynplate {args.command}: interrupted; what was written keeps every step so far (continue "
            "a trajectory with simulate --resume)",
            file=sys.stderr,
        )
        return 130
    _emit(record, getattr(args, "json", False))
    failed = record.get("converged") is False or record.get("outcome") in ("failed", "interrupted")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
