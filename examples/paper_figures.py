"""Every figure of the paper that the model makes: `make figures` writes
outputs/figures/figN.png (titled with the paper's figure number) and outputs/figures/claims.md, the
paper's quantitative claim beside ours for each figure (docs/validation/paper-figures.md).

    .venv/bin/python examples/paper_figures.py [--only 2,7,10] [--fine]

Resolution 3 / joint_levels 1 by default (n0(-1) at the paper case within 2e-7 of resolution 6), ``--fine``
uses resolution 4 / joint_levels 2. Branches are tracked from rigidity 10 (dynplate.coupled.branch); loads on
flat bodies come from dynplate.elastic.flat_loads; lambda_c from dynplate.coupled.stable_state (Omega(phi = 0)
root) and dynplate.dynamics.phase_line (trajectory outcomes, the paper's definition). Fig. 1 is a sketch;
every other figure (2-13) is made, and ``--only branch`` the branch diagram
(outputs/figures/branch.png). Times on 2 cores are in docs/validation/paper-figures.md.
"""

import argparse
import math
import time
from pathlib import Path

import jax.numpy as jnp
import matplotlib

matplotlib.use("Agg")
import beam_convergence  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from flexible_studies import branch  # noqa: E402

import dynplate as dp  # noqa: E402
from dynplate.core.model import BeamModel  # noqa: E402
from dynplate.coupled.branch import track_branch  # noqa: E402
from dynplate.coupled.coupling import CoupledProblem  # noqa: E402
from dynplate.coupled.critical_slip import flexible_critical_slip_length  # noqa: E402
from dynplate.coupled.stability import manifold_slope  # noqa: E402
from dynplate.dynamics.phase_line import phase_line_outcome, trajectory_critical_slip_length  # noqa: E402
from dynplate.elastic.deformation import centerline  # noqa: E402
from dynplate.elastic.flat_loads import flat_loads  # noqa: E402
from dynplate.stokes.thin_plate import PAPER_C1, thin_plate_traction  # noqa: E402

OUTPUT = Path("outputs/figures")
RIGIDITIES = [10.0, 5.0, 2.0, 1.0, 0.5, 0.3, 0.2, 0.15, 0.1]
GRAPHENE_MODULUS_PA = (2.3e11, 7.0e11)  # B of Eq. (12), paper Sec. II B (its Ref. 38)
CLAIMS: list[tuple[str, str, str, str]] = []
# Fig. 9's nine bisections on outcomes run on 96 surface nodes unless --fine: lambda_c there is 1e-4
# from converged, and the flexible shifts are differences on one grid.
TRAJECTORY_GRID = dp.Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)


def claim(figure: str, quantity: str, paper: str, ours: str) -> None:
    CLAIMS.append((figure, quantity, paper, ours))
    print(f"  [{figure}] {quantity}: paper {paper}; dynplate {ours}", flush=True)


def save(figure, number: str) -> None:
    figure.suptitle(f"Fig. {number} (Kamal, Gravelle & Botto), reproduced by dynplate")
    figure.savefig(OUTPUT / f"fig{number}.png", dpi=110)
    plt.close(figure)


