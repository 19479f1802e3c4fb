"""Platelet cross-sections as panels in material coordinates (s, eta).

A body is described, as in the paper (Sec. II A, Fig. 1), by its centerline x0(s), s in [-1, 1], and the
signed distance eta normal to it: the surface point is x0(s) + eta n(s) in the slender region |s| <= L
and a rigid continuation of the end frame in the edge regions L < |s| <= 1 (see
:mod:`dynplate.geometry.centerline`). This module only lays out the closed profile curve in (s, eta),
split into panels graded toward the edges, with ``nodes_per_panel`` Gauss-Legendre nodes each.

The profile is traversed anticlockwise (bottom face left to right, right edge, top face right to left,
left edge), so the outward normal is the tangent turned clockwise. Lengths are in units of the
half-length a.

Shapes (CONVENTIONS.md):
- graphene, n layers: half-thickness b(n) = (n - 1) d_gg / 2 + xi; for n = 1 semicircular ends of
  radius xi; for n > 1 a flat end face of half-length b - xi between two quarter circles of radius xi.
  Slender region |s| <= L = 1 - xi/a.
- ellipse with semi-axes 1 and 1/r (no edge region: L = 1).
- circle of radius 1 (the ellipse with r = 1).
"""

from dataclasses import dataclass
from math import ceil, pi

import equinox as eqx
import numpy as np

from dynplate.core.limits import INTERLAYER_DISTANCE_ANGSTROM
from dynplate.core.platelet import Discretization, Platelet
from dynplate.numerics.legendre import gauss_legendre


class BodyShape(eqx.Module):
    """A closed platelet profile split into panels, in material coordinates.

    Attributes
    ----------
    name : shape name, one of ``SHAPES``.
    aspect_ratio : a/b.
    layers : number of graphene layers n (1 for the ellipse and circle).
    half_thickness : b/a.
    corner_radius : xi/a (graphene), 0 otherwise.
    slender_half_length : L = 1 - xi/a; the edge regions are L < |s| <= 1.
    material_s, material_eta : (P, p) arrays, (s, eta) at the Gauss nodes of each panel.
    in_edge_region : (P,) bool, panel lies in an edge region |s| > L.

    A pytree (final class): the arrays are its leaves, so compiled functions of a shape are keyed on
    the panel layout and the scalars, not on the object's identity.
    """

    name: str = eqx.field(static=True)
    aspect_ratio: float = eqx.field(static=True)
    layers: int = eqx.field(static=True)
    half_thickness: float = eqx.field(static=True)
    corner_radius: float = eqx.field(static=True)
    slender_half_length: float = eqx.field(static=True)
    material_s: np.ndarray
    material_eta: np.ndarray
    in_edge_region: np.ndarray

    @property
    def panel_count(self) -> int:
        return self.material_s.shape[0]

    @property
    def nodes_per_panel(self) -> int:
        return self.material_s.shape[1]

    @property
    def node_count(self) -> int:
        return self.material_s.size


def graded_breakpoints(length: float, scale: float, panels: int) -> np.ndarray:
    """Distances 0 = d_0 < ... < d_panels = length from an edge, graded geometrically toward it.

    d_k = scale ((1 + length/scale)^(k/panels) - 1): near the edge a panel is as long as about
    (distance + scale) ln(1 + length/scale) / panels, so the panels resolve the edge boundary layer of
    width ~ scale and every panel shrinks like 1/panels under refinement.
    """
    fraction = np.arange(panels + 1) / panels
    return scale * ((1.0 + length / scale) ** fraction - 1.0)


def refine_toward_ends(breakpoints: np.ndarray, levels: int) -> np.ndarray:
    """Split the first and last interval geometrically (ratio 1/2, ``levels`` times) toward the ends.

    The ends of a graphene profile segment are joints where the curvature jumps (face to corner arc);
    there the slip traction is not smooth, and dyadic panels restore fast convergence.
    """
    if levels == 0:
        return breakpoints
    if breakpoints.size == 2:  # one interval: halve it first so that the two ends refine apart
        breakpoints = np.array([breakpoints[0], breakpoints.mean(), breakpoints[1]])
    halves = 0.5 ** np.arange(levels, 0, -1)
    first = breakpoints[0] + (breakpoints[1] - breakpoints[0]) * halves
    last = breakpoints[-1] - (breakpoints[-1] - breakpoints[-2]) * halves[::-1]
    return np.concatenate([breakpoints[:1], first, breakpoints[1:-1], last, breakpoints[-1:]])


