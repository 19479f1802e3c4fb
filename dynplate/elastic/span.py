"""The whole deformable span as a smooth curve: the state of the dynamic shape mode.

The shape is the lab-frame tangent angle alpha(s) of the centreline over the whole slender region
s in [-L, L] (no half-turn symmetry imposed), a Chebyshev series in x = s / L,

    alpha(s) = sum_k c_k T_k(s / L),        k = 0 ... K - 1,

and the centreline x0(s) = int_0^s (cos alpha, sin alpha) ds' with x0(0) = 0 (the body's reference
point; a shape's motion does not depend on where it is in a linear flow, see
:mod:`dynplate.coupled.dynamic_shape`). The centreline cannot stretch: its length is exact by
construction. Each cross-section moves rigidly with its centreline point (surface point
x0(s) + eta n(s), n = e_z x t, t = (cos alpha, sin alpha)), and each edge piece |s| > L rigidly with
the end frame, as in :mod:`dynplate.elastic.deformation`. In the quasi-static convention the body frame
is the tangent at the centre: phi = alpha(0) and theta(s) = phi - alpha(s).

Bending energy (rigidity sigma-tilde = B): E = (B/2) int alpha'^2 ds = (B/2) c . G c with the exact
Gram matrix G_kl = (1/L) int T_k' T_l' dx. G annihilates c_0 (a rotation costs nothing).

Every map here is a fixed matrix built once in numpy (exact Chebyshev algebra): values at the
surface nodes, the centreline by Chebyshev interpolation and integration of the tangent at
``2 K + SPAN_OVERSAMPLING`` Gauss-Chebyshev points.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from dynplate.geometry.shapes import BodyShape
from dynplate.numerics.legendre import gauss_legendre

SPAN_OVERSAMPLING = 8
DEFAULT_SHAPE_MODES = 24


class Span(eqx.Module):
    """The Chebyshev description of a graphene shape's deformable span (final class; numpy leaves).

    node_angle : (N, K) c -> alpha at every surface node's anchor (s clipped to [-L, L]).
    node_centreline : (N, Q) tangent at the Chebyshev points -> x0 at every node's anchor.
    sample_angle : (Q, K) c -> alpha at the Q Gauss-Chebyshev points.
    beyond : (N,) signed distance past the end (edge nodes), 0 on the faces.
    eta : (N,) offset along the normal.
    gram : (K, K) the bending energy's Gram matrix G.
    centre : (K,) c -> alpha(0) = phi.
    ends : (2, K) c -> alpha(-L), alpha(L); end_centreline : (2, Q) -> x0(-L), x0(L).
    shape_of_points : (P, p) layout of the surface nodes.
    half_length : L; corner_radius : xi / a.
    """

    node_angle: np.ndarray
    node_centreline: np.ndarray
    sample_angle: np.ndarray
    beyond: np.ndarray
    eta: np.ndarray
    gram: np.ndarray
    centre: np.ndarray
    ends: np.ndarray
    end_centreline: np.ndarray
    panel_layout: tuple[int, int] = eqx.field(static=True)
    half_length: float = eqx.field(static=True)
    corner_radius: float = eqx.field(static=True)

    @property
    def modes(self) -> int:
        return self.gram.shape[0]

    def surface_points(self, c: Float[Array, " K"]) -> Float[Array, "P p 2"]:
        """Lab-frame surface nodes of the shape ``c``, centreline through the origin at s = 0."""
        tangent_samples = _unit(jnp.asarray(self.sample_angle) @ c)
        anchor = jnp.asarray(self.node_centreline) @ tangent_samples
        alpha = jnp.asarray(self.node_angle) @ c
        tangent, normal = _unit(alpha), _unit(alpha + 0.5 * jnp.pi)
        points = anchor + jnp.asarray(self.beyond)[:, None] * tangent + jnp.asarray(self.eta)[:, None] * normal
        return points.reshape(self.panel_layout + (2,))

    def centreline_ends(self, c: Float[Array, " K"]) -> Float[Array, "2 2"]:
        """x0(-L), x0(L)."""
        return jnp.asarray(self.end_centreline) @ _unit(jnp.asarray(self.sample_angle) @ c)

    def bending_energy(self, c: Float[Array, " K"], rigidity) -> Float[Array, ""]:
        return 0.5 * rigidity * c @ (jnp.asarray(self.gram) @ c)


def _unit(angle):
    return jnp.stack([jnp.cos(angle), jnp.sin(angle)], axis=-1)


def chebyshev_values(x: np.ndarray, modes: int) -> np.ndarray:
    """(len(x), modes) T_k(x)."""
    return np.polynomial.chebyshev.chebvander(np.asarray(x, dtype=float), modes - 1)


def chebyshev_coefficients(values_at, modes: int) -> np.ndarray:
    """Chebyshev coefficients (modes,) of the function ``values_at(x)`` on [-1, 1] (interpolation at
    ``modes`` Gauss-Chebyshev points)."""
    x = _gauss_chebyshev(modes)
    return np.linalg.solve(chebyshev_values(x, modes), values_at(x))


def _gauss_chebyshev(count: int) -> np.ndarray:
    return np.cos(np.pi * (np.arange(count) + 0.5) / count)[::-1]


def integration_matrix(x_out: np.ndarray, samples: int, half_length: float) -> np.ndarray:
    """(len(x_out), samples): values at the Gauss-Chebyshev points -> int_0^{x L} f ds at x_out."""
    x = _gauss_chebyshev(samples)
    to_coefficients = np.linalg.inv(chebyshev_values(x, samples))
    antiderivative = np.polynomial.chebyshev.chebint(np.eye(samples), lbnd=0.0, scl=half_length, axis=0)
    return np.polynomial.chebyshev.chebvander(x_out, samples) @ antiderivative @ to_coefficients


def gram_matrix(modes: int, half_length: float) -> np.ndarray:
    """G_kl = (1/L) int_{-1}^{1} T_k'(x) T_l'(x) dx, exact (Gauss-Legendre of degree > 2K)."""
    x, w = gauss_legendre(modes + 2)
    derivative = np.polynomial.chebyshev.chebval(x, np.polynomial.chebyshev.chebder(np.eye(modes), axis=0))
    return (derivative * w) @ derivative.T / half_length


class FaceCut(eqx.Module):
    """The faces paired across the span, for the internal force at a cut (final class; numpy leaves).

    bottom, top : (M,) surface-node indices of the two faces over the same s (the bottom face's Gauss
    nodes, ascending in s over [-L, L]); s : (M,) those arclengths; ds : (M,) their quadrature weights
    in s; cumulative : (M, M) f -> int_{-L}^{s_i} f ds (exact for a polynomial of degree < p on each
    panel); left_edge : the nodes of the edge piece s < -L.
    """

    bottom: np.ndarray
    top: np.ndarray
    s: np.ndarray
    ds: np.ndarray
    cumulative: np.ndarray
    left_edge: np.ndarray


def face_cut(shape: BodyShape) -> FaceCut:
    order = shape.nodes_per_panel
    s_nodes, eta_nodes = np.asarray(shape.material_s), np.asarray(shape.material_eta)
    face = ~np.asarray(shape.in_edge_region)
    bottom_panels = sorted(
        (k for k in range(shape.panel_count) if face[k] and eta_nodes[k, 0] < 0), key=lambda k: s_nodes[k, 0]
    )
    nodes, reference_weights = gauss_legendre(order)
    legendre = np.polynomial.legendre
    to_coefficients = np.linalg.inv(legendre.legvander(nodes, order - 1))
    integrate = legendre.legvander(nodes, order) @ legendre.legint(np.eye(order), lbnd=-1.0, axis=0) @ to_coefficients
    count = len(bottom_panels) * order
    cumulative, ds = np.zeros((count, count)), np.zeros(count)
    for j, k in enumerate(bottom_panels):
        half = 0.5 * (s_nodes[k, -1] - s_nodes[k, 0]) / nodes[-1]
        block = slice(j * order, (j + 1) * order)
        cumulative[block, block] = half * integrate
        cumulative[(j + 1) * order :, block] = half * reference_weights
        ds[block] = half * reference_weights
    index = np.arange(s_nodes.size).reshape(s_nodes.shape)
    bottom = np.concatenate([index[k] for k in bottom_panels])
    flat_s, flat_eta = s_nodes.ravel(), eta_nodes.ravel()
    top_candidates = np.flatnonzero(np.repeat(face, order) & (flat_eta > 0))
    distance = np.abs(flat_s[top_candidates][None, :] - flat_s[bottom][:, None])
    top = top_candidates[np.argmin(distance, axis=1)]
    if distance.min(axis=1).max() > 1e-12:
        raise ValueError("the faces' nodes do not pair across the span")
    edge = np.flatnonzero(~np.repeat(face, order))
    return FaceCut(bottom, top, flat_s[bottom], ds, cumulative, edge[flat_s[edge] < 0])


def build_span(shape: BodyShape, modes: int = DEFAULT_SHAPE_MODES) -> Span:
    """The span of a graphene-like ``shape`` with ``modes`` Chebyshev modes of alpha."""
    if shape.name != "graphene":
        raise ValueError(f"flexible bodies are graphene-like; shape {shape.name!r} has no slender region")
    length = shape.slender_half_length
    s = np.asarray(shape.material_s, dtype=float).ravel()
    x_anchor = np.clip(s / length, -1.0, 1.0)
    samples = 2 * modes + SPAN_OVERSAMPLING
    return Span(
        node_angle=chebyshev_values(x_anchor, modes),
        node_centreline=integration_matrix(x_anchor, samples, length),
        sample_angle=chebyshev_values(_gauss_chebyshev(samples), modes),
        beyond=s - length * x_anchor,
        eta=np.asarray(shape.material_eta, dtype=float).ravel(),
        gram=gram_matrix(modes, length),
        centre=chebyshev_values(np.array([0.0]), modes)[0],
        ends=chebyshev_values(np.array([-1.0, 1.0]), modes),
        end_centreline=integration_matrix(np.array([-1.0, 1.0]), samples, length),
        panel_layout=tuple(shape.material_s.shape),
        half_length=length,
        corner_radius=shape.corner_radius,
    )