def lab_outline(problem: CoupledProblem, theta: np.ndarray, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """The full centerline (x0 from -L to L, body frame) and the same rotated by phi (lab frame)."""
    half = np.asarray(centerline(problem.grid, jnp.asarray(theta)))
    body = np.concatenate([half, -half[::-1]])
    rotation = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    return body, body @ rotation.T


def stop_loads(aspect: float, slip: float, tracked, layers: int = 1, discretization=None):
    """F_E,n(-L) and T_E(-L) at every stop of a branch (one BIM solve each)."""
    problem = CoupledProblem(dp.Platelet("graphene", aspect, layers, slip_length=slip), discretization, BeamModel())
    loads = [problem.loads(p.theta, p.phi) for p in tracked.stops]
    return problem, [float(x.edge_force_n) for x in loads], [float(x.edge_torque) for x in loads]


def fig2(_discretization) -> None:
    aspect = np.geomspace(10, 1e4, 200)
    stress = np.geomspace(0.1, 1e5, 200)
    modulus = math.sqrt(GRAPHENE_MODULUS_PA[0] * GRAPHENE_MODULUS_PA[1])
    rigidity = modulus / aspect[None, :] ** 3 / stress[:, None]  # Eq. (12)
    figure, axis = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    mesh = axis.pcolormesh(aspect, stress, np.log10(rigidity), shading="auto", cmap="viridis")
    figure.colorbar(mesh, label=r"$\log_{10}\tilde\sigma$ (B = %.1e Pa)" % modulus)
    for value, style in zip(GRAPHENE_MODULUS_PA, ("-", "--")):
        axis.plot(aspect, value / aspect**3, "k" + style, label=rf"$\tilde\sigma = 1$, B = {value:.1e} Pa")
    axis.axvline(1000.0, color="r", ls=":", label="single-layer graphene, a/b = 1000")
    for level in (10.0, 2e4):
        axis.axhline(level, color="r", ls="--")
    axis.set(xscale="log", yscale="log", xlabel="a/b", ylabel=r"$\dot\gamma\eta$ (Pa)", ylim=(stress[0], stress[-1]))
    axis.legend(fontsize=7, loc="lower left")
    save(figure, "2")
    threshold = [(b / 2e4) ** (1 / 3) for b in GRAPHENE_MODULUS_PA]
    claim(
        "2",
        "a/b where rigidity = 1 at shear stress 2e4 Pa",
        "~300",
        f"{threshold[0]:.0f}-{threshold[1]:.0f} (B = 2.3e11-7e11 Pa); below it rigidity > 1 (stiff), "
        "so the paper's 'rigid (rigidity < 1)' has the inequality reversed",
    )
    single = [modulus / 1e9 / level for level in (10.0, 2e4)]
    claim(
        "2",
        "rigidity of single-layer graphene (a/b = 1000) at 10 Pa / 2e4 Pa",
        "-",
        f"{single[0]:.3g} / {single[1]:.3g} (B = {modulus:.2e} Pa)",
    )


def fig3(_discretization) -> None:
    figure, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    length = 1.0 - 0.1  # a/b = 10, single layer: L = a - xi ~ 0.9 (illustration of Eq. 14)
    c, k = beam_convergence.polynomial_solution(length)
    s = np.linspace(-length, length, 201)
    axes[0].plot(s, c * s**3 + beam_convergence.A3 * s)
    axes[0].set(xlabel=r"$\tilde s$", ylabel=r"load $\hat\theta'''$", title="(a)")
    theta = c * s**6 / 120 + beam_convergence.A3 * s**4 / 24 + k * s**2 / 2
    axes[1].plot(s, theta)
    axes[1].set(xlabel=r"$\tilde s$", ylabel=r"$\hat\theta^*$", title="(b)")
    inset = axes[1].inset_axes([0.35, 0.55, 0.35, 0.35])
    displacement = -np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(theta[1:]) + np.sin(theta[:-1])) * np.diff(s))])
    inset.plot(s, displacement - displacement[100])
    inset.set_title("n0", fontsize=7)
    beam_convergence.draw(axes[2])
    axes[2].set_title("(c)")
    save(figure, "3")
    claim(
        "3",
        "error of theta(-L) for the Eq. (14) load",
        "O(Delta s^2)",
        "exact to rounding (<= 1e-16) on every grid; a smooth load converges spectrally",
    )


