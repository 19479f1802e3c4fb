"""Tutorial: orientation statistics and viscosity of a suspension.

A 1 um single-layer graphene flake in NMP at 1e3 1/s (examples/scenes/graphene_in_nmp.toml): it would
align without noise, but how ordered is a dilute suspension of such flakes at room temperature, and
what does it add to the viscosity? The Peclet number follows from the temperature and the flake's
depth; the sweep shows the order parameter and [eta] from weak to strong shear. Writes
docs/tutorials/suspension.png and .json (about 20 s).
"""

import json
from pathlib import Path

import dynplate as dp

OUT = Path(__file__).resolve().parents[1] / "docs" / "tutorials"
SCENE = Path(__file__).resolve().parent / "scenes" / "graphene_in_nmp.toml"


# --8<-- [start:main]
def main() -> None:
    dp.enable_float64()
    statistics = dp.brownian(SCENE)  # Pe from [physical] temperature and depth
    print(
        f"Pe = {statistics.peclet:.4g} (critical Pe {statistics.critical_peclet:.3g}): <cos 2phi> = "
        f"{statistics.mean_cos_2phi:.4f}, mean rotation rate {statistics.mean_rotation_rate:.4f}"
    )
    OUT.mkdir(parents=True, exist_ok=True)
    rheology = dp.rheology(SCENE, peclet_sweep=(1.0, 1e6, 19), output=OUT / "suspension.png")
    print(
        f"[eta] = {rheology.intrinsic_viscosity:.4f} per area fraction "
        f"({rheology.physical['viscosity_increment_Pa_s']:.4g} Pa s)"
    )
    sweep = rheology.to_dataset("peclet_sweep")  # xarray, indexed by Pe
    print(sweep.intrinsic_viscosity.sel(peclet=1e6, method="nearest").item())
    (OUT / "suspension.json").write_text(
        json.dumps(
            {
                "peclet": statistics.peclet,
                "critical_peclet": statistics.critical_peclet,
                "mean_cos_2phi": statistics.mean_cos_2phi,
                "mean_rotation_rate": statistics.mean_rotation_rate,
                "intrinsic_viscosity": rheology.intrinsic_viscosity,
            },
            indent=1,
        )
    )


# --8<-- [end:main]
if __name__ == "__main__":
    main()
