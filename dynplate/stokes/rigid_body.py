"""The boundary integral solver for one rigid platelet: assemble once, factor per slip length, then the
rotation rate and surface traction at any orientation phi (paper Eq. 13 with u_D = Omega e_z x x).

The system matrix is built in the body frame, where it does not depend on phi: phi only rotates the
background shear, which splits into three unit flows W, E1, E2 (:mod:`dynplate.dynamics.vector_field`). Every
platelet shape here is mirror-symmetric about both body axes, so by default
(:class:`SymmetricRigidBody`) only the quarter's rows are assembled and the two folded systems are
solved (:mod:`dynplate.stokes.symmetry`): W gives Omega = -1/2 exactly, E1 the rest of Omega and
dOmega/d(slip), E2 the traction that does not turn the body. :class:`OddRigidBody` is the odd system
alone, assembled and folded in one program (what the critical slip length needs).
:class:`FullRigidBody` solves the whole (2N + 3)^2 system, the reference the folded path is tested
against.

Compiled functions are keyed on array shapes, so all bodies with the same panel layout share one
compilation, and the slip length is a traced number (a sweep over it recompiles nothing).

One module of a little over 400 lines: the three rigid bodies (symmetric, odd, full) share one
interface and are tested against each other; apart, each would repeat the others' assembly calls.
"""

import abc
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from dynplate.core.flow import SHEAR
from dynplate.core.platelet import Discretization, Platelet, require_float64
from dynplate.geometry import BodyShape, Surface, build_shape, rigid_surface
from dynplate.runtime.program_cache import persistent_jit
from dynplate.stokes.assembly import (
    FAR_FIELD_MARGIN,
    BoundaryOperators,
    assemble_operators,
    near_levels,
    near_panel_count,
)
from dynplate.stokes.bretherton import BrethertonLaw
from dynplate.stokes.folded_assembly import assemble_folded_operators
from dynplate.stokes.health import SolveHealth, health_record, solve_health
from dynplate.stokes.solve import (
    Factorization,
    FoldedSystems,
    MobilitySolution,
    OddSystem,
    SymmetricFactorization,
    factorize,
    fold_systems,
    mobility_matrix,
    mobility_rhs,
    odd_rhs,
    odd_system,
    shear_gradient_in_body_frame,
    solve_even,
    solve_mobility,
    solve_odd,
    solve_odd_resistance,
    solve_resistance_torque,
)
from dynplate.stokes.symmetry import EVEN, ODD, NodeSymmetry, quarter_symmetry, unfold

UNIT_FLOWS = np.array(
    [
        [[0.0, 0.5], [-0.5, 0.0]],  # W: rotation with the vorticity of u = y e_x
        [[0.0, 0.5], [0.5, 0.0]],  # E1: strain along the body's diagonals
        [[0.5, 0.0], [0.0, -0.5]],  # E2: strain along the body's axes
    ]
)


class RigidField(eqx.Module):
    """Responses of a rigid free body to the unit flows W, E1, E2 (final class), in the flow of
    ``flow_weights``.

    omega_responses : (3,) Omega for each unit flow.
    traction_responses : (3, N, 2) surface traction for each unit flow.
    flow_weights : (3,) the undisturbed flow on W, E1, E2, lab frame (:mod:`dynplate.core.flow`; shear
        by default). Traced: a run in another flow or at another rate compiles nothing.
    """

    omega_responses: Float[Array, " 3"]
    traction_responses: Float[Array, "3 N 2"]
    flow_weights: Float[Array, " 3"] = eqx.field(default_factory=lambda: jnp.asarray(SHEAR.weights()))

    def in_flow(self, weights) -> "RigidField":
        """The same body in the flow with lab-frame ``weights`` (w, e1, e2)."""
        return RigidField(self.omega_responses, self.traction_responses, jnp.asarray(weights, dtype=float))


