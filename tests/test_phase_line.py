"""Critical slip from trajectory outcomes (issue 9, item 3 and check c): the phase line of the
quasi-static dynamics (dynplate/dynamics/phase_line.py) against time-integrated runs and the rigid root."""

import math

import pytest

from dynplate import BeamModel, Discretization, Platelet, critical_slip_length
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.critical_slip import flexible_critical_slip_length
from dynplate.dynamics.phase_line import phase_line_outcome, trajectory_critical_slip_length
from integrators.critical_slip import trajectory_outcome

COARSE = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)  # 96 surface nodes


@pytest.mark.slow  # 46 s; the fast suite's trajectory outcomes are in test_phase_line_outcome_is_...
def test_trajectory_critical_slip_of_a_stiff_platelet_is_the_rigid_root():
    """Rigidity 1e3: the bisection on outcomes brackets the rigid lambda_c (measured: 0.8121606 against
    0.8121611, width 8.5e-6)."""
    platelet = Platelet("graphene", 10.0)
    rigid = critical_slip_length(platelet, COARSE).slip_length
    result = trajectory_critical_slip_length(platelet, 1e3, COARSE, relative_width=1e-4)
    assert result.converged and result.relative_width <= 1e-4
    assert result.low <= rigid <= result.high
    assert {o.outcome for o in result.outcomes} == {"aligned", "tumbling"}


@pytest.mark.slow  # 45 s
def test_phase_line_outcome_is_the_time_integrated_outcome():
    """Rigidity 1, a/b = 10, 1% below and above lambda_c and in the narrow window between the fold of
    the stable state (lambda_c = 0.081217 by outcomes) and the root of Omega*(0) (0.081221): there
    Omega*(0) < 0, the platelet turns through almost a half turn and aligns at phi_c + pi on the far
    side; simulate() (tabulated) does the same. Measured: phi_c equal to 4e-8 (the run's steady
    tolerance 1e-9 over dOmega/dphi = -0.0016) and 1e-10."""
    platelet = Platelet("graphene", 10.0, slip_length=0.1)
    problem = CoupledProblem(platelet, COARSE, BeamModel())
    estimate = flexible_critical_slip_length(platelet, 1.0, COARSE).slip_length
    for slip, outcome, tolerance in (
        (0.99 * estimate, "tumbling", None),
        (1.01 * estimate, "aligned", 1e-8),
        (0.0812190, "aligned", 1e-6),
    ):
        marched = phase_line_outcome(problem, 1.0, slip)
        run = trajectory_outcome(platelet, 1.0, slip, COARSE)
        assert marched.outcome == run.outcome == outcome, (slip, marched.message, run.message)
        if tolerance is not None:
            assert math.remainder(marched.phi_c - run.phi_c, math.pi) == pytest.approx(0.0, abs=tolerance)
    assert slip < estimate and marched.phi_c < -3.0  # the window case aligned after a near half turn


@pytest.mark.slow
@pytest.mark.parametrize(("aspect", "rigidity"), [(10.0, 0.1), (100.0, 0.01)])
def test_low_rigidity_critical_slip_separates_aligning_from_non_aligning_trajectories(aspect, rigidity):
    """Check c: 1% above lambda_c (by outcomes) the platelet aligns, by the phase line and by a
    time-integrated run (direct mode where the table is refused); 1% below it does not (it tumbles, or
    loses its quasi-static shape, reported with the angle). Beside the Omega(phi = 0) root: within
    1e-3 relative (measured at a/b = 10, rigidity 0.1: 4e-7)."""
    platelet = Platelet("graphene", aspect)
    result = trajectory_critical_slip_length(platelet, rigidity, COARSE, relative_width=1e-4)
    assert result.converged, result.message
    problem = CoupledProblem(Platelet("graphene", aspect, slip_length=0.1), COARSE, BeamModel())
    above = phase_line_outcome(problem, rigidity, 1.01 * result.slip_length)
    below = phase_line_outcome(problem, rigidity, 0.99 * result.slip_length)
    assert above.outcome == "aligned"
    assert below.outcome in ("tumbling", "failed")
    if below.outcome == "failed":
        assert below.phi_lost is not None and "lost" in below.message
    run = trajectory_outcome(platelet, rigidity, 1.01 * result.slip_length, COARSE)
    assert run.outcome == "aligned" and run.phi_c == pytest.approx(above.phi_c, abs=1e-6)
    estimate = flexible_critical_slip_length(platelet, rigidity, COARSE)
    if estimate.converged:
        assert estimate.slip_length == pytest.approx(result.slip_length, rel=1e-3)
