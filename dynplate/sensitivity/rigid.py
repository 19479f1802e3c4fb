"""Derivatives of a rigid platelet's results in its aspect ratio a/b and slip length lambda/a.

Omega(0) comes from the quarter-folded odd system (:class:`~dynplate.stokes.rigid_body.OddRigidBody`),
here assembled as a function of a/b: the nodes move smoothly with a/b on the panel layout of the
platelet's own a/b (:func:`~dynplate.geometry.shapes.material_profile`), and one forward-mode pass
through the profile, the assembly and the solve gives dOmega(0)/d(a/b) and dOmega(0)/d(slip) at the
cost of about two assemblies. The derivative is the discretised result's, on the grid the result is
computed on. From it, exactly:

- B = 1 + 2 Omega(0):  dB = 2 dOmega(0);
- Omega(phi) = -1/2 + (B/2) cos 2phi:  dOmega(phi) = cos 2phi dOmega(0);
- phi_c = arccos(1/B)/2 (B > 1):  dphi_c = dB / (2 B sqrt(B^2 - 1));
- lambda_c (Omega(0; a/b, lambda_c) = 0, implicit function theorem):
  dlambda_c/d(a/b) = -(dOmega(0)/d(a/b)) / (dOmega(0)/d(slip));
- the rotational resistance (torque per unit rotation rate), from the same odd system.
"""

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import jax
import jax.numpy as jnp

from dynplate.core.platelet import Discretization, Platelet, require_float64
from dynplate.geometry import build_shape, rigid_surface, surface_from_points
from dynplate.geometry.shapes import ProfileLayout, material_profile, profile_layout
from dynplate.runtime.program_cache import persistent_jit
from dynplate.stokes.assembly import near_levels, near_panel_count
from dynplate.stokes.folded_assembly import assemble_folded_operators
from dynplate.stokes.rigid_body import OddRigidBody, assemble_odd_body
from dynplate.stokes.solve import OddSystem, factorize, odd_system, solve_odd, solve_odd_resistance
from dynplate.stokes.symmetry import ODD, quarter_symmetry

ASPECT_RATIO, SLIP_LENGTH = "aspect_ratio", "slip_length"


@dataclass(frozen=True)
class DifferentiatedLayout:
    """What a program differentiated in a/b keeps static: the profile's panel layout and the near
    field's sizes (a/b and the slip are traced: a fit in either compiles once)."""

    profile: ProfileLayout
    near_panels: int
    levels: int


def differentiated_layout(platelet: Platelet, discretization: Discretization) -> tuple[DifferentiatedLayout, object]:
    """The static layout of ``platelet`` on ``discretization`` and its quarter symmetry, for the
    programs that differentiate through the assembly (here and :mod:`dynplate.sensitivity.rheology`)."""
    surface = rigid_surface(build_shape(platelet, discretization))
    near_panels = near_panel_count(surface)
    layout = DifferentiatedLayout(
        profile_layout(platelet, discretization), near_panels, near_levels(surface, near_panels)
    )
    return layout, quarter_symmetry(surface)


def _odd_assembly(aspect_ratio, symmetry, layout: DifferentiatedLayout):
    """(surface, odd system) at a/b on the layout's panels."""
    material_s, material_eta = material_profile(layout.profile, aspect_ratio)
    surface = surface_from_points(jnp.stack([material_s, material_eta], axis=-1))
    single, double, _ = assemble_folded_operators(
        surface, symmetry, ODD, near_panels=layout.near_panels, levels=layout.levels, compact=True
    )
    return surface, odd_system(surface, symmetry, single, double)


def _odd_outputs(surface, symmetry, system: OddSystem, slip_length):
    """(Omega(0), rotational resistance) of the assembled odd system at ``slip_length``."""
    omega_zero = solve_odd(surface, symmetry, factorize(system.at(slip_length)), system.slip).omega - 0.5
    return jnp.stack([omega_zero, solve_odd_resistance(surface, symmetry, system, slip_length)[0]])


@persistent_jit(static_argnames="layout")
def _odd_tangents(aspect_ratio, slip_length, symmetry, layout: DifferentiatedLayout):
    """(values (2,), derivatives (2, 2)): Omega(0) and the resistance, and their derivatives in
    (a/b, slip). One forward-mode pass through the assembly (along a/b; the system is affine in the
    slip, so the slip's derivative needs the solves alone)."""
    assembled, along = jax.jvp(
        lambda ratio: _odd_assembly(ratio, symmetry, layout), (aspect_ratio,), (jnp.ones_like(aspect_ratio),)
    )
    values, by_ratio = jax.jvp(
        lambda body: _odd_outputs(body[0], symmetry, body[1], slip_length), (assembled,), (along,)
    )
    _, by_slip = jax.jvp(
        lambda slip: _odd_outputs(assembled[0], symmetry, assembled[1], slip),
        (slip_length,),
        (jnp.ones_like(slip_length),),
    )
    return values, jnp.stack([by_ratio, by_slip], axis=1)