def _panel_nodes(breakpoints: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Parameter values (P, p) of the Gauss nodes on consecutive intervals [u_k, u_{k+1}]."""
    left, right = breakpoints[:-1, None], breakpoints[1:, None]
    return 0.5 * (left + right) + 0.5 * (right - left) * nodes[None, :]


@dataclass(frozen=True)
class _Segment:
    """One smooth piece of the profile: (s, eta) as a function of a parameter on given breakpoints."""

    breakpoints: np.ndarray
    s_of: object
    eta_of: object
    in_edge_region: bool

    def nodes(self, reference_nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = _panel_nodes(self.breakpoints, reference_nodes)
        flags = np.full(u.shape[0], self.in_edge_region)
        return self.s_of(u), self.eta_of(u), flags


def _arc(center_s: float, center_eta: float, radius: float, start: float, stop: float, panels: int, joint_levels: int):
    return _Segment(
        refine_toward_ends(np.linspace(start, stop, panels + 1), joint_levels),
        lambda u: center_s + radius * np.cos(u),
        lambda u: center_eta + radius * np.sin(u),
        True,
    )


def _assemble(name, aspect_ratio, layers, corner_radius, slender_half_length, segments, order):
    reference_nodes, _ = gauss_legendre(order)
    parts = [segment.nodes(reference_nodes) for segment in segments]
    return BodyShape(
        name=name,
        aspect_ratio=aspect_ratio,
        layers=layers,
        half_thickness=1.0 / aspect_ratio,
        corner_radius=corner_radius,
        slender_half_length=slender_half_length,
        material_s=np.concatenate([p[0] for p in parts]),
        material_eta=np.concatenate([p[1] for p in parts]),
        in_edge_region=np.concatenate([p[2] for p in parts]),
    )


def graphene(
    aspect_ratio: float,
    *,
    layers: int,
    corner_radius_angstrom: float,
    resolution: int,
    nodes_per_panel: int,
    joint_levels: int,
) -> BodyShape:
    """Graphene-like n-layer platelet (paper Fig. 1b) with half-length 1 and half-thickness 1/A.

    Parameters (validated by :class:`~dynplate.core.platelet.Platelet` and
    :class:`~dynplate.core.platelet.Discretization`; use :func:`build_shape`)
    ----------
    aspect_ratio : a/b.
    layers : number of layers n.
    corner_radius_angstrom : xi in Angstrom, [1.8, 2.5] in the paper; fixes xi/b together with n.
    resolution : panels on each half of each flat face (graded toward the edge); the edges get panels
        of matching size.
    nodes_per_panel : Gauss-Legendre nodes per panel.
    joint_levels : dyadic refinements of the panels at each joint where the curvature jumps.
    """
    xi_angstrom, order = corner_radius_angstrom, nodes_per_panel
    b = 1.0 / aspect_ratio
    b_angstrom = (layers - 1) * INTERLAYER_DISTANCE_ANGSTROM / 2 + xi_angstrom
    xi = b * xi_angstrom / b_angstrom
    length = 1.0 - xi
    face = graded_breakpoints(length, b, resolution)
    first_panel = face[1]

    # Edge panels about as long as the first face panel (a little longer: the traction there is smooth).
    def count(arc_length: float) -> int:
        return max(1, ceil(arc_length / (1.5 * first_panel)))

    # Breakpoints of a whole face from s = -L to L, mirror-symmetric about s = 0.
    whole_face = refine_toward_ends(np.concatenate([-length + face, (length - face[::-1])[1:]]), joint_levels)
    bottom = _Segment(whole_face, lambda u: u, lambda u: np.full_like(u, -b), False)
    top = _Segment(whole_face, lambda u: -u, lambda u: np.full_like(u, b), False)

    if layers == 1:
        arc_panels = 2 * count(pi * xi / 2)
        right = [_arc(length, 0.0, xi, -pi / 2, pi / 2, arc_panels, joint_levels)]
        left = [_arc(-length, 0.0, xi, pi / 2, 3 * pi / 2, arc_panels, joint_levels)]
    else:
        quarter = count(pi * xi / 2)
        flat = b - xi
        face_panels = count(2 * flat)
        right = [
            _arc(length, -flat, xi, -pi / 2, 0.0, quarter, joint_levels),
            _Segment(
                refine_toward_ends(np.linspace(-flat, flat, face_panels + 1), joint_levels),
                lambda u: np.full_like(u, 1.0),
                lambda u: u,
                True,
            ),
            _arc(length, flat, xi, 0.0, pi / 2, quarter, joint_levels),
        ]
        left = [
            _arc(-length, flat, xi, pi / 2, pi, quarter, joint_levels),
            _Segment(
                refine_toward_ends(np.linspace(-flat, flat, face_panels + 1), joint_levels),
                lambda u: np.full_like(u, -1.0),
                lambda u: -u,
                True,
            ),
            _arc(-length, -flat, xi, pi, 3 * pi / 2, quarter, joint_levels),
        ]
    segments = [bottom, *right, top, *left]
    return _assemble("graphene", aspect_ratio, layers, xi, length, segments, order)


def ellipse(aspect_ratio: float, *, resolution: int, nodes_per_panel: int) -> BodyShape:
    """Ellipse with semi-axes 1 (along s) and 1/r, r = ``aspect_ratio`` >= 1 (r = 1: the circle).

    Parametrised by the angle t (s = cos t, eta = sin t / r); each quadrant has ``resolution`` panels
    graded in t toward the tips, where the radius of curvature 1/r^2 is smallest (equal panels for the
    circle).
    """
    r, order = aspect_ratio, nodes_per_panel
    if r == 1.0:
        quadrant = np.linspace(0.0, pi / 2, resolution + 1)
    else:
        quadrant = graded_breakpoints(pi / 2, 1.0 / r, resolution)
    tips_to_sides = np.concatenate([quadrant, (pi - quadrant[::-1])[1:]])
    angles = np.concatenate([tips_to_sides - pi, tips_to_sides[1:]])  # from -pi to pi, anticlockwise
    segment = _Segment(angles, lambda u: np.cos(u), lambda u: np.sin(u) / r, False)
    name = "circle" if r == 1.0 else "ellipse"
    return _assemble(name, r, 1, 0.0, 1.0, [segment], order)


def build_shape(platelet: Platelet, discretization: Discretization = Discretization()) -> BodyShape:
    """The panelled profile of ``platelet`` (validated on its construction)."""
    if platelet.shape == "graphene":
        return graphene(
            platelet.aspect_ratio,
            layers=platelet.layers,
            corner_radius_angstrom=platelet.corner_radius_angstrom,
            resolution=discretization.resolution,
            nodes_per_panel=discretization.nodes_per_panel,
            joint_levels=discretization.joint_levels,
        )
    return ellipse(
        platelet.aspect_ratio, resolution=discretization.resolution, nodes_per_panel=discretization.nodes_per_panel
    )