def rigid_field(surface: Surface, factorization: Factorization) -> RigidField:
    """Solve the factored full free-body system once for each unit flow."""
    solutions = [solve_mobility(surface, factorization, jnp.asarray(flow)) for flow in UNIT_FLOWS]
    return RigidField(jnp.stack([s.omega for s in solutions]), jnp.stack([s.traction for s in solutions]))


_assemble = persistent_jit(
    assemble_operators, static_argnames=("near_panels", "levels", "batch_size", "with_double_layer", "compact")
)


@persistent_jit(static_argnames="slip")
def _factor(surface: Surface, operators: BoundaryOperators, slip_length, slip: bool) -> Factorization:
    return factorize(mobility_matrix(surface, operators, slip_length, slip=slip))


@persistent_jit
def _free_body(surface: Surface, factorization: Factorization, phi) -> MobilitySolution:
    return solve_mobility(surface, factorization, shear_gradient_in_body_frame(phi))


@persistent_jit(static_argnames="slip")
def _resistance(surface, operators, slip_length, slip: bool):
    return solve_resistance_torque(surface, operators, slip_length, jnp.asarray(1.0), slip=slip)


_fold = persistent_jit(fold_systems, static_argnames="slip")


@persistent_jit
def _factor_symmetric(systems: FoldedSystems, slip_length) -> SymmetricFactorization:
    return SymmetricFactorization(
        factorize(systems.odd.at(slip_length)),
        factorize(systems.even_base + slip_length * systems.even_slip),
        systems.odd.slip,
    )


@persistent_jit
def _symmetric_responses(surface, symmetry, factorization: SymmetricFactorization):
    """(Omega_E1, dOmega_E1/d(slip), traction of E1 and of E2 at every node)."""
    odd = solve_odd(surface, symmetry, factorization.odd, factorization.odd_slip_derivative)
    count = surface.nodes.shape[0]
    return (
        odd.omega,
        odd.omega_slip_derivative,
        unfold(odd.traction, symmetry, ODD, count),
        unfold(solve_even(surface, symmetry, factorization), symmetry, EVEN, count),
    )


@persistent_jit
def _symmetric_resistance(surface, symmetry, systems: FoldedSystems, slip_length):
    torque, traction = solve_odd_resistance(surface, symmetry, systems.odd, slip_length)
    return torque, unfold(traction, symmetry, ODD, surface.nodes.shape[0])


def _omega_headline(size: int):
    return jnp.zeros(size).at[-1].set(1.0)


@persistent_jit(static_argnames="slip")
def _full_health(surface, operators, factorization: Factorization, slip_length, slip: bool) -> SolveHealth:
    """Health of Omega(0) from the whole system (rhs: the shear at phi = 0)."""
    rhs = mobility_rhs(surface, shear_gradient_in_body_frame(jnp.asarray(0.0)))
    return solve_health(
        mobility_matrix(surface, operators, slip_length, slip=slip), factorization, rhs, _omega_headline(rhs.shape[0])
    )


@persistent_jit
def _odd_health(surface, symmetry, system: OddSystem, odd: Factorization, slip_length) -> SolveHealth:
    """Health of Omega_E1 (= Omega(0) + 1/2) from the odd system's factors ``odd``."""
    rhs = odd_rhs(surface, symmetry)
    return solve_health(system.at(slip_length), odd, rhs, _omega_headline(rhs.shape[0]))