def fig4(discretization) -> None:
    figure, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    tracked = branch(10.0, 8.0, BeamModel(), discretization, [10.0, 1.0, 0.3, 0.1])
    problem = CoupledProblem(dp.Platelet("graphene", 10.0, slip_length=8.0), discretization, BeamModel())
    rigid = dp.assemble_rigid_body(dp.Platelet("graphene", 10.0, slip_length=8.0), discretization)
    phi_rigid = rigid.law(rigid.factor(8.0)).aligned_angle
    for axis, theta, phi, title in (
        (axes[0], np.zeros(problem.grid.size), phi_rigid, "(a) rigid"),
        (axes[1], tracked.final.theta, tracked.final.phi, r"(b) $\tilde\sigma$ = 0.1"),
    ):
        _, lab = lab_outline(problem, theta, phi)
        axis.plot(lab[:, 0], lab[:, 1])
        axis.set(xlabel="x/a", ylabel="y/a", title=f"{title}, phi_c = {phi:.4f}", aspect="equal")
    counts, values = [], []
    for resolution, joint in ((2, 0), (3, 1), (4, 2), (6, 4)):
        level = dp.Discretization(resolution=resolution, joint_levels=joint)
        result = branch(10.0, 8.0, BeamModel(), level, [10.0, 1.0, 0.3, 0.1])
        counts.append(
            CoupledProblem(dp.Platelet("graphene", 10.0, slip_length=8.0), level, BeamModel()).body.shape.node_count
        )
        values.append(result.final.deflection if result.reached else math.nan)
    axes[2].plot(counts, values, "o-")
    axes[2].axhline(-0.073, color="C3", ls="--", label="paper |n0(-1)| ~ 0.073")
    axes[2].set(xlabel="surface nodes N", ylabel=r"$n_0(-1)$ at $\tilde\sigma = 0.1$", title="(c)")
    axes[2].legend(fontsize=8)
    save(figure, "4")
    claim(
        "4",
        "n0(-1) at rigidity 0.1 (a/b 10, slip 8)",
        "abs(n0(-1)) ~ 0.073",
        "; ".join(f"N = {n}: {v:.7f}" for n, v in zip(counts, values)),
    )
    claim(
        "4",
        "grid needed for n0(-1)",
        "N >= 72 (of its 120)",
        f"change from N = {counts[1]} to {counts[-1]}: {abs(values[1] - values[-1]):.1e}",
    )


def _pair(number: str, cases, discretization, quantity: str, paper: str) -> None:
    """Two-variant branch comparison (Figs. 5, 8, 11): n0(-1) and phi_c against 1/rigidity."""
    figure, axes = plt.subplots(2, len(cases), figsize=(4.5 * len(cases), 7), constrained_layout=True, squeeze=False)
    for column, (aspect, slip, variants) in enumerate(cases):
        changes = []
        finals = []
        for label, model, style in variants:
            tracked = branch(aspect, slip, model, discretization, RIGIDITIES)
            inverse = [1.0 / p.rigidity for p in tracked.stops]
            axes[0, column].plot(inverse, [p.deflection for p in tracked.stops], style, ms=4, label=label)
            axes[1, column].plot(inverse, [p.phi for p in tracked.stops], style, ms=4, label=label)
            finals.append(tracked.final if tracked.reached else None)
        axes[0, column].set_title(f"a/b = {aspect:g}, slip = {slip:g}")
        if all(f is not None for f in finals):
            changes.append(
                f"n0(-1) at rigidity 0.1: {finals[0].deflection:+.4f} ({variants[0][0]}) vs "
                f"{finals[1].deflection:+.4f} ({variants[1][0]})"
            )
        else:
            changes.append("a branch ended before rigidity 0.1")
        claim(number, f"{quantity}, a/b = {aspect:g}, slip {slip:g}", paper, "; ".join(changes))
    for axis in axes.ravel():
        axis.set_xlabel(r"$1/\tilde\sigma$")
        axis.legend(fontsize=7)
    axes[0, 0].set_ylabel(r"$n_0(-1)$")
    axes[1, 0].set_ylabel(r"$\phi_c$")
    save(figure, number)


def fig5(discretization) -> None:
    _pair(
        "5",
        [(10.0, 8.0, [("with tension", BeamModel(), "-o"), ("without tension", BeamModel(tension=False), "--s")])],
        discretization,
        "axial tension",
        "n0(-1) and phi_c 'do not change appreciably'",
    )


def fig8(discretization) -> None:
    variants = [("with q", BeamModel(), "-o"), ("q' = 0", BeamModel(torque_density=False), "--s")]
    _pair(
        "8",
        [(10.0, 8.0, variants), (10.0, 0.1, variants), (100.0, 0.8, variants), (100.0, 0.015, variants)],
        discretization,
        "torque density q",
        "q increases the deflection; significant for slip <~ 0.1 (a/b 10), <~ 0.015 (a/b 100)",
    )


def fig11(discretization) -> None:
    variants = [
        ("full edge BCs (Eq. 10)", BeamModel(), "-o"),
        ("free ends (Eq. 16)", BeamModel(boundary="free"), "--s"),
    ]
    _pair(
        "11",
        [(10.0, 8.0, variants), (100.0, 0.8, variants)],
        discretization,
        "edge conditions",
        "free ends ~20% (a/b 10) / ~35% (a/b 100) smaller n0(-1)",
    )