@dataclass(frozen=True)
class RigidDerivatives:
    """Omega(0) and the rotational resistance of a rigid platelet with their derivatives in a/b and
    slip (``omega_zero_derivative``, ``resistance_derivative``: dicts keyed "aspect_ratio",
    "slip_length"), on one discretisation."""

    omega_zero: float
    resistance: float
    omega_zero_derivative: dict
    resistance_derivative: dict

    @property
    def bretherton(self) -> float:
        return 1.0 + 2.0 * self.omega_zero

    def bretherton_derivative(self) -> dict:
        """dB = 2 dOmega(0)."""
        return {key: 2.0 * value for key, value in self.omega_zero_derivative.items()}

    def omega_derivative(self, phi: float) -> dict:
        """dOmega(phi) = cos 2phi dOmega(0)."""
        return {key: math.cos(2.0 * phi) * value for key, value in self.omega_zero_derivative.items()}

    def aligned_angle_derivative(self) -> dict | None:
        """dphi_c = dB / (2 B sqrt(B^2 - 1)); None where the body tumbles (B <= 1)."""
        b = self.bretherton
        if not b > 1.0:
            return None
        return {key: value / (2.0 * b * math.sqrt(b * b - 1.0)) for key, value in self.bretherton_derivative().items()}

    def aligned_angle(self) -> float | None:
        """phi_c = arctan(2 sqrt(Omega(0) (1 + Omega(0)))) / 2 (cancellation-free near B = 1); None
        where the body tumbles."""
        w = self.omega_zero
        return 0.5 * math.atan(2.0 * math.sqrt(w * (1.0 + w))) if w > 0.0 else None

    def period(self) -> float | None:
        """The tumbling period 2 pi / sqrt(1 - B^2) (|B| < 1), else None."""
        b = self.bretherton
        return 2.0 * math.pi / math.sqrt((1.0 - b) * (1.0 + b)) if abs(b) < 1.0 else None

    def period_derivative(self) -> dict | None:
        """dT = 2 pi B dB / (1 - B^2)^(3/2); None where the body does not tumble."""
        b = self.bretherton
        if not abs(b) < 1.0:
            return None
        factor = 2.0 * math.pi * b / ((1.0 - b) * (1.0 + b)) ** 1.5
        return {key: factor * value for key, value in self.bretherton_derivative().items()}

    def critical_slip_derivative(self) -> dict:
        """dlambda_c/d(a/b) at a root Omega(0) = 0 (implicit function theorem); these derivatives must be
        taken at lambda_c."""
        return {ASPECT_RATIO: -self.omega_zero_derivative[ASPECT_RATIO] / self.omega_zero_derivative[SLIP_LENGTH]}


@persistent_jit
def _slip_tangents(surface, symmetry, system: OddSystem, slip_length):
    """(values (2,), derivatives (2, 1)) of Omega(0) and the resistance in the slip alone: the
    assembled odd system is the same at every slip length."""
    values, derivative = jax.jvp(
        lambda slip: _odd_outputs(surface, symmetry, system, slip), (slip_length,), (jnp.ones_like(slip_length),)
    )
    return values, derivative[:, None]


@lru_cache(maxsize=8)
def _odd_body(platelet: Platelet, discretization: Discretization) -> OddRigidBody:
    """The odd system of a platelet (its slip length set to 0: the assembly does not depend on it), kept
    for the next evaluation at another slip length (a fit of the slip assembles once)."""
    return assemble_odd_body(platelet, discretization)


def rigid_derivatives(
    platelet: Platelet, discretization: Discretization = Discretization(), *, aspect_ratio: bool = True
) -> RigidDerivatives:
    """Omega(0), the resistance and their derivatives for ``platelet`` on ``discretization``: in the
    slip length, and in a/b where ``aspect_ratio`` (the costlier pass through the assembly)."""
    require_float64()
    if platelet.shape == "circle":
        raise ValueError("a circle has no aspect ratio: its Omega = -1/2 at every slip length")
    slip = jnp.asarray(platelet.slip_length, dtype=float)
    if aspect_ratio:
        layout, symmetry = differentiated_layout(platelet, discretization)
        values, derivatives = _odd_tangents(jnp.asarray(platelet.aspect_ratio, dtype=float), slip, symmetry, layout)
        keys: tuple[str, ...] = (ASPECT_RATIO, SLIP_LENGTH)
    else:
        body = _odd_body(replace(platelet, slip_length=0.0), discretization)
        values, derivatives = _slip_tangents(body.surface, body.symmetry, body.system, slip)
        keys = (SLIP_LENGTH,)
    return RigidDerivatives(
        float(values[0]),
        float(values[1]),
        {key: float(derivatives[0, k]) for k, key in enumerate(keys)},
        {key: float(derivatives[1, k]) for k, key in enumerate(keys)},
    )
