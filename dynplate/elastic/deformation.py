"""Deformed bodies: the centerline rebuilt from theta (paper Eq. 1) and the surface placed on it.

theta is carried at the beam nodes (:mod:`dynplate.elastic.beam_grid`) on the left half s in (-L, 0); it is even,
theta(-s) = theta(s), with theta(0) = 0, and the centerline x0 = (s0, n0) is odd with x0(0) = 0:

    x0(s) = -int_s^0 (cos theta, -sin theta) ds'.

Surface points follow CONVENTIONS.md: x0(s) + eta n(s) on the slender region, n = (sin theta, cos theta),
and a rigid continuation of the end frame over the edge regions.
"""

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from dynplate.elastic.beam_grid import BeamGrid
from dynplate.geometry.panels import Surface, surface_from_points
from dynplate.geometry.shapes import BodyShape


def centerline(grid: BeamGrid, theta: Float[Array, " M"]) -> Float[Array, "M 2"]:
    """x0 at the beam nodes from theta (spectral cumulative integration from s = 0)."""
    tangent = jnp.stack([jnp.cos(theta), -jnp.sin(theta)], axis=-1)
    total = jnp.asarray(grid.weights) @ tangent
    return -(total[None, :] - jnp.asarray(grid.cumulative) @ tangent)


def end_state(grid: BeamGrid, theta: Float[Array, " M"]) -> tuple[Float[Array, " 2"], Float[Array, ""]]:
    """x0(-L) and theta(-L)."""
    tangent = jnp.stack([jnp.cos(theta), -jnp.sin(theta)], axis=-1)
    x0_end = -(jnp.asarray(grid.weights) @ tangent)
    theta_end = jnp.asarray(grid.left_end) @ theta
    return x0_end, theta_end


def deflection(grid: BeamGrid, theta: Float[Array, " M"]) -> Float[Array, ""]:
    """n0(-1) = n0(-L) + (xi/a) sin theta(-L), the maximum deflection the paper reports."""
    x0_end, theta_end = end_state(grid, theta)
    return x0_end[1] + grid.corner_radius * jnp.sin(theta_end)


def deflection_of(grid: BeamGrid, theta: np.ndarray) -> float:
    """:func:`deflection` of a shape at hand, in numpy (eager JAX would compile, then dispatch, a
    program per operation: 0.18 s the first time, 1 ms a call after; this takes microseconds)."""
    theta = np.asarray(theta, dtype=float)
    return float(
        np.asarray(grid.weights) @ np.sin(theta) + grid.corner_radius * np.sin(np.asarray(grid.left_end) @ theta)
    )


def deformed_surface(shape: BodyShape, grid: BeamGrid, theta: Float[Array, " M"]) -> Surface:
    """The surface of ``shape`` bent to the centerline given by ``theta`` (jit-able in theta)."""
    s = jnp.asarray(shape.material_s.ravel())
    eta = jnp.asarray(shape.material_eta.ravel())
    x0_nodes = centerline(grid, theta)
    x0_end, theta_end = end_state(grid, theta)
    length = grid.slender_half_length

    # Every surface node: its anchor on the centerline, the tangent angle there and the offset along s.
    side = jnp.sign(s)
    anchor = jnp.tile(side[:, None], (1, 2)) * -x0_end[None, :]  # edge nodes: x0(+-L) = -+ x0(-L)
    angle = jnp.full_like(s, theta_end)
    beyond = s - side * length
    face = jnp.asarray(grid.face_nodes)
    face_sign = jnp.asarray(grid.face_sign)
    anchor = anchor.at[face].set(-face_sign[:, None] * x0_nodes[grid.face_beam_index])
    angle = angle.at[face].set(theta[grid.face_beam_index])
    beyond = beyond.at[face].set(0.0)

    tangent = jnp.stack([jnp.cos(angle), -jnp.sin(angle)], axis=-1)
    normal = jnp.stack([jnp.sin(angle), jnp.cos(angle)], axis=-1)
    points = anchor + beyond[:, None] * tangent + eta[:, None] * normal
    return surface_from_points(points.reshape(shape.material_s.shape + (2,)))