def fig6(discretization) -> None:
    platelet = dp.Platelet("graphene", 10.0, slip_length=8.0)
    problem = CoupledProblem(platelet, discretization, BeamModel())
    rigid = dp.assemble_rigid_body(platelet, discretization)
    phi_rigid = rigid.law(rigid.factor(8.0)).aligned_angle
    stiff = 1e6  # one coupled map from the flat shape: theta = (flat-load shape)/rigidity, linear
    flat_theta, _, _ = problem.evaluate(np.zeros(problem.grid.size), phi_rigid, stiff)
    tracked = branch(10.0, 8.0, BeamModel(), discretization, [10.0, 1.0, 0.3, 0.1])
    states = [(r"$\tilde\sigma\to\infty$", math.inf, np.zeros(problem.grid.size), phi_rigid, stiff * flat_theta)]
    states += [
        (rf"$\tilde\sigma$ = {p.rigidity:g}", p.rigidity, p.theta, p.phi, p.rigidity * p.theta)
        for p in tracked.stops
        if p.rigidity in (10.0, 1.0, 0.1)
    ]
    s = problem.grid.s
    figure, axes = plt.subplots(2, 3, figsize=(14, 8), constrained_layout=True)
    edge_force, edge_torque, inverse = [], [], []
    for label, rigidity, theta, phi, scaled in states:
        loads = problem.loads(theta, phi)
        axes[0, 0].plot(s, loads.normal + loads.torque_density_slope, label=label)
        axes[0, 1].plot(s, scaled, label=label)
        axes[0, 2].plot(s, loads.normal, label=label)
        axes[1, 0].plot(s, loads.torque_density, label=label)
        axes[1, 1].plot(s, loads.torque_density_slope, label=label)
        inverse.append(0.0 if math.isinf(rigidity) else 1.0 / rigidity)
        edge_force.append(float(loads.edge_force_n))
        edge_torque.append(float(loads.edge_torque))
    axes[1, 2].plot(inverse, edge_force, "o-", label=r"$F_{E,n}(-L)$")
    axes[1, 2].plot(inverse, edge_torque, "s-", label=r"$T_E(-L)$")
    axes[1, 2].set(xlabel=r"$1/\tilde\sigma$", title="edge force and torque (paper: insets of (a))")
    for axis, title in zip(
        axes.ravel()[:5], (r"(a) $g_n + q'$", r"(b) $\tilde\sigma\theta$", r"(c) $g_n$", r"(d) $q$", r"(e) $q'$")
    ):
        axis.set(xlabel=r"$\tilde s$", title=title)
    for axis in axes.ravel():
        axis.legend(fontsize=7)
    save(figure, "6")
    reference = states[0][4]
    differences = {
        rigidity: float(np.max(np.abs(scaled - reference)) / np.max(np.abs(reference)))
        for _, rigidity, _, _, scaled in states[1:]
    }
    claim(
        "6",
        "max relative difference of rigidity x theta from the rigid-load curve at rigidity 10 / 1 / 0.1",
        "'practically identical' / same / 25%",
        " / ".join(f"{100 * differences[r]:.1f}%" for r in (10.0, 1.0, 0.1)),
    )


def _ratio(axis, slips, ratio) -> None:
    """q'/g_n on a twin axis (it has poles where g_n changes sign), clipped to [-2, 2]."""
    twin = axis.twinx()
    twin.semilogx(slips, ratio, "g.-", label="ratio q'/g_n (right)")
    twin.set_ylim(-2, 2)
    twin.legend(fontsize=7, loc="lower right")


