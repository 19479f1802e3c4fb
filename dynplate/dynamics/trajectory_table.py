"""The quasi-static table a tabulated trajectory needs: only the angles it will visit.

On the quasi-static manifold phi' = Omega*(phi) is an autonomous 1D flow, so the trajectory from phi0
either tumbles through every orientation or moves monotonically to the first zero of Omega* in the
direction of sign Omega*(phi0) and stays there (:mod:`dynplate.dynamics.phase_line`). The phase line is
therefore marched first (steps of ``MARCH_STEP``, each shape continued from the last, phi_c estimated
by the secant of its bracket):

- aligned: Omega* and theta* are tabulated on the swept interval [phi0, phi_c], extended beyond phi_c
  by ``MARGIN_FRACTION`` of its length (at least ``MINIMUM_MARGIN``), never past the sample beyond
  phi_c where Omega* has the other sign; where Omega* at that end has not changed sign (the secant
  estimate fell short), up to that sample instead. So the stable state, and the interpolant's own
  zero, lie inside. Chebyshev interpolation (:class:`~dynplate.dynamics.tabulation.TableLayout`). The
  trajectory cannot leave the interval; outside it the interpolant is NaN, never extrapolated. This
  is what makes the paper's case (rigidity 0.1, slip 8) tabulable: its shape is lost in the
  compressional quadrant (phi = 2.55), which a trajectory from phi0 = 0 never reaches, so a table
  over every orientation is refused there;
- tumbling: the pi-periodic table over [0, pi) (trigonometric), its first angles started from the
  marched states;
- the shape is lost on the way: no table (a direct run stops at the same angle).

The marched states are kept in the one sampler, so no equilibrium is solved twice.
"""

import math
import time
from dataclasses import replace

import numpy as np

from dynplate.core.validation import ComputationError
from dynplate.coupled.coupling import CoupledProblem
from dynplate.dynamics.phase_line import PhaseLineOutcome, phase_line_outcome
from dynplate.dynamics.tabulation import (
    INITIAL_TABLE_POINTS,
    NoQuasiStaticState,
    QuasiStaticSampler,
    QuasiStaticTable,
    TableLayout,
    converged_table,
    refine_table,
    sample_tolerance,
    table_tolerance,
)

MARCH_STEP = math.pi / 16
# phi_c from the march only places the interval's end, a margin beyond it: it need not be the
# trajectory's digits (the run finds those on the table), so the bracket's secant point serves
# (paper case: 0.2586 for 0.2696), checked by the sign of Omega* at the end, which the table samples.
SECANT_ROOT_TOLERANCE = MARCH_STEP
MARGIN_FRACTION = 0.1
MINIMUM_MARGIN = 1e-2
# Chebyshev degree of the first interval table (9 points), doubled until the estimate meets the
# tolerance; its estimate is that of degree 4, so a table of degree 16 is the usual end.
INITIAL_INTERVAL_DEGREE = 8


def swept_interval(phi0: float, phi_c: float, beyond: float) -> tuple[float, float]:
    """[phi0, phi_c] (either order) extended past phi_c by the margin, never past ``beyond``."""
    margin = max(MARGIN_FRACTION * abs(phi_c - phi0), MINIMUM_MARGIN)
    end = phi_c + math.copysign(min(margin, abs(beyond - phi_c)), beyond - phi_c)
    return (min(phi0, end), max(phi0, end))


def trajectory_table(scene, problem: CoupledProblem, progress=None) -> QuasiStaticTable:
    """The table of ``scene``'s (flexible) trajectory from run.phi0 on ``problem`` (module docstring),
    to :func:`~dynplate.dynamics.tabulation.table_tolerance`; its ``wall_time_s`` includes the march. Raises
    ComputationError where the trajectory loses its quasi-static shape or the table cannot be made to
    tolerance."""
    start = time.perf_counter()
    rigidity, tolerance = scene.platelet.rigidity, table_tolerance(scene)
    slip_length, phi0 = problem.platelet.slip_length, scene.run.phi0
    try:
        sampler = QuasiStaticSampler(problem, rigidity, slip_length, sample_tolerance(tolerance))
        try:  # continued from phi = 0, else from the flat shape (where a direct run starts)
            sampler.sample(np.array([phi0]))
        except NoQuasiStaticState:
            sampler.sample(np.array([phi0]), np.zeros((1, problem.grid.size)))
    except NoQuasiStaticState as error:
        raise ComputationError(f"the quasi-static table: {error} (rigidity {rigidity:g})") from None
    if progress is not None:
        progress(0.0, "table: marching the phase line")
    outcome = phase_line_outcome(
        problem,
        rigidity,
        slip_length,
        phi0=phi0,
        step=MARCH_STEP,
        root_tolerance=SECANT_ROOT_TOLERANCE,
        sampler=sampler,
    )
    if outcome.outcome == "failed":
        raise ComputationError(
            f"the quasi-static table: {outcome.message} (rigidity {rigidity:g}); a "
            "direct-mode run stops at the same angle, with the steps before it kept"
        )
    try:
        table = _refined(sampler, outcome, phi0, tolerance, progress)
    except NoQuasiStaticState as error:  # an angle between the march's, reached by the table alone
        raise ComputationError(
            f"the quasi-static table: {error} (rigidity {rigidity:g}), between the angles the phase line "
            "marched; the platelet loses its quasi-static shape there (compressed, a flexible body buckles): "
            'run it with model.shape_dynamics = "dynamic", or a stiffer platelet or more slip'
        ) from None
    return replace(converged_table(table), wall_time_s=time.perf_counter() - start)  # the march included


def _refined(
    sampler: QuasiStaticSampler, outcome: PhaseLineOutcome, phi0: float, tolerance: float, progress
) -> QuasiStaticTable:
    """The table on the swept interval (aligned) or over every orientation (tumbling), refined to
    ``tolerance``; raises NoQuasiStaticState where an angle of it has no shape."""
    if outcome.aligns:
        interval = swept_interval(phi0, outcome.phi_c, outcome.beyond)
        far_end = np.array([interval[1] if interval[0] == phi0 else interval[0]])
        # phi_c is the bracket's secant point: where Omega* at the interval's far end has not yet
        # changed sign, the stable state lies beyond it, and the table goes to the sample beyond
        omega_far = sampler.sample(far_end, sampler.interpolated(far_end, periodic=False))[0]
        if omega_far * math.copysign(1.0, outcome.beyond - phi0) > 0.0:
            interval = (min(phi0, outcome.beyond), max(phi0, outcome.beyond))
        return refine_table(
            sampler, TableLayout(interval), tolerance=tolerance, initial_size=INITIAL_INTERVAL_DEGREE, progress=progress
        )
    return refine_table(
        sampler, TableLayout(), tolerance=tolerance, initial_size=INITIAL_TABLE_POINTS, progress=progress
    )
