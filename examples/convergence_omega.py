"""Observed order of convergence of Omega(0) with the resolution (check f of the hydrodynamic core).

For graphene-like platelets with a/b = 10 and 100, without slip and at lambda = b (near the critical
slip, where Omega(0) ~ 0 and relative errors matter most), Omega(0) is computed at increasing resolution
and compared with a much finer reference. The observed order between successive resolutions is
log(e_k / e_{k+1}) / log(R_{k+1} / R_k).

Run:  .venv/bin/python examples/convergence_omega.py
"""

import numpy as np

import dynplate as dp

RESOLUTIONS = (2, 3, 4, 6, 8, 12, 16)
REFERENCE_RESOLUTION = 32


def omega_at_zero(platelet: dp.Platelet, resolution: int) -> float:
    body = dp.assemble_rigid_body(platelet, dp.Discretization(resolution=resolution))
    return float(body.free_motion(body.factor(platelet.slip_length), 0.0).omega)


def convergence_table(aspect_ratio: float, slip_over_b: float, resolutions=RESOLUTIONS,
                      reference_resolution=REFERENCE_RESOLUTION) -> list[tuple[int, float, float]]:
    """Rows (resolution, |Omega - Omega_ref|, observed order from the previous row)."""
    platelet = dp.Platelet("graphene", aspect_ratio, slip_length=slip_over_b / aspect_ratio)
    reference = omega_at_zero(platelet, reference_resolution)
    errors = [abs(omega_at_zero(platelet, r) - reference) for r in resolutions]
    rows = []
    for k, (resolution, error) in enumerate(zip(resolutions, errors)):
        order = float("nan")
        if k > 0 and error > 0 and errors[k - 1] > 0:
            order = np.log(errors[k - 1] / error) / np.log(resolution / resolutions[k - 1])
        rows.append((resolution, error, order))
    return rows


def main() -> None:
    dp.enable_float64()
    for aspect_ratio in (10.0, 100.0):
        for slip_over_b in (0.0, 1.0):
            print(f"\na/b = {aspect_ratio:g}, lambda/b = {slip_over_b:g} "
                  f"(reference resolution {REFERENCE_RESOLUTION})")
            print(f"{'resolution':>10} {'|error Omega(0)|':>17} {'observed order':>15}")
            for resolution, error, order in convergence_table(aspect_ratio, slip_over_b):
                print(f"{resolution:>10d} {error:>17.3e} {order:>15.2f}")


if __name__ == "__main__":
    main()
