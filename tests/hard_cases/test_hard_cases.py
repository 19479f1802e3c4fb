"""The hard-case table (issue 10, item 1): cases at the edges of the parameter space, each with the
status it must end in and the invariant it must keep; none may give NaN or Inf. The fast ones run in
`make test`, all of them in `make hardcases` (which prints the table with errors and times; the README
carries it). Measured values are in each case's docstring."""

import math

import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body, critical_slip_length
from dynplate.core.scene import scene_from_dict
from dynplate.coupled.critical_slip import flexible_critical_slip_length
from dynplate.coupled.stable_state import stable_state
from integrators import simulate

GRID = Discretization(resolution=3, joint_levels=1)
FINER = Discretization(resolution=4, joint_levels=2)
TINY = {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8}  # 96 surface nodes


def finite(*values) -> bool:
    return all(math.isfinite(v) for v in values)


def rigid_scene(aspect, slip, *, shape="graphene", t_end=1e4, numerics=None, **run):
    return scene_from_dict(
        {
            "platelet": {"shape": shape, "aspect_ratio": aspect, "slip_length": slip},
            "run": {"t_end": t_end, **run},
            "numerics": {"resolution": 3, "joint_levels": 1, **(numerics or {})},
        }
    )


def bretherton(aspect, slip, discretization=GRID) -> float:
    body = assemble_rigid_body(Platelet("graphene", aspect, slip_length=slip), discretization)
    return body.law(body.factor(slip)).bretherton


@pytest.mark.parametrize(
    "aspect",
    [
        pytest.param(10.0, marks=pytest.mark.slow),
        pytest.param(100.0, marks=pytest.mark.slow),
        pytest.param(1000.0, marks=pytest.mark.slow),
        pytest.param(5000.0, marks=pytest.mark.slow),
    ],
    ids=lambda a: f"rigid a/b={a:g}",
)
def test_thin_rigid_bodies_tumble_with_a_converged_bretherton_parameter(aspect, hard_case):
    """No slip: B < 1 (tumbling) and B on two grids equal to 1e-7 (measured 2e-9 to 4e-10)."""
    coarse, fine = bretherton(aspect, 0.0), bretherton(aspect, 0.0, FINER)
    error = abs(coarse - fine)
    hard_case(status="tumbling" if fine < 1 else "aligned", invariant="B on two grids", error=error, bound=1e-7)
    assert finite(coarse, fine) and fine < 1.0 and error <= 1e-7


def test_free_slip_limit_is_reached_smoothly(hard_case):
    """a/b = 10, slip 0, 1e-6, 1e-2, 1, 1e2, 1e4, 1e6, 1e8: B finite and non-decreasing, continuous at
    zero slip, and approaching the free-slip limit at first order in 1/slip: (B(1e8) - B(1e6)) /
    (B(1e6) - B(1e4)) = 0.01 (measured 0.010022 on this grid, though rounding leaves Omega only ~8
    digits at 1e8: the health report's warning)."""
    body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=1.0), GRID)
    slips = [0.0, 1e-6, 1e-2, 1.0, 1e2, 1e4, 1e6, 1e8]
    values = [body.law(body.factor(s)).bretherton for s in slips]
    ratio = (values[7] - values[6]) / (values[6] - values[5])
    error = abs(ratio / 0.01 - 1.0)
    hard_case(status="tumbling -> aligned", invariant="first-order approach to free slip", error=error, bound=0.05)
    assert finite(*values) and np.all(np.diff(values) >= 0.0)
    assert values[0] < 1.0 < values[-1] and abs(values[1] - values[0]) < 1e-5
    assert error <= 0.05


@pytest.fixture(scope="module")
def near_critical(tmp_path_factory):
    """Trajectories at lambda_c (1 -+ 1e-3) and (1 -+ 1e-6), a/b = 10 (one assembly, four runs)."""
    critical = critical_slip_length(Platelet("graphene", 10.0), GRID).slip_length
    runs = {}
    for relative in (-1e-3, 1e-3, -1e-6, 1e-6):
        scene = rigid_scene(
            10.0, critical * (1 + relative), t_end=1e6, max_revolutions=2, numerics={"max_steps": 100000}
        )
        runs[relative] = simulate(scene, tmp_path_factory.mktemp("near") / f"{relative:g}.h5")
    return runs


def test_period_diverges_as_the_inverse_square_root_below_lambda_c(near_critical, hard_case):
    """T(1e-6) / T(1e-3) = sqrt(1000) (measured 31.625 against 31.623: 6e-5)."""
    low, lower = near_critical[-1e-3], near_critical[-1e-6]
    assert low.outcome == lower.outcome == "tumbling"
    error = abs(lower.period / low.period / math.sqrt(1000.0) - 1.0)
    hard_case(status="tumbling", invariant="T ~ (lambda_c - lambda)^-1/2", error=error, bound=1e-3)
    assert error <= 1e-3


