"""Hydrodynamic loads on the beam from the BIM traction (paper Eqs. 6-8), for any shape, deformed
included.

At each beam node s (left half, s in (-L, 0)) with faces x+- = x0 +- h n:

    g(s)       = f(s,+h) J+ + f(s,-h) J-,          J+- = 1 +- h theta'(s)
    Delta g(s) = f(s,+h) J+ - f(s,-h) J-,
    g_n = g . n,  g_s = g . t,                    t = (cos theta, -sin theta), n = (sin theta, cos theta)
    q   = h (Delta g_n0 sin theta - Delta g_s0 cos theta)        (torque density, anticlockwise)

J+- = dl+-/ds converts force per surface length into force per centerline length (exactly 1 for a flat
body, as in the paper). The edge region s < -L gives F_E(-L) = int f dl and
T_E(-L) = int (x - x0(-L)) x f dl, with F_E,s = F_E . t(-L) and F_E,n = F_E . n(-L).
Components _s0, _n0 are body-frame (e_s0, e_n0) components.
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from dynplate.elastic.beam_grid import BeamGrid
from dynplate.elastic.deformation import centerline, end_state
from dynplate.geometry.panels import Surface


def _cross(a: Float[Array, "... 2"], b: Float[Array, "... 2"]) -> Float[Array, "..."]:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class Loads(eqx.Module):
    """Beam loads at the beam nodes (M,) and the left edge piece (final class).

    normal, tangential : g_n, g_s.   torque_density : q.   torque_density_slope : q'.
    torque_density_at_edge : q(-L).   edge_force_s, edge_force_n : F_E,s(-L), F_E,n(-L).
    edge_torque : T_E(-L) about x0(-L).
    """

    normal: Float[Array, " M"]
    tangential: Float[Array, " M"]
    torque_density: Float[Array, " M"]
    torque_density_slope: Float[Array, " M"]
    torque_density_at_edge: Float[Array, ""]
    edge_force_s: Float[Array, ""]
    edge_force_n: Float[Array, ""]
    edge_torque: Float[Array, ""]


def beam_loads(grid: BeamGrid, surface: Surface, traction: Float[Array, "N 2"], theta: Float[Array, " M"]) -> Loads:
    """Loads of Eqs. (6-8) on the body whose centerline is given by ``theta`` at the beam nodes."""
    h = jnp.asarray(grid.half_thickness)
    slope = jnp.asarray(grid.derivative) @ theta
    top = traction[grid.top_nodes] * (1.0 + h * slope)[:, None]
    bottom = traction[grid.bottom_nodes] * (1.0 - h * slope)[:, None]
    g = top + bottom
    delta = top - bottom
    tangent = jnp.stack([jnp.cos(theta), -jnp.sin(theta)], axis=-1)
    normal = jnp.stack([jnp.sin(theta), jnp.cos(theta)], axis=-1)
    q = h * (delta[:, 1] * jnp.sin(theta) - delta[:, 0] * jnp.cos(theta))

    x0_end, theta_end = end_state(grid, theta)
    edge = grid.left_edge_nodes
    weights = surface.node_weights[edge][:, None]
    edge_force = jnp.sum(weights * traction[edge], axis=0)
    lever = surface.nodes[edge] - x0_end[None, :]
    edge_torque = jnp.sum(surface.node_weights[edge] * _cross(lever, traction[edge]))
    end_tangent = jnp.stack([jnp.cos(theta_end), -jnp.sin(theta_end)])
    end_normal = jnp.stack([jnp.sin(theta_end), jnp.cos(theta_end)])
    return Loads(
        normal=jnp.sum(g * normal, axis=-1),
        tangential=jnp.sum(g * tangent, axis=-1),
        torque_density=q,
        torque_density_slope=jnp.asarray(grid.derivative) @ q,
        torque_density_at_edge=jnp.asarray(grid.left_end) @ q,
        edge_force_s=edge_force @ end_tangent,
        edge_force_n=edge_force @ end_normal,
        edge_torque=edge_torque,
    )


def half_body_fluid_load(grid: BeamGrid, loads: Loads, theta: Float[Array, " M"]):
    """Total fluid force (2,) and torque about the centre on the left half body (slender half and edge
    piece), with the load components placed on the shape ``theta``."""
    x0 = centerline(grid, theta)
    x0_end, theta_end = end_state(grid, theta)
    tangent = jnp.stack([jnp.cos(theta), -jnp.sin(theta)], axis=-1)
    normal = jnp.stack([jnp.sin(theta), jnp.cos(theta)], axis=-1)
    g = loads.tangential[:, None] * tangent + loads.normal[:, None] * normal
    edge_force = loads.edge_force_s * jnp.stack(
        [jnp.cos(theta_end), -jnp.sin(theta_end)]
    ) + loads.edge_force_n * jnp.stack([jnp.sin(theta_end), jnp.cos(theta_end)])
    weights = jnp.asarray(grid.weights)
    force = weights @ g + edge_force
    torque = weights @ (loads.torque_density + _cross(x0, g)) + loads.edge_torque + _cross(x0_end, edge_force)
    return force, torque
