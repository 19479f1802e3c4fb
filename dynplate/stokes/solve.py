"""Paper Eq. (13) with Navier slip, force- and torque-free: traction, rotation rate and translation.

In the body frame, for every surface point x_i (paper Eq. 4 with u_D = U + Omega e_z x x):

    D[u_sl](x_i) - S[f](x_i) - u_sl(x_i)/2 - U - Omega e_z x x_i = -u_inf(x_i),
    u_sl = slip_length (I - n n) . f            (Navier slip, paper Eq. 3),
    int f dl = 0,   int x x f dl = 0             (force- and torque-free, paper Eq. 5).

Unknowns: the traction f (N, 2), the translation U (2) and Omega. The traction is defined up to
p0 n (a constant pressure: S[n] = 0 and the slip, force and torque ignore it, paper Sec. III A); the
gauge p0 = 0 is fixed by the rank-one deflation S -> S + n (w n)^T, whose unique solution has
int n . f dl = 0 (a Wielandt deflation, the preconditioning of Pozrikidis 2002 [49]). The translation
column and force rows keep the system well posed at every body size (no degenerate scale of the 2D
single layer); for a body with two mirror symmetries U = 0.

The resistance problem (Omega prescribed, torque wanted) drops the Omega column and the torque row.
``slip`` is a static switch: with ``slip=False`` the double layer never enters the matrix.
"""

import equinox as eqx
import jax.numpy as jnp
import jax.scipy.linalg as jsl
from jaxtyping import Array, Float

from ..geometry.panels import Surface
from .assembly import BoundaryOperators


def traction_operator(
    surface: Surface, operators: BoundaryOperators, slip_length: Float[Array, ""], *, slip: bool
) -> Float[Array, "2N 2N"]:
    """Matrix of f -> D[u_sl] - S[f] - u_sl/2 + n (w n . f) on the surface (gauge fixed)."""
    count = surface.nodes.shape[0]
    normal = surface.node_normals.reshape(-1)
    weighted_normal = (surface.node_normals * surface.node_weights[:, None]).reshape(-1)
    matrix = -operators.single_layer + jnp.outer(normal, weighted_normal)
    if slip:
        # (D - I/2) . diag(slip_length t t^T): the slip map is block diagonal, so contract per node.
        tangent = surface.node_tangents
        projector = slip_length * tangent[:, :, None] * tangent[:, None, :]  # (N, 2, 2)
        shifted = (operators.double_layer - 0.5 * jnp.eye(2 * count)).reshape(count, 2, count, 2)
        matrix = matrix + jnp.einsum("iajb,jbc->iajc", shifted, projector).reshape(2 * count, 2 * count)
    return matrix


def rigid_motion_columns(surface: Surface) -> Float[Array, "2N 3"]:
    """Velocities of unit translations e_x, e_y and unit rotation e_z x x at the nodes."""
    x, y = surface.nodes[:, 0], surface.nodes[:, 1]
    one, zero = jnp.ones_like(x), jnp.zeros_like(x)
    ex = jnp.stack([one, zero], axis=-1).reshape(-1)
    ey = jnp.stack([zero, one], axis=-1).reshape(-1)
    rotation = jnp.stack([-y, x], axis=-1).reshape(-1)
    return jnp.stack([ex, ey, rotation], axis=-1)


def force_torque_rows(surface: Surface) -> Float[Array, "3 2N"]:
    """Rows giving total force (x, y) and torque about the origin from a flattened traction."""
    w = surface.node_weights
    x, y = surface.nodes[:, 0], surface.nodes[:, 1]
    zero = jnp.zeros_like(w)
    fx = jnp.stack([w, zero], axis=-1).reshape(-1)
    fy = jnp.stack([zero, w], axis=-1).reshape(-1)
    torque = jnp.stack([-w * y, w * x], axis=-1).reshape(-1)
    return jnp.stack([fx, fy, torque])


def mobility_matrix(
    surface: Surface, operators: BoundaryOperators, slip_length: Float[Array, ""], *, slip: bool
) -> Float[Array, "2N+3 2N+3"]:
    """Full system for unknowns [f (2N), U (2), Omega]: node equations, force and torque rows."""
    top = jnp.concatenate(
        [traction_operator(surface, operators, slip_length, slip=slip), -rigid_motion_columns(surface)],
        axis=1,
    )
    bottom = jnp.concatenate([force_torque_rows(surface), jnp.zeros((3, 3))], axis=1)
    return jnp.concatenate([top, bottom], axis=0)


class Factorization(eqx.Module):
    """LU factors of a system matrix (final class): factor once, solve many right-hand sides."""

    lu: Float[Array, "M M"]
    pivots: Array

    def solve(self, rhs: Float[Array, "M ..."]) -> Float[Array, "M ..."]:
        return jsl.lu_solve((self.lu, self.pivots), rhs)


def factorize(matrix: Float[Array, "M M"]) -> Factorization:
    lu, pivots = jsl.lu_factor(matrix)
    return Factorization(lu, pivots)


def background_velocity(surface: Surface, velocity_gradient: Float[Array, "2 2"]) -> Float[Array, "N 2"]:
    """u_inf(x) = grad . x at the nodes, for a linear flow with velocity gradient (du_i/dx_j)."""
    return surface.nodes @ velocity_gradient.T


def shear_gradient_in_body_frame(phi: Float[Array, ""]) -> Float[Array, "2 2"]:
    """Velocity gradient of u_inf = y e_x seen in the frame of a body at angle phi: R^T E R."""
    c, s = jnp.cos(phi), jnp.sin(phi)
    rotation = jnp.array([[c, -s], [s, c]])
    shear = jnp.array([[0.0, 1.0], [0.0, 0.0]])
    return rotation.T @ shear @ rotation


class MobilitySolution(eqx.Module):
    """Traction (N, 2), translation velocity U (2) and rotation rate Omega of a free body."""

    traction: Float[Array, "N 2"]
    translation: Float[Array, " 2"]
    omega: Float[Array, ""]


def solve_mobility(
    surface: Surface, factorization: Factorization, velocity_gradient: Float[Array, "2 2"]
) -> MobilitySolution:
    """Free (force- and torque-free) body in the linear flow ``velocity_gradient`` (body frame)."""
    count = surface.nodes.shape[0]
    rhs = jnp.concatenate(
        [-background_velocity(surface, velocity_gradient).reshape(-1), jnp.zeros(3)]
    )
    z = factorization.solve(rhs)
    return MobilitySolution(z[: 2 * count].reshape(count, 2), z[2 * count : 2 * count + 2], z[-1])


def solve_resistance_torque(
    surface: Surface,
    operators: BoundaryOperators,
    slip_length: Float[Array, ""],
    omega: Float[Array, ""],
    *,
    slip: bool,
) -> tuple[Float[Array, ""], Float[Array, "N 2"]]:
    """Torque and traction on a body rotating at ``omega`` in quiescent fluid (force-free)."""
    count = surface.nodes.shape[0]
    matrix = mobility_matrix(surface, operators, slip_length, slip=slip)[:-1, :-1]
    rotation = rigid_motion_columns(surface)[:, 2]
    rhs = jnp.concatenate([omega * rotation, jnp.zeros(2)])
    z = jnp.linalg.solve(matrix, rhs)
    traction = z[: 2 * count]
    torque = force_torque_rows(surface)[2] @ traction
    return torque, traction.reshape(count, 2)
