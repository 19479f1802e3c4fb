"""The right-hand side dphi/dt = Omega(phi) of a platelet's orientation: pure and jit-able.

Rigid body. In the body frame the system matrix of paper Eq. (13) does not depend on phi: only the
background shear does, and it decomposes exactly as

    R(phi)^T E R(phi) = W + cos(2 phi) E1 + sin(2 phi) E2,
    W = [[0, 1/2], [-1/2, 0]],  E1 = [[0, 1/2], [1/2, 0]],  E2 = [[1/2, 0], [0, -1/2]],

(E = [[0, 1], [0, 0]] the shear u = y e_x). Stokes flow is linear, so the matrix is factored once and
solved for the three unit flows W, E1, E2 (:func:`rigid_field`); every right-hand-side evaluation then
returns the BIM solution at phi as the same combination of the three responses, exact to rounding and
O(1) per evaluation. A test checks it against a direct solve at the same phi.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .coupling import coupled_step
from .geometry.panels import Surface
from .stokes.solve import Factorization, solve_mobility

UNIT_FLOWS = jnp.array([
    [[0.0, 0.5], [-0.5, 0.0]],  # W: rotation with the vorticity of u = y e_x
    [[0.0, 0.5], [0.5, 0.0]],  # E1: strain along the body's diagonals
    [[0.5, 0.0], [0.0, -0.5]],  # E2: strain along the body's axes
])


class RigidField(eqx.Module):
    """Responses of a rigid free body to the unit flows W, E1, E2 (final class).

    omega_responses : (3,) Omega for each unit flow.
    traction_responses : (3, N, 2) surface traction for each unit flow.
    """

    omega_responses: Float[Array, " 3"]
    traction_responses: Float[Array, "3 N 2"]


def rigid_field(surface: Surface, factorization: Factorization) -> RigidField:
    """Solve the factored free-body system once for each unit flow."""
    solutions = [solve_mobility(surface, factorization, flow) for flow in UNIT_FLOWS]
    return RigidField(jnp.stack([s.omega for s in solutions]), jnp.stack([s.traction for s in solutions]))


def _shear_weights(phi: Float[Array, ""]) -> Float[Array, " 3"]:
    return jnp.stack([jnp.ones_like(phi), jnp.cos(2.0 * phi), jnp.sin(2.0 * phi)])


def rigid_rhs(t: Float[Array, ""], phi: Float[Array, ""], field: RigidField) -> Float[Array, ""]:
    """dphi/dt = Omega(phi) for a rigid platelet in u = y e_x; ``t`` is unused (steady flow)."""
    del t
    return field.omega_responses @ _shear_weights(phi)


def rigid_traction(phi: Float[Array, ""], field: RigidField) -> Float[Array, "N 2"]:
    """Surface traction (N, 2), body frame, of the free rigid body at orientation phi."""
    return jnp.einsum("k,kna->na", _shear_weights(phi), field.traction_responses)


class FlexibleState(eqx.Module):
    """Integrator state of a flexible platelet: orientation phi and the quasi-static shape theta at the
    beam nodes (:mod:`dynplate.beam_grid`)."""

    phi: Float[Array, ""]
    theta: Float[Array, " M"]


def _equilibrium(shape, grid, model, slip, state: FlexibleState, slip_length, rigidity, max_iterations,
                 tolerance):
    """Quasi-static shape theta* at state.phi by fixed-point iteration from the carried shape.

    Returns (theta*, Omega, found, mapping) with mapping(theta, phi) the coupled map.
    """
    def mapping(theta, phi):
        return coupled_step(shape, grid, model, slip, theta, phi, slip_length, rigidity)

    def iterate(carry):
        theta, _, k, _, _ = carry
        new, omega, beam_ok = mapping(theta, state.phi)
        return new, omega, k + 1, jnp.max(jnp.abs(new - theta)), beam_ok

    def unfinished(carry):
        theta, _, k, change, _ = carry
        return (k < max_iterations) & (change > tolerance * (1.0 + jnp.max(jnp.abs(theta))))

    start = (state.theta, jnp.asarray(0.0), jnp.asarray(0), jnp.asarray(jnp.inf), jnp.asarray(True))
    theta_star, omega, _, change, beam_ok = jax.lax.while_loop(unfinished, iterate, start)
    found = (beam_ok & (change <= tolerance * (1.0 + jnp.max(jnp.abs(theta_star))))
             & jnp.isfinite(omega))
    return theta_star, omega, found, mapping


def make_flexible_omega(shape, grid, model, *, slip: bool, max_iterations: int = 40,
                        tolerance: float = 1e-11):
    """Omega(phi) at the quasi-static shape, (t, FlexibleState, args) -> Omega (NaN if none): what
    events and saved output need, without the shape sensitivity of :func:`make_flexible_rhs`."""

    def omega(t, state: FlexibleState, args):
        del t
        _, value, found, _ = _equilibrium(shape, grid, model, slip, state, *args, max_iterations,
                                          tolerance)
        return jnp.where(found, value, jnp.nan)

    return omega


def make_flexible_rhs(shape, grid, model, *, slip: bool, max_iterations: int = 40,
                      tolerance: float = 1e-11, sensitivity_tolerance: float = 1e-7):
    """Right-hand side of a flexible platelet, (t, FlexibleState, (slip_length, rigidity)) -> rates.

    Each evaluation performs the BIM/beam equilibrium at the current phi, starting from the carried
    shape (fixed-point iteration of :func:`dynplate.coupling.coupled_step`), and returns
    dphi/dt = Omega(phi, theta*) and dtheta/dt = (dtheta*/dphi) Omega. The shape's sensitivity comes from
    implicit differentiation of the fixed point theta* = G(theta*, phi):
    (I - dG/dtheta) v = dG/dphi, solved by the Neumann iteration v <- (dG/dtheta) v + dG/dphi with
    forward-mode derivatives (JVPs) of G; it converges because the quasi-static map contracts (the
    same condition under which the equilibrium iteration converges), to ``sensitivity_tolerance``
    (relative; the shape rate only steers the carried shape, which every evaluation re-equilibrates,
    so it need not be as tight as ``tolerance``). Where no equilibrium is found the
    rates are NaN, which makes diffrax reject the step and retry it smaller (paper Step 4).
    """

    def rhs(t, state: FlexibleState, args):
        del t
        theta_star, omega, found, mapping = _equilibrium(shape, grid, model, slip, state, *args,
                                                         max_iterations, tolerance)
        _, along_phi = jax.jvp(lambda phi: mapping(theta_star, phi)[0], (state.phi,),
                               (jnp.ones_like(state.phi),))

        def neumann(carry):
            v, k, _ = carry
            _, applied = jax.jvp(lambda theta: mapping(theta, state.phi)[0], (theta_star,), (v,))
            new = applied + along_phi
            return new, k + 1, jnp.max(jnp.abs(new - v))

        def neumann_unfinished(carry):
            v, k, change = carry
            return (k < max_iterations) & (change > sensitivity_tolerance * (1.0 + jnp.max(jnp.abs(v))))

        sensitivity, _, sensitivity_change = jax.lax.while_loop(
            neumann_unfinished, neumann, (along_phi, jnp.asarray(0), jnp.asarray(jnp.inf)))
        ok = (found & jnp.all(jnp.isfinite(sensitivity))
              & (sensitivity_change <= sensitivity_tolerance * (1.0 + jnp.max(jnp.abs(sensitivity)))))
        nan = jnp.asarray(jnp.nan)
        return FlexibleState(jnp.where(ok, omega, nan), jnp.where(ok, sensitivity * omega, nan))

    return rhs
