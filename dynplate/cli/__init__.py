"""Command line: ``dynplate omega | critical-slip | simulate | analyze | plot | animate | equilibrium |
period | brownian | rheology | infer | sweep | plot-sweep``.

Each subcommand prints a readable table, or with ``--json`` one JSON object on one line (valid JSON:
NaN as null, infinities as "inf"; the machine-readable contract documented in docs/guide/commands.md). Bad input
exits with status 2 and a message naming the parameter and its allowed range, before any computation
(and before JAX is imported: the modules imported here are light). A computation that cannot produce
its result exits with status 1 and says why; a result with ``converged`` false or a failed run exits 1
too. Ctrl-C exits 130 and SIGTERM 143, a run's file keeping every step so far.
"""

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from dynplate.cli.parser import parser
from dynplate.core.limits import (
    DEFAULT_JOINT_LEVELS,
    DEFAULT_NODES_PER_PANEL,
    DEFAULT_PERIOD_TOLERANCE,
    DEFAULT_RESOLUTION,
)
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.platelet import enable_float64 as _float64_only
from dynplate.core.validation import ComputationError, ParameterError, check_period_options, check_real
from dynplate.io.json_records import json_safe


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
    return omega(
        platelet, args.phi, discretization=discretization, tolerance=args.tolerance, sensitivities=args.sensitivities
    ).to_dict()


def _critical_slip(args: argparse.Namespace) -> dict:
    from dynplate.api.rigid import critical_slip

    platelet = Platelet("graphene", args.aspect_ratio, _integer(args.layers), 0.0)
    discretization = _discretization(args)
    check_real("rigidity", args.rigidity, minimum=0.0, minimum_inclusive=False, allow_inf=True)
    enable_float64()
    return critical_slip(
        platelet,
        rigidity=args.rigidity,
        method=args.method,
        discretization=discretization,
        tolerance=args.tolerance,
        sensitivities=args.sensitivities,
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
        return equilibrium(scene, progress=bar, sensitivities=args.sensitivities or None).to_dict()
    finally:
        bar.close()


def _period(args: argparse.Namespace) -> dict:
    from dynplate.api.flexible import period
    from dynplate.api.scenes import as_scene

    scene = as_scene(args.scene, args.set, args.tolerance)
    check_period_options(args.points, args.tolerance or DEFAULT_PERIOD_TOLERANCE)
    enable_float64()
    return period(scene, points=args.points, sensitivities=args.sensitivities or None).to_dict()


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
        scene,
        peclet=args.peclet,
        peclet_sweep=_sweep_option(args.peclet_sweep),
        output=args.output,
        sensitivities=args.sensitivities or None,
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
        sensitivities=args.sensitivities or None,
    ).to_dict()


def _infer(args: argparse.Namespace) -> dict:
    from dynplate.api.inference import infer

    return infer(
        args.scene,
        args.observe,
        args.fit,
        overrides=args.set,
        peclet=args.peclet,
        profile=args.profile,
        output=args.output,
        before_work=enable_float64,
    ).to_dict()


def _sweep(args: argparse.Namespace) -> dict:
    from dynplate.api.sweeps import check_sweep_options, sweep

    _, workers = check_sweep_options(args.sweep, args.workers, args.scheduler)
    if workers == 0 and args.scheduler is None:  # on workers this process never imports JAX (0.7 s)
        enable_float64()
    return sweep(
        args.sweep, args.output, workers=args.workers, scheduler=args.scheduler, progress=sys.stderr.isatty()
    ).to_dict()


def _animate(args: argparse.Namespace) -> dict:
    from dynplate.api.runs import animate

    return animate(args.trajectory, args.output, frames=args.frames).to_dict()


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
    "animate": _animate,
    "equilibrium": _equilibrium,
    "period": _period,
    "sweep": _sweep,
    "plot-sweep": _plot_sweep,
    "brownian": _brownian,
    "rheology": _rheology,
    "infer": _infer,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dynplate`` command; returns the exit status."""
    from dynplate.runtime.signals import TERMINATED_EXIT_STATUS, Terminated, terminate_as_interrupt

    args = parser().parse_args(argv)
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


def run() -> None:
    """The ``dynplate`` command: :func:`main`, then the process ends at once, its output flushed (every
    file a command writes is closed before it returns). The interpreter's teardown, which frees every
    compiled program one by one, took 0.3-0.7 s of each command (measured: omega at a/b 1000, 2.2-2.8 s
    whole against 1.9-2.2 s); an exception that escapes :func:`main` takes the usual way out."""
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
