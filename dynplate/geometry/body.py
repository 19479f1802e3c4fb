"""The undeformed surface of a shape: its material profile (s, eta) is the body-frame position.

Bent bodies (slender region on a bent centerline, rigid edge pieces) are built by
:func:`dynplate.elastic.deformation.deformed_surface`.
"""

import jax.numpy as jnp

from dynplate.geometry.panels import Surface, surface_from_points
from dynplate.geometry.shapes import BodyShape
from dynplate.runtime.program_cache import persistent_jit


@persistent_jit
def _surface_of_profile(material_s, material_eta) -> Surface:
    return surface_from_points(jnp.stack([material_s, material_eta], axis=-1))


def rigid_surface(shape: BodyShape) -> Surface:
    """The undeformed surface of ``shape`` (straight centerline x0(s) = (s, 0)); one compiled program
    per panel layout rather than an eager operation per step."""
    return _surface_of_profile(jnp.asarray(shape.material_s), jnp.asarray(shape.material_eta))
