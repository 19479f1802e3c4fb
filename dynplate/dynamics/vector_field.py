"""The right-hand side dphi/dt = Omega(phi) of a platelet's orientation: pure and jit-able.

Rigid body. In the body frame the system matrix of paper Eq. (13) does not depend on phi: only the
background flow does, and for the shear it decomposes exactly as

    R(phi)^T E R(phi) = W + cos(2 phi) E1 + sin(2 phi) E2,
    W = [[0, 1/2], [-1/2, 0]],  E1 = [[0, 1/2], [1/2, 0]],  E2 = [[1/2, 0], [0, -1/2]],

(E = [[0, 1], [0, 0]] the shear u = y e_x). Stokes flow is linear, so the matrix is factored once and
solved for the three unit flows W, E1, E2 (:meth:`dynplate.stokes.rigid_body.AbstractRigidBody.field`); every
right-hand-side evaluation then
returns the BIM solution at phi as the same combination of the three responses, exact to rounding and
O(1) per evaluation; any other linear flow (:mod:`dynplate.core.flow`) is another combination. A test
checks it against a direct solve at the same phi.

Flexible body. The state is (phi, theta at the beam nodes); every evaluation re-solves the quasi-static
shape at phi from the carried one (Anderson-accelerated fixed point of the coupled map while it
contracts, else Newton-Krylov) and returns Omega with the shape rate from implicit differentiation
(:class:`FlexibleField`, callable as the right-hand side); :meth:`FlexibleField.observe` gives the
re-equilibrated state, Omega and the coupling diagnostics for saved steps and events, and
:meth:`FlexibleField.diagnose` says why a right-hand side failed. The field is a pytree holding the
body, so one compilation serves every run with the same panel layout and model.
"""

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from dynplate.coupled.coupling import COUPLING_OK, FlexibleBody, coupled_map
from dynplate.numerics.krylov import gmres
from dynplate.runtime.program_cache import persistent_jit
from dynplate.stokes.rigid_body import RigidField
from dynplate.stokes.solve import flow_weights_in_body_frame

# Largest Krylov space of the GMRES solves (the beam has tens to a few hundred nodes).
MAX_KRYLOV_DIMENSION = 40
# The fixed-point iteration gives way to Newton-Krylov once it contracts slower than this per iteration.
PICARD_RATE_LIMIT = 0.5
# Anderson acceleration of the fixed-point iteration: differences of this many past iterates.
ANDERSON_MEMORY = 5
NEWTON_ITERATIONS = 12
# Newton stops when its residual has not improved on its best for this many steps: where no shape
# exists (past a fold, as a buckling platelet's) it wanders about a floor instead of converging
NEWTON_PATIENCE = 3
NEWTON_KRYLOV_TOLERANCE = 1e-4
# Change in theta (relative to 1 + max |theta|) at which an equilibrium counts as found: above the
# coupled map's rounding floor, measured at 1e-11 to 1e-10 on 600-1100 surface nodes (a tighter
# tolerance stalls there and reports no equilibrium).
EQUILIBRIUM_TOLERANCE = 1e-9
# The shape rate by finite differences of the coupled map (one map each, a third of a forward-mode
# derivative's cost): step relative to 1 + max |theta|, between the truncation error (~step) and the
# map's rounding (up to ~1e-10 / step on 1000-node grids), and the relative residual of its solve. The
# rate only steers the carried shape, which every evaluation re-equilibrates: a relative error of 1e-3
# costs at most one more fixed-point iteration.
SHAPE_RATE_STEP = 1e-5
SHAPE_RATE_TOLERANCE = 1e-3
SHAPE_RATES = ("difference", "forward")


def rigid_rhs(t: Float[Array, ""], phi: Float[Array, ""], field: RigidField) -> Float[Array, ""]:
    """dphi/dt = Omega(phi) for a rigid platelet in the field's flow; ``t`` is unused (steady flow)."""
    del t
    return field.omega_responses @ flow_weights_in_body_frame(field.flow_weights, phi)


def rigid_traction(phi: Float[Array, ""], field: RigidField) -> Float[Array, "N 2"]:
    """Surface traction (N, 2), body frame, of the free rigid body at orientation phi."""
    return jnp.einsum("k,kna->na", flow_weights_in_body_frame(field.flow_weights, phi), field.traction_responses)


