"""Fluid-structure coupling at fixed orientation (paper Sec. III, Steps 2-4) and the stable state at
one rigidity (branch tracking in rigidity: :mod:`dynplate.coupled.branch`).

One coupled map (Steps 2 and 3): theta -> surface bent to theta -> BIM traction and Omega at phi ->
loads (Eqs. 6-8) -> beam (:mod:`dynplate.elastic.beam`) -> new theta. Its fixed point is the quasi-static shape
at phi. The plain fixed-point iteration can oscillate or diverge as the rigidity drops; Anderson
acceleration (type II, with damping) converges where it does not. The stable state solves the fixed
point and Omega(phi) = 0 together: phi is updated by a secant step on Omega inside the same accelerated
iteration (a Newton step in phi with the rigid body's slope dOmega/dphi).
"""

from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from dynplate.core.flow import SHEAR, Flow
from dynplate.core.model import BeamModel
from dynplate.core.platelet import Discretization, Platelet, require_float64
from dynplate.elastic.beam import solve_beam
from dynplate.elastic.beam_grid import BeamGrid, beam_grid
from dynplate.elastic.deformation import deflection_of, deformed_surface
from dynplate.elastic.loads import beam_loads
from dynplate.geometry.body import rigid_surface
from dynplate.geometry.shapes import BodyShape, build_shape
from dynplate.runtime.program_cache import persistent_jit
from dynplate.stokes.assembly import FAR_FIELD_MARGIN, near_levels, near_panel_count
from dynplate.stokes.free_motion import free_motion
from dynplate.stokes.solve import gradient_in_body_frame
from dynplate.stokes.symmetry import NodeSymmetry, point_symmetry

CONTINUATION_START = 10.0
DEFAULT_TOLERANCE = 1e-10
DEFAULT_MAX_ITERATIONS = 60
ANDERSON_MEMORY = 5

# Status codes of one coupled map (:func:`coupled_step`); only COUPLING_OK gives a usable shape.
COUPLING_OK = 0
BEAM_NOT_CONVERGED = 1
QUADRATURE_UNRESOLVED = 2
NOT_FINITE = 3
COUPLING_MESSAGES = {
    BEAM_NOT_CONVERGED: "the beam's Newton iteration (axial tension) did not converge",
    QUADRATURE_UNRESOLVED: (
        "the bent surface brings panels closer than the smooth quadrature allows "
        "(near-field margin below FAR_FIELD_MARGIN): refine numerics.resolution"
    ),
    NOT_FINITE: "the BIM or the beam produced a non-finite solution",
}


class FlexibleBody(eqx.Module):
    """What a flexible platelet's coupled problem is made of (final class): a pytree whose arrays are
    traced and whose switches and sizes are static, so every body with the same panel layout and model
    shares one compilation (and a second run of a scene compiles nothing).

    shape : panelled profile; grid : beam grid on its face panels; model : beam variant (static);
    slip : include the double layer (slip_length > 0; static); near_panels : graded panels per target,
    chosen on the undeformed surface with one spare (:func:`dynplate.stokes.assembly.near_panel_count`);
    near_levels : their grading depth, likewise with one spare level (:func:`~dynplate.stokes.assembly.near_levels`);
    symmetry : the half-turn symmetry x -> -x of every shape bent with theta even (the left half and
    its images), or None to solve the whole system (the reference the folded one is tested against;
    every linear flow is odd under x -> -x, so the symmetry holds in each); flow_weights : the
    undisturbed flow on the unit flows W, E1, E2 (:mod:`dynplate.core.flow`; traced).
    """

    shape: BodyShape
    grid: BeamGrid
    symmetry: NodeSymmetry | None
    model: BeamModel = eqx.field(static=True)
    slip: bool = eqx.field(static=True)
    near_panels: int = eqx.field(static=True)
    near_levels: int = eqx.field(static=True)
    flow_weights: Float[Array, " 3"]


def flexible_body(
    shape: BodyShape, model: BeamModel, *, slip: bool, symmetric: bool = True, flow: Flow = SHEAR
) -> FlexibleBody:
    symmetry = point_symmetry(shape.material_s, shape.material_eta) if symmetric else None
    surface = rigid_surface(shape)
    near_panels = near_panel_count(surface, spare=1)
    return FlexibleBody(
        shape,
        beam_grid(shape),
        symmetry,
        model,
        slip,
        near_panels,
        near_levels(surface, near_panels, spare=1),
        jnp.asarray(flow.weights()),
    )


