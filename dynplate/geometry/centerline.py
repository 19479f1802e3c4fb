"""From material coordinates (s, eta) to body-frame positions, given the centerline.

CONVENTIONS.md (paper Eq. 1): the centerline x0(s) = (s0, n0) has tangent (cos theta, -sin theta) and
normal n(s) = (sin theta, cos theta), theta the clockwise tangent angle with theta(0) = 0. A surface point
of the slender region |s| <= L is x0(s) + eta n(s). The edge regions L < |s| <= 1 are rigid: they continue
the end frame at s = +-L, x = x0(+-L) + (s -+ L) t(+-L) + eta n(+-L), so that the centerline runs on as a
straight segment along the end tangent.

A centerline is any callable ``centerline(s) -> (x0, theta)`` on |s| <= L, vectorised over ``s``;
:func:`straight_centerline` is the undeformed one.
"""

from collections.abc import Callable

import jax.numpy as jnp
from jaxtyping import Array, Float

Centerline = Callable[[Float[Array, "..."]], tuple[Float[Array, "... 2"], Float[Array, "..."]]]


def straight_centerline(s: Float[Array, "..."]) -> tuple[Float[Array, "... 2"], Float[Array, "..."]]:
    """The undeformed centerline x0(s) = (s, 0), theta = 0."""
    s = jnp.asarray(s)
    return jnp.stack([s, jnp.zeros_like(s)], axis=-1), jnp.zeros_like(s)


def place_on_centerline(
    material_s: Float[Array, "..."],
    material_eta: Float[Array, "..."],
    slender_half_length: float,
    centerline: Centerline = straight_centerline,
) -> Float[Array, "... 2"]:
    """Body-frame positions of material points (s, eta), slender region bent, edge regions rigid."""
    s = jnp.asarray(material_s)
    eta = jnp.asarray(material_eta)
    anchor_s = jnp.clip(s, -slender_half_length, slender_half_length)
    x0, theta = centerline(anchor_s)
    tangent = jnp.stack([jnp.cos(theta), -jnp.sin(theta)], axis=-1)
    normal = jnp.stack([jnp.sin(theta), jnp.cos(theta)], axis=-1)
    return x0 + (s - anchor_s)[..., None] * tangent + eta[..., None] * normal
