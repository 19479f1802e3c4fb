"""Where a quasi-static trajectory goes, without time stepping, and the critical slip length as the
paper defines it (Sec. IV A, Fig. 9a): the slip separating trajectories that align from those that do
not.

On the quasi-static manifold the state is phi alone and its dynamics is the autonomous, pi-periodic
1D flow phi' = Omega*(phi) (theta = theta*(phi)). Its trajectory from phi0 therefore moves in the
direction of sign Omega*(phi0) and stops at the first zero of Omega* it meets (a stable state: the
flow changes sign there against the motion); if it meets none within a half turn it tumbles. The
phase line is marched from phi0 in that direction in steps of ``step`` with each shape continued from
the last (:class:`~dynplate.dynamics.tabulation.QuasiStaticSampler`), until

- Omega* changes sign: ``aligned``, phi_c by a root solve between the two samples;
- moving down (Omega* < 0), a local maximum of Omega* lies between three samples: it is located by a
  bounded scalar search, and if it is positive, the trajectory stops at its upper zero (``aligned``).
  Near the critical slip the positive interval is narrower than any fixed step (its width grows like
  sqrt(lambda - lambda_c)), so this search is what resolves the bifurcation;
- a half turn (plus two steps, to see a maximum at the wrap) is covered: ``tumbling`` (its period is
  ``dynplate period``'s business: near lambda_c the bottleneck needs far finer sampling than a march);
- a shape is not found even at step/64 beyond the last one: ``failed`` (the platelet loses its
  quasi-static shape there, e.g. buckling in the compressional quadrant at low rigidity), with the
  angle, counted as not aligning. Where a shape is not found, the march bisects between the last
  shape and that angle (so it tries each angle once, unless it failed from farther than step/64).

This is the outcome :func:`integrators.simulate` reaches from the same phi0 (tested against it on
both sides of lambda_c), at the cost of one equilibrium per step instead of a time integration.
"""

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from dynplate.core.accuracy import FLEXIBLE_LADDER, Refinement, refine
from dynplate.core.model import BeamModel
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.validation import check_real
from dynplate.coupled.coupling import CoupledProblem
from dynplate.dynamics.tabulation import NoQuasiStaticState, QuasiStaticSampler
from dynplate.stokes.critical_slip import critical_slip_length

DEFAULT_STEP = math.pi / 32
DEFAULT_EQUILIBRIUM_TOLERANCE = 1e-10
DEFAULT_RELATIVE_WIDTH = 1e-4
ROOT_TOLERANCE = 1e-13
MAX_EXPANSIONS = 8
MAX_STEP_HALVINGS_FACTOR = 64  # a shape not found is retried at half the step, down to step/64


@dataclass(frozen=True)
class PhaseLineOutcome:
    """Where the quasi-static trajectory from phi0 goes at ``slip_length``.

    outcome : aligned / tumbling / failed.  phi_c : the stable angle (aligned; it may lie almost a half
    turn from phi0, where the platelet aligns after passing the compressional quadrant).  phi_lost :
    where no shape was found (failed).  samples : (phi, Omega*) marched.  theta_c : the stable shape
    (aligned; the shape solved nearest to phi_c, within the root solve's 1e-13).
    """

    slip_length: float
    outcome: str
    phi_c: float | None
    phi_lost: float | None
    message: str
    samples: tuple[np.ndarray, np.ndarray]
    wall_time_s: float
    theta_c: np.ndarray | None = None
    beyond: float | None = None

    @property
    def aligns(self) -> bool:
        return self.outcome == "aligned"

    def record(self) -> dict:
        return {
            "slip_length": self.slip_length,
            "outcome": self.outcome,
            "phi_c": self.phi_c,
            "phi_lost": self.phi_lost,
            "message": self.message,
            "samples": len(self.samples[0]),
            "wall_time_s": self.wall_time_s,
        }


class _Marcher:
    """Omega*(phi) at any angle, each shape started from the known one nearest in phi alone (a shape
    not found from there is tried again from nearer by the march, not from a farther start)."""

    def __init__(self, sampler: QuasiStaticSampler):
        self.sampler = sampler

    def omega(self, phi: float) -> float:
        known = self.sampler.found
        if known:
            nearest = min(known, key=lambda p: abs(p - phi))
            return float(self.sampler.sample(np.array([phi]), known[nearest][0][None], fallback=False)[0])
        return float(self.sampler.sample(np.array([phi]))[0])

    def shape_near(self, phi: float) -> np.ndarray:
        return self.sampler.found[min(self.sampler.found, key=lambda p: abs(p - phi))][0]


