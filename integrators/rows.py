"""A segment's saved rows: observed (Omega; a flexible body's shape re-equilibrated at each row's
phi), checked (the first non-finite one ends the run) and written (steps, shapes and centerlines).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from dynplate.elastic.deformation import centerline
from dynplate.io.trajectory_file import TrajectoryWriter
from integrators.segment import SegmentResult
from integrators.system import System, observe


def first_unusable_row(omegas: np.ndarray, states) -> int | None:
    """Index of the first saved row with a non-finite Omega or state (None if all are finite)."""
    if omegas.size == 0:
        return None
    bad = ~np.isfinite(omegas)
    for leaf in jax.tree_util.tree_leaves(states):
        bad |= ~np.all(np.isfinite(np.asarray(leaf).reshape(omegas.size, -1)), axis=1)
    rows = np.flatnonzero(bad)
    return int(rows[0]) if rows.size else None


def centerlines(grid, thetas: np.ndarray) -> np.ndarray:
    """Body-frame centerlines (steps, 2M, 2) from theta at the beam nodes: left half, then the right
    half by symmetry (x0 odd). The rows are padded to a power of two so that the few sizes this
    meets compile once each, not once per segment's row count."""
    count = thetas.shape[0]
    padded = np.zeros((max(8, 1 << (count - 1).bit_length()), thetas.shape[1]))
    padded[:count] = thetas
    left = np.asarray(_centerline_rows(grid, jnp.asarray(padded)))[:count]
    return np.concatenate([left, -left[:, ::-1]], axis=1)


@eqx.filter_jit
def _centerline_rows(grid, thetas):
    return jax.vmap(lambda theta: centerline(grid, theta))(thetas)


def append_shapes(writer: TrajectoryWriter, system: System, grid, phis: np.ndarray, states, diagnostics) -> None:
    """The shapes of saved rows, where the body bends: re-equilibrated ones with their coupling
    diagnostics (direct mode), or the table's interpolated ones, with no iterations and the table's
    shape error estimate as the residual (tabulated mode)."""
    if phis.size == 0:
        return
    if system.flexible:
        writer.append_shapes(
            states.theta,
            centerlines(grid, states.theta),
            diagnostics.iterations,
            diagnostics.residual,
            diagnostics.newton,
        )
    elif system.shapes is not None:
        thetas = system.shapes.at(phis)
        count = phis.size
        writer.append_shapes(
            thetas,
            centerlines(grid, thetas),
            np.zeros(count, dtype=int),
            np.full(count, float(system.shape_error)),
            np.zeros(count, dtype=bool),
        )


def observe_rows(system: System, segment: SegmentResult, keep: np.ndarray):
    """(states, Omega, diagnostics) of the saved rows ``keep`` of a segment: for a flexible body the
    shape re-equilibrated at the row's phi from the integrated one (NaN where none is found), one row
    after another; otherwise the states and the Omega the segment computed for its whole buffer."""
    if not system.flexible:
        return np.asarray(segment.states)[keep], np.asarray(segment.omegas)[keep], None
    states = jax.tree_util.tree_map(lambda leaf: np.asarray(leaf)[keep], segment.states)
    rows = [
        observe(system, jax.tree_util.tree_map(lambda leaf: jnp.asarray(leaf[k]), states))
        for k in range(int(np.count_nonzero(keep)))
    ]
    if not rows:
        return states, np.zeros(0), None
    observed, omegas, diagnostics = (
        jax.tree_util.tree_map(lambda *leaves: np.stack(leaves), *part) for part in zip(*rows)
    )
    return observed, np.asarray(omegas), diagnostics
