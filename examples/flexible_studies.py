"""Flexible platelets: the paper's model claims measured (checks c and d), with figures under outputs/.

- Fig. 4(c): convergence of the deflection n0(-1) at rigidity 0.1 (a/b = 10, lambda-tilde = 8) with the
  BIM resolution (the beam uses the same panels, so N_f refines with it).
- Fig. 5: n0(-1) and phi_c against 1/rigidity with and without axial tension.
- Fig. 8: with and without the torque density q, and with q's sign reversed alone (the experiment
  behind the argument of docs/guide/flexible.md about the paper's sign of q; it breaks the half-body torque balance).
- Fig. 11: full edge boundary conditions (Eq. 10) against free ends (Eq. 16), a/b = 10 and 100.
- The lowest rigidity reached by branch tracking (the paper reports sigma_c ~ 0.09 for a/b = 10,
  lambda-tilde = 8).

Each curve is one branch tracked from rigidity 10 (dynplate.coupled.branch.track_branch). Run:
    .venv/bin/python examples/flexible_studies.py [--quick]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import dynplate as dp  # noqa: E402
from dynplate.core.model import BeamModel  # noqa: E402
from dynplate.coupled.branch import Branch, track_branch  # noqa: E402
from dynplate.coupled.coupling import CoupledProblem  # noqa: E402

OUTPUT = Path("outputs")
RIGIDITIES = [10.0, 5.0, 2.0, 1.0, 0.5, 0.3, 0.2, 0.15, 0.1, 0.08, 0.06, 0.05]


def branch(
    aspect: float,
    slip: float,
    model: BeamModel,
    discretization: dp.Discretization,
    rigidities=RIGIDITIES,
    layers: int = 1,
) -> Branch:
    """The stable state's branch from rigidity 10 through ``rigidities`` (tracked, dynplate.coupled.branch)."""
    platelet = dp.Platelet("graphene", aspect, layers, slip_length=slip)
    body = dp.assemble_rigid_body(platelet, discretization)
    law = body.law(body.factor(slip))
    problem = CoupledProblem(platelet, discretization, model)
    return track_branch(problem, rigidities, law.aligned_angle, law.slope_at_aligned_angle)


def table(title: str, tracked: Branch) -> None:
    print(f"\n{title}")
    print(f"{'rigidity':>10} {'n0(-1)':>12} {'phi_c':>10} {'iterations':>10}")
    for state in tracked.stops:
        print(f"{state.rigidity:>10.4g} {state.deflection:>12.6f} {state.phi:>10.6f} {state.iterations:>10d}")
    print(f"  branch: {tracked.message}")


def compare(axes, label_a, states_a, label_b, states_b):
    for label, states, style in ((label_a, states_a, "-o"), (label_b, states_b, "--s")):
        good = states.stops
        inverse = [1.0 / s.rigidity for s in good]
        axes[0].plot(inverse, [s.deflection for s in good], style, ms=4, label=label)
        axes[1].plot(inverse, [s.phi for s in good], style, ms=4, label=label)
    axes[0].set_ylabel(r"$n_0(-1)$")
    axes[1].set_ylabel(r"$\phi_c$")
    for axis in axes:
        axis.set_xlabel(r"$1/\tilde\sigma$")
        axis.legend(fontsize=8)


def relative_difference(states_a, states_b, rigidity):
    a = {s.rigidity: s for s in states_a.stops}
    b = {s.rigidity: s for s in states_b.stops}
    if rigidity not in a or rigidity not in b:
        return float("nan"), float("nan")
    return (abs(b[rigidity].deflection / a[rigidity].deflection - 1.0), abs(b[rigidity].phi / a[rigidity].phi - 1.0))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="coarse discretisation only")
    quick = parser.parse_args().quick
    dp.enable_float64()
    OUTPUT.mkdir(exist_ok=True)
    base = dp.Discretization(resolution=4, joint_levels=2)

    # Fig. 4(c): resolution convergence of n0(-1) at rigidity 0.1.
    levels = [(2, 0), (3, 1), (4, 2)] + ([] if quick else [(6, 4)])
    values = []
    for resolution, joint in levels:
        tracked = branch(
            10.0,
            8.0,
            BeamModel(),
            dp.Discretization(resolution=resolution, joint_levels=joint),
            rigidities=[10.0, 1.0, 0.3, 0.1],
        )
        values.append(tracked.final.deflection if tracked.reached else float("nan"))
    print("\nFig. 4(c): n0(-1) at rigidity 0.1, a/b = 10, lambda-tilde = 8")
    for (resolution, joint), value in zip(levels, values):
        print(
            f"  resolution {resolution}, joint_levels {joint}: n0(-1) = {value:.8f} "
            f"(change from finest {abs(value - values[-1]):.2e})"
        )
    figure, axis = plt.subplots(figsize=(5, 4), constrained_layout=True)
    axis.plot([r for r, _ in levels], values, "o-")
    axis.axhline(-0.073, color="C3", ls="--", label="paper |n0(-1)| ~ 0.073")
    axis.set_xlabel("resolution")
    axis.set_ylabel(r"$n_0(-1)$ at $\tilde\sigma = 0.1$")
    axis.legend()
    figure.savefig(OUTPUT / "fig4c_convergence.png", dpi=120)
    plt.close(figure)

    cases = {
        "fig5_tension": (
            "a/b = 10, lambda = 8: with tension",
            (10.0, 8.0, BeamModel()),
            "without tension",
            (10.0, 8.0, BeamModel(tension=False)),
        ),
        "fig8_torque_density_slip8": (
            "a/b = 10, lambda = 8: with q",
            (10.0, 8.0, BeamModel()),
            "q = 0",
            (10.0, 8.0, BeamModel(torque_density=False)),
        ),
        "fig8_torque_density_slip0.1": (
            "a/b = 10, lambda = 0.1: with q",
            (10.0, 0.1, BeamModel()),
            "q = 0",
            (10.0, 0.1, BeamModel(torque_density=False)),
        ),
        "fig8_torque_density_reversed": (
            "a/b = 10, lambda = 8: with q (derived sign)",
            (10.0, 8.0, BeamModel()),
            "q with its sign reversed alone",
            (10.0, 8.0, BeamModel(equations="reversed_torque_density")),
        ),
        "fig11_edges_ab10": (
            "a/b = 10, lambda = 8: full edge BCs",
            (10.0, 8.0, BeamModel()),
            "free ends",
            (10.0, 8.0, BeamModel(boundary="free")),
        ),
        "fig11_edges_ab100": (
            "a/b = 100, lambda = 0.8: full edge BCs",
            (100.0, 0.8, BeamModel()),
            "free ends",
            (100.0, 0.8, BeamModel(boundary="free")),
        ),
    }
    for name, (label_a, args_a, label_b, args_b) in cases.items():
        states_a = branch(*args_a, base)
        states_b = branch(*args_b, base)
        table(f"{name}: {label_a}", states_a)
        table(f"{name}: {label_b}", states_b)
        for rigidity in (1.0, 0.1):
            deflection, angle = relative_difference(states_a, states_b, rigidity)
            print(
                f"  {name} at rigidity {rigidity:g}: relative change of n0(-1) {deflection:.3%}, of phi_c {angle:.3%}"
            )
        figure, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
        compare(axes, label_a, states_a, label_b, states_b)
        figure.savefig(OUTPUT / f"{name}.png", dpi=120)
        plt.close(figure)
    print(f"\nfigures written to {OUTPUT}/")


if __name__ == "__main__":
    main()
