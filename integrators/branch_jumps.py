"""Branch jumps of a flexible run's quasi-static shape: saved rows whose re-equilibrated shape lies on
another branch of equilibria than the one integrated to them.
"""

import numpy as np

# A saved flexible row lies on another branch of quasi-static shapes than the one integrated to it
# (a branch jump) when its re-equilibrated shape differs from the integrated one by more than
# JUMP_FRACTION of the shape's change over the step and by more than a floor, JUMP_FLOOR or
# JUMP_RTOL_FACTOR x rtol if larger (both relative to 1 + max |theta|). The floor sits above the
# equilibrium tolerance 1e-9, so a shape that stops changing at a steady state is not one (its
# difference over change reached 0.49 there, at 6e-9), and above the integration error (measured at
# most 9.8e-6 at rtol 1e-4, 4.2e-9 at rtol 1e-7, at most 0.025 of the step's change).
JUMP_FRACTION = 0.5
JUMP_FLOOR = 1e-6
JUMP_RTOL_FACTOR = 10.0
# The carried shape moves at the differenced shape rate, solved to a relative residual of
# FlexibleField.sensitivity_tolerance (1e-3; its error measured at 1e-3 and below), so within a segment
# it drifts from the manifold by up to about that fraction of the shape's path since the segment
# began: a defect below JUMP_DRIFT_FACTOR x tolerance x that path is drift, not a jump. (Without this
# allowance the paper case's slow approach to its stable state, rigidity 0.1 on 96 nodes, reported a
# jump: defect 2.1e-5 against a step change of 4.2e-5, after a path of ~0.02.)
JUMP_DRIFT_FACTOR = 10.0


def branch_jumps(
    previous: np.ndarray,
    integrated: np.ndarray,
    observed: np.ndarray,
    ts: np.ndarray,
    phis: np.ndarray,
    floor: float = JUMP_FLOOR,
    drift: float = 0.0,
) -> list[dict]:
    """The branch jumps among a segment's saved flexible rows (see ``JUMP_FRACTION``).

    ``integrated`` (rows, M) are the shapes the integrator carried to the rows, ``observed`` the
    shapes re-equilibrated from them at the rows' phi, ``previous`` the (observed) shape the segment
    started from. Along one branch the two differ by the integration error, a small part of the
    shape's change over the step; a re-equilibration that lands on another branch (the carried one
    folded away, or the iteration was drawn to a neighbour) differs by the distance between the
    branches. The integrated shape then stays that far off for the rest of the segment, so a run of
    flagged rows is one jump, reported at its first row: t, phi, the shape's jump and its change over
    the step (both relative to 1 + max |theta|). ``floor``: the smallest difference that counts;
    ``drift``: the fraction of the shape's path since ``previous`` (summed changes) that the carried
    shape may drift from the manifold (see ``JUMP_DRIFT_FACTOR``), which does not count either.
    """
    if observed.shape[0] == 0:
        return []
    scale = 1.0 + np.max(np.abs(observed), axis=1)
    defect = np.max(np.abs(observed - integrated), axis=1) / scale
    before = np.concatenate([previous[None], observed[:-1]])
    change = np.max(np.abs(observed - before), axis=1) / scale
    flagged = (defect > floor) & (defect > JUMP_FRACTION * change) & (defect > drift * np.cumsum(change))
    first = flagged & ~np.concatenate([[False], flagged[:-1]])
    return [
        {"t": float(ts[k]), "phi": float(phis[k]), "shape_jump": float(defect[k]), "step_change": float(change[k])}
        for k in np.flatnonzero(first)
    ]


def jump_warning(jumps: list[dict]) -> str:
    first = jumps[0]
    return (
        f"{len(jumps)} branch jump(s) of the quasi-static shape, the first at t = {first['t']:.6g}, "
        f"phi = {first['phi']:.6g} (shape jump {first['shape_jump']:.2g} relative to 1 + max |theta|): "
        "the run left the branch it followed there, where that branch folds away or the iteration "
        "was drawn to a neighbouring one; rows after it lie on another branch (branch_jumps lists "
        "them all; check the shapes there, or continue in rigidity with `dynplate equilibrium`)"
    )