def phase_line_outcome(
    problem: CoupledProblem,
    rigidity: float,
    slip_length: float,
    *,
    phi0: float = 0.0,
    step: float = DEFAULT_STEP,
    tolerance: float = DEFAULT_EQUILIBRIUM_TOLERANCE,
    root_tolerance: float = ROOT_TOLERANCE,
    sampler: QuasiStaticSampler | None = None,
) -> PhaseLineOutcome:
    """The outcome of the quasi-static trajectory of ``problem`` from ``phi0`` (module docstring), phi_c
    located to ``root_tolerance`` (absolute; a bracket no wider than that gives its secant point, no
    root solve). ``sampler``: the states to march with and keep (its
    equilibrium tolerance replaces ``tolerance``; a new one by default)."""
    from scipy.optimize import brentq, minimize_scalar  # here: 0.2 s of imports a trajectory skips

    step = check_real("step", step, minimum=0.0, maximum=math.pi / 2, minimum_inclusive=False)
    start = time.perf_counter()
    phis: list[float] = []
    omegas: list[float] = []

    def done(outcome: str, message: str, phi_c=None, lost=None, beyond=None) -> PhaseLineOutcome:
        shape = None if phi_c is None else marcher.shape_near(phi_c)
        return PhaseLineOutcome(
            slip_length,
            outcome,
            phi_c,
            lost,
            message,
            (np.array(phis), np.array(omegas)),
            time.perf_counter() - start,
            shape,
            beyond,
        )

    marcher = None
    try:
        marcher = _Marcher(sampler or QuasiStaticSampler(problem, rigidity, slip_length, tolerance))
        phis.append(phi0)
        omegas.append(marcher.omega(phi0))
    except NoQuasiStaticState as error:
        return done("failed", str(error), lost=phi0)
    direction = 1.0 if omegas[0] > 0.0 else -1.0
    position, current = phi0, step
    end = phi0 + direction * (math.pi + 2 * step)
    # the nearest angle ahead where no shape was found, the position it was tried from, and why: the
    # march bisects towards it, and calls the shape lost once it failed from within ``closest``
    closest = step / MAX_STEP_HALVINGS_FACTOR * (1.0 + 1e-9)
    lost = lost_from = lost_error = None
    while direction * (end - position) > 0.0:
        if lost is not None and abs(lost - position) <= closest:
            if abs(lost - lost_from) <= closest:
                return done(
                    "failed",
                    f"the quasi-static shape is lost moving from phi0 = {phi0:g} (last shape at "
                    f"phi = {position:.6g}, none {abs(lost - position):.2g} beyond): {lost_error}",
                    lost=lost,
                )
            phi = lost  # it failed from farther away: tried again from here
        else:
            reach = current if lost is None else min(current, abs(lost - position) / 2.0)
            phi = position + direction * reach
        try:
            omega = marcher.omega(phi)
        except NoQuasiStaticState as error:  # a shape too far from its start: come closer before calling it lost
            lost, lost_from, lost_error = phi, position, error
            continue
        if lost is not None and direction * (phi - lost) >= 0.0:
            lost = None
        phis.append(phi)
        omegas.append(omega)
        position, current = phi, min(step, 2.0 * abs(phi - position))
        try:  # the root and maximum searches solve shapes between two found ones
            if omega * direction <= 0.0:  # crossed a zero against the motion: a stable state
                if abs(phi - phis[-2]) <= root_tolerance:  # the secant point is as close as asked
                    root = phis[-2] + (phi - phis[-2]) * omegas[-2] / (omegas[-2] - omega)
                else:
                    root = brentq(marcher.omega, min(phis[-2], phi), max(phis[-2], phi), xtol=root_tolerance)
                return done("aligned", "Omega* changes sign", phi_c=root, beyond=phi)
            if direction < 0.0 and len(omegas) >= 3 and omegas[-2] > max(omegas[-1], omegas[-3]):
                upper = phis[-3]
                search = minimize_scalar(
                    lambda p: -marcher.omega(p), bounds=(phi, upper), method="bounded", options={"xatol": 1e-10}
                )
                if -search.fun > 0.0:
                    root = brentq(marcher.omega, search.x, upper, xtol=root_tolerance)
                    return done(
                        "aligned",
                        f"Omega* has a positive maximum {-search.fun:.3g} at phi = {search.x:.6g}",
                        phi_c=root,
                        beyond=float(search.x),
                    )
        except NoQuasiStaticState as error:
            return done(
                "failed",
                f"the quasi-static shape is lost between phi = {phis[-2]:.6g} and {phi:.6g} while locating "
                f"the stable state: {error}",
                lost=phi,
            )
    return done("tumbling", f"no zero of Omega* in a half turn from phi0 = {phi0:g}")


@dataclass(frozen=True)
class OutcomeCriticalSlip:
    """lambda_c/a as the midpoint of the bracket [low, high]: the largest slip seen not to align and
    the smallest seen to align; ``relative_width`` = (high - low)/high. ``outcomes`` keeps every run."""

    slip_length: float
    slip_over_b: float
    low: float
    high: float
    converged: bool
    message: str
    outcomes: list = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def relative_width(self) -> float:
        return (self.high - self.low) / self.high if self.high > 0 else math.nan

    @property
    def evaluations(self) -> int:
        return len(self.outcomes)


