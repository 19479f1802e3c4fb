"""Tutorial: what slip length does a measured angle imply, and how sure?

A 1 um single-layer graphene flake in NMP at 1e3 1/s (examples/scenes/graphene_in_nmp.toml) is seen
aligned at 2.0 +- 0.3 degrees. Fitting the slip length to that angle (exact Jacobian, Gauss-Newton
standard error) and drawing the profile of chi^2 shows what the angle can and cannot say; the exact
sensitivities of the suspension's order parameter say whether measuring that instead would do better.
Writes docs/tutorials/infer.png and .json (about 40 s).
"""

import json
from pathlib import Path

import dynplate as dp

OUT = Path(__file__).resolve().parents[1] / "docs" / "tutorials"
SCENE = Path(__file__).resolve().parent / "scenes" / "graphene_in_nmp.toml"


# --8<-- [start:main]
def main() -> None:
    dp.enable_float64()
    OUT.mkdir(parents=True, exist_ok=True)
    angle = dp.infer(
        SCENE,
        {"phi_c_deg": (2.0, 0.3)},
        ["physical.slip_length"],
        profile="physical.slip_length",
        output=OUT / "infer.png",
    )
    low, high = angle.profile["interval"]  # where chi^2 rises by 1: None where it never does
    print(angle.summary[0], "|", angle.message)
    print(f"68 % interval from the profile: {low * 1e9:.0f} nm to {'no upper bound' if high is None else high}")
    # the largest angle the rigid flake reaches, at any slip (here 1 m: lambda/a = 2e6)
    limit = dp.equilibrium(SCENE, overrides=['physical.slip_length="1 m"']).physical["phi_c_deg"]
    print(f"phi_c at unlimited slip: {limit:.3f} degrees")
    order = dp.sensitivities(SCENE, "brownian")  # d(result)/d(input), inputs in SI units
    by = order.physical_derivatives["order_parameter"]
    print(
        f"order parameter {order.order_parameter:.4f}: per nm of slip {by['physical.slip_length'] * 1e-9:.2e}, "
        f"per kelvin {by['physical.temperature']:.2e}, per mPa s {by['physical.viscosity'] * 1e-3:.2e}"
    )
    (OUT / "infer.json").write_text(
        json.dumps(
            {
                "slip_from_angle_m": angle.fit["physical.slip_length"],
                "standard_error_m": angle.standard_errors["physical.slip_length"],
                "interval_m": [low, high],
                "phi_c_deg_unlimited_slip": limit,
                "order_parameter": order.order_parameter,
                "order_parameter_per_nm_slip": by["physical.slip_length"] * 1e-9,
                "order_parameter_per_kelvin": by["physical.temperature"],
            },
            indent=1,
        )
    )


# --8<-- [end:main]
if __name__ == "__main__":
    main()
