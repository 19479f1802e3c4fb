"""The buckling case across rigidities (``make buckling-study``): graphene a/b 10 without slip in shear, a
C1 seed of 1e-3 a, three revolutions in the dynamic shape mode at rigidity 0.3, 0.2 and 0.1
(examples/scenes/buckling_graphene.toml with numerics.rtol = atol = 1e-4: halving it moves the period by
6e-5), written to outputs/buckling_study/rigidity_<B>.h5; a run whose file is already complete is read,
not repeated.

Prints and writes docs/generated/buckling_study.md: per rigidity the period and its error estimate, the
C1 growth (largest / entry amplitude) in each compressional passage, the largest tip deflection, and the
suspension's [eta] and N1 coefficient averaged over the revolutions after the first; with the rigid
body's period and N1 (zero: a tumbling rigid body's time-averaged N1 vanishes by symmetry) beside them.
About 15 minutes on two cores.
"""

import platform
import sys
from pathlib import Path

import dynplate as dp
from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.dynamics.shape_analysis import shape_summary
from dynplate.io.shape_file import read_shape_run

SCENE = Path("examples/scenes/buckling_graphene.toml")
RIGIDITIES = (0.3, 0.2, 0.1)
OVERRIDES = ("numerics.rtol=1e-4", "numerics.atol=1e-4", "run.t_end=150", "numerics.chunks=75")
OUTPUTS = Path("outputs/buckling_study")
TABLE = Path("docs/generated/buckling_study.md")
GRID = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)  # the scene's


def run(rigidity: float) -> dict:
    path = OUTPUTS / f"rigidity_{rigidity:g}.h5"
    if path.exists() and read_shape_run(path).outcome in ("tumbling", "aligned"):
        print(f"rigidity {rigidity:g}: reading {path}", flush=True)
    else:
        path.unlink(missing_ok=True)
        print(f"rigidity {rigidity:g}: running into {path}", flush=True)
        dp.simulate(SCENE, path, overrides=(*OVERRIDES, f"platelet.rigidity={rigidity}"))
    return shape_summary(read_shape_run(path))


def rigid_row() -> str:
    """The rigid body on the same surface nodes: its period and its orbit-averaged [eta] and N1."""
    from dynplate.suspension.rheology import deterministic_rheology, stresslet_law

    platelet = Platelet("graphene", 10.0, 1, 0.0)
    body = assemble_rigid_body(platelet, GRID)
    factorization = body.factor(0.0)
    law = body.law(factorization)
    rheology = deterministic_rheology(stresslet_law(body, factorization, 0.0), law.bretherton)
    return (
        f"| rigid | tumbling | {law.period:.6g} | | 0 | {rheology.intrinsic_viscosity:.4f} "
        f"| {rheology.normal_stress_coefficient:.4f} | | |"
    )


def passages_text(summary: dict) -> str:
    growth = [p["growth"] for p in summary["compression_passages"] if p["complete"] and p["growth"] is not None]
    return ", ".join(f"{value:.3g}" for value in growth)


def main() -> int:
    dp.enable_float64()
    OUTPUTS.mkdir(parents=True, exist_ok=True)
    rows = [rigid_row()]
    for rigidity in RIGIDITIES:
        summary = run(rigidity)
        rows.append(
            "| {:g} | {} | {:.6g} +- {:.1g} | {} | {:.3f} | {:.4f} | {:.4f} | {:.1g} | {:.0f} |".format(
                rigidity,
                summary["outcome"],
                summary["period"] or float("nan"),
                summary["period_error_estimate"] or float("nan"),
                passages_text(summary),
                summary["max_deflection"],
                summary.get("intrinsic_viscosity", float("nan")),
                summary.get("normal_stress_coefficient", float("nan")),
                summary.get("rheology_error_estimate", float("nan")),
                summary["wall_time_s"],
            )
        )
    header = [
        f"Measured on {platform.node()} ({platform.machine()}, {platform.python_version()}); graphene a/b 10, no slip,",
        "shear, C1 seed 1e-3 a, 96 nodes, 16 modes, rtol 1e-4, three revolutions.",
        "",
        "| rigidity | outcome | period | C1 growth per compressional passage | max deflection (a) "
        "| [eta] | N1 coefficient | average's error | wall s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    text = "\n".join([*header, *rows]) + "\n"
    TABLE.parent.mkdir(parents=True, exist_ok=True)
    TABLE.write_text(text)
    print(text)
    print(f"written to {TABLE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