def bisect_outcomes(
    classify: Callable[[float], object],
    estimate: float,
    half_thickness: float,
    *,
    relative_width: float = DEFAULT_RELATIVE_WIDTH,
    progress: Callable | None = None,
) -> OutcomeCriticalSlip:
    """Bisection in the slip length on ``classify(slip)`` (an outcome with ``.aligns`` and
    ``.outcome``), from the bracket [0.98, 1.05] x ``estimate`` widened by 10% steps until its ends
    disagree (at most MAX_EXPANSIONS), to ``relative_width``."""
    relative_width = check_real("relative_width", relative_width, minimum=1e-9, maximum=0.5)
    start = time.perf_counter()
    outcomes: list = []
    seen: dict[float, bool] = {}
    steps = math.ceil(math.log2(0.07 / relative_width)) + 2

    def aligns(slip: float) -> bool:
        if slip not in seen:
            outcome = classify(slip)
            outcomes.append(outcome)
            seen[slip] = outcome.aligns
            if progress is not None:
                progress(min(1.0, len(outcomes) / steps), f"slip {slip:.8g}: {outcome.outcome}")
        return seen[slip]

    def result(converged: bool, message: str, low: float, high: float) -> OutcomeCriticalSlip:
        middle = 0.5 * (low + high)
        return OutcomeCriticalSlip(
            middle, middle / half_thickness, low, high, converged, message, outcomes, time.perf_counter() - start
        )

    low, high = 0.98 * estimate, 1.05 * estimate
    for _ in range(MAX_EXPANSIONS):
        if not aligns(low):
            break
        high, low = low, low / 1.1
    else:
        return result(False, f"trajectories align down to slip_length {low:g}", low, high)
    for _ in range(MAX_EXPANSIONS):
        if aligns(high):
            break
        low, high = high, 1.1 * high
    else:
        last = outcomes[-1]
        return result(
            False, f"no trajectory aligns up to slip_length {high:g} (last: {last.outcome}: {last.message})", low, high
        )
    while (high - low) / high > relative_width:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if aligns(middle) else (middle, high)
    failed = sum(o.outcome == "failed" for o in outcomes)
    note = f" ({failed} runs lost the quasi-static shape, counted as not aligning)" if failed else ""
    return result(True, "converged" + note, low, high)


def trajectory_critical_slip_length(
    platelet: Platelet,
    rigidity: float,
    discretization: Discretization = Discretization(),
    *,
    model: BeamModel | None = None,
    relative_width: float = DEFAULT_RELATIVE_WIDTH,
    progress: Callable | None = None,
) -> OutcomeCriticalSlip:
    """lambda_c/a of ``platelet`` at ``rigidity`` by bisection on the outcome of the quasi-static
    trajectory from the flat shape at phi0 = 0 (:func:`phase_line_outcome`), bracketed around the rigid
    lambda_c of the same discretisation. One compilation serves every slip length."""
    rigidity = check_real("rigidity", rigidity, minimum=0.0, minimum_inclusive=False, allow_inf=True)
    rigid = critical_slip_length(platelet, discretization)
    if not rigid.converged:
        return OutcomeCriticalSlip(
            math.nan, math.nan, math.nan, math.nan, False, f"rigid critical slip: {rigid.message}"
        )
    if math.isinf(rigidity):
        return OutcomeCriticalSlip(
            rigid.slip_length,
            rigid.slip_over_b,
            rigid.slip_length,
            rigid.slip_length,
            True,
            "rigid: the roots +-phi_c merge at phi = 0, solved directly",
        )
    # any slip > 0 assembles the double layer; each outcome passes its own slip length
    problem = CoupledProblem(
        replace(platelet, slip_length=platelet.half_thickness), discretization, model or BeamModel()
    )
    return bisect_outcomes(
        lambda slip: phase_line_outcome(problem, rigidity, slip),
        rigid.slip_length,
        platelet.half_thickness,
        relative_width=relative_width,
        progress=progress,
    )


def trajectory_critical_slip_to_tolerance(
    platelet: Platelet, rigidity: float, tolerance: float, *, model: BeamModel | None = None
) -> Refinement[OutcomeCriticalSlip]:
    """:func:`trajectory_critical_slip_length` bisected to tolerance/4 on the flexible ladder's rungs
    until two rungs agree to ``tolerance`` (relative, :func:`dynplate.core.accuracy.refine`)."""
    return refine(
        lambda d: trajectory_critical_slip_length(platelet, rigidity, d, model=model, relative_width=tolerance / 4),
        lambda r: (r.slip_over_b,) if r.converged else None,
        FLEXIBLE_LADDER,
        "critical_slip",
        tolerance,
        platelet.aspect_ratio,
    )