def test_aligned_angle_grows_as_the_square_root_above_lambda_c(near_critical, hard_case):
    """phi_c(1e-3) / phi_c(1e-6) = sqrt(1000) (measured 31.620: 9e-5)."""
    high, higher = near_critical[1e-3], near_critical[1e-6]
    assert high.outcome == higher.outcome == "aligned"
    error = abs(high.phi_c / higher.phi_c / math.sqrt(1000.0) - 1.0)
    hard_case(status="aligned", invariant="phi_c ~ (lambda - lambda_c)^1/2", error=error, bound=1e-3)
    assert error <= 1e-3


@pytest.mark.slow  # 25 s; make hardcases runs it
def test_critical_slip_grows_with_the_number_of_layers(hard_case):
    """lambda_c / b at a/b = 10 for 1, 2, 3, 10, 30 layers: 0.812, 1.155, 1.449, 2.681, 3.997."""
    values = [critical_slip_length(Platelet("graphene", 10.0, layers=n), GRID) for n in (1, 2, 3, 10, 30)]
    assert all(v.converged for v in values)
    ratios = [v.slip_over_b for v in values]
    smallest_rise = float(np.min(np.diff(ratios)))
    hard_case(
        status="converged",
        invariant="lambda_c monotone in layers (smallest rise)",
        error=max(0.0, -smallest_rise),
        bound=0.0,
    )
    assert finite(*ratios) and smallest_rise > 0.0


@pytest.fixture(scope="module")
def aligned_case():
    body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=0.8), GRID)
    return body.law(body.factor(0.8)).aligned_angle


def test_start_at_the_unstable_fixed_point_is_reported_not_called_aligned(aligned_case, tmp_path, hard_case):
    """phi0 = -phi_c, where Omega = 0 but dOmega/dphi > 0: the run ends `incomplete` saying so, and
    stays there (measured drift 0)."""
    trajectory = simulate(rigid_scene(10.0, 0.8, t_end=500.0, phi0=-aligned_case), tmp_path / "unstable.h5")
    drift = float(np.max(np.abs(trajectory.phi + aligned_case)))
    hard_case(status=trajectory.outcome, invariant="stays at -phi_c", error=drift, bound=1e-9)
    assert trajectory.outcome == "incomplete" and "unstable fixed point" in trajectory.message
    assert drift <= 1e-9


@pytest.mark.parametrize("phi0", [math.pi / 2, -math.pi / 2], ids=["phi0=+pi/2", "phi0=-pi/2"])
def test_starts_broadside_align_at_the_root_of_omega(phi0, aligned_case, tmp_path, hard_case):
    """Measured |phi_c - root| 5e-11 and 5.8e-11 (steady tolerance 1e-10 over dOmega/dphi = -0.57)."""
    trajectory = simulate(rigid_scene(10.0, 0.8, t_end=500.0, phi0=phi0), tmp_path / "broadside.h5")
    error = abs(math.remainder(trajectory.phi_c - aligned_case, math.pi))
    hard_case(status=trajectory.outcome, invariant="phi_c = root of Omega", error=error, bound=1e-9)
    assert trajectory.outcome == "aligned" and error <= 1e-9


@pytest.mark.parametrize("rtol", [1e-4, 1e-7, 1e-10, 1e-13], ids=lambda r: f"rtol={r:g}")
def test_jeffery_period_error_follows_the_integrator_tolerance(rtol, tmp_path, hard_case):
    """Ellipse r = 5, two revolutions: |T - 2 pi (r + 1/r)| / T below 10 rtol (and 1e-11 at the
    finest, the BIM's own error on this grid). Measured 0.5, 0.63, 0.2 rtol and 1.1e-13."""
    ratio = 5.0
    scene = rigid_scene(
        ratio,
        0.0,
        shape="ellipse",
        t_end=200.0,
        max_revolutions=2,
        numerics={"resolution": 4, "rtol": rtol, "atol": rtol * 1e-2, "max_steps": 200000},
    )
    trajectory = simulate(scene, tmp_path / "jeffery.h5")
    error = abs(trajectory.period / (2 * math.pi * (ratio + 1 / ratio)) - 1.0)
    bound = max(10 * rtol, 1e-11)
    hard_case(status=trajectory.outcome, invariant="Jeffery period", error=error, bound=bound)
    assert trajectory.outcome == "tumbling" and error <= bound


