"""Mirror symmetry of a doubly symmetric body: the boundary integral equation folded onto one quarter.

A rigid platelet (graphene, ellipse, circle) is mirror-symmetric about both body axes. With
M_x = diag(-1, 1) and M_y = diag(1, -1), a velocity field has parity chi_g = +-1 under the mirror g
when g u(g x) = chi_g u(x). The three unit parts of the shear in the body frame
(:data:`dynplate.dynamics.vector_field.UNIT_FLOWS`) have definite parities, and so do the responses of the body:

- W, rigid rotation with the vorticity: the body turns with the fluid, Omega = -1/2 and f = 0 exactly;
- E1, strain along the diagonals, u = (y, x)/2: odd under both mirrors, and so are the traction and the
  rotation e_z x x; it carries all of Omega(phi) - (-1/2), so B = 2 Omega_E1;
- E2, strain along the axes, u = (x, -y)/2: even under both; U = 0 and Omega = 0 by symmetry.

A density f of parities (chi_x, chi_y) is fixed by its values on the quarter x > 0, y > 0: at the image
g(x_q) of a quarter node it is c_g f_q with c_g = chi_g g, g running over the identity, M_x, M_y and
M_x M_y = -I. The (2N)^2 Nystrom system therefore folds into a (2T)^2 one, T = N/4,

    A_red[i, j] = sum_g A[i, g(j)] c_g         (i, j quarter nodes, 2 x 2 blocks),

and only the T quarter rows of the layer potentials need assembling (4x less quadrature, 64x less LU).
In the odd class the pressure null space p0 n (even) is absent, so no gauge is needed, U = 0, and the
rotation column and torque row remain; in the even class the gauge int n . f = 0 is kept by the same
rank-one deflation as the full system (it folds to 4 n_i (w n)_j^T). The full system stays available and
a test holds every folded solve equal to it.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from dynplate.geometry.panels import Surface

# Symmetry groups, each as its operations g (2 x 2 orthogonal matrices, as nested tuples).
IDENTITY = ((1.0, 0.0), (0.0, 1.0))
MIRROR_X = ((-1.0, 0.0), (0.0, 1.0))
MIRROR_Y = ((1.0, 0.0), (0.0, -1.0))
HALF_TURN = ((-1.0, 0.0), (0.0, -1.0))
QUARTER = (IDENTITY, MIRROR_X, MIRROR_Y, HALF_TURN)  # a rigid doubly symmetric body
POINT = (IDENTITY, HALF_TURN)  # a bent quasi-static body in shear: x -> -x
# Characters chi_g of the densities, in the order of the group's operations.
ODD = (1.0, -1.0, -1.0, 1.0)  # QUARTER: E1, the rotation and their tractions
EVEN = (1.0, 1.0, 1.0, 1.0)  # QUARTER: E2 and the pressure
INVARIANT = (1.0, 1.0)  # POINT: every linear flow, the rotation and the traction (f(-x) = -f(x))


class NodeSymmetry(eqx.Module):
    """A symmetry group of the surface's nodes (final class).

    region : (T,) indices of the nodes of a fundamental region (T = N / number of operations).
    images : (G, T) for each operation, the index of the image of each node of the region.
    operations : the group's 2 x 2 matrices (static).
    """

    region: Int[Array, " T"]
    images: Int[Array, "G T"]
    operations: tuple = eqx.field(static=True)


def _nearest_within(points: np.ndarray, queries: np.ndarray, window: float) -> tuple[np.ndarray, np.ndarray]:
    """For each query point, the distance to the nearest of ``points`` whose x lies within ``window``
    of the query's, and its index (inf and 0 when there is none): a sort and a binary search, so no
    N x N distance table and no spatial tree (scipy.spatial costs 0.15 s to import)."""
    order = np.argsort(points[:, 0], kind="stable")
    sorted_x = points[order, 0]
    low = np.searchsorted(sorted_x, queries[:, 0] - window, side="left")
    high = np.searchsorted(sorted_x, queries[:, 0] + window, side="right")
    width = max(int((high - low).max(initial=0)), 1)
    candidates = low[:, None] + np.arange(width)
    valid = candidates < high[:, None]
    candidates = order[np.minimum(candidates, points.shape[0] - 1)]
    distance = np.where(valid, np.linalg.norm(points[candidates] - queries[:, None, :], axis=-1), np.inf)
    best = distance.argmin(axis=1)
    rows = np.arange(queries.shape[0])
    return distance[rows, best], candidates[rows, best]


def _node_symmetry(points: np.ndarray, region: np.ndarray, operations: tuple, tolerance: float) -> NodeSymmetry:
    window = tolerance * np.abs(points).max()
    if len(operations) * region.size != points.shape[0]:
        raise ValueError("the surface's nodes do not split into mirror-image regions")
    images = []
    for operation in operations:
        distance, nearest = _nearest_within(points, points[region] @ np.asarray(operation).T, window)
        if distance.max() > window:
            raise ValueError("the surface is not mirror-symmetric under the group's operations")
        images.append(nearest)
    images = np.stack(images)
    if np.unique(images).size != points.shape[0]:
        raise ValueError("the mirror images of the region do not cover the surface once")
    return NodeSymmetry(jnp.asarray(region), jnp.asarray(images), operations)


def quarter_symmetry(surface: Surface, *, tolerance: float = 1e-12) -> NodeSymmetry:
    """The quarter x > 0, y > 0 of a surface symmetric about both axes and its images (eager, numpy).
    Raises ValueError when the nodes are not mirror images of each other to ``tolerance`` or when a
    node lies on a symmetry axis."""
    nodes = np.asarray(surface.nodes)
    if np.any(np.abs(nodes) < tolerance * np.abs(nodes).max()):
        raise ValueError("a node lies on a symmetry axis; the surface does not split into quarters")
    region = np.flatnonzero((nodes[:, 0] > 0) & (nodes[:, 1] > 0))
    return _node_symmetry(nodes, region, QUARTER, tolerance)


def point_symmetry(material_s: np.ndarray, material_eta: np.ndarray, *, tolerance: float = 1e-12) -> NodeSymmetry:
    """The left half s < 0 of a profile symmetric under (s, eta) -> (-s, -eta), and its images: the
    node map of every shape bent with an odd centerline (a quasi-static shape in shear), found once
    from the material coordinates."""
    points = np.stack([np.ravel(material_s), np.ravel(material_eta)], axis=-1)
    return _node_symmetry(points, np.flatnonzero(points[:, 0] < 0), POINT, tolerance)


def _operation_coefficients(symmetry: NodeSymmetry, characters: tuple) -> np.ndarray:
    """c_g = chi_g g, (G, 2, 2): the density at g(x_q) is c_g f_q."""
    return np.asarray(characters)[:, None, None] * np.asarray(symmetry.operations)


def diagonal_signs(symmetry: NodeSymmetry, characters: tuple) -> np.ndarray | None:
    """(G, 2): the diagonals of the c_g where every c_g is diagonal (the mirrors and the half turn:
    a sign per column), else None."""
    coefficients = _operation_coefficients(symmetry, characters)
    if not np.all(coefficients == coefficients * np.eye(2)):
        return None
    return np.stack([np.diag(c) for c in coefficients])


def fold(rows: Float[Array, "2T 2N"], symmetry: NodeSymmetry, characters: tuple) -> Float[Array, "2T 2T"]:
    """The region's rows of an operator, acting on densities with the given characters through their
    values on the region: sum_g A[i, g(j)] c_g. Mirrors and the half turn have diagonal c_g, whose
    product is a sign per column (no 2 x 2 products)."""
    count = symmetry.region.shape[0]
    blocks = rows.reshape(count, 2, -1, 2)
    signs = diagonal_signs(symmetry, characters)
    if signs is not None:
        folded = sum(blocks[:, :, symmetry.images[g], :] * jnp.asarray(sign) for g, sign in enumerate(signs))
    else:
        folded = sum(
            jnp.einsum("iajb,bc->iajc", blocks[:, :, symmetry.images[g], :], jnp.asarray(c))
            for g, c in enumerate(_operation_coefficients(symmetry, characters))
        )
    return folded.reshape(2 * count, 2 * count)


def unfold(
    values: Float[Array, "T 2"], symmetry: NodeSymmetry, characters: tuple, node_count: int
) -> Float[Array, "N 2"]:
    """Values at every node of a density with the given characters from its values on the region."""
    full = jnp.zeros((node_count, 2))
    for g, c in enumerate(_operation_coefficients(symmetry, characters)):
        full = full.at[symmetry.images[g]].set(values @ jnp.asarray(c).T)
    return full
