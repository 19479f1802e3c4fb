"""A flexible platelet's body as a smooth function of its aspect ratio a/b on a fixed panel layout: what
a flexible result's derivative in a/b differentiates (:mod:`dynplate.sensitivity.equilibrium`).

At fixed half-length a the thickness is b/a = 1/(a/b), and graphene's corner radius xi/a (the edge
pieces) scales with it; the slender region is |s| <= L = 1 - xi/a. The surface nodes move with a/b on the
panels of the platelet's own a/b (:func:`~dynplate.geometry.shapes.material_profile`), and the beam grid,
made of the bottom face's panels (:mod:`dynplate.elastic.beam_grid`), moves with them: its nodes,
quadrature weights, cumulative-integral and derivative matrices and half thickness are rebuilt here in
jax.numpy from the traced profile (its node pairings and index arrays do not change). At the a/b the
layout was made for, the body equals :func:`~dynplate.coupled.coupling.flexible_body`'s to rounding
(tested). Derivatives are the discretised result's, on the grid it is computed on.
"""

from dataclasses import replace

import equinox as eqx
import jax.numpy as jnp

from dynplate.coupled.coupling import FlexibleBody
from dynplate.elastic.beam_grid import BeamGrid, panel_geometry
from dynplate.geometry.shapes import ProfileLayout, material_profile


def grid_on_profile(grid: BeamGrid, material_s, material_eta, corner_radius) -> BeamGrid:
    """``grid`` with its geometry rebuilt from the (traced) profile (material_s, material_eta) and
    corner radius xi/a; the grid's panels are the bottom face's, in the order of its nodes."""
    flat_s, flat_eta = material_s.reshape(-1), material_eta.reshape(-1)
    s = flat_s[grid.bottom_nodes]
    weights, cumulative, derivative = panel_geometry(s, grid.nodes_per_panel, jnp)
    return replace(
        grid,
        s=s,
        weights=weights,
        cumulative=cumulative,
        derivative=derivative,
        half_thickness=jnp.abs(flat_eta[grid.bottom_nodes]),
        slender_half_length=1.0 - corner_radius,
        corner_radius=corner_radius,
    )


def body_at_aspect_ratio(body: FlexibleBody, layout: ProfileLayout, aspect_ratio) -> FlexibleBody:
    """``body`` (made for its shape's a/b on ``layout``) at the traced ``aspect_ratio``: its profile and
    beam grid moved to that a/b (inside a traced function: the arrays and lengths are then traced)."""
    material_s, material_eta = material_profile(layout, aspect_ratio)
    corner_radius = body.shape.corner_radius * body.shape.aspect_ratio / aspect_ratio  # xi/a ~ b/a
    shape = eqx.tree_at(lambda sh: (sh.material_s, sh.material_eta), body.shape, (material_s, material_eta))
    return eqx.tree_at(
        lambda b: (b.shape, b.grid),
        body,
        (shape, grid_on_profile(body.grid, material_s, material_eta, corner_radius)),
    )
