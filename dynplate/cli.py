"""Command line: ``dynplate omega | critical-slip | simulate | analyze | plot | equilibrium | period |
brownian | rheology | sweep | plot-sweep``.

Each subcommand prints a readable table, or with ``--json`` one JSON object on one line (valid JSON:
NaN as null, infinities as "inf"; the machine-readable contract documented in the README). Bad input
exits with status 2 and a message naming the parameter and its allowed range, before any computation
(and before JAX is imported: the modules imported here are light). A computation that cannot produce
its result exits with status 1 and says why; a result with ``converged`` false or a failed run exits 1
too. Ctrl-C exits 130 and SIGTERM 143, a run's file keeping every step so far.
"""

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from functools import partial
from pathlib import Path

from dynplate.core.accuracy import fixed_record
from dynplate.core.limits import (
    CRITICAL_SLIP_METHODS,
    DEFAULT_JOINT_LEVELS,
    DEFAULT_NODES_PER_PANEL,
    DEFAULT_PERIOD_TOLERANCE,
    DEFAULT_RESOLUTION,
)
from dynplate.core.physical import physical_results
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.platelet import enable_float64 as _float64_only
from dynplate.core.validation import (ComputationError, ParameterError, check_integer, check_period_options, check_real,
                         check_tolerance)


def _add_discretization(parser: argparse.ArgumentParser, headline: str) -> None:
    parser.add_argument("--tolerance", type=float, default=None,
                        help=f"requested accuracy of {headline}: dynplate chooses the cheapest "
                             "discretisation that meets it and reports error_estimate (an explicit "
                             "--resolution, --nodes-per-panel or --joint-levels overrides it)")
    parser.add_argument("--resolution", type=float, default=None,
                        help=f"panels per half face (graded to the edges); default {DEFAULT_RESOLUTION}")
    parser.add_argument("--nodes-per-panel", type=float, default=None,
                        help=f"Gauss-Legendre nodes per panel; default {DEFAULT_NODES_PER_PANEL}")
    parser.add_argument("--joint-levels", type=float, default=None,
                        help="dyadic panel refinements at the curvature jumps of the graphene edge; "
                             f"default {DEFAULT_JOINT_LEVELS}")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _add_scene_tolerance(parser: argparse.ArgumentParser, headline: str) -> None:
    parser.add_argument("--tolerance", type=float, default=None,
                        help=f"requested relative accuracy of {headline} (overrides numerics.tolerance); "
                             "the discretisation is chosen to meet it unless the scene fixes it")


def _add_sweep(command: argparse.ArgumentParser, option: str, text: str) -> None:
    command.add_argument(option, type=float, nargs=3, default=None, metavar=("START", "STOP", "COUNT"),
                         help=f"also {text} (geometric), plotted to -o")