@dataclass(frozen=True)
class AbstractRigidBody(abc.ABC):
    """An assembled rigid platelet: its panelled shape, surface and layer potentials. Build with
    :func:`assemble_rigid_body`.

    with_slip : the double layer was assembled (static), needed for slip_length > 0.
    """

    shape: BodyShape
    surface: Surface
    operators: BoundaryOperators
    with_slip: bool

    def _check_slip(self, slip_length: float) -> None:
        if slip_length > 0.0 and not self.with_slip:
            raise ValueError(
                "this RigidBody was assembled without the double layer (with_slip=False); "
                "assemble it with with_slip=True to use slip_length > 0"
            )

    @abc.abstractmethod
    def factor(self, slip_length: float):
        """The factorised free-body system at ``slip_length`` (lambda/a)."""

    @abc.abstractmethod
    def free_motion(self, factorization, phi: float) -> MobilitySolution:
        """Traction (every node), translation and Omega of the free body at orientation ``phi`` in
        u_inf = y e_x."""

    @abc.abstractmethod
    def field(self, factorization) -> RigidField:
        """The responses to the unit flows W, E1, E2 that a trajectory superposes."""

    @abc.abstractmethod
    def health(self, factorization, slip_length: float) -> SolveHealth:
        """Residual, condition estimate and rounding error of Omega (:mod:`dynplate.stokes.health`) of
        the system ``factorization`` factors at ``slip_length``."""

    @abc.abstractmethod
    def rotation_response(self, slip_length: float) -> tuple[float, np.ndarray]:
        """Torque (negative: it resists) and traction (N, 2) of the body rotating at unit rate in
        quiescent fluid, force-free."""

    def rotational_resistance(self, slip_length: float) -> float:
        """Torque on the body rotating at unit rate in quiescent fluid (negative: it resists)."""
        return self.rotation_response(slip_length)[0]

    def law(self, factorization) -> BrethertonLaw:
        """Omega(phi) = -1/2 + (B/2) cos 2 phi of this doubly symmetric body, from Omega(0)."""
        return BrethertonLaw(float(self.free_motion(factorization, 0.0).omega))

    @property
    def quadrature_resolved(self) -> bool:
        """True when every target-panel pair left to the smooth rule is far enough for it."""
        return bool(self.operators.near_field.margin >= FAR_FIELD_MARGIN)


@dataclass(frozen=True)
class FullRigidBody(AbstractRigidBody):
    """The whole (2N + 3)^2 system: traction on every node, U and Omega unknown (final class)."""

    def factor(self, slip_length: float) -> Factorization:
        self._check_slip(slip_length)
        return _factor(self.surface, self.operators, jnp.asarray(slip_length), slip=self.with_slip)

    def free_motion(self, factorization: Factorization, phi: float) -> MobilitySolution:
        return _free_body(self.surface, factorization, jnp.asarray(phi))

    def field(self, factorization: Factorization) -> RigidField:
        return rigid_field(self.surface, factorization)

    def health(self, factorization: Factorization, slip_length: float) -> SolveHealth:
        return _full_health(
            self.surface, self.operators, factorization, jnp.asarray(slip_length, dtype=float), slip=self.with_slip
        )

    def rotation_response(self, slip_length: float) -> tuple[float, np.ndarray]:
        self._check_slip(slip_length)
        torque, traction = _resistance(
            self.surface,
            self.operators,
            jnp.asarray(slip_length, dtype=float),
            slip=self.with_slip and slip_length > 0.0,
        )
        return float(torque), np.asarray(traction)