class FlexibleState(eqx.Module):
    """Integrator state of a flexible platelet: orientation phi and the quasi-static shape theta at the
    beam nodes (:mod:`dynplate.elastic.beam_grid`)."""

    phi: Float[Array, ""]
    theta: Float[Array, " M"]


class CouplingDiagnostics(eqx.Module):
    """How one quasi-static shape was found: iterations (coupled maps of the fixed point, or Newton
    steps), the last change of theta, whether Newton-Krylov took over (1.0) or not (0.0), and the
    status code of the last coupled map (:data:`dynplate.coupled.coupling.COUPLING_MESSAGES`). All float64,
    as diffrax's save buffers need (final class)."""

    iterations: Float[Array, ""]
    residual: Float[Array, ""]
    newton: Float[Array, ""]
    status: Float[Array, ""]


class QuasiStaticSolution(eqx.Module):
    """A quasi-static shape found at one orientation (final class): theta* (the last coupled map's
    output), the input of that last map (``last_input``, whose image theta* is known exactly: the base
    point of finite-difference derivatives), Omega at that input, whether it counts as found, the
    coupled map (theta, phi) -> (theta_new, Omega, status) and the coupling diagnostics."""

    theta: Float[Array, " M"]
    last_input: Float[Array, " M"]
    omega: Float[Array, ""]
    found: Array
    mapping: Callable = eqx.field(static=True)
    diagnostics: CouplingDiagnostics


def _equilibrium(body: FlexibleBody, state: FlexibleState, slip_length, rigidity, max_iterations, tolerance):
    """Quasi-static shape theta* at state.phi, from the carried shape.

    Fixed-point iteration of the coupled map G first (one map per iteration), Anderson-accelerated
    (``ANDERSON_MEMORY`` past iterates; at rigidity 0.1 with slip G has one slowly contracting mode,
    and the plain iteration took 16-24 maps where this takes 5-7); once it contracts slower than
    ``PICARD_RATE_LIMIT`` per iteration, or oscillates and diverges as it can at low rigidity,
    Newton-Krylov from the carried shape instead: each step
    solves (I - dG/dtheta) delta = G(theta) - theta by GMRES on JVPs of G (inexact Newton, relative
    residual ``NEWTON_KRYLOV_TOLERANCE``), at most ``NEWTON_ITERATIONS`` steps, and none once
    ``NEWTON_PATIENCE`` steps have not lowered its best residual (no shape there).

    Returns a :class:`QuasiStaticSolution`.
    """

    def mapping(theta, phi):
        return coupled_map(body, theta, phi, slip_length, rigidity)

    def small(change, theta):
        return change <= tolerance * (1.0 + jnp.max(jnp.abs(theta)))

    def picard(carry):
        x, _, _, _, k, change, _, _, inputs, residuals = carry
        image, omega, status = mapping(x, state.phi)
        residual = image - x
        inputs = jnp.concatenate([inputs[1:], x[None]])
        residuals = jnp.concatenate([residuals[1:], residual[None]])
        # Anderson (type II, undamped) over the last min(k, ANDERSON_MEMORY) differences
        known = (jnp.arange(ANDERSON_MEMORY) >= ANDERSON_MEMORY - k)[:, None]
        d_input = jnp.where(known, inputs[1:] - inputs[:-1], 0.0)
        d_residual = jnp.where(known, residuals[1:] - residuals[:-1], 0.0)
        gamma = jnp.linalg.lstsq(d_residual.T, residual)[0]
        mixed = x + residual - (d_input + d_residual).T @ gamma
        return (mixed, x, image, omega, k + 1, jnp.max(jnp.abs(residual)), change, status, inputs, residuals)

    def picard_unfinished(carry):
        _, _, image, _, k, change, previous, status, _, _ = carry
        contracting = (k < 3) | (change < PICARD_RATE_LIMIT * previous)
        return (k < max_iterations) & ~small(change, image) & contracting & (status == COUPLING_OK)

    inf = jnp.asarray(jnp.inf)
    ok = jnp.asarray(COUPLING_OK, dtype=jnp.int32)
    history = jnp.zeros((ANDERSON_MEMORY + 1, state.theta.shape[0]))
    start = (state.theta, state.theta, state.theta, jnp.asarray(0.0), jnp.asarray(0), inf, inf, ok, history, history)
    _, input_p, theta_p, omega_p, count_p, change_p, _, status_p, _, _ = jax.lax.while_loop(
        picard_unfinished, picard, start
    )
    picard_found = (status_p == COUPLING_OK) & small(change_p, theta_p) & jnp.isfinite(omega_p)

    def newton_step(carry):
        theta, _, _, k, _, _, best, since_best = carry
        new, omega, status = mapping(theta, state.phi)
        residual = new - theta
        size = jnp.max(jnp.abs(residual))

        def operator(v):
            return v - jax.jvp(lambda th: mapping(th, state.phi)[0], (theta,), (v,))[1]

        def corrected(_):
            return (
                theta
                + gmres(
                    operator,
                    residual,
                    tolerance=NEWTON_KRYLOV_TOLERANCE,
                    max_iterations=min(body.grid.size, MAX_KRYLOV_DIMENSION),
                ).x
            )

        # The step's own residual decides convergence; the Krylov solve runs only when it is needed.
        done = small(jnp.max(jnp.abs(residual)), theta) | (status != COUPLING_OK)
        return (
            jax.lax.cond(done, lambda _: new, corrected, None),
            theta,
            omega,
            k + 1,
            size,
            status,
            jnp.minimum(best, size),
            jnp.where(size < best, 0, since_best + 1),
        )

    def newton_unfinished(carry):
        theta, _, _, k, change, status, _, since_best = carry
        return (
            (k < NEWTON_ITERATIONS)
            & (since_best < NEWTON_PATIENCE)
            & ~small(change, theta)
            & (status == COUPLING_OK)
            & jnp.all(jnp.isfinite(theta))
        )

    def newton(_):
        theta, last_input, omega, count, change, status, _, _ = jax.lax.while_loop(
            newton_unfinished,
            newton_step,
            (state.theta, state.theta, jnp.asarray(0.0), jnp.asarray(0), inf, ok, inf, jnp.asarray(0)),
        )
        found = (status == COUPLING_OK) & small(change, theta) & jnp.isfinite(omega)
        return (
            theta,
            last_input,
            omega,
            found,
            CouplingDiagnostics(count.astype(float), change, jnp.asarray(1.0), status.astype(float)),
        )

    def fixed_point(_):
        return (
            theta_p,
            input_p,
            omega_p,
            picard_found,
            CouplingDiagnostics(count_p.astype(float), change_p, jnp.asarray(0.0), status_p.astype(float)),
        )

    theta_star, last_input, omega, found, diagnostics = jax.lax.cond(picard_found, fixed_point, newton, None)
    return QuasiStaticSolution(theta_star, last_input, omega, found, mapping, diagnostics)


