"""Tutorial: a flexible platelet at the paper's case.

Single-layer graphene, a/b = 10, slip lambda/a = 8 and bending rigidity 0.1 (examples/scenes/
flexible_graphene.toml, the paper's Fig. 4 case): its stable orientation and shape are found without a
trajectory, by following the equilibrium from a stiff body down in rigidity, and compared with the
rigid body's. Writes docs/tutorials/flexible.png and .json (about 30 s).
"""

import json
from pathlib import Path

import numpy as np

import dynplate as dp
from dynplate.plots.figure import new_figure, save_figure

OUT = Path(__file__).resolve().parents[1] / "docs" / "tutorials"
SCENE = Path(__file__).resolve().parent / "scenes" / "flexible_graphene.toml"


# --8<-- [start:main]
def main() -> None:
    dp.enable_float64()
    state = dp.equilibrium(SCENE)  # the branch from rigidity 10 down to the scene's 0.1
    rigid = dp.equilibrium(SCENE, overrides=["platelet.rigidity=inf"])
    print(
        f"flexible: phi_c = {state.phi_c:.6f}, deflection n0(-1) = {state.deflection:.6f} "
        f"({state.status}); rigid: phi_c = {rigid.phi_c:.6f}"
    )

    branch = state.branch  # the states followed: rigidity, phi_c and n0(-1) along the way
    figure, (left, right) = new_figure(1, 2, figsize=(10, 4), layout="constrained")
    rigidities = np.array([point["rigidity"] for point in branch])
    left.semilogx(rigidities, [point["phi_c"] for point in branch], "o-", ms=3, label="flexible")
    left.axhline(rigid.phi_c, color="k", ls=":", label="rigid")
    left.set_xlabel("rigidity sigma-tilde")
    left.set_ylabel("phi_c (rad)")
    left.legend()
    right.semilogx(rigidities, [point["deflection"] for point in branch], "s-", ms=3, color="C3")
    right.set_xlabel("rigidity sigma-tilde")
    right.set_ylabel("deflection n0(-1) / a")
    OUT.mkdir(parents=True, exist_ok=True)
    save_figure(figure, OUT / "flexible.png")
    (OUT / "flexible.json").write_text(
        json.dumps(
            {
                "phi_c": state.phi_c,
                "deflection": state.deflection,
                "status": state.status,
                "rigid_phi_c": rigid.phi_c,
                "branch_points": len(branch),
            },
            indent=1,
        )
    )


# --8<-- [end:main]
if __name__ == "__main__":
    main()