@dataclass(frozen=True)
class SymmetricRigidBody(AbstractRigidBody):
    """The system folded onto the quarter x > 0, y > 0 (final class); ``operators`` holds the quarter's
    rows only, ``systems`` their folds (once per body). Equal to :class:`FullRigidBody` to rounding
    (tested)."""

    symmetry: NodeSymmetry
    systems: FoldedSystems

    def factor(self, slip_length: float) -> SymmetricFactorization:
        self._check_slip(slip_length)
        return _factor_symmetric(self.systems, jnp.asarray(slip_length, dtype=float))

    def _responses(self, factorization: SymmetricFactorization):
        return _symmetric_responses(self.surface, self.symmetry, factorization)

    def free_motion(self, factorization: SymmetricFactorization, phi: float) -> MobilitySolution:
        omega_e1, _, traction_e1, traction_e2 = self._responses(factorization)
        double = 2.0 * jnp.asarray(phi)
        return MobilitySolution(
            jnp.cos(double) * traction_e1 + jnp.sin(double) * traction_e2,
            jnp.zeros(2),
            -0.5 + jnp.cos(double) * omega_e1,
        )

    def omega_zero(self, factorization: SymmetricFactorization) -> tuple[float, float]:
        """Omega(phi = 0) and its derivative in the slip length (one more solve with the same LU)."""
        omega_e1, derivative, _, _ = self._responses(factorization)
        return float(omega_e1) - 0.5, float(derivative)

    def law(self, factorization: SymmetricFactorization) -> BrethertonLaw:
        return BrethertonLaw(self.omega_zero(factorization)[0])

    def field(self, factorization: SymmetricFactorization) -> RigidField:
        omega_e1, _, traction_e1, traction_e2 = self._responses(factorization)
        return RigidField(
            jnp.stack([jnp.asarray(-0.5), omega_e1, jnp.asarray(0.0)]),
            jnp.stack([jnp.zeros_like(traction_e1), traction_e1, traction_e2]),
        )

    def health(self, factorization: SymmetricFactorization, slip_length: float) -> SolveHealth:
        return _odd_health(
            self.surface, self.symmetry, self.systems.odd, factorization.odd, jnp.asarray(slip_length, dtype=float)
        )

    def rotation_response(self, slip_length: float) -> tuple[float, np.ndarray]:
        self._check_slip(slip_length)
        torque, traction = _symmetric_resistance(
            self.surface, self.symmetry, self.systems, jnp.asarray(slip_length, dtype=float)
        )
        return float(torque), np.asarray(traction)


RigidBody = AbstractRigidBody  # the type every rigid solver returns


class OddSolve(eqx.Module):
    """The odd system solved at one slip length (final class): ``omega`` = Omega(0), ``slope`` =
    dOmega(0)/d(slip), and the ``health`` of Omega(0) from the same factors (a few triangular solves,
    ~2 ms on 1300 nodes: cheaper than a second program to load per grid)."""

    omega: Float[Array, ""]
    slope: Float[Array, ""]
    health: SolveHealth
    slip_length: Float[Array, ""]


@persistent_jit(static_argnames=("near_panels", "levels"))
def _assemble_odd(surface: Surface, symmetry: NodeSymmetry, near_panels: int, levels: int):
    """The quarter's rows of S and D folded as they are assembled (:mod:`dynplate.stokes.folded_assembly`)
    into the odd system, in one program (the even class is never formed), and the near-field margin."""
    single, double, near = assemble_folded_operators(
        surface, symmetry, ODD, near_panels=near_panels, levels=levels, compact=True
    )
    return odd_system(surface, symmetry, single, double), near.margin


@persistent_jit
def _solve_odd_at(surface, symmetry, system: OddSystem, slip_length) -> OddSolve:
    factorization = factorize(system.at(slip_length))
    odd = solve_odd(surface, symmetry, factorization, system.slip)
    health = _odd_health(surface, symmetry, system, factorization, slip_length)
    return OddSolve(odd.omega - 0.5, odd.omega_slip_derivative, health, slip_length)


@persistent_jit
def solve_odd_batch(surface, symmetry, system: OddSystem, slip_lengths) -> Float[Array, " S"]:
    """Omega(0) at each of ``slip_lengths`` (S,) from one assembled odd system: one batched program, an
    LU per slip length (what a sweep over the slip shares, :mod:`dynplate.sweeps.blocks`)."""
    rhs = odd_rhs(surface, symmetry)

    def omega_zero(slip_length):
        return factorize(system.at(slip_length)).solve(rhs)[-1] - 0.5

    return jax.vmap(omega_zero)(slip_lengths)


