"""Branch tracking in rigidity: pseudo-arclength continuation of a flexible platelet's equilibrium that
cannot jump to another solution silently, with turning points (folds) located.

The branch is the curve x(s) = (theta, phi, mu) of solutions of

    theta = G(theta, phi; sigma),   Omega(theta, phi; sigma) = 0,   mu = ln(1 / sigma),

(G the coupled map of :mod:`dynplate.coupled.coupling`, sigma the rigidity; with ``find_phi=False`` phi is held
fixed and the second equation dropped: the quasi-static shape at one orientation), parametrised by its
arclength s in the metric |dx|^2 = mean(dtheta^2) + dphi^2 + dmu^2. It starts at the rigid end
(sigma = 10, where the coupled iteration converges from the flat shape) and runs toward smaller
rigidity.

Predictor: the secant through the last two points (at the start, the chord to a state 1e-3 further
in mu), extended by the step ds. Corrector: the fixed point of the coupled map together with
Omega = 0 and the pseudo-arclength condition <d, x - x_pred> = 0 (d the secant's unit direction): the
extended system of :mod:`dynplate.coupled.extended_system`, regular at a fold, where mu alone cannot
parametrise the branch. It is solved by Anderson-accelerated fixed-point iteration while that
converges within ``ANDERSON_ITERATIONS`` maps (cheap: one coupled map per iteration), and by
Newton-Krylov from the first step where it does not (where dG/dtheta has an eigenvalue beyond the
unit circle: on the paper case its largest is -0.39 at rigidity 0.1, -0.72 at 0.03 and -1.02 at 0.001,
96 nodes; before the beam was anchored at the centre it grew like exp(L sqrt(l / sigma)), -42 at 0.03).
A Newton iterate stopped by a small correction is verified by one more map. Step control: a step
whose corrected point lies farther than ``MAX_CORRECTION`` * ds from its prediction, or whose corrector
does not converge, is rejected and retried with half the step, never accepted; easy steps grow by
``STEP_GROWTH`` up to ``max_step``, and a Newton corrector that needs more than ``SLOW_NEWTON``
steps halves the next one.

Folds: mu(s) has a maximum (the secant's mu component changes sign). Its location is refined by
fitting a parabola through the three points around the maximum and correcting at its vertex until
the fold rigidity moves by less than ``FOLD_TOLERANCE`` (relative). Past a fold the branch continues
toward larger rigidity: no state on it reaches the requested rigidity.

One module of a little over 400 lines: the predictor, the two correctors and the fold location share
the tracker's state along one branch.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np

from dynplate.core.platelet import Discretization
from dynplate.core.validation import ParameterError, check_real
from dynplate.coupled.coupling import (
    ANDERSON_MEMORY,
    CONTINUATION_START,
    COUPLING_MESSAGES,
    COUPLING_OK,
    DEFAULT_TOLERANCE,
    AndersonMixing,
    CoupledProblem,
)
from dynplate.coupled.extended_system import metric_weights, newton_step

# Steps in arclength (mu = ln 1/rigidity dominates it: 0.5 is about a fifth of a decade).
INITIAL_STEP = 0.25
TANGENT_STEP = 1e-3
MAX_STEP = 0.5
MIN_STEP = 1e-4
# Largest accepted distance of a corrected point from its prediction, in step lengths.
MAX_CORRECTION = 0.2
STEP_GROWTH = 1.5
MAX_STEPS = 400
ANDERSON_ITERATIONS = 20
NEWTON_ITERATIONS = 10
SLOW_NEWTON = 5
# Fold location: refinement stops when mu moves by less than this (relative rigidity change).
FOLD_TOLERANCE = 1e-5
# A Newton iterate stopped by a small correction is accepted where its residual is below this times
# the tolerance (rounding in a fine grid's map, ~1e-10 at 640 nodes, cannot reach 1e-10 itself). The
# convergence criterion is the correction, which bounds a converging Newton iterate's error; the
# residual bound only guards against a huge Jacobian making the correction small. (Not reached on the
# paper case's default grid, a finer one, its 1e-9 ladder or its flexible critical slip.)
CORRECTION_ACCEPTANCE = 1e3


@dataclass
class BranchPoint:
    """One solution on the branch: rigidity sigma, shape theta, orientation phi (fixed where phi is not
    solved for), Omega there, deflection n0(-1), arclength s from the start, corrector iterations."""

    rigidity: float
    theta: np.ndarray
    phi: float
    omega: float
    deflection: float
    arclength: float
    iterations: int

    @property
    def mu(self) -> float:
        return -math.log(self.rigidity)


@dataclass
class Branch:
    """The result of :func:`track_branch`.

    points : accepted points in arclength order; stops : the states at the requested rigidities
    (``stop_rigidities``) the branch reached, in order; reached : every stop was reached; fold : the
    located turning point, where the branch folded before the last stop; status : "reached",
    "folded" or "failed", with ``message``; rejected_steps : steps refused by the step control;
    tracked_on : the coarser grid the points between the stops were tracked on
    (:mod:`dynplate.coupled.two_grid`), None where it is the problem's own.
    """

    points: list[BranchPoint]
    stops: list[BranchPoint]
    reached: bool
    fold: BranchPoint | None
    status: str
    message: str
    rejected_steps: int = 0
    tracked_on: Discretization | None = None

    @property
    def final(self) -> BranchPoint | None:
        return self.stops[-1] if self.reached else None


@dataclass
class _Tracker:
    problem: CoupledProblem
    find_phi: bool
    omega_slope: float
    slip_length: float | None
    tolerance: float
    size: int = field(init=False)
    weights: np.ndarray = field(init=False)
    newton_only: bool = False

    def __post_init__(self) -> None:
        self.size = self.problem.grid.size
        self.weights = metric_weights(self.size)

    @property
    def slip_length_value(self) -> float:
        return self.problem.platelet.slip_length if self.slip_length is None else self.slip_length

    def vector(self, theta: np.ndarray, phi: float, mu: float) -> np.ndarray:
        return np.concatenate([theta, [phi, mu]])

    def norm(self, x: np.ndarray) -> float:
        return math.sqrt(self.dot(x, x))

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """<a, b>_W, the metric of :func:`dynplate.coupled.extended_system.metric_weights`."""
        return float(np.sum(self.weights * a * b))

    def correct(self, prediction: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray | None, float, int, str]:
        """Solve the extended system from ``prediction`` with <direction, x - prediction> = 0: the
        accelerated fixed-point iteration first (cheap while it works), else Newton-Krylov.

        Returns (x, Omega, iterations, message); x is None where both failed."""
        iterations = 0
        if not self.newton_only:
            x, omega, iterations, message = self.anderson(prediction, direction)
            if x is not None:
                return x, omega, iterations, message
            # The fixed point has stopped working (an eigenvalue of dG/dtheta beyond the unit circle):
            # Newton from here on.
            self.newton_only = True
        x, omega, newton_iterations, message = self.newton(prediction, direction)
        return x, omega, iterations + newton_iterations, message

    def converged(self, theta_change: float, theta: np.ndarray, omega: float, constraint: float) -> bool:
        return (
            theta_change < self.tolerance * (1.0 + float(np.max(np.abs(theta))))
            and (not self.find_phi or abs(omega) < self.tolerance)
            and abs(constraint) < self.tolerance
        )

    def anderson(self, prediction: np.ndarray, direction: np.ndarray):
        m = self.size
        anderson = AndersonMixing(ANDERSON_MEMORY, 1.0)
        x = prediction.copy()
        for iteration in range(1, ANDERSON_ITERATIONS + 1):
            rigidity = math.exp(-x[m + 1])
            theta_new, omega, status = self.problem.evaluate(x[:m], x[m], rigidity, self.slip_length)
            if status != COUPLING_OK:
                return None, omega, iteration, COUPLING_MESSAGES[status]
            constraint = self.dot(direction, x - prediction)
            phi_new = x[m] - omega / self.omega_slope if self.find_phi else x[m]
            g = np.concatenate([theta_new, [phi_new, x[m + 1] - constraint]])
            if self.converged(float(np.max(np.abs(theta_new - x[:m]))), x[:m], omega, constraint):
                return g, omega, iteration, "converged"
            x = anderson.next(x, g)
        return None, float("nan"), ANDERSON_ITERATIONS, f"no convergence in {ANDERSON_ITERATIONS} iterations"

    def newton(self, prediction: np.ndarray, direction: np.ndarray):
        args = (
            jnp.asarray(prediction),
            jnp.asarray(direction),
            jnp.asarray(self.slip_length_value),
            jnp.asarray(abs(self.omega_slope)),
            jnp.asarray(self.tolerance),
        )
        x, previous = jnp.asarray(prediction), math.inf
        for iteration in range(1, NEWTON_ITERATIONS + 1):
            step = newton_step(self.problem.body, x, *args, self.find_phi)
            status, correction = int(step.status), float(step.correction)
            if status != COUPLING_OK:
                return None, float(step.omega), iteration, COUPLING_MESSAGES[status]
            if bool(step.solved):
                return np.asarray(x), float(step.omega), iteration, "converged"
            if correction < self.tolerance:
                return self.verified(np.asarray(step.x), iteration)
            if correction > previous:  # diverging: the prediction lies outside Newton's basin
                return None, float("nan"), iteration, "Newton-Krylov diverged (its correction grew)"
            x, previous = step.x, correction
        return None, float("nan"), NEWTON_ITERATIONS, f"Newton-Krylov: no convergence in {NEWTON_ITERATIONS} steps"

    def verified(self, x: np.ndarray, iterations: int):
        """Accept a Newton iterate that stopped on the size of its correction only if the map there is
        usable and its residual within ``CORRECTION_ACCEPTANCE`` x tolerance (a huge Jacobian, e.g.
        through a beam solve at the edge of convergence, also makes the correction tiny)."""
        m = self.size
        theta_new, omega, status = self.problem.evaluate(x[:m], x[m], math.exp(-x[m + 1]), self.slip_length)
        change = float(np.max(np.abs(theta_new - x[:m])))
        bound = CORRECTION_ACCEPTANCE * self.tolerance
        if (
            status == COUPLING_OK
            and change < bound * (1.0 + float(np.max(np.abs(x[:m]))))
            and (not self.find_phi or abs(omega) < bound)
        ):
            return x, omega, iterations, "converged"
        reason = (
            COUPLING_MESSAGES[status]
            if status != COUPLING_OK
            else (f"residual {max(change, abs(omega)):.2e} where the correction stalled")
        )
        return None, float("nan"), iterations, f"Newton-Krylov stalled: {reason}"

    def point(self, x: np.ndarray, omega: float, arclength: float, iterations: int) -> BranchPoint:
        m = self.size
        return BranchPoint(
            math.exp(-x[m + 1]), x[:m].copy(), float(x[m]), omega, self.problem.deflection(x[:m]), arclength, iterations
        )


def track_branch(
    problem: CoupledProblem,
    stop_rigidities: list[float],
    phi0: float,
    omega_slope: float,
    *,
    find_phi: bool = True,
    slip_length: float | None = None,
    start_rigidity: float = CONTINUATION_START,
    max_step: float = MAX_STEP,
    tolerance: float = DEFAULT_TOLERANCE,
    progress: Callable | None = None,
) -> Branch:
    """Follow the equilibrium branch from ``start_rigidity`` (flat shape, orientation ``phi0``) down to
    the smallest of ``stop_rigidities``, returning the states at each of them.

    ``omega_slope`` ~ dOmega/dphi with its sign (the rigid body's), used by the corrector's phi update.
    """
    if not stop_rigidities:
        raise ParameterError("stop_rigidities = []: give at least one rigidity to reach")
    stops = sorted(
        (check_real("stop_rigidities", r, minimum=0.0, minimum_inclusive=False) for r in stop_rigidities), reverse=True
    )
    start_rigidity = max(start_rigidity, stops[0])
    tracker = _Tracker(problem, find_phi, omega_slope, slip_length, tolerance)
    m = tracker.size
    first = problem.solve(
        start_rigidity,
        np.zeros(m),
        phi0,
        find_phi=find_phi,
        omega_slope=omega_slope,
        slip_length=slip_length,
        tolerance=tolerance,
    )
    if not first.converged:
        return Branch(
            [], [], False, None, "failed", f"no equilibrium at the starting rigidity {start_rigidity:g}: {first.status}"
        )
    points = [BranchPoint(start_rigidity, first.theta, first.phi, first.omega, first.deflection, 0.0, first.iterations)]
    reached: list[BranchPoint] = [points[0]] * sum(1 for r in stops if r == start_rigidity)
    pending = [r for r in stops if r < start_rigidity]
    x_last = tracker.vector(first.theta, first.phi, -math.log(start_rigidity))
    direction = _initial_direction(tracker, x_last)
    if direction is None:
        return Branch(
            points,
            reached,
            False,
            None,
            "failed",
            f"no equilibrium just below the starting rigidity {start_rigidity:g}",
        )
    step, rejected = min(INITIAL_STEP, max_step), 0
    for _ in range(MAX_STEPS):
        if not pending:
            return Branch(points, reached, True, None, "reached", "every requested rigidity reached", rejected)
        prediction = x_last + step * direction
        x, omega, iterations, message = tracker.correct(prediction, direction)
        distance = math.inf if x is None else tracker.norm(x - prediction)
        if x is None or distance > MAX_CORRECTION * step:
            rejected += 1
            step /= 2
            if step < MIN_STEP:
                why = (
                    f"corrector failed: {message}"
                    if x is None
                    else f"corrected point {distance:.3g} from its prediction"
                )
                return Branch(
                    points,
                    reached,
                    False,
                    None,
                    "failed",
                    f"branch tracking stopped below rigidity {points[-1].rigidity:.6g}: steps exhausted ({why})",
                    rejected,
                )
            continue
        chord = x - x_last
        length = tracker.norm(chord)
        new_direction = chord / length
        point = tracker.point(x, omega, points[-1].arclength + length, iterations)
        if new_direction[m + 1] < 0.0 and direction[m + 1] > 0.0:
            fold = _locate_fold(tracker, points[-2] if len(points) > 1 else points[-1], points[-1], point)
            return Branch(
                points + [point],
                reached,
                False,
                fold,
                "folded",
                f"the branch folds at rigidity {fold.rigidity:.6g} (turning point): it has no "
                f"state below that rigidity",
                rejected,
            )
        while pending and point.rigidity <= pending[0]:
            stop = _pin(tracker, points[-1], point, pending.pop(0))
            if stop is None:
                return Branch(
                    points,
                    reached,
                    False,
                    None,
                    "failed",
                    "the corrector failed at a requested rigidity inside an accepted step",
                    rejected,
                )
            reached.append(stop)
        points.append(point)
        x_last, direction = x, new_direction
        if progress is not None:
            span = -math.log(stops[-1]) - points[0].mu
            progress(min(1.0, (point.mu - points[0].mu) / span), f"rigidity {point.rigidity:.4g}: phi {point.phi:.6f}")
        if tracker.newton_only and iterations > SLOW_NEWTON:
            step *= 0.5
        elif distance < 0.25 * MAX_CORRECTION * step and (not tracker.newton_only or iterations <= 3):
            step = min(step * STEP_GROWTH, max_step)
    return Branch(points, reached, False, None, "failed", f"{MAX_STEPS} steps taken", rejected)


def solve_state(
    problem: CoupledProblem,
    rigidity: float,
    theta0: np.ndarray,
    phi0: float,
    omega_slope: float,
    *,
    find_phi: bool = True,
    slip_length: float | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> BranchPoint | None:
    """The equilibrium at one ``rigidity`` nearest the start (theta0, phi0) by the branch corrector
    with mu held fixed (Anderson, then Newton-Krylov where the fixed point fails); None where neither
    converges. With ``find_phi=False`` phi stays at phi0 (the quasi-static shape there)."""
    rigidity = check_real("rigidity", rigidity, minimum=0.0, minimum_inclusive=False)
    tracker = _Tracker(problem, find_phi, omega_slope, slip_length, tolerance)
    start = tracker.vector(np.asarray(theta0, dtype=float), phi0, -math.log(rigidity))
    pinned = np.zeros_like(start)
    pinned[-1] = 1.0
    x, omega, iterations, _ = tracker.correct(start, pinned)
    if x is None:
        return None
    point = tracker.point(x, omega, 0.0, iterations)
    point.rigidity = rigidity
    return point


def _initial_direction(tracker: _Tracker, start: np.ndarray) -> np.ndarray | None:
    """The branch's unit direction at its start: the chord to the state at mu + ``TANGENT_STEP``
    (corrected with mu held fixed)."""
    pinned = np.zeros_like(start)
    pinned[-1] = 1.0
    x, *_ = tracker.correct(start + TANGENT_STEP * pinned, pinned)
    if x is None:
        return None
    return (x - start) / tracker.norm(x - start)


def _pin(tracker: _Tracker, before: BranchPoint, after: BranchPoint, rigidity: float) -> BranchPoint | None:
    """The state at ``rigidity`` between two accepted points (corrected with mu held fixed)."""
    mu = -math.log(rigidity)
    weight = (mu - before.mu) / (after.mu - before.mu)
    a = tracker.vector(before.theta, before.phi, before.mu)
    b = tracker.vector(after.theta, after.phi, after.mu)
    prediction = a + weight * (b - a)
    prediction[-1] = mu
    pinned = np.zeros_like(prediction)
    pinned[-1] = 1.0
    x, omega, iterations, _ = tracker.correct(prediction, pinned)
    if x is None:
        return None
    arclength = before.arclength + weight * (after.arclength - before.arclength)
    point = tracker.point(x, omega, arclength, iterations)
    point.rigidity = rigidity
    return point


def _locate_fold(tracker: _Tracker, a: BranchPoint, b: BranchPoint, c: BranchPoint) -> BranchPoint:
    """The turning point (maximum of mu along the branch) near b, from the bracketing points a, c."""
    triple = [a, b, c]
    for _ in range(20):
        offsets = np.array([p.arclength for p in triple]) - b.arclength
        # A parabola in arclength through the three states (every component; mu is the last).
        curvature, slope, value = np.polyfit(
            offsets, np.stack([tracker.vector(p.theta, p.phi, p.mu) for p in triple]), 2
        )
        if curvature[-1] >= 0.0:
            break
        vertex = -slope[-1] / (2.0 * curvature[-1])
        derivative = 2.0 * curvature * vertex + slope
        x, omega, iterations, _ = tracker.correct(
            curvature * vertex**2 + slope * vertex + value, derivative / tracker.norm(derivative)
        )
        if x is None:
            break
        point = tracker.point(x, omega, b.arclength + vertex, iterations)
        moved = abs(point.mu - b.mu)
        triple = sorted(triple + [point], key=lambda p: p.arclength)
        best = min(max(max(range(4), key=lambda k: triple[k].mu), 1), 2)
        triple = triple[best - 1 : best + 2]
        b = triple[1]
        if moved < FOLD_TOLERANCE:
            break
    return max(triple, key=lambda p: p.mu)
