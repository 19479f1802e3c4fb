"""Two-grid branch tracking: the branch followed on a coarse grid, each requested state corrected on
the fine one.

The branch of :mod:`dynplate.coupled.branch` is a curve in (theta, phi, mu). On a coarser discretisation it
moves by that grid's discretisation error only (on ``COARSE_GRID`` at a/b = 10: phi_c by 2e-5 and
n0(-1) by 4e-4 relative, the flexible ladder's first rung), far less than the distance to any other
solution, and a coarse map costs a fraction of a fine one (6 ms against 38 ms on 544 nodes). So the
branch is tracked on the coarse grid, with its step control and fold detection unchanged, and each
requested state is then solved on the fine grid by the branch corrector with mu held fixed
(:func:`dynplate.coupled.branch.solve_state`), started from the coarse state carried onto the fine beam grid
(:meth:`dynplate.elastic.beam_grid.BeamGrid.interpolate`). The corrected state is accepted under the rule
every branch step obeys: it lies within ``MAX_CORRECTION`` x ``INITIAL_STEP`` of its start, in the
branch's metric. Where the coarse branch folds or fails before a requested rigidity, a correction
fails or moves too far, or the fine grid is not much finer, the whole branch is tracked on the fine
grid instead (a fold is located there).

The points of a two-grid branch between the requested states are the coarse grid's (carried onto the
fine beam grid); ``Branch.tracked_on`` names that grid.
"""

import math
import threading
import weakref
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from dynplate.core.flow import Flow
from dynplate.core.model import BeamModel
from dynplate.core.platelet import Discretization, Platelet
from dynplate.coupled.branch import INITIAL_STEP, MAX_CORRECTION, Branch, BranchPoint, solve_state, track_branch
from dynplate.coupled.coupling import DEFAULT_TOLERANCE, CoupledProblem
from dynplate.coupled.extended_system import metric_weights

COARSE_GRID = Discretization(resolution=2, nodes_per_panel=8, joint_levels=0)
# The fine grid is tracked directly unless it has at least this many times the coarse grid's nodes.
MIN_NODE_RATIO = 2
TRANSFER_DISTANCE = MAX_CORRECTION * INITIAL_STEP


def coarse_problem(problem: CoupledProblem) -> CoupledProblem | None:
    """``problem`` on ``COARSE_GRID``, or None where that would not be much cheaper or cannot be
    built (a body too thin for its panels)."""
    coarse = _coarse_problem(problem.platelet, problem.model, problem.symmetric, problem.flow)
    return coarse if coarse is not None and _much_finer(problem, coarse) else None


# The coarse problems in use, by platelet, model, symmetry and flow: held only while some caller holds one
# (every grid of a refinement and the background build that loads its map ask for the same one), so
# no assembled body outlives the computations that use it.
_COARSE_PROBLEMS: "weakref.WeakValueDictionary[tuple, CoupledProblem]" = weakref.WeakValueDictionary()
_COARSE_LOCK = threading.Lock()
_UNBUILDABLE: set[tuple] = set()


def _coarse_problem(platelet: Platelet, model: BeamModel, symmetric: bool, flow: Flow) -> CoupledProblem | None:
    """The coarse grid's problem, built once while it is in use (``_COARSE_PROBLEMS``)."""
    key = (platelet, model, symmetric, flow)
    with _COARSE_LOCK:
        if key in _UNBUILDABLE:
            return None
        problem = _COARSE_PROBLEMS.get(key)
        if problem is None:
            try:
                problem = CoupledProblem(platelet, COARSE_GRID, model, symmetric, flow)
            except ValueError:
                _UNBUILDABLE.add(key)
                return None
            _COARSE_PROBLEMS[key] = problem
        return problem


def _much_finer(problem: CoupledProblem, coarse: CoupledProblem) -> bool:
    return problem.shape.material_s.size >= MIN_NODE_RATIO * coarse.shape.material_s.size


def track_two_grid(
    problem: CoupledProblem,
    stop_rigidities: list[float],
    phi0: float,
    omega_slope: float,
    *,
    find_phi: bool = True,
    slip_length: float | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    progress: Callable | None = None,
    coarse_tracks: dict | None = None,
) -> Branch:
    """:func:`dynplate.coupled.branch.track_branch` (same arguments and result), tracked on the coarse grid
    and corrected on ``problem``'s at each of ``stop_rigidities``; on ``problem``'s grid alone where
    the module docstring says.

    ``coarse_tracks``: a dict shared by the calls for one platelet on several fine grids (the rungs of
    a refinement): the coarse branch is tracked by the first and corrected by every one. Its stops are
    the coarse grid's own converged states (to ``tolerance``), whichever fine grid's ``phi0`` started
    them, so only the fine corrections differ."""
    options = dict(find_phi=find_phi, slip_length=slip_length, tolerance=tolerance)
    key = (problem.platelet, problem.model, problem.symmetric, tuple(stop_rigidities), find_phi, slip_length, tolerance)
    if coarse_tracks is not None and key in coarse_tracks:
        coarse, rough = coarse_tracks[key]
        if not _much_finer(problem, coarse):
            coarse = None
    else:
        coarse = coarse_problem(problem)
        rough = (
            None
            if coarse is None
            else track_branch(coarse, stop_rigidities, phi0, omega_slope, progress=progress, **options)
        )
        if coarse_tracks is not None and coarse is not None:
            coarse_tracks[key] = (coarse, rough)
    if coarse is not None and rough.reached:
        stops = [_corrected(problem, coarse, point, omega_slope, **options) for point in rough.stops]
        if all(stop is not None for stop in stops):
            points = [_carried(coarse, problem, point) for point in rough.points]
            return replace(rough, points=points, stops=stops, tracked_on=COARSE_GRID)
    return track_branch(problem, stop_rigidities, phi0, omega_slope, progress=progress, **options)


def _carried(coarse: CoupledProblem, fine: CoupledProblem, point: BranchPoint) -> BranchPoint:
    """A coarse branch point with its shape carried onto the fine beam grid."""
    return replace(point, theta=coarse.grid.interpolate(point.theta, fine.grid.s))


def _corrected(
    fine: CoupledProblem, coarse: CoupledProblem, point: BranchPoint, omega_slope: float, **options
) -> BranchPoint | None:
    """The fine grid's state at ``point``'s rigidity, from the coarse state; None where the
    corrector fails or lands farther than ``TRANSFER_DISTANCE`` from its start."""
    start = _carried(coarse, fine, point)
    state = solve_state(fine, point.rigidity, start.theta, point.phi, omega_slope, **options)
    if state is None:
        return None
    weights = metric_weights(fine.grid.size)
    change = np.concatenate([state.theta - start.theta, [state.phi - start.phi, 0.0]])
    if math.sqrt(float(np.sum(weights * change * change))) > TRANSFER_DISTANCE:
        return None
    return replace(state, arclength=point.arclength)