def bent_free_motion(body: FlexibleBody, theta, phi, slip_length):
    """Step 2: the free body bent to ``theta`` at ``phi`` in its flow -> (its surface, the
    MobilitySolution with the traction at every node, near-field margin). Pure and traceable; where
    the body has the half-turn symmetry, the left half's rows only, folded with the half turn (2x less
    quadrature, 8x less LU). Forward-mode derivatives move the surface without differentiating the
    assembly (:func:`~dynplate.stokes.free_motion.free_motion`)."""
    surface = deformed_surface(body.shape, body.grid, theta)
    gradient = gradient_in_body_frame(body.flow_weights, phi)
    motion, margin = free_motion(
        surface, gradient, slip_length, body.symmetry, body.near_panels, body.near_levels, body.slip
    )
    return surface, motion, margin


def coupled_loads(body: FlexibleBody, theta, phi, slip_length):
    """Step 2 and the loads of Eqs. (6-8): the surface bent to ``theta`` at ``phi`` -> (Loads, Omega,
    near-field margin). Pure and traceable."""
    surface, motion, margin = bent_free_motion(body, theta, phi, slip_length)
    return beam_loads(body.grid, surface, motion.traction, theta), motion.omega, margin


def coupled_response(body: FlexibleBody, theta, phi, slip_length, rigidity):
    """Steps 2 and 3 with what passes between them: (the beam's solution, the surface bent to
    ``theta``, its free motion at ``phi``, the near-field margin). Pure and traceable."""
    surface, motion, margin = bent_free_motion(body, theta, phi, slip_length)
    beam = solve_beam(body.grid, beam_loads(body.grid, surface, motion.traction, theta), rigidity, body.model)
    return beam, surface, motion, margin


def coupled_step(body: FlexibleBody, theta, phi, slip_length, rigidity):
    """One coupled map (Steps 2 and 3): (theta, phi) -> (theta_new, Omega, status).

    ``status`` (int): ``COUPLING_OK``, or why the result is unusable (``COUPLING_MESSAGES``): the beam's
    Newton iteration failed, the bent surface left a pair on the smooth rule too close (near-field
    margin), or something was not finite. Pure and traceable (forward-mode differentiable).
    """
    beam, _, motion, margin = coupled_response(body, theta, phi, slip_length, rigidity)
    omega = motion.omega
    finite = jnp.all(jnp.isfinite(beam.theta)) & jnp.isfinite(omega)
    status = jnp.where(
        ~finite,
        NOT_FINITE,
        jnp.where(
            ~beam.converged,
            BEAM_NOT_CONVERGED,
            jnp.where(margin < FAR_FIELD_MARGIN, QUADRATURE_UNRESOLVED, COUPLING_OK),
        ),
    ).astype(jnp.int32)
    return beam.theta, omega, status


# The coupled map, compiled once per panel layout and model (the body is a traced argument).
coupled_map = persistent_jit(coupled_step)
_coupled_loads = persistent_jit(coupled_loads)


@dataclass
class CoupledState:
    """A converged (or last) coupled solution at one rigidity."""

    rigidity: float
    theta: np.ndarray
    phi: float
    omega: float
    deflection: float
    converged: bool
    iterations: int
    residual: float
    status: str


class AndersonMixing:
    """Anderson acceleration (type II) of x -> G(x), with damping ``beta``."""

    def __init__(self, memory: int, beta: float):
        self.memory, self.beta = memory, beta
        self.x_history: list[np.ndarray] = []
        self.g_history: list[np.ndarray] = []

    def next(self, x: np.ndarray, g: np.ndarray) -> np.ndarray:
        self.x_history.append(x)
        self.g_history.append(g)
        self.x_history, self.g_history = self.x_history[-self.memory - 1 :], self.g_history[-self.memory - 1 :]
        residuals = [gk - xk for xk, gk in zip(self.x_history, self.g_history)]
        if len(residuals) == 1:
            return x + self.beta * residuals[-1]
        d_residual = np.stack([residuals[k + 1] - residuals[k] for k in range(len(residuals) - 1)], axis=1)
        d_x = np.stack([self.x_history[k + 1] - self.x_history[k] for k in range(len(residuals) - 1)], axis=1)
        gamma, *_ = np.linalg.lstsq(d_residual, residuals[-1], rcond=None)
        return x + self.beta * residuals[-1] - (d_x + self.beta * d_residual) @ gamma


