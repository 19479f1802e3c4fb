"""Platelet shapes (graphene n-layer, ellipse, circle) as panelled profiles, and their surfaces."""

from dynplate.geometry.body import rigid_surface as rigid_surface
from dynplate.geometry.panels import Surface as Surface
from dynplate.geometry.panels import surface_from_points as surface_from_points
from dynplate.geometry.shapes import BodyShape as BodyShape
from dynplate.geometry.shapes import build_shape as build_shape
from dynplate.geometry.shapes import ellipse as ellipse
from dynplate.geometry.shapes import graphene as graphene
