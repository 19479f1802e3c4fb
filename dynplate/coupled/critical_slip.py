"""The critical slip length of a flexible platelet: the slip at which Omega(phi = 0) = 0 with the
quasi-static shape there (the rigid one is :mod:`dynplate.stokes.critical_slip`), at a fixed
discretisation or to a tolerance.
"""

import time
from dataclasses import replace

import numpy as np

from dynplate.core.accuracy import FLEXIBLE_LADDER, Refinement, refine
from dynplate.core.model import BeamModel
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.validation import check_real
from dynplate.coupled.branch import track_branch
from dynplate.coupled.coupling import CONTINUATION_START, CoupledProblem
from dynplate.stokes.critical_slip import CriticalSlip, critical_slip_length


class _NoShape(Exception):
    """No quasi-static shape at phi = 0 for a slip length of the root solve (message carried)."""


def flexible_critical_slip_length(
    platelet: Platelet,
    rigidity: float,
    discretization: Discretization = Discretization(),
    *,
    model: BeamModel | None = None,
    relative_tolerance: float = 1e-10,
) -> CriticalSlip:
    """Critical slip length of a flexible platelet: the slip at which Omega(phi = 0) = 0 with the
    quasi-static shape at phi = 0 (paper Sec. IV A, Fig. 9a).

    For a rigid body the two roots +-phi_c of Omega merge at phi = 0 when the slip reaches lambda_c, so
    this criterion is exact; for a flexible body Omega(phi) is even only to first order in the
    deflection, so it locates the fold to that order (the paper finds lambda_c by bisecting on the
    outcome of trajectories instead). Each root-solve step is one coupled fixed point at phi = 0, warm
    started from the previous shape (by tracking the branch in rigidity from 10 at phi = 0 where that
    fails, :func:`dynplate.coupled.branch.track_branch`);
    one compilation serves all slip lengths.
    """
    rigidity = check_real("rigidity", rigidity, minimum=0.0, minimum_inclusive=False)
    start = time.perf_counter()
    b = platelet.half_thickness
    problem = CoupledProblem(replace(platelet, slip_length=b), discretization, model or BeamModel())
    shape_guess = np.zeros(problem.grid.size)
    evaluations = 0

    def omega_at_zero(slip_length: float) -> float:
        nonlocal evaluations, shape_guess
        evaluations += 1
        state = problem.solve(rigidity, shape_guess, 0.0, find_phi=False, omega_slope=1.0, slip_length=slip_length)
        if not state.converged and rigidity < CONTINUATION_START:
            # Low rigidity: reach the shape by tracking its branch in rigidity at phi = 0 (Sec. III).
            branch = track_branch(problem, [rigidity], 0.0, 1.0, find_phi=False, slip_length=slip_length)
            if not branch.reached:
                raise _NoShape(f"no quasi-static shape at phi = 0, slip_length = {slip_length:g}: {branch.message}")
            state = branch.final
        elif not state.converged:
            raise _NoShape(f"no quasi-static shape at phi = 0, slip_length = {slip_length:g}: {state.status}")
        shape_guess = state.theta
        return state.omega

    def result(value: float, converged: bool, residual: float, message: str) -> CriticalSlip:
        return CriticalSlip(value, value / b, converged, evaluations, residual, message, time.perf_counter() - start)

    from scipy.optimize import brentq  # here: 0.2 s of imports stable_state and the period skip

    rigid = critical_slip_length(platelet, discretization)
    if not rigid.converged or rigid.slip_length <= 0.0:
        return result(float("nan"), False, float("nan"), f"rigid critical slip: {rigid.message}")
    try:
        # Bracket around the rigid value (flexibility shifts lambda_c by a few per cent), widening
        # geometrically; the coupled iteration is hardest without slip, so the bracket stays away
        # from slip_length = 0.
        low, high = 0.95 * rigid.slip_length, 1.05 * rigid.slip_length
        omega_low, omega_high = omega_at_zero(low), omega_at_zero(high)
        expansions = 0
        while omega_low > 0.0 or omega_high < 0.0:
            if expansions == 12:
                return result(
                    float("nan"),
                    False,
                    max(omega_low, -omega_high),
                    f"no sign change of Omega(0) in [{low:g}, {high:g}]",
                )
            if omega_low > 0.0:
                low, omega_low = 0.8 * low, omega_at_zero(0.8 * low)
            if omega_high < 0.0:
                high, omega_high = 1.25 * high, omega_at_zero(1.25 * high)
            expansions += 1
        root, info = brentq(
            omega_at_zero, low, high, xtol=1e-15 * high, rtol=relative_tolerance, full_output=True, disp=False
        )
        residual = omega_at_zero(root)
    except _NoShape as error:
        return result(float("nan"), False, float("nan"), str(error))
    message = "converged" if info.converged else f"Brent root solve stopped: {info.flag}"
    return replace(result(float(root), bool(info.converged), residual, message), root_shape=shape_guess)


def flexible_critical_slip_to_tolerance(
    platelet: Platelet, rigidity: float, tolerance: float, *, model: BeamModel | None = None
) -> Refinement[CriticalSlip]:
    """:func:`flexible_critical_slip_length` on the cheapest rung of the flexible ladder whose lambda_c
    is estimated to be within ``tolerance`` (relative)."""
    return refine(
        lambda d: flexible_critical_slip_length(platelet, rigidity, d, model=model),
        lambda r: (r.slip_over_b,) if r.converged else None,
        FLEXIBLE_LADDER,
        "critical_slip",
        tolerance,
        platelet.aspect_ratio,
    )
