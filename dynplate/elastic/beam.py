"""Euler-Bernoulli beam with torque density, axial tension and rigid edge pieces (paper Eqs. 9-11,
A5-A7), with the signs derived from the conventions of CONVENTIONS.md.

Derivation. Let N(s) be the force and M(s) the moment (anticlockwise) that the part beyond s exerts on
the part before it, t = (cos theta, -sin theta), n = (sin theta, cos theta) = e_z x t, so t' = -theta' n
and n' = theta' t. Bending: M = B alpha' with alpha = -theta the anticlockwise tangent angle, so
M = -B theta' (B the rigidity sigma-tilde). With N = l t + V n (l the tension), balances of a segment
under the load g per length and torque density q per length give

    l' + V theta' + g_s = 0,        V' - l theta' + g_n = 0,        M' + V + q = 0,

hence V = B theta'' - q and

    B theta''' = q' + l theta' - g_n,        l' = -g_s - (B theta'' - q) theta'.

Edge piece s in [-1, -L] (rigid): N(-L) + F_E(-L) = 0 and M(-L) + T_E(-L) = 0 give

    B theta'(-L) = T_E(-L),   B theta''(-L) = q(-L) - F_E,n(-L),   l(-L) = -F_E,s(-L),

with theta(0) = 0 and theta even. The paper prints B theta''' + l theta' + g_n + q' = 0,
B theta''(-L) = -q(-L) + F_E,n and l(-L) = F_E,s; our q' and l terms and the last two conditions carry the
opposite sign, and the tangential balance keeps the V theta' term the paper drops. What decides it is
the exact force and torque balance of the half body, which these equations satisfy (at the coupled
fixed point, to the BIM's accuracy: 1e-8 and below, :func:`half_body_balance`, tested) and the printed
ones do not.

Centre anchoring. These are four conditions for a problem of order four (theta''' and l'), with
theta(0) = 0; a fifth holds too: the body is symmetric under the half turn, which maps the moment M(0)
that the right half exerts on the left onto the one the left exerts on the right, so M(0) = -M(0) = 0,
i.e. theta'(0) = 0. The five are consistent exactly where the loads leave the half body torque-free on
the solved shape (at the fixed point). Shooting from the edge with all three edge conditions amplifies
any misfit, however small, by the growing mode of B theta''' = l theta', ~exp(L sqrt(l / B)) toward the
centre (1e4 at rigidity 0.008 on the paper case, where the coupled map then jumps between shapes and
the beam's Newton iteration fails). So the full model imposes theta'(0) = 0 in place of the edge shear
condition B theta''(-L) = q(-L) - F_E,n, whose misfit is returned (``edge_residual``; zero at the fixed
point to the BIM's accuracy): the problem is then well conditioned at any rigidity. The variants below
keep the three edge conditions (shooting), as the paper's formulation does.

Model variants (static switches, :class:`~dynplate.core.model.BeamModel`): ``tension`` off sets l = 0;
``torque_density`` off sets q = 0 everywhere; ``boundary="free"`` uses the free ends of Eq. (16),
theta' = theta'' = 0 at -L (and l(-L) = 0); ``boundary="unloaded"`` drops the edge loads but keeps the
end consistent with the torque density (M = V = l = 0 at -L, so B theta''(-L) = q(-L));
``equations="printed"`` uses the paper's printed signs (Eqs. 9-10, A5-A7) instead of ours, to show what
they would give; ``equations="reversed_torque_density"`` keeps ours but reverses the sign of q alone
(q, q' and q(-L)). Each variant breaks the half-body balance by the load it drops or misplaces; the
residual is returned so that the size of the neglect is always visible.

Discretisation: spectral elements on the BIM face panels (:mod:`dynplate.elastic.beam_grid`); u = theta''' is
the unknown, and theta'', theta', theta follow by exact cumulative integration. Without tension the
solution is explicit; with tension a Newton iteration on u (jax.jacfwd) converges in a few steps.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from dynplate.core.model import BeamModel
from dynplate.elastic.beam_grid import BeamGrid
from dynplate.elastic.loads import Loads, half_body_fluid_load

NEWTON_ITERATIONS = 30
NEWTON_TOLERANCE = 1e-13


class BeamSolution(eqx.Module):
    """theta, theta' (slope), theta'' (bend) at the beam nodes, tension l and shear V; Newton status;
    edge_residual = B theta''(-L) - (q(-L) - F_E,n), the edge shear misfit of the centre-anchored full
    model (0 for the variants, which impose that condition)."""

    theta: Float[Array, " M"]
    slope: Float[Array, " M"]
    bend: Float[Array, " M"]
    tension: Float[Array, " M"]
    shear: Float[Array, " M"]
    converged: Float[Array, ""]
    iterations: Float[Array, ""]
    residual: Float[Array, ""]
    edge_residual: Float[Array, ""]


def _integrate_profile(grid: BeamGrid, u, first_end, second_end):
    """theta'', theta', theta from u = theta''' and the end values at -L, with theta(0) = 0."""
    cumulative = jnp.asarray(grid.cumulative)
    second = second_end + cumulative @ u
    first = first_end + cumulative @ second
    theta = -(jnp.asarray(grid.weights) @ first - cumulative @ first)
    return theta, first, second


def solve_beam(grid: BeamGrid, loads: Loads, rigidity: Float[Array, ""], model: BeamModel) -> BeamSolution:
    """Solve the beam for fixed loads (jit-able; ``model`` static)."""
    # Static weight of the torque density: 0 (off), -1 (reversed, the sign experiment) or 1.
    q_weight = 0.0 if not model.torque_density else -1.0 if model.equations == "reversed_torque_density" else 1.0
    q = q_weight * loads.torque_density
    q_slope = q_weight * loads.torque_density_slope
    q_edge = q_weight * loads.torque_density_at_edge
    # "printed": the signs of paper Eqs. (9-10) as printed, for comparison (they break the balance).
    sign = -1.0 if model.equations == "printed" else 1.0
    if model.boundary == "full":
        first_end = loads.edge_torque / rigidity
        edge_bend = sign * (q_edge - loads.edge_force_n) / rigidity
        tension_end = -sign * loads.edge_force_s
    elif model.boundary == "unloaded":  # the edges carry no load: M(-L) = V(-L) = l(-L) = 0
        first_end = jnp.zeros(())
        edge_bend = sign * q_edge / rigidity
        tension_end = jnp.zeros(())
    else:
        first_end = edge_bend = tension_end = jnp.zeros(())
    centre_anchored = model == BeamModel()  # the complete model; each variant keeps the edge conditions
    cumulative = jnp.asarray(grid.cumulative)
    centre_row = jnp.asarray(grid.right_end) @ cumulative  # f -> int_{-L}^0 f as the profile integrates

    def second_end(u):
        if not centre_anchored:
            return edge_bend
        # theta'(0) = 0, i.e. M(0) = 0, read at s = 0 as the solution's theta'(0) is.
        return -(first_end + centre_row @ (cumulative @ u)) / jnp.sum(centre_row)

    def profile(u):
        theta, first, second = _integrate_profile(grid, u, first_end, second_end(u))
        shear = rigidity * second - q
        if model.tension:
            bending_term = 0.0 if model.equations == "printed" else shear * first
            tension = tension_end + cumulative @ (-loads.tangential - bending_term)
        else:
            tension = jnp.zeros_like(u)
        return theta, first, second, tension, shear

    def residual(u):
        _, first, _, tension, _ = profile(u)
        return u - (sign * (q_slope + tension * first) - loads.normal) / rigidity

    u = (sign * q_slope - loads.normal) / rigidity  # exact without tension
    iterations = jnp.asarray(0)
    if model.tension:
        # Newton starts from the linear problem with the tension of the loads alone (the bending term
        # V theta' dropped), much closer to the root at low rigidity than the tension-free u.
        load_tension = tension_end - cumulative @ loads.tangential

        def linear_residual(v):
            _, first, _ = _integrate_profile(grid, v, first_end, second_end(v))
            return v - (sign * (q_slope + load_tension * first) - loads.normal) / rigidity

        u = u - jnp.linalg.solve(jax.jacfwd(linear_residual)(u), linear_residual(u))

        def step(carry):
            u, k, _ = carry
            r = residual(u)
            u = u - jnp.linalg.solve(jax.jacfwd(residual)(u), r)
            return u, k + 1, jnp.max(jnp.abs(r))

        def keep_going(carry):
            _, k, size = carry
            return (k < NEWTON_ITERATIONS) & (size > NEWTON_TOLERANCE * (1.0 + jnp.max(jnp.abs(carry[0]))))

        u, iterations, _ = jax.lax.while_loop(keep_going, step, (u, iterations, jnp.asarray(jnp.inf)))
    final = jnp.max(jnp.abs(residual(u)))
    theta, first, second, tension, shear = profile(u)
    converged = final <= 1e3 * NEWTON_TOLERANCE * (1.0 + jnp.max(jnp.abs(u)))
    edge_residual = rigidity * (second_end(u) - edge_bend)
    return BeamSolution(theta, first, second, tension, shear, converged, iterations, final, edge_residual)


def half_body_balance(
    grid: BeamGrid, loads: Loads, solution: BeamSolution, rigidity: Float[Array, ""]
) -> tuple[Float[Array, " 2"], Float[Array, ""]]:
    """Force (2,) and torque residuals of the left half body in the solved shape: internal N(0), M(0)
    plus the fluid load (components g_n, g_s, q, F_E, T_E placed on that shape).

    Zero to rounding for the full model; a variant's residual is the load it neglects.
    """
    theta = solution.theta
    right = jnp.asarray(grid.right_end)
    internal_force = jnp.stack([right @ solution.tension, right @ solution.shear])  # t(0)=e_x, n(0)=e_y
    internal_moment = -rigidity * (right @ solution.slope)
    force, torque = half_body_fluid_load(grid, loads, theta)
    return internal_force + force, internal_moment + torque