def fig7(discretization) -> None:
    slips = np.geomspace(1e-3, 1e2, 16)
    figure, axes = plt.subplots(2, 3, figsize=(14, 8), constrained_layout=True)
    for row, aspect in enumerate((10.0, 100.0)):
        rows = [flat_loads(dp.Platelet("graphene", aspect, slip_length=float(slip)), discretization) for slip in slips]
        no_slip = flat_loads(dp.Platelet("graphene", aspect), discretization, phi=0.0)
        centre = np.array([-r.centre_torque_density / 2 for r in rows])  # the paper's normalisation
        eq15 = (1 / aspect) / (1 + PAPER_C1 * slips)
        limit = np.array([(1 / aspect) * thin_plate_traction(float(x)).centre for x in slips])
        axes[row, 0].loglog(slips, centre, "k-", label="BIM (phi_c, or 0 where it tumbles)")
        axes[row, 0].loglog(slips, eq15, "r--", label="Eq. (15), c1 = 4/pi")
        axes[row, 0].loglog(slips, limit, "b:", label="zero-thickness limit (exact)")
        axes[row, 0].set(ylabel=r"$-q(0)/2$", title=f"a/b = {aspect:g}")
        slope_n = np.array([r.centre_normal_slope for r in rows])
        slope_q = np.array([r.centre_torque_curvature for r in rows])
        axes[row, 1].semilogx(slips, slope_n, label=r"$g_n/\tilde s$ at 0")
        axes[row, 1].semilogx(slips, slope_q, label=r"$q'/\tilde s$ at 0")
        _ratio(axes[row, 1], slips, slope_q / slope_n)
        edge_n = np.array([r.edge_normal for r in rows])
        edge_q = np.array([r.edge_torque_density_slope for r in rows])
        axes[row, 2].semilogx(slips, edge_n, label=r"$g_n(-L)$")
        axes[row, 2].semilogx(slips, edge_q, label=r"$q'(-L)$")
        _ratio(axes[row, 2], slips, edge_q / edge_n)
        for axis in axes[row]:
            axis.set_xlabel(r"$\tilde\lambda$")
            axis.legend(fontsize=7)
        index = int(np.argmin(np.abs(slips - 1.0)))
        claim(
            "7",
            f"q(0) at slip {slips[index]:.3g}, a/b = {aspect:g} (paper normalisation, b/a at no slip)",
            f"Eq. (15): {eq15[index]:.4g}",
            f"BIM {centre[index]:.4g}; zero-thickness limit {limit[index]:.4g} (Eq. 15 holds to first "
            "order in the slip; c1 -> 2 at large slip)",
        )
        claim(
            "7",
            f"q'/g_n as s -> 0 at no slip, a/b = {aspect:g}",
            "0.45" if aspect == 10 else "0.09",
            f"{no_slip.centre_ratio:.4f} (sign: q anticlockwise, Eq. 7)",
        )
        claim(
            "7",
            f"q'/g_n at s = -L, slip 0.001 / 100, a/b = {aspect:g}",
            "comparable or greater than 1 at small slip, small at large slip",
            f"{rows[0].edge_ratio:.3g} / {rows[-1].edge_ratio:.3g}",
        )
    save(figure, "7")


def fig9(discretization) -> None:
    figure, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    omega_rigidities = (1.0, 0.1, 0.03, 0.01)
    trajectory_rigidities = (1.0, 0.1, 0.01)
    shape_state = None
    for aspect in (10.0, 50.0, 100.0):
        platelet = dp.Platelet("graphene", aspect)
        rigid = dp.critical_slip_length(platelet, discretization)
        inverse, values = [0.0], [rigid.slip_over_b]
        for rigidity in omega_rigidities:
            result = flexible_critical_slip_length(platelet, rigidity, discretization)
            if result.converged:
                inverse.append(1 / rigidity)
                values.append(result.slip_over_b)
        (line,) = axes[0].plot(inverse, values, "o-", label=f"a/b = {aspect:g}: Omega(phi=0) root")
        points = []
        for rigidity in trajectory_rigidities:
            result = trajectory_critical_slip_length(platelet, rigidity, discretization, relative_width=1e-4)
            change = result.slip_length / rigid.slip_length - 1
            claim(
                "9",
                f"lambda_c a/b by trajectories, a/b = {aspect:g}, rigidity {rigidity:g}",
                "+10% at a/b 100, rigidity 0.01" if aspect == 100 else "slow increase",
                f"{result.slip_over_b:.6f} ({100 * change:+.3f}% vs rigid {rigid.slip_over_b:.6f}; "
                f"bracket width {result.relative_width:.0e})"
                if result.converged
                else f"none: {result.message[:120]}",
            )
            if result.converged:
                points.append((1 / rigidity, result.slip_over_b))
                aligned = [o for o in result.outcomes if o.aligns and o.slip_length == result.high]
                if aspect == 50.0 and rigidity == 0.01 and aligned:
                    shape_state = (aligned[0], result.high)
        if points:
            axes[0].plot(*zip(*points), "x", ms=9, color=line.get_color(), label=f"a/b = {aspect:g}: trajectories")
    axes[0].set(xlabel=r"$1/\tilde\sigma$", ylabel=r"$\lambda_c/b = \tilde\lambda_c\, a/b$", title="(a)")
    axes[0].legend(fontsize=7)
    if shape_state is not None:
        outcome, slip = shape_state
        problem = CoupledProblem(dp.Platelet("graphene", 50.0, slip_length=slip), discretization, BeamModel())
        body, lab = lab_outline(problem, outcome.theta_c, outcome.phi_c)
        axes[1].plot(lab[:, 0], lab[:, 1], label="lab frame")
        axes[1].plot(body[:, 0], body[:, 1], "--", label="particle frame")
        axes[1].set_title(f"(b) a/b = 50, rigidity 0.01, slip = lambda_c: phi_c = {outcome.phi_c:.4f}")
        axes[1].legend(fontsize=7)
        claim(
            "9",
            "deflection at lambda_c, rigidity 0.01, a/b = 50",
            "small",
            f"n0(-1) = {problem.deflection(outcome.theta_c):.4f}",
        )
    save(figure, "9")


