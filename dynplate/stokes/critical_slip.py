"""The rigid-limit critical slip length lambda_c of a platelet: the slip length at which Omega(0) = 0
(paper Sec. IV A), where a flat rigid platelet stops tumbling (B = 1).

It is found by Newton's method in the slip length with dOmega(0)/d(slip) from the same factorisation
of the quarter-folded odd system, started at a fitted lambda_c/b (or a coarser grid's root) and
safeguarded by a bracket; :func:`critical_slip_to_tolerance` chooses the discretisation for a
requested accuracy (:mod:`dynplate.core.accuracy`). A root solve that meets a non-finite Omega stops
with ``converged = False`` and says where. The flexible counterpart is
:mod:`dynplate.coupled.critical_slip`.
"""

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from dynplate.core.accuracy import RIGID_LADDER, Refinement, refine
from dynplate.core.platelet import Discretization, Platelet
from dynplate.stokes.health import SolveHealth
from dynplate.stokes.rigid_body import OddRigidBody, OddSolve, assemble_odd_body


class _Unusable(Exception):
    """A root solve's function had no usable value (non-finite Omega, no quasi-static shape): ends the
    solve with ``converged = False`` and the message carried."""


@dataclass(frozen=True)
class CriticalSlip:
    """Rigid-limit critical slip length lambda_c: Omega(phi = 0) = 0 there.

    slip_length : lambda_c / a.    slip_over_b : lambda_c / b.
    converged : the root solve met its tolerance;  message : why not, otherwise.
    health : the health of the last solve at the root (:mod:`dynplate.stokes.health`; None where there
        is no root or for a flexible body);  rounding_error : the relative rounding error of lambda_c
        it implies, rounding_error(Omega) / (lambda_c |dOmega(0)/d(slip)|).
    root_shape : a flexible body's quasi-static tangent angles theta at phi = 0 at the root (None for a
        rigid one), what the root's derivative in the rigidity starts from.
    """

    slip_length: float
    slip_over_b: float
    converged: bool
    evaluations: int
    omega_residual: float
    message: str
    wall_time_s: float
    health: SolveHealth | None = None
    rounding_error: float = float("nan")
    root_shape: np.ndarray | None = None


def _newton_in_bracket(
    evaluate: Callable[[float], tuple[float, float]],
    low: float,
    high: float,
    value_low: float,
    value_high: float,
    relative_tolerance: float,
    max_iterations: int = 60,
) -> tuple[float, bool]:
    """Root of an increasing f in (low, high), f(low) < 0 < f(high): Newton steps with f' from
    ``evaluate`` (x -> (f, f')), a bisection wherever a step would leave the bracket. Returns the root
    and whether the last step met the tolerance."""
    x = low - value_low * (high - low) / (value_high - value_low)  # secant start
    for _ in range(max_iterations):
        value, slope = evaluate(x)
        low, high = (x, high) if value < 0.0 else (low, x)
        step = -value / slope if slope > 0.0 else np.inf
        candidate = x + step if low < x + step < high else 0.5 * (low + high)
        if abs(candidate - x) <= relative_tolerance * abs(candidate):
            return candidate, True
        x = candidate
    return x, False


WARM_START_STEPS = 6  # Newton steps from a guess before the bracketed search takes over


def _newton_from(
    evaluate: Callable[[float], tuple[float, float]],
    guess: float,
    relative_tolerance: float,
    rounding: Callable[[], float] = lambda: 0.0,
) -> tuple[float, float, float] | None:
    """Plain Newton from ``guess`` (a root found on a coarser grid): (root, f, f') at the last
    evaluation, or None when a step leaves slip > 0 or the steps do not converge. A step below
    ``relative_tolerance`` or below ``rounding()`` (the relative rounding error of a root from the
    last evaluation) ends it; steps that stop shrinking (by half) have reached f's rounding floor:
    the point with the smallest |f| is the root."""
    x, previous, best = guess, math.inf, None
    for _ in range(WARM_START_STEPS):
        value, slope = evaluate(x)
        if not slope > 0.0:
            return None
        if best is None or abs(value) < abs(best[1]):
            best = (x, value, slope)
        step = -value / slope
        if not x + step > 0.0:
            return None
        if abs(step) <= max(relative_tolerance, rounding()) * abs(x + step):
            return x + step, value, slope
        if abs(step) > 0.5 * previous:
            return best
        x, previous = x + step, abs(step)
    return None


# Where Newton starts without a coarser grid's root: lambda_c / b of single-layer graphene in the rigid
# limit, a cubic in b/a through this code's converged values at a/b = 5, 10, 20, 30, 100, 300, 1000 and
# 3000 (0.8659 ... 0.7719; within 1.5e-6 of each; paper Sec. IV A: ~0.83). Other shapes and layer counts
# start there too; a start outside Newton's basin falls back to the bracketed search.
TYPICAL_SLIP_FIT = (0.77176656, 0.35096674, 0.47777099, 0.60504232)  # coefficients of (b/a)^0 ... ^3


