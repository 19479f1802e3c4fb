"""Two-grid branch tracking (dynplate.coupled.two_grid): the states equal those of tracking on the fine grid
alone (check a of the speed issue), the fallback to the fine grid, and the shape carried between beam
grids."""

import numpy as np
import pytest

from dynplate import BeamModel, Discretization, Platelet, assemble_rigid_body
from dynplate.coupled import two_grid
from dynplate.coupled.branch import track_branch
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.two_grid import COARSE_GRID, coarse_problem, track_two_grid

PLATELET = Platelet("graphene", 10.0, slip_length=8.0)
FINE = Discretization(resolution=3, nodes_per_panel=8, joint_levels=1)  # 192 nodes, twice the coarse grid's
STOPS = [1.0, 0.3]


@pytest.fixture(scope="module")
def fine():
    body = assemble_rigid_body(PLATELET, FINE)
    law = body.law(body.factor(PLATELET.slip_length))
    problem = CoupledProblem(PLATELET, FINE, BeamModel())
    return problem, law, track_branch(problem, STOPS, law.aligned_angle, law.slope_at_aligned_angle)


def test_carried_shape_is_exact_for_panel_polynomials_and_converges():
    coarse = CoupledProblem(PLATELET, COARSE_GRID, BeamModel()).grid
    finer = CoupledProblem(PLATELET, Discretization(6, 8, 4), BeamModel()).grid

    def polynomial(s):
        return 0.3 * s**7 - s**3 + 2.0 * s  # degree 7 < 8 nodes per panel

    assert np.abs(coarse.interpolate(polynomial(coarse.s), finer.s) - polynomial(finer.s)).max() < 1e-13

    def smooth(s):
        return np.sin(3.0 * s) * np.exp(s)

    # measured 2.3e-7 (16 beam nodes -> 80) and 9.8e-11 (80 -> 16)
    assert np.abs(coarse.interpolate(smooth(coarse.s), finer.s) - smooth(finer.s)).max() < 2e-6
    assert np.abs(finer.interpolate(smooth(finer.s), coarse.s) - smooth(coarse.s)).max() < 1e-9


def test_two_grid_states_equal_the_fine_branch(fine):
    """Each requested state equals the fine grid's own branch to the corrector's tolerance (1e-10):
    measured 1e-13 in phi_c and n0(-1) on the paper case's 640-node grid."""
    problem, law, reference = fine
    branch = track_two_grid(problem, STOPS, law.aligned_angle, law.slope_at_aligned_angle)
    assert branch.reached and branch.tracked_on == COARSE_GRID and reference.tracked_on is None
    for stop, expected in zip(branch.stops, reference.stops):
        assert stop.rigidity == expected.rigidity
        assert stop.phi == pytest.approx(expected.phi, abs=1e-10)
        assert stop.deflection == pytest.approx(expected.deflection, abs=1e-10)
        np.testing.assert_allclose(stop.theta, expected.theta, atol=1e-9)
    # the coarse points are carried onto the fine beam grid, in arclength order
    assert all(point.theta.shape == (problem.grid.size,) for point in branch.points)
    assert np.all(np.diff([point.arclength for point in branch.points]) > 0)


def test_shared_coarse_branch_is_tracked_once_and_gives_the_same_states(fine, monkeypatch):
    """``coarse_tracks`` (the rungs of ``equilibrium --tolerance``): the second fine grid reuses the
    first's coarse branch, started from another phi0, and its states equal its own two-grid branch's
    to the corrector's tolerance."""
    problem, law, _ = fine
    other = CoupledProblem(PLATELET, Discretization(resolution=4, nodes_per_panel=8, joint_levels=1), BeamModel())
    own = track_two_grid(other, STOPS, law.aligned_angle, law.slope_at_aligned_angle)
    shared: dict = {}
    track_two_grid(problem, STOPS, law.aligned_angle + 1e-3, law.slope_at_aligned_angle, coarse_tracks=shared)
    tracked = []
    monkeypatch.setattr(two_grid, "track_branch", lambda *a, **k: tracked.append(a) or track_branch(*a, **k))
    reused = track_two_grid(other, STOPS, law.aligned_angle, law.slope_at_aligned_angle, coarse_tracks=shared)
    assert tracked == [] and reused.tracked_on == COARSE_GRID and len(shared) == 1
    for stop, expected in zip(reused.stops, own.stops):
        assert stop.phi == pytest.approx(expected.phi, abs=1e-10)
        assert stop.deflection == pytest.approx(expected.deflection, abs=1e-10)


def test_refused_correction_falls_back_to_the_fine_grid(fine, monkeypatch):
    problem, law, reference = fine
    monkeypatch.setattr(two_grid, "TRANSFER_DISTANCE", 0.0)
    branch = track_two_grid(problem, STOPS, law.aligned_angle, law.slope_at_aligned_angle)
    assert branch.reached and branch.tracked_on is None
    assert branch.final.deflection == reference.final.deflection


def test_grid_not_much_finer_than_the_coarse_one_is_tracked_directly():
    assert coarse_problem(CoupledProblem(PLATELET, COARSE_GRID, BeamModel())) is None
    assert coarse_problem(CoupledProblem(PLATELET, FINE, BeamModel())) is not None