def fig10(discretization) -> None:
    aspects = np.array([10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0])
    rows = [flat_loads(dp.Platelet("graphene", float(a), slip_length=80.0 / a), discretization) for a in aspects]
    quantities = {
        r"$|T_E(-L)|$": [abs(r.edge_torque) for r in rows],
        r"$|q(-L)|$": [abs(r.edge_torque_density) for r in rows],
        r"$|F_{E,n}(-L)|$": [abs(r.edge_force_n) for r in rows],
    }
    figure, axis = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    exponents = {}
    for label, values in quantities.items():
        exponents[label] = np.polyfit(np.log(aspects[-3:]), np.log(values[-3:]), 1)[0]
        axis.loglog(aspects, values, "o-", label=f"{label} ~ (a/b)^{exponents[label]:.2f}")
    axis.set(xlabel="a/b", title=r"rigid flat platelet at $\phi_c$, $\tilde\lambda a/b = 80$")
    axis.legend(fontsize=8)
    save(figure, "10")
    claim(
        "10",
        "decay with a/b of T_E, q(-L), F_E,n at -L (exponent, last three a/b)",
        "all tend to 0; F_E,n decays slowest",
        ", ".join(f"{k.strip('$|').split('(')[0]}: {v:.2f}" for k, v in exponents.items()),
    )


def _family(number: str, cases, discretization, quantity: str, paper: str) -> None:
    """Figs. 12-13: shapes at rigidity 0.1, n0(-1), phi_c, F_E,n(-L) and T_E(-L) against 1/rigidity."""
    figure, axes = plt.subplots(1, 5, figsize=(22, 4), constrained_layout=True)
    finals = []
    for label, aspect, slip, layers in cases:
        tracked = branch(aspect, slip, BeamModel(), discretization, RIGIDITIES, layers=layers)
        problem, force, torque = stop_loads(aspect, slip, tracked, layers, discretization)
        inverse = [1 / p.rigidity for p in tracked.stops]
        if tracked.reached:
            body, lab = lab_outline(problem, tracked.final.theta, tracked.final.phi)
            axes[0].plot(lab[:, 0], lab[:, 1], label=label)
        axes[1].plot(inverse, [p.deflection for p in tracked.stops], "o-", ms=4, label=label)
        axes[2].plot(inverse, [p.phi for p in tracked.stops], "o-", ms=4, label=label)
        axes[3].plot(inverse, force, "o-", ms=4, label=label)
        axes[4].plot(inverse, torque, "o-", ms=4, label=label)
        finals.append(f"{label}: {tracked.final.deflection:+.4f}" if tracked.reached else f"{label}: ended")
    for axis, title in zip(
        axes,
        (
            r"(a) centerline, $\tilde\sigma$ = 0.1",
            r"(b) $n_0(-1)$",
            r"(c) $\phi_c$",
            r"(d) $F_{E,n}(-L)$",
            r"(e) $T_E(-L)$",
        ),
    ):
        axis.set_title(title)
        axis.legend(fontsize=7)
        if axis is not axes[0]:
            axis.set_xlabel(r"$1/\tilde\sigma$")
    save(figure, number)
    claim(number, f"n0(-1) at rigidity 0.1 against {quantity}", paper, "; ".join(finals))


