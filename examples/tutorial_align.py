"""Tutorial: does my flake align, and at what angle?

A single-layer graphene flake 2 um long in water, sheared at 1e4 1/s, with a slip length of 60 nm
(examples/scenes/physical_graphene.toml). We ask dynplate for the flake's Bretherton parameter and its
critical slip length, then integrate its orientation from the flow direction until it settles, and
draw phi(t). Writes docs/tutorials/align.png and docs/tutorials/align.json (about 30 s).
"""

import json
from pathlib import Path

import dynplate as dp

OUT = Path(__file__).resolve().parents[1] / "docs" / "tutorials"
SCENE = Path(__file__).resolve().parent / "scenes" / "physical_graphene.toml"


# --8<-- [start:main]
def main() -> None:
    dp.enable_float64()
    # [physical]: 2 um, 60 nm slip, water, 1e4 1/s; a thin flake settles slowly: t_end 2000 shear times
    scene = dp.load_scene(SCENE, ["run.t_end=2000"])
    platelet = scene.platelet.platelet()
    print(f"a/b = {platelet.aspect_ratio:g}, lambda/a = {platelet.slip_length:g}")

    omega = dp.omega(platelet, 0.0)  # Omega at phi = 0 and the Bretherton parameter B
    critical = dp.critical_slip(platelet)  # lambda_c: B = 1 there
    print(
        f"B = {omega.bretherton:.6f} (> 1 aligns); lambda_c/b = {critical.slip_over_b:.6f}, "
        f"this flake's lambda/b = {platelet.slip_length * platelet.aspect_ratio:g}"
    )

    path = Path("outputs/tutorial_align.h5")
    path.unlink(missing_ok=True)
    trajectory = dp.simulate(scene, path)  # from phi0 = 0 until |Omega| < 1e-10
    record = trajectory.to_dict()
    print(f"{trajectory.outcome} at phi_c = {record['physical']['phi_c_deg']:.4f} degrees")

    OUT.mkdir(parents=True, exist_ok=True)
    dp.plot(path, OUT / "align.png")
    (OUT / "align.json").write_text(
        json.dumps(
            {
                "aspect_ratio": platelet.aspect_ratio,
                "slip_length": platelet.slip_length,
                "bretherton": omega.bretherton,
                "critical_slip_over_b": critical.slip_over_b,
                "outcome": trajectory.outcome,
                "phi_c": trajectory.phi_c,
                "phi_c_deg": record["physical"]["phi_c_deg"],
            },
            indent=1,
        )
    )


# --8<-- [end:main]
if __name__ == "__main__":
    main()
