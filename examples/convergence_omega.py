"""Observed order of convergence of Omega(0) with resolution (check f of the hydrodynamic core).

Graphene-like platelets, a/b = 10 and 100, at lambda = b (near the critical slip, where Omega(0) ~ 0
and errors matter most) and without slip. Omega(0) is compared with a much finer reference
(resolution 16, joint_levels 9). Two refinements:

- ``resolution`` R at fixed ``joint_levels``: every panel shrinks like 1/R;
- ``joint_levels`` J at fixed R: only the panels at the joints where the curvature jumps (face to
  corner arc) halve, which is where the slip traction is not smooth.

Observed order between successive rows: log(e_k / e_{k+1}) / log(h_k / h_{k+1}), with h the panel size
(h ~ 1/R, or h ~ 2^-J at the joints).

Run:  .venv/bin/python examples/convergence_omega.py
"""

import numpy as np

import dynplate as dp
from dynplate.geometry import build_shape

REFERENCE = dp.Discretization(resolution=16, joint_levels=9)


def omega_at_zero(platelet: dp.Platelet, discretization: dp.Discretization) -> float:
    body = dp.assemble_rigid_body(platelet, discretization)
    return float(body.free_motion(body.factor(platelet.slip_length), 0.0).omega)


def observed_orders(sizes: list[float], errors: list[float]) -> list[float]:
    """Order between consecutive (panel size, error) pairs; NaN for the first row."""
    orders = [float("nan")]
    for k in range(1, len(errors)):
        orders.append(float(np.log(errors[k - 1] / errors[k]) / np.log(sizes[k - 1] / sizes[k])))
    return orders


def study(
    aspect_ratio: float, slip_over_b: float, discretizations: list[dp.Discretization], sizes: list[float]
) -> list[tuple[dp.Discretization, float, float]]:
    platelet = dp.Platelet("graphene", aspect_ratio, slip_length=slip_over_b / aspect_ratio)
    reference = omega_at_zero(platelet, REFERENCE)
    errors = [abs(omega_at_zero(platelet, d) - reference) for d in discretizations]
    return list(zip(discretizations, errors, observed_orders(sizes, errors)))


def resolution_study(aspect_ratio, slip_over_b, resolutions=(2, 3, 4, 6, 8), joint_levels=4):
    discretizations = [dp.Discretization(resolution=r, joint_levels=joint_levels) for r in resolutions]
    return study(aspect_ratio, slip_over_b, discretizations, [1.0 / r for r in resolutions])


def joint_study(aspect_ratio, slip_over_b, joint_levels=(0, 1, 2, 3, 4, 5), resolution=6):
    discretizations = [dp.Discretization(resolution=resolution, joint_levels=j) for j in joint_levels]
    return study(aspect_ratio, slip_over_b, discretizations, [0.5**j for j in joint_levels])


def print_table(title: str, aspect_ratio: float, rows) -> None:
    print(f"\n{title}")
    print(f"{'resolution':>10} {'joint_levels':>12} {'nodes':>6} {'|error Omega(0)|':>17} {'order':>6}")
    for discretization, error, order in rows:
        nodes = build_shape(dp.Platelet("graphene", aspect_ratio), discretization).node_count
        print(
            f"{discretization.resolution:>10d} {discretization.joint_levels:>12d} {nodes:>6d} "
            f"{error:>17.3e} {order:>6.2f}"
        )


def main() -> None:
    dp.enable_float64()
    for aspect_ratio in (10.0, 100.0):
        for slip_over_b in (1.0, 0.0):
            label = f"a/b = {aspect_ratio:g}, lambda/b = {slip_over_b:g}"
            print_table(
                f"{label}: refining everywhere (resolution)", aspect_ratio, resolution_study(aspect_ratio, slip_over_b)
            )
            if slip_over_b > 0:
                print_table(
                    f"{label}: refining the joints (joint_levels)", aspect_ratio, joint_study(aspect_ratio, slip_over_b)
                )


if __name__ == "__main__":
    main()