def fig12(discretization) -> None:
    _family(
        "12",
        [
            ("a/b = 10, slip 8", 10.0, 8.0, 1),
            ("a/b = 50, slip 1.6", 50.0, 1.6, 1),
            ("a/b = 100, slip 0.8", 100.0, 0.8, 1),
        ],
        discretization,
        "a/b",
        "deformation decreases as a/b increases",
    )


def fig13(discretization) -> None:
    _family(
        "13", [(f"n = {n}", 10.0, 8.0, n) for n in (1, 2, 3)], discretization, "layers n", "n0(-1) increases with n"
    )


def branch_diagram(discretization) -> None:
    """Not a paper figure: the states of the paper case (a/b 10, slip 8) against 1/rigidity down to
    0.001, the stable branch from phi_c and the unstable one from pi - phi_c, each with its manifold
    slope dOmega*/dphi (dynplate.coupled.stability), and where trajectories from the flat shape at phi0 = 0 go."""
    platelet = dp.Platelet("graphene", 10.0, slip_length=8.0)
    problem = CoupledProblem(platelet, discretization, BeamModel())
    rigid = dp.assemble_rigid_body(platelet, discretization)
    law = rigid.law(rigid.factor(8.0))
    stops = [10.0, 3.0, 1.0, 0.3, 0.1, 0.03, 0.01, 0.003, 0.001]
    figure, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    ends = []
    for label, phi0, slope0, style in (
        ("stable (phi_c)", law.aligned_angle, law.slope_at_aligned_angle, "-"),
        ("unstable (pi - phi_c)", math.pi - law.aligned_angle, -law.slope_at_aligned_angle, "--"),
    ):
        tracked = track_branch(problem, stops, phi0, slope0)
        inverse = [1.0 / p.rigidity for p in tracked.points]
        axes[0].plot(inverse, [p.deflection for p in tracked.points], style, label=label)
        axes[1].plot(inverse, [p.phi for p in tracked.points], style, label=label)
        slopes = [(p.rigidity, manifold_slope(problem, p)) for p in tracked.stops]
        last = tracked.points[-1]
        if not tracked.reached:
            for axis, value in ((axes[0], last.deflection), (axes[1], last.phi)):
                axis.plot(1.0 / last.rigidity, value, "kx", ms=9)
        ends.append((label, tracked, slopes, last))
        signs = ", ".join(f"{r:g}: {s:+.4f}" for r, s in slopes)
        claim(
            "branch",
            f"dOmega*/dphi along the {label} branch",
            "-",
            f"{signs} ({_stability(slopes)})",
        )
    (_, stable, _, _), (_, saddle, _, saddle_last) = ends
    stable_last = stable.final if stable.reached else stable.points[-1]
    claim(
        "branch",
        "lowest rigidity with a stable state (sigma_c)",
        "sigma_c ~ 0.09",
        "none above 0.001: the stable branch reaches 0.001 without a fold "
        f"(n0(-1) = {stable_last.deflection:.5f}, phi_c = {stable_last.phi:.5f})"
        if stable.reached
        else f"branch {stable.status} at rigidity {stable_last.rigidity:.5g}: {stable.message[:100]}",
    )
    claim(
        "branch",
        "unstable state (pi - phi_c) at low rigidity",
        "-",
        f"{saddle.status} at rigidity {saddle_last.rigidity:.5g} (n0(-1) = {saddle_last.deflection:.4f}, "
        f"phi = {saddle_last.phi:.4f}): {saddle.message[:110]}",
    )
    outcomes = []
    for rigidity in (0.01, 0.003, 0.001):
        outcome = phase_line_outcome(problem, rigidity, 8.0)
        outcomes.append(
            f"{rigidity:g}: {outcome.outcome}"
            + (f" at phi_c = {outcome.phi_c:.6f}" if outcome.aligns else f" ({outcome.message[:60]})")
        )
    claim("branch", "trajectory from the flat shape at phi0 = 0", "-", "; ".join(outcomes))
    axes[0].axvline(1 / 0.09, color="C3", ls=":", label="paper sigma_c ~ 0.09")
    axes[1].axvline(1 / 0.09, color="C3", ls=":")
    axes[0].set(
        xscale="log",
        xlabel=r"$1/\tilde\sigma$",
        ylabel=r"$n_0(-1)$",
        title="a/b = 10, slip 8: states (x: end of a branch)",
    )
    axes[1].set(xscale="log", xlabel=r"$1/\tilde\sigma$", ylabel=r"$\phi$ of the state")
    axes[0].legend(fontsize=7)
    figure.suptitle("Branch diagram of the paper case (dynplate; solid: stable, dashed: unstable)")
    figure.savefig(OUTPUT / "branch.png", dpi=110)
    plt.close(figure)


