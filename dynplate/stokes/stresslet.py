"""The stresslet of a body in Stokes flow from its surface traction and velocity (2D, per unit depth;
eta = 1):

    S_ij = closed integral of [ (x_i f_j + x_j f_i) / 2 - (u_i n_j + u_j n_i) ] dl,

f = sigma . n the traction on the body (n outward), u the fluid's velocity on the surface: the slip
velocity u_sl = lambda (f . t) t plus the surface's own motion. The motion's part is the body's strain
rate integrated over its area: zero for a rigid motion (its gradient is antisymmetric) and for the
dynamic shape mode's inextensible bending (each cross-section moves rigidly, symmetric about its
centreline point, so the fibres at +-n stretch and shrink alike), kept for any other. S is the
coefficient of the disturbance's far field, u_r -> -(x . S . x) / (2 pi r^3), for a force- and
torque-free body (tested with the BIM velocity, rigid and deforming).
"""

import jax.numpy as jnp


def body_stresslet(surface, traction, slip_length, body_velocity=None):
    """S (2, 2) of the traction (N, 2) on ``surface``, in the surface's frame (module docstring). The
    fluid's velocity on the surface is the slip's plus ``body_velocity`` (N, 2), the surface's own
    motion where it is not rigid (a deforming body; None: rigid, its part integrates to zero)."""
    x, n = surface.nodes, surface.node_normals
    t = surface.tangent.reshape(-1, 2)
    w = surface.weights.reshape(-1)
    moment = jnp.einsum("n,ni,nj->ij", w, x, traction)
    surface_velocity = slip_length * jnp.sum(traction * t, axis=1)[:, None] * t
    if body_velocity is not None:
        surface_velocity = surface_velocity + body_velocity
    velocity = jnp.einsum("n,ni,nj->ij", w, surface_velocity, n)
    return 0.5 * (moment + moment.T) - (velocity + velocity.T)
