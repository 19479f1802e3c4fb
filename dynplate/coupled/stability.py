"""Which flexible equilibria a platelet can reach: their stability on the quasi-static manifold, and a
search for solutions other than the tracked branch.

On the quasi-static manifold the dynamics is the 1D flow phi' = Omega*(phi), with
Omega*(phi) = Omega(theta*(phi), phi) and theta*(phi) the quasi-static shape at phi. An equilibrium
(Omega* = 0) is stable where dOmega*/dphi < 0. The slope is the central difference of Omega* over
phi +- ``MANIFOLD_STEP``, each side's shape re-solved there (so the shape's sensitivity to phi is
included, not only the rigid body's dOmega/dphi): error ~ step^2 Omega*''' plus the equilibrium
tolerance / step (1e-6 for the defaults).

Other solutions are searched by solving the coupled equations at one rigidity from several starts
(:func:`dynplate.coupled.branch.solve_state`: Anderson, then Newton-Krylov) and keeping those that differ from
the known ones.
"""

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from dynplate.coupled.branch import BranchPoint, solve_state
from dynplate.coupled.coupling import DEFAULT_TOLERANCE, CoupledProblem

MANIFOLD_STEP = 1e-4
# Two states are the same where phi (mod pi) and theta agree to this.
SAME_STATE = 1e-6


@dataclass
class ClassifiedState:
    """An equilibrium with its manifold slope dOmega*/dphi (nan where a neighbouring shape was not
    found) and how it was found."""

    point: BranchPoint
    slope: float
    found_by: str

    @property
    def stability(self) -> str:
        if not math.isfinite(self.slope):
            return "unknown"
        return "stable" if self.slope < 0.0 else "unstable"

    def record(self) -> dict:
        return {
            "rigidity": self.point.rigidity,
            "phi_c": self.point.phi,
            "deflection": self.point.deflection,
            "omega_slope": self.slope,
            "stability": self.stability,
            "found_by": self.found_by,
        }


def manifold_slope(
    problem: CoupledProblem,
    point: BranchPoint,
    *,
    step: float = MANIFOLD_STEP,
    slip_length: float | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> float:
    """dOmega*/dphi at the equilibrium ``point`` (module docstring); nan where no shape is found."""
    omegas = []
    for phi in (point.phi - step, point.phi + step):
        state = solve_state(
            problem, point.rigidity, point.theta, phi, 1.0, find_phi=False, slip_length=slip_length, tolerance=tolerance
        )
        if state is None:
            return math.nan
        omegas.append(state.omega)
    return (omegas[1] - omegas[0]) / (2.0 * step)


def same_state(a: BranchPoint, b: BranchPoint) -> bool:
    return abs(math.remainder(a.phi - b.phi, math.pi)) < SAME_STATE and float(
        np.max(np.abs(a.theta - b.theta))
    ) < SAME_STATE * (1.0 + float(np.max(np.abs(a.theta))))


def search_states(
    problem: CoupledProblem,
    rigidity: float,
    starts: Iterable[tuple[np.ndarray, float, str]],
    omega_slope: float,
    known: list[BranchPoint],
    *,
    tolerance: float = DEFAULT_TOLERANCE,
) -> list[ClassifiedState]:
    """Equilibria at ``rigidity`` reached from ``starts`` (theta0, phi0, label) that are none of
    ``known``, each classified by its manifold slope."""
    found: list[ClassifiedState] = []
    for theta0, phi0, label in starts:
        point = solve_state(problem, rigidity, theta0, phi0, omega_slope, tolerance=tolerance)
        if point is None or any(same_state(point, other) for other in known + [s.point for s in found]):
            continue
        found.append(ClassifiedState(point, manifold_slope(problem, point, tolerance=tolerance), label))
    return found
