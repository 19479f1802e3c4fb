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

    A pytree (final class): the arrays and the four lengths are its leaves, so compiled functions of a
    shape are keyed on the panel layout, not on a/b or the object's identity (one program serves every
    a/b of a layout).
    """

    name: str = eqx.field(static=True)
    aspect_ratio: float
    layers: int = eqx.field(static=True)
    half_thickness: float
    corner_radius: float
    slender_half_length: float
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


def graded_breakpoints(length, scale, panels: int):
    """Distances 0 = d_0 < ... < d_panels = length from an edge, graded geometrically toward it.

    d_k = scale ((1 + length/scale)^(k/panels) - 1): near the edge a panel is as long as about
    (distance + scale) ln(1 + length/scale) / panels, so the panels resolve the edge boundary layer of
    width ~ scale and every panel shrinks like 1/panels under refinement (``length`` and ``scale`` may
    be traced).
    """
    fraction = np.arange(panels + 1) / panels
    return scale * ((1.0 + length / scale) ** fraction - 1.0)


def refine_toward_ends(breakpoints, levels: int, xp=np):
    """Split the first and last interval geometrically (ratio 1/2, ``levels`` times) toward the ends.

    The ends of a graphene profile segment are joints where the curvature jumps (face to corner arc);
    there the slip traction is not smooth, and dyadic panels restore fast convergence.
    """
    if levels == 0:
        return breakpoints
    if breakpoints.shape[0] == 2:  # one interval: halve it first so that the two ends refine apart
        breakpoints = xp.stack([breakpoints[0], 0.5 * (breakpoints[0] + breakpoints[1]), breakpoints[1]])
    halves = 0.5 ** np.arange(levels, 0, -1)
    first = breakpoints[0] + (breakpoints[1] - breakpoints[0]) * halves
    last = breakpoints[-1] - (breakpoints[-1] - breakpoints[-2]) * halves[::-1]
    return xp.concatenate([breakpoints[:1], first, breakpoints[1:-1], last, breakpoints[-1:]])


@dataclass(frozen=True)
class _Segment:
    """One smooth piece of the profile: (s, eta) as a function of a parameter on given breakpoints."""

    breakpoints: object
    s_of: object
    eta_of: object
    in_edge_region: bool

    def nodes(self, reference_nodes: np.ndarray, xp=np) -> tuple:
        left, right = self.breakpoints[:-1, None], self.breakpoints[1:, None]
        u = 0.5 * (left + right) + 0.5 * (right - left) * reference_nodes[None, :]
        return self.s_of(u), self.eta_of(u), np.full(u.shape[0], self.in_edge_region)


def _arc(center_s, center_eta, radius, start, stop, panels: int, joint_levels: int, xp=np) -> _Segment:
    return _Segment(
        refine_toward_ends(xp.linspace(start, stop, panels + 1), joint_levels, xp),
        lambda u: center_s + radius * xp.cos(u),
        lambda u: center_eta + radius * xp.sin(u),
        True,
    )


def _profile(segments: list[_Segment], order: int, xp=np) -> tuple:
    """(material_s, material_eta, in_edge_region) of the segments' panels, ``order`` nodes each."""
    reference_nodes, _ = gauss_legendre(order)
    parts = [segment.nodes(reference_nodes, xp) for segment in segments]
    return (
        xp.concatenate([p[0] for p in parts]),
        xp.concatenate([p[1] for p in parts]),
        np.concatenate([p[2] for p in parts]),
    )


@dataclass(frozen=True)
class _GrapheneLayout:
    """The panel counts of a graphene profile that the breakpoints do not fix: the edge's arcs and (n > 1)
    its flat end face, chosen for the aspect ratio the platelet has (static under differentiation)."""

    arc_panels: int
    face_panels: int


def _graphene_dimensions(aspect_ratio, layers: int, corner_radius_angstrom: float) -> tuple:
    """(b, xi, L) in units of a: half-thickness, corner radius and slender half-length."""
    b = 1.0 / aspect_ratio
    b_angstrom = (layers - 1) * INTERLAYER_DISTANCE_ANGSTROM / 2 + corner_radius_angstrom
    xi = b * corner_radius_angstrom / b_angstrom
    return b, xi, 1.0 - xi


def _graphene_layout(aspect_ratio: float, layers: int, corner_radius_angstrom: float, resolution: int):
    b, xi, length = _graphene_dimensions(aspect_ratio, layers, corner_radius_angstrom)
    first_panel = float(graded_breakpoints(length, b, resolution)[1])

    # Edge panels about as long as the first face panel (a little longer: the traction there is smooth).
    def count(arc_length: float) -> int:
        return max(1, ceil(arc_length / (1.5 * first_panel)))

    if layers == 1:
        return _GrapheneLayout(2 * count(pi * xi / 2), 0)
    return _GrapheneLayout(count(pi * xi / 2), count(2 * (b - xi)))


