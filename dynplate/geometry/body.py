"""The undeformed surface of a shape: its material profile (s, eta) is the body-frame position.

Bent bodies (slender region on a bent centerline, rigid edge pieces) are built by
:func:`dynplate.deformation.deformed_surface`.
"""

import jax.numpy as jnp

from .panels import Surface, surface_from_points
from .shapes import BodyShape


def rigid_surface(shape: BodyShape) -> Surface:
    """The undeformed surface of ``shape`` (straight centerline x0(s) = (s, 0))."""
    return surface_from_points(jnp.stack([jnp.asarray(shape.material_s), jnp.asarray(shape.material_eta)],
                                         axis=-1))