def rigid_observation(t: Float[Array, ""], phi: Float[Array, ""], field: RigidField):
    """(phi, Omega, None) for a rigid platelet: the counterpart of :meth:`FlexibleField.observe`."""
    return phi, rigid_rhs(t, phi, field), None


class FlexibleDiagnosis(eqx.Module):
    """Why a flexible right-hand side failed at a state (final class): whether the equilibrium was
    found (and the coupling diagnostics), and the relative residual of the shape sensitivity solve."""

    found: Array
    diagnostics: CouplingDiagnostics
    sensitivity_residual: Array


class FlexibleField(eqx.Module):
    """The right-hand side of a flexible platelet, (t, FlexibleState, (slip_length, rigidity)) -> rates
    (final class; call it).

    Each evaluation performs the BIM/beam equilibrium at the current phi, starting from the carried
    shape (fixed point of :func:`dynplate.coupled.coupling.coupled_step`, else Newton-Krylov), and returns
    dphi/dt = Omega(phi, theta*) and dtheta/dt = (dtheta*/dphi) Omega. The shape's sensitivity comes from
    implicit differentiation of the fixed point theta* = G(theta*, phi):
    (I - dG/dtheta) v = dG/dphi, solved by GMRES (:mod:`dynplate.numerics.krylov`) to ``sensitivity_tolerance``
    (relative residual). ``shape_rate`` says how the derivatives of G are taken: "difference" (default)
    by one-sided differences of G about the last map's input, whose image is known (one map per
    product, step ``SHAPE_RATE_STEP``), or "forward" by forward-mode derivatives (JVPs, exact, three
    times the cost; the reference the differences are tested against). The shape rate only steers the
    carried shape, which every evaluation re-equilibrates, so neither Omega nor phi(t) depends on it
    beyond the equilibrium's tolerance: it need not be as accurate as ``tolerance``. Where no
    equilibrium is found, or the sensitivity solve does not converge, the rates are NaN, which makes
    diffrax reject the step and retry it smaller (paper Step 4).
    """

    body: FlexibleBody
    max_iterations: int = eqx.field(static=True, default=40)
    tolerance: float = eqx.field(static=True, default=EQUILIBRIUM_TOLERANCE)
    sensitivity_tolerance: float = eqx.field(static=True, default=SHAPE_RATE_TOLERANCE)
    shape_rate: str = eqx.field(static=True, default="difference")

    def __check_init__(self):
        if self.shape_rate not in SHAPE_RATES:
            raise ValueError(f"shape_rate = {self.shape_rate!r}: expected one of {SHAPE_RATES}")

    def _equilibrium(self, state: FlexibleState, args) -> QuasiStaticSolution:
        return _equilibrium(self.body, state, *args, self.max_iterations, self.tolerance)

    def _sensitivity(self, state: FlexibleState, equilibrium: QuasiStaticSolution):
        def image(theta, phi):
            return equilibrium.mapping(theta, phi)[0]

        if self.shape_rate == "forward":
            theta_star = equilibrium.theta
            _, along_phi = jax.jvp(lambda phi: image(theta_star, phi), (state.phi,), (jnp.ones_like(state.phi),))

            def operator(v):
                return v - jax.jvp(lambda theta: image(theta, state.phi), (theta_star,), (v,))[1]
        else:  # about the last map's input x, whose image G(x, phi) = theta* is already known
            base, image_of_base = equilibrium.last_input, equilibrium.theta
            step = SHAPE_RATE_STEP * (1.0 + jnp.max(jnp.abs(base)))
            along_phi = (image(base, state.phi + step) - image_of_base) / step

            def operator(v):
                scale = step / jnp.maximum(jnp.max(jnp.abs(v)), jnp.finfo(float).tiny)
                return v - (image(base + scale * v, state.phi) - image_of_base) / scale

        return gmres(
            operator,
            along_phi,
            tolerance=self.sensitivity_tolerance,
            max_iterations=min(self.body.grid.size, MAX_KRYLOV_DIMENSION),
        )

    def __call__(self, t, state: FlexibleState, args) -> FlexibleState:
        del t
        equilibrium = self._equilibrium(state, args)
        sensitivity = self._sensitivity(state, equilibrium)
        ok = (
            equilibrium.found
            & jnp.all(jnp.isfinite(sensitivity.x))
            & (sensitivity.relative_residual <= self.sensitivity_tolerance)
        )
        nan = jnp.asarray(jnp.nan)
        omega = equilibrium.omega
        return FlexibleState(jnp.where(ok, omega, nan), jnp.where(ok, sensitivity.x * omega, nan))

    def observe(self, t, state: FlexibleState, args):
        """(FlexibleState(phi, theta*), Omega, CouplingDiagnostics): the state re-equilibrated at its
        phi and the rotation rate there (NaN where no equilibrium is found), without the shape
        sensitivity; what saved output, events and the stability check need."""
        del t
        equilibrium = self._equilibrium(state, args)
        nan = jnp.asarray(jnp.nan)
        return (
            FlexibleState(state.phi, jnp.where(equilibrium.found, equilibrium.theta, nan)),
            jnp.where(equilibrium.found, equilibrium.omega, nan),
            equilibrium.diagnostics,
        )

    def diagnose(self, state: FlexibleState, args) -> FlexibleDiagnosis:
        """What the right-hand side meets at ``state``: equilibrium found or not, and the sensitivity
        solve's residual (NaN where there is no equilibrium to differentiate)."""
        equilibrium = self._equilibrium(state, args)
        sensitivity = self._sensitivity(state, equilibrium)
        finite = jnp.all(jnp.isfinite(sensitivity.x))
        residual = jnp.where(equilibrium.found & finite, sensitivity.relative_residual, jnp.nan)
        return FlexibleDiagnosis(equilibrium.found, equilibrium.diagnostics, residual)


@persistent_jit
def observe_flexible(field: FlexibleField, state: FlexibleState, args):
    """:meth:`FlexibleField.observe` compiled once per panel layout and model, shared by trajectories
    (saved steps, the stability check) and the quasi-static period."""
    return field.observe(0.0, state, args)


@persistent_jit
def flexible_rate(field: FlexibleField, state: FlexibleState, args) -> FlexibleState:
    """The right-hand side ``field(t, state, args)`` compiled on its own (once per panel layout and
    model), for callers outside a trajectory: checks, benchmarks."""
    return field(0.0, state, args)