def typical_critical_slip_over_b(aspect_ratio: float) -> float:
    """The fitted lambda_c / b of single-layer graphene at a/b = ``aspect_ratio`` (Newton's start)."""
    x = 1.0 / aspect_ratio
    return sum(c * x**k for k, c in enumerate(TYPICAL_SLIP_FIT))


def critical_slip_length(
    platelet: Platelet,
    discretization: Discretization = Discretization(),
    *,
    relative_tolerance: float = 1e-12,
    guess: float | None = None,
    body: OddRigidBody | None = None,
) -> CriticalSlip:
    """Slip length at which the rigid ``platelet`` stops rotating at phi = 0 (its own slip_length is
    ignored).

    One assembly of the quarter-folded odd system (:class:`~dynplate.stokes.rigid_body.OddRigidBody`); each step
    of the root solve factors it at a new slip length and takes dOmega(0)/d(slip) from the same
    factors, so Newton's method converges in a few steps. It starts at ``guess`` (lambda_c / a from a
    coarser grid) or, without one, at :func:`typical_critical_slip_over_b` b; where those steps fail, a search
    safeguarded by a bracket takes over. The residual is Omega(0) at the last point evaluated (a step
    of at most the tolerance from the root), and the health is that of the solve nearest the root.
    ``body``: the odd system already assembled (on its own discretisation), else assembled here."""
    start = time.perf_counter()
    body = assemble_odd_body(platelet, discretization) if body is None else body
    evaluations, solves = 0, []

    def omega_at_zero(slip_length: float) -> tuple[float, float]:
        nonlocal evaluations
        evaluations += 1
        solves.append(body.solve_at(slip_length))
        value, slope = float(solves[-1].omega), float(solves[-1].slope)
        if not (np.isfinite(value) and np.isfinite(slope)):
            raise _Unusable(f"Omega(0) = {value} (not finite) at slip_length = {slip_length:g}")
        return value, slope

    b = platelet.half_thickness

    def root_rounding(solve: OddSolve, root: float | None = None) -> float:
        """Relative rounding error of a root (default: at the solve's slip length) from this solve:
        rounding(Omega) / (lambda |dOmega/dlambda|); inf where the slope vanishes."""
        scale = abs(float(solve.slope) * (float(solve.slip_length) if root is None else root))
        return float(solve.health.rounding_error) / scale if scale > 0.0 else math.inf

    def result(value: float, converged: bool, residual: float, message: str) -> CriticalSlip:
        found = CriticalSlip(value, value / b, converged, evaluations, residual, message, time.perf_counter() - start)
        if not (converged and value > 0.0 and solves):
            return found
        nearest = min(solves, key=lambda solve: abs(float(solve.slip_length) - value))
        return replace(found, health=nearest.health, rounding_error=root_rounding(nearest, value))

    typical = typical_critical_slip_over_b(platelet.aspect_ratio)
    start_at = typical * b if guess is None else guess
    start_name = "the coarser grid's root" if guess is not None else f"the typical lambda/b = {typical:.6f}"
    try:
        warm = _newton_from(omega_at_zero, start_at, relative_tolerance, lambda: root_rounding(solves[-1]))
        if warm is not None:
            root, residual, _ = warm
            return result(float(root), True, residual, f"converged (Newton from {start_name})")
        low, (omega_low, _) = 0.0, omega_at_zero(0.0)
        if omega_low >= 0.0:
            return result(0.0, True, omega_low, "Omega(0) >= 0 without slip: the body aligns at any slip")
        high, (omega_high, _) = b, omega_at_zero(b)
        expansions = 0
        while omega_high < 0.0:
            if expansions == 40:
                return result(
                    float("nan"),
                    False,
                    omega_high,
                    f"no sign change of Omega(0) up to slip_length = {high:g}: the body tumbles at every slip length",
                )
            low, omega_low = high, omega_high
            high *= 2.0
            omega_high = omega_at_zero(high)[0]
            expansions += 1
        root, converged = _newton_in_bracket(omega_at_zero, low, high, omega_low, omega_high, relative_tolerance)
        residual, _ = omega_at_zero(root)
    except _Unusable as error:
        return result(float("nan"), False, float("nan"), f"root solve stopped: {error}")
    message = "converged" if converged else "Newton root solve did not meet its tolerance in 60 steps"
    return result(float(root), converged, residual, message)


def critical_slip_to_tolerance(platelet: Platelet, tolerance: float) -> Refinement[CriticalSlip]:
    """:func:`critical_slip_length` on the cheapest rung of the rigid ladder whose lambda_c is
    estimated to be within ``tolerance`` (relative) of the converged value; each rung after the first
    starts Newton from the root of the one before."""
    roots: list[float] = []

    def on_rung(body: OddRigidBody) -> CriticalSlip:
        found = critical_slip_length(platelet, guess=roots[-1] if roots else None, body=body)
        if found.converged and found.slip_length > 0.0:
            roots.append(found.slip_length)
        return found

    return refine(
        on_rung,
        lambda r: (r.slip_over_b,) if r.converged else None,
        RIGID_LADDER,
        "critical_slip",
        tolerance,
        platelet.aspect_ratio,
        prepare=lambda d: assemble_odd_body(platelet, d).warm_solves(),
    )
