"""Discrete surface: panels of Gauss-Legendre nodes, with tangents, normals and quadrature weights.

Everything is derived from the node positions alone (``points``, shape (P, p, 2), panels in
anticlockwise order): on each panel the position is the degree p-1 polynomial through its nodes in the
reference parameter t in [-1, 1], so the same code serves undeformed and deformed bodies. Arrays are
node-major, (P, p, ...) or flattened to (N, ...) with N = P p (CONVENTIONS.md, STYLE.md rule 6).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from dynplate.numerics.legendre import coefficients_matrix, gauss_legendre, legendre_derivatives


class Surface(eqx.Module):
    """A closed curve discretised on panels (final class).

    Attributes
    ----------
    points : (P, p, 2) node positions, body frame.
    coefficients : (P, p, 2) Legendre coefficients of the position on each panel.
    tangent : (P, p, 2) unit tangent (anticlockwise).
    normal : (P, p, 2) unit outward normal (tangent turned clockwise).
    weights : (P, p) arclength quadrature weights (Gauss weight x |dx/dt|).
    """

    points: Float[Array, "P p 2"]
    coefficients: Float[Array, "P p 2"]
    tangent: Float[Array, "P p 2"]
    normal: Float[Array, "P p 2"]
    weights: Float[Array, "P p"]

    @property
    def nodes(self) -> Float[Array, "N 2"]:
        return self.points.reshape(-1, 2)

    @property
    def node_normals(self) -> Float[Array, "N 2"]:
        return self.normal.reshape(-1, 2)

    @property
    def node_tangents(self) -> Float[Array, "N 2"]:
        return self.tangent.reshape(-1, 2)

    @property
    def node_weights(self) -> Float[Array, " N"]:
        return self.weights.reshape(-1)

    @property
    def panel_lengths(self) -> Float[Array, " P"]:
        return self.weights.sum(axis=1)


def surface_from_points(points: Float[Array, "P p 2"]) -> Surface:
    """Build a :class:`Surface` from node positions (jit-able)."""
    order = points.shape[1]
    nodes, gauss_weights = gauss_legendre(order)
    coefficients = jnp.einsum("mk,Pkd->Pmd", coefficients_matrix(order), points)
    _, first, _ = legendre_derivatives(jnp.asarray(nodes), order)
    velocity = jnp.einsum("km,Pmd->Pkd", first, coefficients)
    speed = jnp.linalg.norm(velocity, axis=-1)
    tangent = velocity / speed[..., None]
    normal = jnp.stack([tangent[..., 1], -tangent[..., 0]], axis=-1)
    return Surface(points, coefficients, tangent, normal, jnp.asarray(gauss_weights) * speed)


def enclosed_area(surface: Surface) -> Float[Array, ""]:
    """The area the closed surface encloses, 1/2 closed integral of x . n dl."""
    return 0.5 * jnp.sum(surface.node_weights * jnp.sum(surface.nodes * surface.node_normals, axis=1))


def panel_index_of_nodes(panel_count: int, order: int) -> np.ndarray:
    """(N,) panel number of each flattened node."""
    return np.repeat(np.arange(panel_count), order)
