"""The beam grid: the Gauss nodes of the BIM face panels on the left half of the slender region.

The Euler-Bernoulli beam is solved on the same panels as the boundary integrals (spectral elements on
[-L, 0], graded toward the edge like the BIM panels), so the loads need no interpolation and every
quantity is a piecewise polynomial: cumulative integrals, derivatives and end values are exact for
polynomials of degree < nodes_per_panel. The right half follows by symmetry (theta even, x0 odd).

:class:`BeamGrid` also records, for every surface node, which beam node it sits on: face nodes by |s|
(with the sign of s for the odd quantities), edge nodes of the left end.
"""

import equinox as eqx
import numpy as np

from dynplate.geometry.shapes import BodyShape
from dynplate.numerics.legendre import coefficients_matrix, gauss_legendre


class BeamGrid(eqx.Module):
    """The beam discretisation of one graphene shape (final class; a pytree of numpy arrays, so that
    compiled functions are keyed on its sizes, not on its identity).

    s : (M,) beam nodes on (-L, 0), ascending.
    weights : (M,) quadrature weights in s.
    cumulative : (M, M) c = cumulative @ f gives c_i = int_{-L}^{s_i} f ds.
    derivative : (M, M) f'(s_i) = derivative @ f (panel-wise).
    left_end, right_end : (M,) rows giving f(-L) and f(0) from the nodal values.
    bottom_nodes, top_nodes : (M,) surface-node indices of the faces at eta = -h and +h over each beam node.
    half_thickness : (M,) h at the beam nodes.
    face_beam_index, face_sign : (F,) for every face surface node (``face_nodes``), its beam node and sign(s).
    left_edge_nodes : surface-node indices of the edge region s < -L.
    nodes_per_panel : Gauss nodes per panel (the polynomial degree + 1 on each).
    """

    s: np.ndarray
    weights: np.ndarray
    cumulative: np.ndarray
    derivative: np.ndarray
    left_end: np.ndarray
    right_end: np.ndarray
    bottom_nodes: np.ndarray
    top_nodes: np.ndarray
    half_thickness: np.ndarray
    face_nodes: np.ndarray
    face_beam_index: np.ndarray
    face_sign: np.ndarray
    left_edge_nodes: np.ndarray
    slender_half_length: float
    corner_radius: float
    nodes_per_panel: int = eqx.field(static=True)

    @property
    def size(self) -> int:
        return self.s.size

    def interpolate(self, values: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The piecewise polynomial through ``values`` (M,) at this grid's nodes, evaluated at the
        points ``s`` in [-L, 0] (numpy): each point in the panel that holds it, by that panel's Lagrange
        interpolant (exact for polynomials of degree < nodes_per_panel on each panel). How a shape found
        on one grid starts the solve on another."""
        order = self.nodes_per_panel
        nodes = np.asarray(self.s).reshape(-1, order)
        last_node = gauss_legendre(order)[0][-1]
        centres = 0.5 * (nodes[:, 0] + nodes[:, -1])
        halves = 0.5 * (nodes[:, -1] - nodes[:, 0]) / last_node
        edges = np.append(centres - halves, centres[-1] + halves[-1])
        panel = np.clip(np.searchsorted(edges, s) - 1, 0, centres.size - 1)
        t = (np.asarray(s) - centres[panel]) / halves[panel]
        basis = np.polynomial.legendre.legvander(t, order - 1) @ coefficients_matrix(order)
        return np.einsum("ij,ij->i", basis, np.asarray(values).reshape(-1, order)[panel])


def reference_panel_operators(order: int):
    """Reference-panel matrices: cumulative integral from -1, derivative, values at -1 and +1 (numpy:
    eager JAX would compile a program per operation, 0.2 s per grid)."""
    legendre = np.polynomial.legendre
    nodes, weights = gauss_legendre(order)
    to_coefficients = coefficients_matrix(order)
    # column m of each: the Legendre series of P_m' and of int_{-1}^t P_m
    first = legendre.legvander(nodes, order - 2) @ legendre.legder(np.eye(order), axis=0)
    integrals = legendre.legvander(nodes, order) @ legendre.legint(np.eye(order), lbnd=-1.0, axis=0)
    ends = legendre.legvander(np.array([-1.0, 1.0]), order - 1)
    return (
        integrals @ to_coefficients,
        first @ to_coefficients,
        ends[0] @ to_coefficients,
        ends[1] @ to_coefficients,
        weights,
    )


def panel_geometry(s, order: int, xp=np):
    """(weights (M,), cumulative (M, M), derivative (M, M)) of the beam nodes ``s`` (M,), panel after
    panel of ``order`` Gauss nodes each, in ``xp`` (numpy for a grid built once; jax.numpy where the
    nodes are traced, :mod:`dynplate.sensitivity.flexible_geometry`)."""
    panels = s.reshape(-1, order)
    half = 0.5 * (panels[:, -1] - panels[:, 0]) / gauss_legendre(order)[0][-1]  # (P,)
    integrate, differentiate, _, _, reference_weights = reference_panel_operators(order)
    count = panels.shape[0]
    column_half = xp.repeat(half, order)
    # a panel's own block integrates within it; the rows after it take its whole integral
    cumulative = (
        xp.kron(xp.eye(count), integrate)
        + xp.kron(xp.tril(xp.ones((count, count)), -1), xp.ones((order, 1)) * reference_weights[None, :])
    ) * column_half[None, :]
    derivative = xp.kron(xp.eye(count), differentiate) / column_half[:, None]
    return column_half * xp.tile(xp.asarray(reference_weights), count), cumulative, derivative


def beam_grid(shape: BodyShape) -> BeamGrid:
    """Build the beam grid of a graphene-like ``shape`` (its slender faces must be mirror-symmetric)."""
    if shape.name != "graphene":
        raise ValueError(f"flexible bodies are graphene-like; shape {shape.name!r} has no slender region")
    order = shape.nodes_per_panel
    s_nodes, eta_nodes = shape.material_s, shape.material_eta
    face_panel = ~shape.in_edge_region
    left_bottom = [
        k for k in range(shape.panel_count) if face_panel[k] and eta_nodes[k, 0] < 0 and s_nodes[k].mean() < 0
    ]
    left_bottom.sort(key=lambda k: s_nodes[k, 0])
    _, _, left_row, right_row, _ = reference_panel_operators(order)

    count = len(left_bottom) * order
    weights, cumulative, derivative = panel_geometry(s_nodes[left_bottom].reshape(-1), order)
    left_end = np.zeros(count)
    left_end[:order] = left_row
    right_end = np.zeros(count)
    right_end[-order:] = right_row

    flat_s, flat_eta = s_nodes.ravel(), eta_nodes.ravel()
    node_index = np.arange(flat_s.size).reshape(s_nodes.shape)
    bottom_nodes = np.concatenate([node_index[k] for k in left_bottom])
    beam_s = flat_s[bottom_nodes]
    face = np.repeat(face_panel, order)
    face_nodes = np.flatnonzero(face)
    distance = np.abs(np.abs(flat_s[face_nodes])[:, None] + beam_s[None, :])  # |s| against -s_beam
    face_beam_index = np.argmin(distance, axis=1)
    if distance[np.arange(face_nodes.size), face_beam_index].max() > 1e-12:
        raise ValueError("face nodes are not mirror-symmetric; cannot pair them with the beam grid")
    face_sign = np.where(flat_s[face_nodes] > 0, 1.0, -1.0)
    top_left = face_nodes[(flat_eta[face_nodes] > 0) & (flat_s[face_nodes] < 0)]
    top_nodes = np.empty(count, dtype=int)
    top_nodes[face_beam_index[np.searchsorted(face_nodes, top_left)]] = top_left
    edge = np.flatnonzero(~face)
    return BeamGrid(
        s=beam_s,
        weights=weights,
        cumulative=cumulative,
        derivative=derivative,
        left_end=left_end,
        right_end=right_end,
        bottom_nodes=bottom_nodes,
        top_nodes=top_nodes,
        half_thickness=np.abs(flat_eta[bottom_nodes]),
        face_nodes=face_nodes,
        face_beam_index=face_beam_index,
        face_sign=face_sign,
        left_edge_nodes=edge[flat_s[edge] < 0],
        slender_half_length=shape.slender_half_length,
        corner_radius=shape.corner_radius,
        nodes_per_panel=order,
    )
