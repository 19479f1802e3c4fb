"""Mirror symmetry of a doubly symmetric body: the boundary integral equation folded onto one quarter.

A rigid platelet (graphene, ellipse, circle) is mirror-symmetric about both body axes. With
M_x = diag(-1, 1) and M_y = diag(1, -1), a velocity field has parity chi_g = +-1 under the mirror g
when g u(g x) = chi_g u(x). The three unit parts of the shear in the body frame
(:data:`dynplate.vector_field.UNIT_FLOWS`) have definite parities, and so do the responses of the body:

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

from ..geometry.panels import Surface

# The symmetry operations g (identity, mirror in x, mirror in y, both): their matrices.
OPERATIONS = np.array([np.eye(2), np.diag([-1.0, 1.0]), np.diag([1.0, -1.0]), -np.eye(2)])
ODD = (-1.0, -1.0)  # (chi_x, chi_y) of E1, the rotation and their tractions
EVEN = (1.0, 1.0)  # of E2 and the pressure


class QuarterSymmetry(eqx.Module):
    """Which nodes make up the quarter x > 0, y > 0 and where their images lie (final class).

    quarter : (T,) indices of the quarter's nodes, T = N/4.
    images : (4, T) for each operation in OPERATIONS, the index of the image of each quarter node.
    """

    quarter: Int[Array, " T"]
    images: Int[Array, "4 T"]


def quarter_symmetry(surface: Surface, *, tolerance: float = 1e-12) -> QuarterSymmetry:
    """The node maps of a doubly symmetric surface (eager, numpy). Raises ValueError when the nodes are
    not mirror images of each other to ``tolerance`` or when a node lies on a symmetry axis."""
    nodes = np.asarray(surface.nodes)
    scale = np.abs(nodes).max()
    quarter = np.flatnonzero((nodes[:, 0] > 0) & (nodes[:, 1] > 0))
    if np.any(np.abs(nodes) < tolerance * scale) or 4 * quarter.size != nodes.shape[0]:
        raise ValueError("the surface's nodes do not split into four mirror-image quarters")
    images = []
    for operation in OPERATIONS:
        mirrored = nodes[quarter] @ operation.T
        distance = np.linalg.norm(mirrored[:, None, :] - nodes[None, :, :], axis=-1)
        nearest = np.argmin(distance, axis=1)
        if distance[np.arange(quarter.size), nearest].max() > tolerance * scale:
            raise ValueError("the surface is not mirror-symmetric about both axes")
        images.append(nearest)
    images = np.stack(images)
    if np.unique(images).size != nodes.shape[0]:
        raise ValueError("the mirror images of the quarter do not cover the surface once")
    return QuarterSymmetry(jnp.asarray(quarter), jnp.asarray(images))


def _images(parity: tuple[float, float]) -> np.ndarray:
    """c_g = chi_g g for the four operations, (4, 2, 2)."""
    chi_x, chi_y = parity
    return np.array([1.0, chi_x, chi_y, chi_x * chi_y])[:, None, None] * OPERATIONS


def fold(rows: Float[Array, "2T 2N"], symmetry: QuarterSymmetry,
         parity: tuple[float, float]) -> Float[Array, "2T 2T"]:
    """The quarter rows of an operator, acting on densities of the given parity through their quarter
    values: sum_g A[i, g(j)] c_g."""
    count = symmetry.quarter.shape[0]
    blocks = rows.reshape(count, 2, -1, 2)
    folded = sum(jnp.einsum("iajb,bc->iajc", blocks[:, :, symmetry.images[g], :], jnp.asarray(c))
                 for g, c in enumerate(_images(parity)))
    return folded.reshape(2 * count, 2 * count)


def unfold(quarter_values: Float[Array, "T 2"], symmetry: QuarterSymmetry,
           parity: tuple[float, float], node_count: int) -> Float[Array, "N 2"]:
    """Values at every node of a density of the given parity from its quarter values."""
    full = jnp.zeros((node_count, 2))
    for g, c in enumerate(_images(parity)):
        full = full.at[symmetry.images[g]].set(quarter_values @ jnp.asarray(c).T)
    return full
