"""Helper for tests that read a stresslet off the BIM's far field: the disturbance velocity
-S[f] + D[u] at points off the surface (the exterior representation of dynplate.stokes.solve's
integral equation, u the fluid's velocity on the surface; a rigid motion's double layer vanishes
outside), by the panels' own quadrature (exact to rounding far away), and the cos 2theta and
sin 2theta modes of r u_r, which tend to -(S_xx - S_yy) / (4 pi) and -S_xy / (2 pi)."""

import jax.numpy as jnp
import numpy as np

from dynplate.stokes.kernels import double_layer_kernel, single_layer_kernel


def disturbance(surface, traction, surface_velocity, points):
    x, n, w = np.asarray(surface.nodes), np.asarray(surface.node_normals), np.asarray(surface.node_weights)
    r = x[None] - points[:, None]
    single = np.asarray(single_layer_kernel(jnp.asarray(r)))
    double = np.asarray(double_layer_kernel(jnp.asarray(r), jnp.asarray(np.broadcast_to(n, r.shape))))
    return -np.einsum("pnij,nj,n->pi", single, traction, w) + np.einsum("pnij,nj,n->pi", double, surface_velocity, w)


def far_field_modes(surface, traction, surface_velocity, radius, count=64):
    """The cos 2theta and sin 2theta modes of r u_r on the circle of ``radius``."""
    theta = np.arange(count) * 2 * np.pi / count
    direction = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    radial = radius * np.sum(disturbance(surface, traction, surface_velocity, radius * direction) * direction, 1)
    return np.array([2 * np.mean(radial * np.cos(2 * theta)), 2 * np.mean(radial * np.sin(2 * theta))])


def extrapolated_modes(surface, traction, surface_velocity, radii=(50.0, 100.0, 200.0)):
    """The modes at three doubling radii, and their two Richardson steps (errors r^-2, r^-4)."""
    modes = [far_field_modes(surface, traction, surface_velocity, r) for r in radii]
    once = [(4 * fine - coarse) / 3 for coarse, fine in zip(modes, modes[1:])]
    return modes, (16 * once[1] - once[0]) / 15