@dataclass
class CoupledProblem:
    """A flexible platelet at given slip in ``flow`` (shear by default): its body and the coupled map."""

    platelet: Platelet
    discretization: Discretization
    model: BeamModel
    symmetric: bool = True
    flow: Flow = SHEAR
    body: FlexibleBody = field(init=False)

    def __post_init__(self) -> None:
        require_float64()
        self.body = flexible_body(
            build_shape(self.platelet, self.discretization),
            self.model,
            slip=self.platelet.has_slip,
            symmetric=self.symmetric,
            flow=self.flow,
        )

    @property
    def shape(self) -> BodyShape:
        return self.body.shape

    @property
    def grid(self) -> BeamGrid:
        return self.body.grid

    def evaluate(
        self, theta: np.ndarray, phi: float, rigidity: float, slip_length: float | None = None
    ) -> tuple[np.ndarray, float, int]:
        """One coupled map -> (theta_new, Omega, status); ``slip_length`` overrides the platelet's
        (same compiled map)."""
        slip = self.platelet.slip_length if slip_length is None else slip_length
        # numpy arguments: 1 ms a call less than jnp.asarray's (a map on the coarse grid takes 7)
        theta_new, omega, status = coupled_map(
            self.body, *(np.asarray(value, dtype=float) for value in (theta, phi, slip, rigidity))
        )
        return np.asarray(theta_new), float(omega), int(status)

    def warm(self) -> None:
        """Load the coupled map's program for this grid without running it (a problem built in a
        background thread is then ready to iterate)."""
        coupled_map.warm(
            self.body,
            jnp.zeros(self.grid.size),
            jnp.asarray(0.0),
            jnp.asarray(self.platelet.slip_length),
            jnp.asarray(1.0),
        )

    def loads(self, theta: np.ndarray, phi: float, slip_length: float | None = None):
        """The beam loads (:class:`~dynplate.elastic.loads.Loads`, numpy leaves) on the shape ``theta`` at
        ``phi``."""
        slip = self.platelet.slip_length if slip_length is None else slip_length
        loads, _, _ = _coupled_loads(self.body, jnp.asarray(theta), jnp.asarray(phi), jnp.asarray(slip))
        return jax.tree_util.tree_map(np.asarray, loads)

    def deflection(self, theta: np.ndarray) -> float:
        return deflection_of(self.grid, theta)

    def solve(
        self,
        rigidity: float,
        theta0: np.ndarray,
        phi0: float,
        *,
        find_phi: bool,
        omega_slope: float,
        tolerance: float = DEFAULT_TOLERANCE,
        max_iterations: int = DEFAULT_MAX_ITERATIONS,
        beta: float = 1.0,
        slip_length: float | None = None,
    ) -> CoupledState:
        """Fixed point of the coupled map at ``phi0`` (``find_phi=False``) or jointly with
        Omega(phi) = 0 (``find_phi=True``; ``omega_slope`` ~ dOmega/dphi, e.g. of the rigid body, with
        its sign: phi moves by the Newton step -Omega / omega_slope)."""
        if find_phi and not (np.isfinite(omega_slope) and omega_slope != 0.0):
            raise ValueError(f"omega_slope = {omega_slope!r}: a finite, nonzero dOmega/dphi is needed to update phi")
        anderson = AndersonMixing(ANDERSON_MEMORY, beta)
        x = np.concatenate([theta0, [phi0]])
        omega = float("nan")
        for iteration in range(1, max_iterations + 1):
            theta_new, omega, status = self.evaluate(x[:-1], x[-1], rigidity, slip_length)
            if status != COUPLING_OK:
                return self._state(
                    rigidity, x, omega, False, iteration, np.inf, f"iteration failed: {COUPLING_MESSAGES[status]}"
                )
            phi_new = x[-1] - omega / omega_slope if find_phi else x[-1]
            g = np.concatenate([theta_new, [phi_new]])
            size = float(np.max(np.abs(g - x)))
            if size < tolerance * (1.0 + np.max(np.abs(x[:-1]))) and (not find_phi or abs(omega) < tolerance):
                return self._state(rigidity, g, omega, True, iteration, size, "converged")
            x = anderson.next(x, g)
        return self._state(
            rigidity,
            x,
            omega,
            False,
            max_iterations,
            size,
            f"iteration failed: no convergence in {max_iterations} iterations",
        )

    def _state(self, rigidity, x, omega, converged, iterations, residual, status) -> CoupledState:
        return CoupledState(
            rigidity,
            x[:-1].copy(),
            float(x[-1]),
            omega,
            self.deflection(x[:-1]),
            converged,
            iterations,
            float(residual),
            status,
        )
