"""What accuracy costs in time: error against warm wall time, one curve per method, in one run.

Panels (docs/generated/accuracy_cost.png, and a table printed for each):
1. Omega(0) of graphene a/b = 100 with slip lambda = b: the quarter-folded rigid system (default)
   and the whole system, on each rung of the rigid ladder (dynplate.core.accuracy).
2. lambda_c / b at a/b = 30: each rung (Newton in the slip length), and ``--tolerance`` T = 1e-5 ...
   1e-10 (two or more rungs and the a-posteriori estimate), whose error is below T.
3. The paper's flexible equilibrium (a/b = 10, slip 8, rigidity 0.1): n0(-1) on the flexible rungs.
4. A flexible tumbling orbit (a/b = 10, no slip, rigidity 1), the period by three methods: from the
   quasi-static states (an equilibrium at every angle of an adaptive trapezoidal rule, quadrature to
   1e-7), a tabulated trajectory of three revolutions (``quasi_static = "tabulated"``, table to 1e-9,
   rtol 1e-10) on the first two flexible rungs, and a direct trajectory (the equilibrium in every
   right-hand side) of one revolution at rtol 1e-6 on the first rung; all against the quasi-static
   period on the third rung (whose own error is ~6e-7).
Errors are against the next finer rung than any timed one. Times are warm (the layout compiled once
before timing) except for the orbit (one call each, compilation included).
Run (about 20 minutes on 2 cores):  .venv/bin/python examples/accuracy_cost.py
"""

import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import jax
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

import dynplate as dp  # noqa: E402

dp.enable_float64()

from dynplate.core.accuracy import FLEXIBLE_LADDER, RIGID_LADDER  # noqa: E402
from dynplate.core.scene import load_scene, with_discretization  # noqa: E402
from dynplate.coupled.stable_state import stable_state  # noqa: E402
from dynplate.dynamics.period import quasi_static_period  # noqa: E402
from dynplate.stokes.critical_slip import critical_slip_length, critical_slip_to_tolerance  # noqa: E402
from integrators import simulate  # noqa: E402

FIGURE = Path(__file__).resolve().parents[1] / "docs" / "generated" / "accuracy_cost.png"


def warm(function, *args) -> tuple[object, float]:
    """(result, seconds) of a second call, the first having compiled what it needs."""
    function(*args)
    start = time.perf_counter()
    result = function(*args)
    return result, time.perf_counter() - start


def omega_zero(platelet: dp.Platelet, discretization: dp.Discretization, symmetric: bool) -> float:
    body = dp.assemble_rigid_body(platelet, discretization, symmetric=symmetric)
    return float(body.free_motion(body.factor(platelet.slip_length), 0.0).omega)


def print_rows(title: str, rows: list[tuple[str, float, float]]) -> None:
    print(f"\n{title}\n{'method / discretisation':<34} {'error':>10} {'warm s':>8}")
    for label, error, seconds in rows:
        print(f"{label:<34} {error:>10.2e} {seconds:>8.3f}")


def rigid_omega() -> dict[str, list]:
    platelet = dp.Platelet("graphene", 100.0, slip_length=0.01)
    reference = omega_zero(platelet, RIGID_LADDER.rungs[-1].discretization, True)
    curves = {}
    for label, symmetric in (("quarter-folded system", True), ("whole system", False)):
        rows = []
        for rung in RIGID_LADDER.rungs[:-2]:
            d = rung.discretization
            value, seconds = warm(omega_zero, platelet, d, symmetric)
            rows.append((f"{label} res {d.resolution} jl {d.joint_levels}", abs(value - reference), seconds))
        curves[label] = rows
        print_rows(f"Omega(0), a/b = 100, slip = b: {label}", rows)
    return curves


def rigid_critical_slip() -> dict[str, list]:
    platelet = dp.Platelet("graphene", 30.0)
    reference = critical_slip_length(platelet, RIGID_LADDER.rungs[-1].discretization).slip_over_b
    rows = []
    for rung in RIGID_LADDER.rungs[:-2]:
        d = rung.discretization
        result, seconds = warm(critical_slip_length, platelet, d)
        rows.append((f"rung res {d.resolution} jl {d.joint_levels}", abs(result.slip_over_b / reference - 1), seconds))
    print_rows("lambda_c / b, a/b = 30, each rung", rows)
    requested = []
    for tolerance in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        refinement, seconds = warm(critical_slip_to_tolerance, platelet, tolerance)
        requested.append(
            (
                f"--tolerance {tolerance:g} -> res {refinement.discretization.resolution}",
                abs(refinement.result.slip_over_b / reference - 1),
                seconds,
            )
        )
    print_rows("lambda_c / b, a/b = 30, --tolerance T (error must be < T)", requested)
    return {"each rung": rows, "--tolerance T": requested}


def first(function, *args) -> tuple[object, float]:
    """(result, seconds) of one call, compilation included (for jobs of many seconds)."""
    start = time.perf_counter()
    result = function(*args)
    return result, time.perf_counter() - start


