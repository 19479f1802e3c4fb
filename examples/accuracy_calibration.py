"""Calibration of the accuracy ladder (dynplate.core.accuracy): the error of each rung against a much finer
discretisation, for the quantities ``--tolerance`` controls.

Rigid (a/b = 10, 30, 100, 1000; a/b = 20 and 300 are held out for the tests): Omega(0) with slip
lambda = b (absolute, in units of the shear rate) and lambda_c/b (relative), against resolution 24,
joint_levels 11. Flexible (paper case a/b = 10, slip 8, rigidity 1; tumbling a/b = 10 without slip,
rigidity 1, at phi = 0.3; the paper case at its rigidity 0.1 too): phi_c, n0(-1) and Omega
(relative), against the finest flexible rung's successor. Prints one table per quantity: the maximum
over the cases is what the ladder's ``expected_error`` records. Run (about 10 minutes; ``--flexible``:
the flexible table alone, about 5):
    .venv/bin/python examples/accuracy_calibration.py [--flexible]
"""

import dataclasses
import sys

import numpy as np

import dynplate as dp

dp.enable_float64()

from dynplate.core.accuracy import FLEXIBLE_LADDER, RIGID_LADDER  # noqa: E402
from dynplate.core.scene import load_scene  # noqa: E402
from dynplate.coupled.coupling import CoupledProblem  # noqa: E402
from dynplate.coupled.stable_state import stable_state  # noqa: E402
from dynplate.stokes.critical_slip import critical_slip_length  # noqa: E402
from dynplate.stokes.rigid_body import assemble_odd_body  # noqa: E402

RIGID_REFERENCE = dp.Discretization(resolution=24, nodes_per_panel=16, joint_levels=11)
FLEXIBLE_REFERENCE = dp.Discretization(resolution=14, nodes_per_panel=8, joint_levels=8)
ASPECT_RATIOS = (10, 30, 100, 1000)


def rigid_values(aspect_ratio: float, discretization: dp.Discretization) -> tuple[float, float]:
    platelet = dp.Platelet("graphene", aspect_ratio)
    omega = assemble_odd_body(platelet, discretization).solve_at(platelet.half_thickness).omega
    return float(omega), critical_slip_length(platelet, discretization).slip_over_b


def flexible_values(discretization: dp.Discretization) -> tuple[float, ...]:
    states = []
    for rigidity in (1.0, 0.1):
        scene = load_scene("examples/scenes/flexible_graphene.toml", (f"platelet.rigidity={rigidity}",))
        scene = dataclasses.replace(
            scene,
            numerics=dataclasses.replace(
                scene.numerics,
                resolution=discretization.resolution,
                joint_levels=discretization.joint_levels,
                nodes_per_panel=discretization.nodes_per_panel,
            ),
        )
        states.append(stable_state(scene))
    problem = CoupledProblem(dp.Platelet("graphene", 10.0), discretization, dp.BeamModel())
    tumbling = problem.solve(1.0, np.zeros(problem.grid.size), 0.3, find_phi=False, omega_slope=1.0, tolerance=1e-12)
    return (*(s[k] for s in states for k in ("phi_c", "deflection")), tumbling.omega)


def table(title: str, ladder, errors: np.ndarray, columns: list[str]) -> None:
    print(f"\n{title}")
    print(f"{'res':>4} {'p':>3} {'jl':>3} " + " ".join(f"{c:>11}" for c in columns) + f" {'max':>10}")
    for rung, row in zip(ladder, errors):
        d = rung.discretization
        print(
            f"{d.resolution:>4d} {d.nodes_per_panel:>3d} {d.joint_levels:>3d} "
            + " ".join(f"{e:>11.2e}" for e in row)
            + f" {row.max():>10.2e}"
        )


def main() -> None:
    if "--flexible" not in sys.argv[1:]:
        rigid_tables()
    reference = np.array(flexible_values(FLEXIBLE_REFERENCE))
    values = np.array([flexible_values(rung.discretization) for rung in FLEXIBLE_LADDER.rungs])
    d = FLEXIBLE_REFERENCE
    table(
        f"flexible, relative to resolution {d.resolution} / {d.nodes_per_panel} nodes per panel / joint_levels "
        f"{d.joint_levels}",
        FLEXIBLE_LADDER.rungs,
        np.abs(values / reference - 1),
        ["phi_c s=1", "n0(-1) s=1", "phi_c s=.1", "n0(-1) s=.1", "Omega(0.3)"],
    )


def rigid_tables() -> None:
    references = {a: rigid_values(a, RIGID_REFERENCE) for a in ASPECT_RATIOS}
    rows = [[rigid_values(a, rung.discretization) for a in ASPECT_RATIOS] for rung in RIGID_LADDER.rungs]
    omega_errors = np.array([[abs(v[0] - references[a][0]) for v, a in zip(row, ASPECT_RATIOS)] for row in rows])
    slip_errors = np.array([[abs(v[1] / references[a][1] - 1) for v, a in zip(row, ASPECT_RATIOS)] for row in rows])
    columns = [f"a/b={a}" for a in ASPECT_RATIOS]
    table("|Omega(0) - reference|, slip lambda = b", RIGID_LADDER.rungs, omega_errors, columns)
    table("|lambda_c / reference - 1|", RIGID_LADDER.rungs, slip_errors, columns)


if __name__ == "__main__":
    main()