def test_near_circle_keeps_jeffery(tmp_path, hard_case):
    """Ellipse of axis ratio 1 + 1e-6: B = (r^2 - 1) / (r^2 + 1) ~ 1e-6 to 1e-12 absolute, and the
    period 2 pi (r + 1/r) from a trajectory (measured 1.3e-16 and 2e-11)."""
    ratio = 1.0 + 1e-6
    trajectory = simulate(
        rigid_scene(ratio, 0.0, shape="ellipse", t_end=100.0, max_revolutions=2, numerics={"resolution": 4}),
        tmp_path / "circle.h5",
    )
    exact_b = (ratio**2 - 1) / (ratio**2 + 1)
    error_b = abs(trajectory.attributes["bretherton"] - exact_b)
    error_t = abs(trajectory.period / (2 * math.pi * (ratio + 1 / ratio)) - 1.0)
    hard_case(status=trajectory.outcome, invariant="Jeffery B and period", error=max(error_b, error_t), bound=1e-9)
    assert trajectory.outcome == "tumbling" and error_b <= 1e-12 and error_t <= 1e-9


def flexible_scene(aspect, slip, rigidity):
    return scene_from_dict(
        {
            "platelet": {"shape": "graphene", "aspect_ratio": aspect, "slip_length": slip, "rigidity": rigidity},
            "run": {"t_end": 1.0},
            "numerics": TINY,
        }
    )


@pytest.mark.slow  # 15-30 s each
@pytest.mark.parametrize("aspect", [10.0, 100.0, 1000.0], ids=lambda a: f"flexible a/b={a:g}")
def test_flexible_equilibrium_is_healthy(aspect, hard_case):
    """Rigidity 1, lambda/b = 8: the stable state converges with its coupled residual below 1e-10 and
    no health warning."""
    record = stable_state(flexible_scene(aspect, 8.0 / aspect, 1.0))
    hard_case(
        status="converged" if record["converged"] else record["status"],
        invariant="coupled residual",
        error=record.get("coupled_residual", math.inf),
        bound=1e-10,
    )
    assert record["converged"] and record["warnings"] == [] and finite(record["phi_c"], record["deflection"])
    assert record["coupled_residual"] <= 1e-10


@pytest.mark.slow  # about 30 s
def test_very_stiff_platelet_equals_the_rigid_one(hard_case):
    """Rigidity 1e6: phi_c equals the rigid body's to 1e-6 (measured 7.7e-9) and n0(-1) ~ 1e-8."""
    record = stable_state(flexible_scene(10.0, 0.8, 1e6))
    error = abs(record["phi_c"] - record["rigid_phi_c"])
    hard_case(
        status="converged" if record["converged"] else record["status"],
        invariant="phi_c = rigid",
        error=error,
        bound=1e-6,
    )
    assert record["converged"] and error <= 1e-6 and abs(record["deflection"]) < 1e-6


@pytest.mark.slow  # about 30 s
def test_critical_slip_past_the_fold_says_so(hard_case):
    """Rigidity 0.03 at a/b = 10 is below the fold of the quasi-static shape at phi = 0 (0.0424 on this
    grid): no lambda_c from Omega(0), an explicit status and message, no NaN passed off as a value."""
    result = flexible_critical_slip_length(Platelet("graphene", 10.0), 0.03, Discretization(**TINY))
    hard_case(
        status="not converged" if not result.converged else "converged",
        invariant="message names the fold",
        error=0.0 if "folds" in result.message else 1.0,
        bound=0.0,
    )
    assert not result.converged and "folds at rigidity" in result.message


@pytest.mark.slow  # about 15 s
def test_thousand_revolutions_keep_their_period(tmp_path, hard_case):
    """Ellipse r = 5 at rtol 1e-10: 1000 revolutions, every half turn found, period spread and drift per
    revolution below the integrator tolerance (measured spread 3e-10, drift 7e-15 per revolution)."""
    ratio = 5.0
    scene = rigid_scene(
        ratio,
        0.0,
        shape="ellipse",
        t_end=40000.0,
        max_revolutions=1000,
        numerics={"resolution": 4, "chunks": 100, "max_steps": 500000},
    )
    trajectory = simulate(scene, tmp_path / "thousand.h5")
    periods = trajectory.half_turn_times[2::2] - trajectory.half_turn_times[:-2:2]
    spread = float(np.ptp(periods) / periods.mean())
    drift = abs(np.polyfit(np.arange(periods.size), periods, 1)[0]) / periods.mean()
    hard_case(status=trajectory.outcome, invariant="period spread over 1000 revolutions", error=spread, bound=1e-9)
    assert trajectory.outcome == "tumbling" and trajectory.half_turn_times.size == 2000
    assert spread <= 1e-9 and drift <= 1e-10
