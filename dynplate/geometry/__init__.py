"""Platelet shapes (graphene n-layer, ellipse, circle) as panelled profiles, and their surfaces."""

from .body import rigid_surface as rigid_surface
from .panels import Surface as Surface
from .panels import surface_from_points as surface_from_points
from .shapes import BodyShape as BodyShape
from .shapes import build_shape as build_shape
from .shapes import ellipse as ellipse
from .shapes import graphene as graphene