def _graphene_segments(
    aspect_ratio, layers: int, corner_radius_angstrom: float, resolution: int, joint_levels: int, layout, xp=np
) -> list[_Segment]:
    b, xi, length = _graphene_dimensions(aspect_ratio, layers, corner_radius_angstrom)
    face = graded_breakpoints(length, b, resolution)
    # Breakpoints of a whole face from s = -L to L, mirror-symmetric about s = 0.
    whole_face = refine_toward_ends(xp.concatenate([-length + face, (length - face[::-1])[1:]]), joint_levels, xp)
    bottom = _Segment(whole_face, lambda u: u, lambda u: xp.full_like(u, -b), False)
    top = _Segment(whole_face, lambda u: -u, lambda u: xp.full_like(u, b), False)
    if layers == 1:
        right = [_arc(length, 0.0, xi, -pi / 2, pi / 2, layout.arc_panels, joint_levels, xp)]
        left = [_arc(-length, 0.0, xi, pi / 2, 3 * pi / 2, layout.arc_panels, joint_levels, xp)]
        return [bottom, *right, top, *left]
    quarter, flat = layout.arc_panels, b - xi

    def end_face(side: float) -> _Segment:
        return _Segment(
            refine_toward_ends(xp.linspace(-flat, flat, layout.face_panels + 1), joint_levels, xp),
            lambda u: xp.full_like(u, side),
            lambda u: side * u,
            True,
        )

    right = [
        _arc(length, -flat, xi, -pi / 2, 0.0, quarter, joint_levels, xp),
        end_face(1.0),
        _arc(length, flat, xi, 0.0, pi / 2, quarter, joint_levels, xp),
    ]
    left = [
        _arc(-length, flat, xi, pi / 2, pi, quarter, joint_levels, xp),
        end_face(-1.0),
        _arc(-length, -flat, xi, pi, 3 * pi / 2, quarter, joint_levels, xp),
    ]
    return [bottom, *right, top, *left]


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
    layout = _graphene_layout(aspect_ratio, layers, corner_radius_angstrom, resolution)
    segments = _graphene_segments(aspect_ratio, layers, corner_radius_angstrom, resolution, joint_levels, layout)
    _, xi, length = _graphene_dimensions(aspect_ratio, layers, corner_radius_angstrom)
    return _body_shape("graphene", aspect_ratio, layers, xi, length, _profile(segments, nodes_per_panel))


def _ellipse_segment(aspect_ratio, resolution: int, circle: bool, xp=np) -> _Segment:
    if circle:
        quadrant = np.linspace(0.0, pi / 2, resolution + 1)
    else:
        quadrant = graded_breakpoints(pi / 2, 1.0 / aspect_ratio, resolution)
    tips_to_sides = xp.concatenate([quadrant, (pi - quadrant[::-1])[1:]])
    angles = xp.concatenate([tips_to_sides - pi, tips_to_sides[1:]])  # from -pi to pi, anticlockwise
    return _Segment(angles, lambda u: xp.cos(u), lambda u: xp.sin(u) / aspect_ratio, False)


def ellipse(aspect_ratio: float, *, resolution: int, nodes_per_panel: int) -> BodyShape:
    """Ellipse with semi-axes 1 (along s) and 1/r, r = ``aspect_ratio`` >= 1 (r = 1: the circle).

    Parametrised by the angle t (s = cos t, eta = sin t / r); each quadrant has ``resolution`` panels
    graded in t toward the tips, where the radius of curvature 1/r^2 is smallest (equal panels for the
    circle).
    """
    circle = aspect_ratio == 1.0
    segment = _ellipse_segment(aspect_ratio, resolution, circle)
    name = "circle" if circle else "ellipse"
    return _body_shape(name, aspect_ratio, 1, 0.0, 1.0, _profile([segment], nodes_per_panel))


def _body_shape(name, aspect_ratio, layers, corner_radius, slender_half_length, profile) -> BodyShape:
    material_s, material_eta, in_edge_region = profile
    return BodyShape(
        name=name,
        aspect_ratio=aspect_ratio,
        layers=layers,
        half_thickness=1.0 / aspect_ratio,
        corner_radius=corner_radius,
        slender_half_length=slender_half_length,
        material_s=material_s,
        material_eta=material_eta,
        in_edge_region=in_edge_region,
    )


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


@dataclass(frozen=True)
class ProfileLayout:
    """What fixes a profile's panels apart from a/b (hashable: a static argument of compiled code):
    the shape, graphene's layers and corner radius, the discretisation and graphene's edge panel counts
    (chosen for one a/b, :func:`profile_layout`)."""

    shape: str
    layers: int
    corner_radius_angstrom: float
    discretization: Discretization
    edge: _GrapheneLayout | None


def profile_layout(platelet: Platelet, discretization: Discretization) -> ProfileLayout:
    """The layout of ``platelet``'s profile at its own a/b."""
    if platelet.shape == "circle":
        raise ValueError("the circle has no aspect ratio to differentiate in")
    edge = None
    if platelet.shape == "graphene":
        edge = _graphene_layout(
            platelet.aspect_ratio, platelet.layers, platelet.corner_radius_angstrom, discretization.resolution
        )
    return ProfileLayout(platelet.shape, platelet.layers, platelet.corner_radius_angstrom, discretization, edge)


def material_profile(layout: ProfileLayout, aspect_ratio):
    """(material_s, material_eta), each (P, p), of the profile at the aspect ratio ``aspect_ratio`` (a
    traced scalar: jax.numpy throughout) on a fixed panel ``layout``: the nodes as a smooth function of
    a/b, what the derivative of a result in a/b differentiates (:mod:`dynplate.sensitivity`). At the
    a/b the layout was made for it is :func:`build_shape`'s profile to rounding."""
    import jax.numpy as jnp

    grid = layout.discretization
    if layout.shape == "graphene":
        segments = _graphene_segments(
            aspect_ratio,
            layout.layers,
            layout.corner_radius_angstrom,
            grid.resolution,
            grid.joint_levels,
            layout.edge,
            jnp,
        )
    else:
        segments = [_ellipse_segment(aspect_ratio, grid.resolution, False, jnp)]
    material_s, material_eta, _ = _profile(segments, grid.nodes_per_panel, jnp)
    return material_s, material_eta
