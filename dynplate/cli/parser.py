"""The command line's parser: every command with its options, their help and their defaults."""

import argparse

from dynplate.core.limits import (
    CRITICAL_SLIP_METHODS,
    DEFAULT_JOINT_LEVELS,
    DEFAULT_NODES_PER_PANEL,
    DEFAULT_PERIOD_TOLERANCE,
    DEFAULT_RESOLUTION,
)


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


def _add_sensitivities(command: argparse.ArgumentParser, what: str) -> None:
    command.add_argument(
        "--sensitivities",
        action="store_true",
        help=f"add the exact derivatives of {what} (forward mode through the solves, implicit "
        "differentiation at roots; no finite differences)",
    )


def _add_overrides(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scene value, e.g. --set platelet.slip_length=0.5 (repeatable)",
    )


def parser() -> argparse.ArgumentParser:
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
    _add_sensitivities(omega, "Omega and B in a/b and the slip length")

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
    _add_sensitivities(critical, "lambda_c in a/b (rigid) or the rigidity (flexible, --method omega)")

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
    _add_sensitivities(equilibrium, "phi_c and n0(-1) in the scene's parameters (also numerics.sensitivities)")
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
    _add_sensitivities(period, "the period in the slip, the rigidity and a/b (also numerics.sensitivities)")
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
    _add_sensitivities(brownian, "the moments in Pe and the scene's parameters (also numerics.sensitivities)")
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
    _add_sensitivities(
        rheology, "[eta] and the normal stress coefficient in the scene's parameters (also numerics.sensitivities)"
    )
    _add_overrides(rheology)
    rheology.add_argument("--json", action="store_true", help="print one JSON object")

    infer = commands.add_parser(
        "infer",
        help="fit scene parameters (slip length, rigidity, ...) to measured orientations, periods or "
        "viscosities: best fit, standard errors, correlations",
    )
    infer.add_argument("scene", help="scene file (TOML): the model, and where the fitted parameters start")
    infer.add_argument(
        "--observe",
        action="append",
        default=[],
        metavar="NAME=VALUE+-SIGMA",
        help="a measurement and its standard deviation (repeatable): phi_c, phi_c_deg, deflection, "
        "deflection_nm, period, period_s, mean_cos_2phi, order_parameter, intrinsic_viscosity",
    )
    infer.add_argument(
        "--fit",
        action="append",
        default=[],
        metavar="KEY",
        help="a parameter to fit (repeatable): platelet.slip_length, platelet.rigidity, platelet.aspect_ratio, "
        "run.peclet, or physical.slip_length, physical.length, physical.bending_rigidity, ... in a scene "
        "in physical units",
    )
    infer.add_argument(
        "--profile", default=None, metavar="KEY", help="also chi^2 along this fitted parameter, plotted to -o"
    )
    infer.add_argument("--peclet", type=float, default=None, help="Pe for Brownian observables (default: the scene's)")
    infer.add_argument("-o", "--output", default=None, help="PNG of the profile")
    _add_overrides(infer)
    infer.add_argument("--json", action="store_true", help="print one JSON object")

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

    animate = commands.add_parser("animate", help="GIF of the platelet moving, from a dynamic-shape run file")
    animate.add_argument("trajectory", help="HDF5 file written by dynplate simulate (model.shape_dynamics = dynamic)")
    animate.add_argument("-o", "--output", required=True, help="animation to write (.gif)")
    animate.add_argument(
        "--frames", type=int, default=120, help="frames (states equally spaced in the run; default 120)"
    )
    animate.add_argument("--json", action="store_true", help="print one JSON object")
    plot_sweep = commands.add_parser("plot-sweep", help="phase diagram (two axes) or curves (one) of a sweep")
    plot_sweep.add_argument("sweep_file", help="NetCDF file written by dynplate sweep")
    plot_sweep.add_argument("-o", "--output", required=True, help="PNG file to write")
    plot_sweep.add_argument(
        "--no-critical-curve", action="store_true", help="skip the critical slip curve lambda_c(a/b) on a phase diagram"
    )
    plot_sweep.add_argument("--json", action="store_true", help="print one JSON object")
    return parser
