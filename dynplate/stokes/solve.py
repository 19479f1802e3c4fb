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

For a doubly symmetric body the same equations fold onto one quarter (:mod:`dynplate.stokes.symmetry`):
:func:`fold_systems` gives the odd system (the E1 response, which carries Omega, affine in the slip
length so that dOmega/d(slip) comes from the same factors) and the even one (the E2 response).
"""

import equinox as eqx
import jax.numpy as jnp
import jax.scipy.linalg as jsl
from jaxtyping import Array, Float

from dynplate.geometry.panels import Surface
from dynplate.stokes.assembly import BoundaryOperators
from dynplate.stokes.symmetry import EVEN, INVARIANT, ODD, NodeSymmetry, fold, unfold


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


def flow_weights_in_body_frame(weights: Float[Array, " 3"], phi: Float[Array, ""]) -> Float[Array, " 3"]:
    """The lab-frame flow ``weights`` (w, e1, e2) on the unit flows W, E1, E2
    (:mod:`dynplate.core.flow`) seen from a body at angle phi: R^T G R = w W + (e1 cos 2phi - e2 sin 2phi)
    E1 + (e1 sin 2phi + e2 cos 2phi) E2 (the rotation W is unchanged, the strain turns by -2 phi)."""
    c, s = jnp.cos(2.0 * phi), jnp.sin(2.0 * phi)
    w, e1, e2 = weights[0], weights[1], weights[2]
    return jnp.stack([w * jnp.ones_like(phi), e1 * c - e2 * s, e1 * s + e2 * c])


def gradient_in_body_frame(weights: Float[Array, " 3"], phi: Float[Array, ""]) -> Float[Array, "2 2"]:
    """Velocity gradient R^T G R of the linear flow with lab-frame ``weights`` in the frame of a body at
    angle phi."""
    w, e1, e2 = flow_weights_in_body_frame(weights, phi)
    return jnp.array([[0.5 * e2, 0.5 * (w + e1)], [0.5 * (e1 - w), -0.5 * e2]])


class MobilitySolution(eqx.Module):
    """Traction (N, 2), translation velocity U (2) and rotation rate Omega of a free body."""

    traction: Float[Array, "N 2"]
    translation: Float[Array, " 2"]
    omega: Float[Array, ""]


def mobility_rhs(surface: Surface, velocity_gradient: Float[Array, "2 2"]) -> Float[Array, " 2N+3"]:
    """Right-hand side of :func:`mobility_matrix` for the linear flow ``velocity_gradient``."""
    return jnp.concatenate([-background_velocity(surface, velocity_gradient).reshape(-1), jnp.zeros(3)])


def solve_mobility(
    surface: Surface, factorization: Factorization, velocity_gradient: Float[Array, "2 2"]
) -> MobilitySolution:
    """Free (force- and torque-free) body in the linear flow ``velocity_gradient`` (body frame)."""
    count = surface.nodes.shape[0]
    z = factorization.solve(mobility_rhs(surface, velocity_gradient))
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


# Folded systems of a doubly symmetric body (dynplate.stokes.symmetry): unknowns on the quarter only.


def _slip_part(double: Float[Array, "2T 2T"], tangents: Float[Array, "T 2"]) -> Float[Array, "2T 2T"]:
    """(D - I/2) . diag(t t^T): the slip term per unit slip length (the slip map is block diagonal)."""
    count = tangents.shape[0]
    shifted = (double - 0.5 * jnp.eye(2 * count)).reshape(count, 2, count, 2)
    projector = tangents[:, :, None] * tangents[:, None, :]
    return jnp.einsum("iajb,jbc->iajc", shifted, projector).reshape(2 * count, 2 * count)


class OddSystem(eqx.Module):
    """The free body's odd (E1) system folded onto the quarter, affine in the slip length (final
    class): ``base + slip_length * slip``, unknowns [f on the quarter (2T), Omega]; the folded integral
    equation at the quarter's nodes and zero torque (U and the pressure null space are absent in the
    odd class). It carries all of Omega(phi) + 1/2."""

    base: Float[Array, "2T+1 2T+1"]
    slip: Float[Array, "2T+1 2T+1"]

    def at(self, slip_length: Float[Array, ""]) -> Float[Array, "2T+1 2T+1"]:
        return self.base + slip_length * self.slip


class FoldedSystems(eqx.Module):
    """The free body's folded systems, affine in the slip length (final class):

    odd : the :class:`OddSystem` (the E1 response, which carries Omega).
    even_base + slip_length even_slip : unknowns f on the quarter (no Omega, no U), gauge fixed by the
        folded deflection 4 n_i (w n)_j^T, which keeps int n . f = 0 as in the full system.
    """

    odd: OddSystem
    even_base: Float[Array, "2T 2T"]
    even_slip: Float[Array, "2T 2T"]


def odd_system(
    surface: Surface, symmetry: NodeSymmetry, single: Float[Array, "2T 2T"], double: Float[Array, "2T 2T"] | None
) -> OddSystem:
    """The odd system from the folded (ODD) single and double layers of the region (``double`` None:
    no slip)."""
    quarter = symmetry.region
    x, y = surface.nodes[quarter, 0], surface.nodes[quarter, 1]
    w = surface.node_weights[quarter]
    rotation = jnp.stack([-y, x], axis=-1).reshape(-1, 1)
    torque = jnp.stack([-w * y, w * x], axis=-1).reshape(1, -1)
    top = jnp.concatenate([-single, -rotation], axis=1)
    base = jnp.concatenate([top, jnp.concatenate([torque, jnp.zeros((1, 1))], axis=1)], axis=0)
    slip_part = jnp.zeros_like(base)
    if double is not None:
        slip_part = slip_part.at[:-1, :-1].set(_slip_part(double, surface.node_tangents[quarter]))
    return OddSystem(base, slip_part)


def fold_odd_system(surface: Surface, symmetry: NodeSymmetry, operators: BoundaryOperators, *, slip: bool) -> OddSystem:
    """Fold the quarter rows ``operators`` into the odd system alone (what Omega(0) and a root in the
    slip length need)."""
    return odd_system(
        surface,
        symmetry,
        fold(operators.single_layer, symmetry, ODD),
        fold(operators.double_layer, symmetry, ODD) if slip else None,
    )


def fold_systems(
    surface: Surface, symmetry: NodeSymmetry, operators: BoundaryOperators, *, slip: bool
) -> FoldedSystems:
    """Fold the quarter rows ``operators`` once; each slip length then costs a sum and an LU."""
    quarter = symmetry.region
    w = surface.node_weights[quarter]
    normal = surface.node_normals[quarter].reshape(-1)
    weighted = (surface.node_normals[quarter] * w[:, None]).reshape(-1)
    even_base = -fold(operators.single_layer, symmetry, EVEN) + 4.0 * jnp.outer(normal, weighted)
    even_slip = jnp.zeros_like(even_base)
    if slip:
        even_slip = _slip_part(fold(operators.double_layer, symmetry, EVEN), surface.node_tangents[quarter])
    return FoldedSystems(fold_odd_system(surface, symmetry, operators, slip=slip), even_base, even_slip)


class SymmetricFactorization(eqx.Module):
    """LU factors of the odd and even systems at one slip length, and the odd system's derivative in
    the slip length (final class)."""

    odd: Factorization
    even: Factorization
    odd_slip_derivative: Float[Array, "2T+1 2T+1"]


class OddResponse(eqx.Module):
    """The free body in the unit flow E1: Omega_E1 (= B/2), its derivative in the slip length, and the
    traction on the quarter."""

    omega: Float[Array, ""]
    omega_slip_derivative: Float[Array, ""]
    traction: Float[Array, "T 2"]


def _strain_velocity(points: Float[Array, "T 2"], flow: Float[Array, "2 2"]) -> Float[Array, "T 2"]:
    return points @ flow.T


def odd_rhs(surface: Surface, symmetry: NodeSymmetry) -> Float[Array, " 2T+1"]:
    """Right-hand side of the odd system: the unit flow E1 = [[0, 1/2], [1/2, 0]] on the quarter."""
    flow = jnp.array([[0.0, 0.5], [0.5, 0.0]])
    return jnp.concatenate([-_strain_velocity(surface.nodes[symmetry.region], flow).reshape(-1), jnp.zeros(1)])


def solve_odd(
    surface: Surface, symmetry: NodeSymmetry, odd: Factorization, slip_derivative: Float[Array, "2T+1 2T+1"]
) -> OddResponse:
    """Solve the odd system (factors ``odd``, derivative A1 in the slip length) for the unit flow
    E1; dz/d(slip) = -A^-1 A1 z from the same LU factors."""
    z = odd.solve(odd_rhs(surface, symmetry))
    dz = -odd.solve(slip_derivative @ z)
    return OddResponse(z[-1], dz[-1], z[:-1].reshape(-1, 2))


def solve_even(surface: Surface, symmetry: NodeSymmetry, factorization: SymmetricFactorization) -> Float[Array, "T 2"]:
    """Traction on the quarter for the unit flow E2 = [[1/2, 0], [0, -1/2]] (Omega = 0, U = 0)."""
    flow = jnp.array([[0.5, 0.0], [0.0, -0.5]])
    rhs = -_strain_velocity(surface.nodes[symmetry.region], flow).reshape(-1)
    return factorization.even.solve(rhs).reshape(-1, 2)


def solve_odd_resistance(
    surface: Surface, symmetry: NodeSymmetry, odd: OddSystem, slip_length: Float[Array, ""]
) -> tuple[Float[Array, ""], Float[Array, "T 2"]]:
    """Torque and traction (on the quarter ``symmetry.region``) of the body rotating at unit rate in
    quiescent fluid (the rotation is odd: folded onto the odd system ``odd``)."""
    matrix = odd.at(slip_length)[:-1, :-1]
    quarter = symmetry.region
    x, y = surface.nodes[quarter, 0], surface.nodes[quarter, 1]
    traction = jnp.linalg.solve(matrix, jnp.stack([-y, x], axis=-1).reshape(-1)).reshape(-1, 2)
    w = surface.node_weights[quarter]
    return 4.0 * jnp.sum(w * (x * traction[:, 1] - y * traction[:, 0])), traction


# A body symmetric under the half turn x -> -x (a bent quasi-static platelet in shear): every linear
# flow, the rotation and the traction keep that symmetry (f(-x) = -f(x)), so the system folds onto the
# left half (INVARIANT characters of the POINT group). U = 0 and the force rows vanish; the pressure
# null space p0 n has the symmetry too, so the gauge stays (the deflection folds to 2 n_i (w n)_j^T).


def half_mobility_matrix(
    surface: Surface, symmetry: NodeSymmetry, operators: BoundaryOperators, slip_length: Float[Array, ""], *, slip: bool
) -> Float[Array, "2T+1 2T+1"]:
    """The free body's system folded onto the half ``symmetry.region``: unknowns [f on the half (2T),
    Omega]; rows: the integral equation at the half's nodes and zero torque."""
    region = symmetry.region
    x, y = surface.nodes[region, 0], surface.nodes[region, 1]
    w = surface.node_weights[region]
    normal = surface.node_normals[region].reshape(-1)
    weighted = (surface.node_normals[region] * w[:, None]).reshape(-1)
    operator = -fold(operators.single_layer, symmetry, INVARIANT) + 2.0 * jnp.outer(normal, weighted)
    if slip:
        operator = operator + slip_length * _slip_part(
            fold(operators.double_layer, symmetry, INVARIANT), surface.node_tangents[region]
        )
    rotation = jnp.stack([-y, x], axis=-1).reshape(-1, 1)
    torque = jnp.stack([-w * y, w * x], axis=-1).reshape(1, -1)
    top = jnp.concatenate([operator, -rotation], axis=1)
    return jnp.concatenate([top, jnp.concatenate([torque, jnp.zeros((1, 1))], axis=1)], axis=0)


def half_mobility_rhs(
    surface: Surface, symmetry: NodeSymmetry, velocity_gradient: Float[Array, "2 2"]
) -> Float[Array, " 2T+1"]:
    """Right-hand side of :func:`half_mobility_matrix` for the linear flow ``velocity_gradient``."""
    points = surface.nodes[symmetry.region]
    return jnp.concatenate([-(points @ velocity_gradient.T).reshape(-1), jnp.zeros(1)])


def solve_half_mobility(
    surface: Surface, symmetry: NodeSymmetry, factorization: Factorization, velocity_gradient: Float[Array, "2 2"]
) -> MobilitySolution:
    """The free body in a linear flow from the half system; the traction is returned at every node."""
    z = factorization.solve(half_mobility_rhs(surface, symmetry, velocity_gradient))
    traction = unfold(z[:-1].reshape(-1, 2), symmetry, INVARIANT, surface.nodes.shape[0])
    return MobilitySolution(traction, jnp.zeros(2), z[-1])