@dataclass(frozen=True)
class OddRigidBody:
    """The odd (E1) class alone of a doubly symmetric rigid platelet, with the double layer (final
    class; build with :func:`assemble_odd_body`): Omega(0) and dOmega(0)/d(slip) at any slip length from
    one LU of the (2T + 1)^2 odd system each, what a root in the slip length needs. Its system is
    :class:`SymmetricRigidBody`'s odd one (tested)."""

    shape: BodyShape
    surface: Surface
    symmetry: NodeSymmetry
    system: OddSystem
    margin: float

    def solve_at(self, slip_length: float) -> OddSolve:
        """Omega(0), dOmega(0)/d(slip) and the health of Omega(0) at ``slip_length`` (lambda/a)."""
        return _solve_odd_at(self.surface, self.symmetry, self.system, jnp.asarray(slip_length, dtype=float))

    def warm_solves(self) -> "OddRigidBody":
        """Load the solve's program for this body's shapes without solving (the body, for chaining): a
        body assembled in a background thread is then ready to solve at once."""
        _solve_odd_at.warm(self.surface, self.symmetry, self.system, jnp.asarray(0.0))
        return self

    @property
    def quadrature_resolved(self) -> bool:
        return self.margin >= FAR_FIELD_MARGIN


def assemble_odd_body(platelet: Platelet, discretization: Discretization = Discretization()) -> OddRigidBody:
    """Assemble the odd system of ``platelet`` (undeformed, with the double layer; its slip length is
    not used). Raises RuntimeError when JAX is not in float64."""
    require_float64()
    shape = build_shape(platelet, discretization)
    surface = rigid_surface(shape)
    near_panels = near_panel_count(surface)
    symmetry = quarter_symmetry(surface)
    system, margin = _assemble_odd(surface, symmetry, near_panels, near_levels(surface, near_panels))
    return OddRigidBody(shape, surface, symmetry, system, float(margin))


def assemble_rigid_body(
    platelet: Platelet,
    discretization: Discretization = Discretization(),
    *,
    with_slip: bool | None = None,
    symmetric: bool = True,
) -> AbstractRigidBody:
    """Assemble the boundary integral operators of ``platelet`` (undeformed).

    ``with_slip`` (static) includes the double layer needed for slip_length > 0; by default it follows
    ``platelet.has_slip``. ``symmetric`` (default) folds the system onto one quarter
    (:class:`SymmetricRigidBody`); ``symmetric=False`` solves the whole system (:class:`FullRigidBody`).
    Raises RuntimeError when JAX is not in float64.
    """
    require_float64()
    shape = build_shape(platelet, discretization)
    surface = rigid_surface(shape)
    slip = platelet.has_slip if with_slip is None else bool(with_slip)
    near_panels = near_panel_count(surface)
    levels = near_levels(surface, near_panels)
    if not symmetric:
        operators = _assemble(surface, near_panels=near_panels, levels=levels, with_double_layer=slip, compact=True)
        return FullRigidBody(shape, surface, operators, slip)
    symmetry = quarter_symmetry(surface)
    operators = _assemble(
        surface, near_panels=near_panels, levels=levels, with_double_layer=slip, targets=symmetry.region, compact=True
    )
    systems = _fold(surface, symmetry, operators, slip=slip)
    return SymmetricRigidBody(shape, surface, operators, slip, symmetry, systems)


@dataclass(frozen=True)
class FlatBody:
    """A platelet's undeformed body solved at its own slip length: the body, its factors, its Bretherton
    law and the health record of Omega (:func:`dynplate.stokes.health.health_record`), what a flexible
    run starts from (final class; build with :func:`solve_flat_body`)."""

    body: AbstractRigidBody
    factorization: object
    law: BrethertonLaw
    health: dict


def solve_flat_body(platelet: Platelet, discretization: Discretization, tolerance: float | None) -> FlatBody:
    """Assemble and factor ``platelet`` undeformed; ``tolerance``: the one its health is judged by."""
    body = assemble_rigid_body(platelet, discretization)
    factorization = body.factor(platelet.slip_length)
    health = health_record(body.health(factorization, platelet.slip_length), tolerance, "Omega of the flat body")
    return FlatBody(body, factorization, body.law(factorization), health)
