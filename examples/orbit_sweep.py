"""Orbit analysis: period and alignment angle of a/b = 10 graphene across slip lengths.

Runs one trajectory per slip length (files under outputs/sweep/), then plots the tumbling period
against lambda/b beside the rigid-body law 4 pi / sqrt(1 - B^2) (B from the core solver), and above the
critical slip the stable angle phi_c beside arccos(1/B)/2, with lambda_c from the root solve marked.
Writes outputs/orbit_sweep.png and prints the table. Run:  .venv/bin/python examples/orbit_sweep.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import dynplate as dp  # noqa: E402
from dynplate.core.scene import scene_from_dict  # noqa: E402
from integrators import simulate  # noqa: E402

ASPECT_RATIO = 10.0
SLIP_OVER_B = (0.0, 0.2, 0.4, 0.6, 0.7, 0.75, 0.79, 0.805, 0.82, 0.85, 0.9, 1.0, 1.5, 3.0, 10.0, 80.0)
NUMERICS = {"resolution": 4, "joint_levels": 2}  # Omega error ~1e-9: far below what the plot shows
OUTPUT = Path("outputs")


def run_sweep() -> list[dict]:
    folder = OUTPUT / "sweep"
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for slip_over_b in SLIP_OVER_B:
        slip = slip_over_b / ASPECT_RATIO
        path = folder / f"graphene_ab{ASPECT_RATIO:g}_slip{slip_over_b:g}.h5"
        path.unlink(missing_ok=True)
        scene = scene_from_dict(
            {
                "platelet": {"shape": "graphene", "aspect_ratio": ASPECT_RATIO, "slip_length": slip},
                "run": {"t_end": 20000.0, "max_revolutions": 2},
                "numerics": NUMERICS,
            }
        )
        trajectory = simulate(scene, path)
        bretherton = trajectory.attributes["bretherton"]
        law = dp.BrethertonLaw((bretherton - 1.0) / 2.0)
        rows.append(
            {
                "slip_over_b": slip_over_b,
                "outcome": trajectory.outcome,
                "B": bretherton,
                "period": trajectory.period,
                "phi_c": trajectory.phi_c,
                "law": law.aligned_angle if law.aligns else law.period,
            }
        )
        print(
            f"{slip_over_b:>8g} {trajectory.outcome:>10} {bretherton:>12.8f} "
            f"{trajectory.period or float('nan'):>12.6f} {trajectory.phi_c or float('nan'):>12.8f} "
            f"{rows[-1]['law']:>12.6f}"
        )
    return rows


def plot(rows: list[dict], critical: float, path: Path) -> None:
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    tumbling = [r for r in rows if r["outcome"] == "tumbling"]
    aligned = [r for r in rows if r["outcome"] == "aligned"]
    left.plot([r["slip_over_b"] for r in tumbling], [r["period"] for r in tumbling], "o", label="trajectory")
    left.plot(
        [r["slip_over_b"] for r in tumbling], [r["law"] for r in tumbling], "k+", ms=10, label=r"$4\pi/\sqrt{1-B^2}$"
    )
    left.set_yscale("log")
    left.set_xlabel(r"$\lambda/b$")
    left.set_ylabel(r"period $T\dot\gamma$")
    right.semilogx([r["slip_over_b"] for r in aligned], [r["phi_c"] for r in aligned], "o", label="trajectory")
    right.semilogx(
        [r["slip_over_b"] for r in aligned],
        [r["law"] for r in aligned],
        "k+",
        ms=10,
        label=r"$\frac{1}{2}\arccos(1/B)$",
    )
    right.set_xlabel(r"$\lambda/b$")
    right.set_ylabel(r"$\phi_c$ (rad)")
    for axis in (left, right):
        axis.axvline(critical, color="C3", ls="--", label=rf"$\lambda_c/b$ = {critical:.4f}")
        axis.legend()
    figure.suptitle(f"rigid single-layer graphene, a/b = {ASPECT_RATIO:g}")
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main() -> None:
    dp.enable_float64()
    critical = dp.critical_slip_length(dp.Platelet("graphene", ASPECT_RATIO), dp.Discretization(**NUMERICS)).slip_over_b
    print(f"lambda_c / b = {critical:.6f} (root solve)")
    print(f"{'lambda/b':>8} {'outcome':>10} {'B':>12} {'period':>12} {'phi_c':>12} {'rigid law':>12}")
    rows = run_sweep()
    plot(rows, critical, OUTPUT / "orbit_sweep.png")
    print(f"wrote {OUTPUT / 'orbit_sweep.png'}")


if __name__ == "__main__":
    main()
