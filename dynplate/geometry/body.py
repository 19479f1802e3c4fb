"""Surfaces of bodies: a shape's material profile placed on its centerline."""

from .centerline import Centerline, place_on_centerline, straight_centerline
from .panels import Surface, surface_from_points
from .shapes import BodyShape


def body_surface(shape: BodyShape, centerline: Centerline = straight_centerline) -> Surface:
    """The surface of ``shape`` with its slender region on ``centerline`` (jit-able in the centerline)."""
    points = place_on_centerline(
        shape.material_s, shape.material_eta, shape.slender_half_length, centerline
    )
    return surface_from_points(points)


def rigid_surface(shape: BodyShape) -> Surface:
    """The undeformed surface of ``shape`` (straight centerline)."""
    return body_surface(shape)
