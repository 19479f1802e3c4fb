"""Platelet shapes (graphene n-layer, ellipse, circle), their placement on a centerline, and panels."""

from .centerline import place_on_centerline as place_on_centerline
from .centerline import straight_centerline as straight_centerline
from .body import rigid_surface as rigid_surface
from .panels import Surface as Surface
from .panels import surface_from_points as surface_from_points
from .shapes import SHAPES as SHAPES
from .shapes import BodyShape as BodyShape
from .shapes import build_shape as build_shape
from .shapes import circle as circle
from .shapes import ellipse as ellipse
from .shapes import graphene as graphene