def _add_overrides(command: argparse.ArgumentParser) -> None:
    command.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                         help="override a scene value, e.g. --set platelet.slip_length=0.5 (repeatable)")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dynplate",
        description="Thin slippery platelets in shear flow u = y e_x (nondimensional: a = 1, shear rate 1).",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    omega = commands.add_parser("omega", help="rotation rate Omega = dphi/dt of a rigid platelet")
    omega.add_argument("--shape", default="graphene", help="graphene | ellipse | circle")
    omega.add_argument("--aspect-ratio", type=float, default=None,
                       help="a/b (ellipse: semi-axes 1 and 1/A); 1 or omitted for the circle")
    omega.add_argument("--layers", type=float, default=1, help="graphene layers n >= 1")
    omega.add_argument("--slip-length", type=float, default=0.0, help="lambda/a >= 0")
    omega.add_argument("--phi", type=float, default=0.0, help="orientation angle (radians)")
    _add_discretization(omega, "Omega (absolute, in units of the shear rate)")

    critical = commands.add_parser(
        "critical-slip", help="critical slip length lambda_c of graphene: rigid (Omega(0) = 0) or flexible "
                              "(--rigidity; --method omega or trajectory)")
    critical.add_argument("--aspect-ratio", type=float, required=True, help="a/b > 1")
    critical.add_argument("--layers", type=float, default=1, help="graphene layers n >= 1")
    critical.add_argument("--rigidity", type=float, default=float("inf"),
                          help="sigma-tilde > 0 for a flexible platelet (default inf: rigid)")
    critical.add_argument("--method", choices=CRITICAL_SLIP_METHODS, default="omega",
                          help="omega (default): root of Omega(phi = 0) with the shape at phi = 0; "
                               "trajectory: the slip separating aligning from non-aligning "
                               "quasi-static trajectories from phi0 = 0 (the paper's definition; "
                               "bisection to --tolerance/4, default width 1e-4)")
    _add_discretization(critical, "lambda_c (relative)")

    simulate = commands.add_parser("simulate", help="integrate phi(t) for a scene, write an HDF5 trajectory")
    simulate.add_argument("scene", help="scene file (TOML), see examples/scenes/")
    simulate.add_argument("-o", "--output", default=None, help="HDF5 file to create (default: [output] file)")
    simulate.add_argument("--resume", default=None, metavar="OUT.h5",
                          help="continue the interrupted, failed or killed run in this file (same scene)")
    _add_overrides(simulate)
    simulate.add_argument("--json", action="store_true", help="print the outcome as one JSON object")

    analyze = commands.add_parser("analyze", help="outcome, phi_c or period of a trajectory file")
    analyze.add_argument("trajectory", help="HDF5 file written by dynplate simulate")
    analyze.add_argument("--json", action="store_true", help="print one JSON object")

    equilibrium = commands.add_parser(
        "equilibrium", help="stable state of a (flexible) platelet: phi_c, shape and deflection")
    equilibrium.add_argument("scene", help="scene file (TOML) with a finite platelet.rigidity")
    _add_overrides(equilibrium)
    _add_scene_tolerance(equilibrium, "phi_c and n0(-1)")
    equilibrium.add_argument("--json", action="store_true", help="print one JSON object")

    period = commands.add_parser(
        "period", help="tumbling period of a flexible platelet from its quasi-static states (no trajectory)")
    period.add_argument("scene", help="scene file (TOML) with a finite platelet.rigidity")
    period.add_argument("--points", type=int, default=32,
                        help="initial orientations in [0, pi), doubled until --tolerance is met "
                             "(default 32)")
    period.add_argument("--tolerance", type=float, default=None,
                        help="requested relative accuracy of the period (overrides numerics.tolerance): "
                             "quadrature and, unless the scene fixes it, discretisation; without it, "
                             f"the quadrature alone to {DEFAULT_PERIOD_TOLERANCE:g} on the scene's grid")
    _add_overrides(period)
    period.add_argument("--json", action="store_true", help="print one JSON object")

    plot = commands.add_parser("plot", help="plot phi(t) and Omega(phi) of a trajectory file, or the "
                                            "orientation histogram of a Brownian one")
    plot.add_argument("trajectory", help="HDF5 file written by dynplate simulate")
    plot.add_argument("-o", "--output", required=True, help="figure to write (.png, .pdf, .svg, ...)")
    plot.add_argument("--json", action="store_true", help="print one JSON object")

    brownian = commands.add_parser(
        "brownian", help="steady orientation distribution of a Brownian platelet (Fokker-Planck)")
    brownian.add_argument("scene", help="scene file (TOML); a flexible platelet's drift is its quasi-static "
                                        "table's Omega*(phi)")
    brownian.add_argument("--peclet", type=float, default=None,
                          help="rotary Peclet number shear rate / D_r (default: from the scene's "
                               "[physical] temperature and depth)")
    _add_sweep(brownian, "--peclet-sweep", "the order parameter and mean rotation rate at COUNT Pe from START "
                                           "to STOP")
    brownian.add_argument("-o", "--output", default=None, help="PNG of the Pe sweep")
    _add_overrides(brownian)
    brownian.add_argument("--json", action="store_true", help="print one JSON object")

    rheology = commands.add_parser(
        "rheology", help="stresslet, intrinsic viscosity and normal stress coefficient of a dilute suspension "
                         "of platelets, deterministic or Brownian")
    rheology.add_argument("scene", help="scene file (TOML); a flexible platelet's stresslets are those of its "
                                        "quasi-static table's bent shapes")
    rheology.add_argument("--peclet", type=float, default=None,
                          help="Brownian: average over the Fokker-Planck density at this Pe, with the "
                               "Brownian stress (default: deterministic, or from [physical] temperature "
                               "and depth where the scene gives them)")
    _add_sweep(rheology, "--peclet-sweep", "[eta] and the normal stress coefficient at COUNT Pe")
    _add_sweep(rheology, "--slip-sweep", "[eta] and the normal stress coefficient at COUNT slip lengths lambda/a "
                                         "(Brownian too with a Pe)")
    rheology.add_argument("-o", "--output", default=None, help="PNG of the sweep")
    _add_overrides(rheology)
    rheology.add_argument("--json", action="store_true", help="print one JSON object")

    sweep = commands.add_parser("sweep", help="run a task over a grid of scene values on Dask, write NetCDF")
    sweep.add_argument("sweep", help="sweep file (TOML): task, base scene, [axes]; see examples/sweeps/")
    sweep.add_argument("-o", "--output", required=True, help="NetCDF file to write (continued if it holds "
                                                             "the same sweep)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="a running distributed scheduler, e.g. tcp://host:8786 (default: a local cluster)")
    sweep.add_argument("--workers", type=int, default=2,
                       help="local cluster worker processes (default 2; 0: run the points in this process)")
    sweep.add_argument("--json", action="store_true", help="print the summary as one JSON object")

    plot_sweep = commands.add_parser("plot-sweep", help="phase diagram (two axes) or curves (one) of a sweep")
    plot_sweep.add_argument("sweep_file", help="NetCDF file written by dynplate sweep")
    plot_sweep.add_argument("-o", "--output", required=True, help="PNG file to write")
    plot_sweep.add_argument("--no-critical-curve", action="store_true",
                            help="skip the critical slip curve lambda_c(a/b) on a phase diagram")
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


def _discretization(args: argparse.Namespace) -> Discretization:
    return Discretization(
        DEFAULT_RESOLUTION if args.resolution is None else _integer(args.resolution),
        DEFAULT_NODES_PER_PANEL if args.nodes_per_panel is None else _integer(args.nodes_per_panel),
        DEFAULT_JOINT_LEVELS if args.joint_levels is None else _integer(args.joint_levels))


def _explicit(args: argparse.Namespace) -> bool:
    """A discretisation value was given on the command line."""
    return any(getattr(args, key) is not None for key in ("resolution", "nodes_per_panel", "joint_levels"))


def _tolerance(args: argparse.Namespace) -> float | None:
    """The requested accuracy, None when not given or when an explicit discretisation overrides it."""
    if args.tolerance is None:
        return None
    tolerance = check_tolerance("tolerance", args.tolerance)
    return None if _explicit(args) else tolerance


def _scene(args: argparse.Namespace):
    """The scene file with its --set overrides and --tolerance."""
    from dynplate.core.scene import load_scene, with_tolerance

    scene = load_scene(args.scene, tuple(args.set))
    return with_tolerance(scene, None if args.tolerance is None else check_tolerance("tolerance",
                                                                                      args.tolerance))


def json_safe(value):
    """``value`` with every float NaN (at any depth) as None and every infinity as "inf" / "-inf", so
    that the printed JSON is valid (the standard has neither)."""
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    if isinstance(value, float):
        if math.isnan(value):
            return None
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
    return value


def _emit(record: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(json_safe(record), allow_nan=False))
        return
    width = max(len(key) for key in record)
    for key, value in record.items():
        text = f"{value:.12g}" if isinstance(value, float) else str(value)
        print(f"{key:<{width}}  {text}")


def _omega(args: argparse.Namespace) -> dict:
    phi = check_real("phi", args.phi)
    aspect = 1.0 if args.shape == "circle" and args.aspect_ratio is None else args.aspect_ratio
    platelet = Platelet(args.shape, aspect, _integer(args.layers), args.slip_length)
    discretization, tolerance = _discretization(args), _tolerance(args)
    enable_float64()
    from dynplate.stokes.rotation import rotation_rate, rotation_rate_to_tolerance

    start = time.perf_counter()
    from dynplate.stokes.health import health_record

    if tolerance is None:
        result = rotation_rate(platelet, phi, discretization)
        accuracy = {**fixed_record(discretization, _explicit(args)), "tolerance": args.tolerance}
    else:
        refinement = rotation_rate_to_tolerance(platelet, phi, tolerance)
        result, accuracy = refinement.result, {**refinement.record(), "tolerance": tolerance,
                                               "converged": refinement.converged}
    return {
        "omega": result.omega,
        "bretherton": result.bretherton,
        "phi": phi,
        "shape": platelet.shape,
        "aspect_ratio": platelet.aspect_ratio,
        "layers": platelet.layers,
        "slip_length": platelet.slip_length,
        "slip_over_b": platelet.slip_length * platelet.aspect_ratio,
        **accuracy,
        "nodes": int(result.nodes.shape[0]),
        "quadrature_resolved": result.quadrature_resolved,
        **health_record(result.health, tolerance, "Omega"),
        "wall_time_s": time.perf_counter() - start,
    }


def _critical_slip(args: argparse.Namespace) -> dict:
    platelet = Platelet("graphene", args.aspect_ratio, _integer(args.layers), 0.0)
    discretization, tolerance = _discretization(args), _tolerance(args)
    rigidity = check_real("rigidity", args.rigidity, minimum=0.0, minimum_inclusive=False, allow_inf=True)
    enable_float64()
    from dynplate.stokes.critical_slip import CriticalSlip
    from dynplate.stokes.health import health_record

    start = time.perf_counter()
    # each method imports only its own solvers (the rigid one needs neither diffrax nor optimistix)
    if args.method == "trajectory":
        from dynplate.dynamics.phase_line import trajectory_critical_slip_length, trajectory_critical_slip_to_tolerance

        fixed = partial(trajectory_critical_slip_length, platelet, rigidity)
        refined = partial(trajectory_critical_slip_to_tolerance, platelet, rigidity)
    elif math.isinf(rigidity):
        from dynplate.stokes.critical_slip import critical_slip_length, critical_slip_to_tolerance

        fixed, refined = partial(critical_slip_length, platelet), partial(critical_slip_to_tolerance, platelet)
    else:
        from dynplate.coupled.critical_slip import flexible_critical_slip_length, flexible_critical_slip_to_tolerance

        fixed = partial(flexible_critical_slip_length, platelet, rigidity)
        refined = partial(flexible_critical_slip_to_tolerance, platelet, rigidity)
    if tolerance is None:
        result = fixed(discretization)
        accuracy = {**fixed_record(discretization, _explicit(args)), "tolerance": args.tolerance}
        converged = result.converged
    else:
        refinement = refined(tolerance)
        result, accuracy = refinement.result, {**refinement.record(), "tolerance": tolerance}
        converged = result.converged and refinement.converged
    if args.method == "trajectory":
        details = {"bracket": [result.low, result.high], "relative_width": result.relative_width,
                   "outcomes": [o.record() for o in result.outcomes]}
    else:
        details = {"omega_residual": result.omega_residual}
    if isinstance(result, CriticalSlip) and result.health is not None:
        details |= health_record(result.health, tolerance, "lambda_c (relative)", result.rounding_error)
    return {
        "slip_length": result.slip_length,
        "slip_over_b": result.slip_over_b,
        "converged": converged,
        "message": result.message,
        "method": args.method,
        **details,
        "evaluations": result.evaluations,
        "aspect_ratio": platelet.aspect_ratio,
        "layers": platelet.layers,
        "rigidity": rigidity,
        **accuracy,
        "wall_time_s": time.perf_counter() - start,
    }


# Trajectory attributes echoed in the JSON where the run has them (accuracy, quasi-static mode).
SUMMARY_EXTRAS = ("discretization_choice", "tolerance", "error_estimate", "quasi_static", "table_kind",
                  "table_lower", "table_upper", "table_points", "table_tolerance", "table_error_estimate",
                  "table_shape_error_estimate", "table_wall_time_s", "solve_residual", "condition_estimate",
                  "rounding_error_estimate")


def _summary(trajectory) -> dict:
    attributes = trajectory.attributes
    return {
        "outcome": trajectory.outcome,
        "message": trajectory.message,
        "phi_c": trajectory.phi_c,
        "period": trajectory.period,
        "period_error_estimate": trajectory.period_error_estimate,
        "revolutions": trajectory.revolutions,
        "bretherton": attributes.get("bretherton"),
        "steps": int(trajectory.t.size),
        "t_final": float(trajectory.t[-1]) if trajectory.t.size else None,
        "phi_final": float(trajectory.phi[-1]) if trajectory.t.size else None,
        **{key: attributes[key] for key in SUMMARY_EXTRAS if key in attributes},
        **({"physical": physical_results(json.loads(attributes["physical"]), phi_c=trajectory.phi_c,
                                         period=trajectory.period)} if "physical" in attributes else {}),
        "branch_jumps": trajectory.branch_jumps,
        "warnings": trajectory.warnings,
        "wall_time_s": attributes.get("wall_time_s"),
    }


def _simulate(args: argparse.Namespace) -> dict:
    from dynplate.core.scene import load_scene

    scene = load_scene(args.scene, tuple(args.set))
    if args.resume is not None and args.output is not None:
        raise ParameterError(f"--resume {args.resume!r} and -o {args.output!r}: a resumed run continues "
                             "in its own file; give one of them")
    output = args.resume or args.output or scene.output.file
    if args.resume is not None and not Path(output).is_file():
        raise ParameterError(f"--resume {output!r}: no such trajectory file")
    if args.resume is None and Path(output).exists():
        raise ParameterError(f"output file {output!r} exists; choose another -o, remove it, or "
                             f"continue it with --resume {output}")
    if scene.run.peclet is not None:  # Brownian: Langevin paths (integrators.langevin)
        if args.resume is not None:
            raise ParameterError("--resume: a Brownian run (run.peclet) cannot be continued; run it again")
        enable_float64()
        from integrators.langevin import simulate_brownian_scene

        return simulate_brownian_scene(scene, output)
    enable_float64()
    from integrators import simulate

    from dynplate.runtime.progress import ProgressBar

    bar = ProgressBar(f"simulate {Path(args.scene).name}")
    try:
        trajectory = simulate(scene, output, progress=bar, resume=args.resume is not None)
    finally:
        bar.close()
    return {**_summary(trajectory), "file": str(output)}


def _analyze(args: argparse.Namespace) -> dict:
    from dynplate.io.run_file import file_kind

    if file_kind(args.trajectory, "analyze") == "brownian":
        from dynplate.io.brownian_file import read_brownian

        return {**_brownian_summary(read_brownian(args.trajectory)), "file": args.trajectory}
    from dynplate.io.trajectory import read_trajectory

    return {**_summary(read_trajectory(args.trajectory)), "file": args.trajectory}


def _brownian_summary(paths) -> dict:
    """A Brownian file's outcome, its paths' moments after a burn-in of a tenth of the time saved,
    with standard errors, beside the Fokker-Planck values of the drift the paths followed."""
    from dynplate.suspension.fokker_planck import Drift, fourier_solution
    from dynplate.io.brownian_file import path_statistics

    attributes = paths.attributes
    statistics = path_statistics(paths, paths.t[-1] / 10 if paths.t.size else 0.0)
    density = fourier_solution(Drift.tabulated(*paths.drift_coefficients), float(attributes["peclet"]))
    return {"outcome": paths.outcome, "message": paths.message, "peclet": attributes.get("peclet"),
            "bretherton": attributes.get("bretherton"), "realisations": paths.realisations,
            "saved_times": int(paths.t.size), "t_final": float(paths.t[-1]) if paths.t.size else None,
            "seed": attributes.get("seed"), **statistics,
            "fokker_planck": {key: value for key, value in density.record().items() if key.startswith("mean_")},
            "wall_time_s": attributes.get("wall_time_s")}


def _equilibrium(args: argparse.Namespace) -> dict:
    scene = _scene(args)
    enable_float64()
    from dynplate.coupled.stable_state import stable_state

    from dynplate.runtime.progress import ProgressBar

    bar = ProgressBar(f"equilibrium {Path(args.scene).name}")
    try:
        result = stable_state(scene, progress=bar)
    finally:
        bar.close()
    if scene.physical is not None:
        result["physical"] = scene.physical.results(phi_c=result.get("phi_c"),
                                                    deflection=result.get("deflection"))
    return result


def _period(args: argparse.Namespace) -> dict:
    scene = _scene(args)
    check_period_options(args.points, args.tolerance or DEFAULT_PERIOD_TOLERANCE)
    enable_float64()
    from dynplate.dynamics.period import quasi_static_period

    result = quasi_static_period(scene, points=args.points)
    if scene.physical is not None:
        result["physical"] = scene.physical.results(period=result.get("period"))
    return result


def _plot(args: argparse.Namespace) -> dict:
    from dynplate.core.validation import check_figure_path
    from dynplate.io.run_file import file_kind

    check_figure_path("-o", args.output)
    if file_kind(args.trajectory, "plot") == "brownian":
        from dynplate.io.brownian_file import read_brownian
        from dynplate.plots.trajectory import plot_brownian

        return {"figure": str(plot_brownian(read_brownian(args.trajectory), args.output))}
    from dynplate.io.trajectory import read_trajectory
    from dynplate.plots.trajectory import plot_trajectory

    return {"figure": str(plot_trajectory(read_trajectory(args.trajectory), args.output))}


def _brownian(args: argparse.Namespace) -> dict:
    from dynplate.core.scene import load_scene
    from dynplate.suspension.scene_drift import PECLET_RANGE, check_peclet, check_sweep

    scene = load_scene(args.scene, tuple(args.set))
    check_sweep("--peclet-sweep", args.peclet_sweep, *PECLET_RANGE, args.output)
    check_peclet(scene, args.peclet)
    enable_float64()
    import numpy as np

    from dynplate.suspension.fokker_planck import critical_peclet, fourier_solution, peclet_sweep
    from dynplate.plots.suspension import plot_peclet_sweep
    from dynplate.suspension.scene_drift import scene_drift, scene_peclet

    start = time.perf_counter()
    drift = scene_drift(scene)
    peclet = scene_peclet(scene, args.peclet, drift.resistance)
    statistics = fourier_solution(drift.drift, peclet)
    record = {**statistics.record(), **drift.record, "critical_peclet": critical_peclet(drift.drift)}
    if args.peclet_sweep is not None:
        low, high, count = args.peclet_sweep
        sweep = peclet_sweep(drift.drift, np.geomspace(low, high, int(count)))
        bretherton = drift.record["bretherton"]
        title = (f"B = {bretherton:.6g}" if bretherton is not None
                 else f"rigidity {scene.platelet.rigidity:g} (quasi-static table)")
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        plot_peclet_sweep(sweep, title, args.output)
        record["peclet_sweep"] = {**sweep, "figure": args.output}
    if scene.physical is not None:
        record["physical"] = scene.physical.results(phi_c=record["phi_c"], peclet=peclet)
    return {**record, "wall_time_s": time.perf_counter() - start}


def _rheology(args: argparse.Namespace) -> dict:
    from dynplate.core.scene import load_scene
    from dynplate.suspension.scene_drift import PECLET_RANGE, check_peclet, check_sweep, has_peclet

    scene = load_scene(args.scene, tuple(args.set))
    check_sweep("--peclet-sweep", args.peclet_sweep, *PECLET_RANGE, args.output)
    check_sweep("--slip-sweep", args.slip_sweep, 1e-8, 1e8, args.output)
    if args.peclet_sweep is not None and args.slip_sweep is not None:
        raise ParameterError("--peclet-sweep and --slip-sweep: give one sweep per call")
    if args.slip_sweep is not None and not scene.platelet.is_rigid:
        raise ParameterError(f"--slip-sweep with platelet.rigidity = {scene.platelet.rigidity:g}: the slip "
                             "sweep is rigid-only (a flexible one needs a quasi-static table per slip "
                             "length; run `dynplate rheology` per slip length, or `dynplate sweep`)")
    brownian = has_peclet(scene, args.peclet)
    if brownian:
        check_peclet(scene, args.peclet)
    enable_float64()
    import numpy as np

    from dynplate.suspension.fokker_planck import fourier_solution, order_parameter
    from dynplate.plots.suspension import plot_peclet_rheology, plot_slip_rheology
    from dynplate.suspension.scene_drift import peclet_rheology_sweep, scene_drift, scene_peclet, slip_rheology_sweep

    start = time.perf_counter()
    drift = scene_drift(scene)
    record = dict(drift.record)
    statistics = None
    if brownian:
        statistics = fourier_solution(drift.drift, scene_peclet(scene, args.peclet, drift.resistance))
        record |= {"order_parameter": order_parameter(statistics), "mean_cos_2phi": statistics.mean_cos_2phi,
                   "mean_sin_2phi": statistics.mean_sin_2phi, "converged": statistics.converged}
    rheology = drift.rheology(statistics)
    record |= rheology.record()
    if drift.table is not None:
        record["stresslet_error_estimate"] = drift.bent_stresslets.error_estimate
    title = f"a/b = {record['aspect_ratio']:g}, lambda/a = {record['slip_length']:g}"
    if args.peclet_sweep is not None:
        low, high, count = args.peclet_sweep
        sweep = peclet_rheology_sweep(drift, np.geomspace(low, high, int(count)))
        record["peclet_sweep"] = {**sweep, "figure": plot_peclet_rheology(sweep, title, args.output)}
    if args.slip_sweep is not None:
        low, high, count = args.slip_sweep
        sweep = slip_rheology_sweep(scene, np.geomspace(low, high, int(count)), rheology.peclet)
        title = f"a/b = {record['aspect_ratio']:g}" + ("" if rheology.peclet is None else
                                                       f", Pe = {rheology.peclet:.3g}")
        record["slip_sweep"] = {**sweep, "figure": plot_slip_rheology(sweep, title, args.output)}
    if scene.physical is not None:
        record["physical"] = scene.physical.results(
            phi_c=record["phi_c"], peclet=rheology.peclet, intrinsic_viscosity=rheology.intrinsic_viscosity,
            normal_stress_coefficient=rheology.normal_stress_coefficient)
    return {**record, "wall_time_s": time.perf_counter() - start}


def _sweep(args: argparse.Namespace) -> dict:
    from dynplate.sweeps.definition import load_sweep
    from dynplate.sweeps.runner import run_sweep

    sweep = load_sweep(args.sweep)
    workers = check_integer("--workers", args.workers, minimum=0, maximum=1024)
    if args.scheduler is not None and not args.scheduler.strip():
        raise ParameterError("--scheduler '': give an address such as tcp://127.0.0.1:8786")
    enable_float64()
    return run_sweep(sweep, args.output, workers=workers, scheduler=args.scheduler,
                     progress=sys.stderr.isatty())


def _plot_sweep(args: argparse.Namespace) -> dict:
    from dynplate.core.validation import check_figure_path

    check_figure_path("-o", args.output)
    if not Path(args.sweep_file).is_file():
        raise ParameterError(f"sweep file {args.sweep_file!r} does not exist")
    enable_float64()
    from dynplate.plots.sweep import plot_sweep

    return plot_sweep(args.sweep_file, args.output, draw_critical=not args.no_critical_curve)


COMMANDS = {"omega": _omega, "critical-slip": _critical_slip, "simulate": _simulate,
            "analyze": _analyze, "plot": _plot, "equilibrium": _equilibrium, "period": _period,
            "sweep": _sweep, "plot-sweep": _plot_sweep, "brownian": _brownian,
            "rheology": _rheology}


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
        print(f"dynplate {args.command}: terminated (SIGTERM); what was written keeps every step so far "
              "(continue a trajectory with simulate --resume)", file=sys.stderr)
        return TERMINATED_EXIT_STATUS
    except KeyboardInterrupt:
        print(f"dynplate {args.command}: interrupted; what was written keeps every step so far (continue "
              "a trajectory with simulate --resume)", file=sys.stderr)
        return 130
    _emit(record, getattr(args, "json", False))
    failed = record.get("converged") is False or record.get("outcome") in ("failed", "interrupted")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