FIGURES = {
    "2": fig2,
    "3": fig3,
    "4": fig4,
    "5": fig5,
    "6": fig6,
    "7": fig7,
    "8": fig8,
    "9": fig9,
    "10": fig10,
    "11": fig11,
    "12": fig12,
    "13": fig13,
    "branch": branch_diagram,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default=",".join(FIGURES), help="comma-separated figure numbers")
    parser.add_argument("--fine", action="store_true", help="resolution 4 / joint_levels 2")
    parser.add_argument(
        "--quick", action="store_true", help="resolution 2 / joint_levels 0 / 8 nodes per panel (a smoke run, minutes)"
    )
    args = parser.parse_args()
    chosen = [n.strip() for n in args.only.split(",") if n.strip()]
    unknown = [n for n in chosen if n not in FIGURES]
    if unknown:
        parser.error(f"--only: unknown figure(s) {', '.join(unknown)}; choose from {', '.join(FIGURES)}")
    dp.enable_float64()
    OUTPUT.mkdir(parents=True, exist_ok=True)
    discretization = (
        dp.Discretization(resolution=4, joint_levels=2)
        if args.fine
        else dp.Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
        if args.quick
        else dp.Discretization(resolution=3, joint_levels=1)
    )
    previous = _read_claims(OUTPUT / "claims.md")
    for number in chosen:
        start = time.perf_counter()
        print(f"Fig. {number}:", flush=True)
        figure_discretization = TRAJECTORY_GRID if number == "9" and not args.fine else discretization
        FIGURES[number](figure_discretization)
        previous[number] = ([row for row in CLAIMS if row[0] == number], time.perf_counter() - start)
        _write_claims(OUTPUT / "claims.md", previous)
        print(
            f"  wrote {OUTPUT}/{'branch' if number == 'branch' else 'fig' + number}.png ({previous[number][1]:.0f} s)",
            flush=True,
        )
    print(f"wrote {OUTPUT}/claims.md")


def _read_claims(path: Path) -> dict:
    """Rows and times of figures made before (kept for those not remade now)."""
    made: dict = {}
    if not path.exists():
        return made
    claims, times = path.read_text().split("\n\n", 1)
    for line in claims.splitlines()[2:]:
        figure, quantity, paper, ours = (cell.strip() for cell in line.strip("|").split(" | "))
        made.setdefault(figure, ([], 0.0))[0].append((figure, quantity, paper, ours))
    for line in times.splitlines()[2:]:
        figure, seconds = (cell.strip() for cell in line.strip("|").split(" | "))
        made[figure] = (made.get(figure, ([], 0.0))[0], float(seconds))
    return made


def _stability(slopes) -> str:
    if all(s < 0 for _, s in slopes):
        return "stable"
    return "unstable" if all(s > 0 for _, s in slopes) else "mixed"


def _write_claims(path: Path, made: dict) -> None:
    order = sorted(made, key=lambda n: (not n.isdigit(), int(n) if n.isdigit() else 0))
    lines = ["| figure | quantity | paper | dynplate |", "|---|---|---|---|"]
    lines += [f"| {f} | {q} | {p} | {o} |" for n in order for f, q, p, o in made[n][0]]
    lines += ["", "| figure | wall time (s, 2 cores) |", "|---|---|"]
    lines += [f"| {n} | {made[n][1]:.0f} |" for n in order]
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