def on_flexible_rungs(
    scene, evaluate, title: str, rungs: int, timing=warm, reference: float | None = None
) -> list[tuple[str, float, float]]:
    """evaluate(scene) -> value on the first ``rungs`` flexible rungs, against ``reference`` (default:
    the value on the next rung)."""
    if reference is None:
        reference = evaluate(with_discretization(scene, FLEXIBLE_LADDER.rungs[rungs].discretization))
    rows = []
    for rung in FLEXIBLE_LADDER.rungs[:rungs]:
        d = rung.discretization
        value, seconds = timing(evaluate, with_discretization(scene, d))
        rows.append(
            (f"res {d.resolution} p {d.nodes_per_panel} jl {d.joint_levels}", abs(value / reference - 1), seconds)
        )
    print_rows(title, rows)
    return rows


def trajectory_period(scene, *, quasi_static: str, rtol: float, revolutions: int) -> float:
    """The mean period of a trajectory of the scene (written to a temporary file)."""
    scene = replace(
        scene,
        numerics=replace(scene.numerics, quasi_static=quasi_static, rtol=rtol, atol=rtol / 100),
        run=replace(scene.run, max_revolutions=revolutions, t_end=50.0 * revolutions),
    )
    with tempfile.TemporaryDirectory() as folder:
        trajectory = simulate(scene, Path(folder) / "orbit.h5")
    if trajectory.outcome != "tumbling":
        raise RuntimeError(f"orbit run: {trajectory.outcome}: {trajectory.message}")
    return trajectory.period


def flexible_orbit(scene) -> dict[str, list]:
    reference = quasi_static_period(
        with_discretization(scene, FLEXIBLE_LADDER.rungs[2].discretization), tolerance=1e-7
    )["period"]
    title = "flexible tumbling period, rigidity 1 (one call, compilation included)"
    return {
        "quasi-static period (trapezoid)": on_flexible_rungs(
            scene,
            lambda s: quasi_static_period(s, tolerance=1e-7)["period"],
            f"{title}: quasi-static",
            2,
            first,
            reference,
        ),
        "tabulated trajectory, 3 revolutions": on_flexible_rungs(
            scene,
            lambda s: trajectory_period(s, quasi_static="tabulated", rtol=1e-10, revolutions=3),
            f"{title}: tabulated trajectory",
            2,
            first,
            reference,
        ),
        "direct trajectory, 1 revolution": on_flexible_rungs(
            scene,
            lambda s: trajectory_period(s, quasi_static="direct", rtol=1e-6, revolutions=1),
            f"{title}: direct trajectory",
            1,
            first,
            reference,
        ),
    }


def plot(panels: list[tuple[str, dict[str, list]]]) -> None:
    figure, axes = plt.subplots(2, 2, figsize=(10, 8))
    for axis, (title, curves) in zip(axes.flat, panels):
        for label, rows in curves.items():
            errors = [max(row[1], 1e-16) for row in rows]
            axis.loglog([row[2] for row in rows], errors, "o-", label=label)
        axis.set(title=title, xlabel="wall time (s)", ylabel="error")
        axis.grid(True, which="both", alpha=0.3)
        # labelled ticks at 1, 2 and 5 per decade (where the times span less than a factor 3, at every
        # digit and at 1.2 and 1.5 too: a span just above a power of ten gets labels), plainly
        # formatted; the minor ticks stay unlabelled (their labels overlap)
        times = [row[2] for rows in curves.values() for row in rows]
        narrow = max(times) < 3.0 * min(times)
        subs = (1.0, 1.2, 1.5, *(float(d) for d in range(2, 10))) if narrow else (1.0, 2.0, 5.0)
        axis.xaxis.set_major_locator(matplotlib.ticker.LogLocator(subs=subs))
        axis.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda value, _: f"{value:g}"))
        axis.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        axis.legend(fontsize=8)
    figure.suptitle(
        f"dynplate {dp.__version__}, JAX {jax.__version__} on {jax.devices()[0].platform}, "
        f"{os.cpu_count()} cores {platform.machine()}, {platform.node()}",
        fontsize=9,
    )
    figure.tight_layout()
    FIGURE.parent.mkdir(exist_ok=True)
    figure.savefig(FIGURE, dpi=120)
    print(f"\nwrote {FIGURE}")


def main() -> None:
    print(f"JAX {jax.__version__} on {jax.devices()[0].platform}, {platform.node()}")
    panels = [
        ("Omega(0), a/b = 100, slip = b (absolute)", rigid_omega()),
        ("lambda_c / b, a/b = 30 (relative)", rigid_critical_slip()),
    ]
    paper = load_scene("examples/scenes/flexible_graphene.toml")
    panels.append(
        (
            "flexible equilibrium n0(-1), paper case (relative)",
            {
                "direct (equilibrium at each state)": on_flexible_rungs(
                    paper, lambda s: stable_state(s)["deflection"], "flexible equilibrium n0(-1), rigidity 0.1", 3
                )
            },
        )
    )
    panels.append(
        (
            "flexible orbit period, rigidity 1 (relative)",
            flexible_orbit(load_scene("examples/scenes/flexible_tumbling.toml")),
        )
    )
    plot(panels)


if __name__ == "__main__":
    main()
