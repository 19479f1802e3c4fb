"""Derivatives of a rigid platelet suspension's intrinsic viscosity [eta] and first normal stress
coefficient in a/b, the slip length and (Brownian) Pe.

The stresslet law (:class:`~dynplate.suspension.rheology.StressletLaw`: the unit flows' and the unit
rotation's stresslets, zeta_r, the area) is differentiated by forward mode through the quarter-folded
assembly and solves (as :mod:`dynplate.sensitivity.rigid` does Omega(0)); a law's tangent is a law
itself (every stresslet is linear in it). Then, exactly:

- aligned (B > 1): S = S_lab(phi_c), dS = dS_lab(phi_c) + S_lab'(phi_c) dphi_c (S_lab a trigonometric
  polynomial of degree 2 in 2phi, differentiated term by term);
- tumbling: S = sum_k rho^k a_k (the orbit's moments, rho = B / (1 + sqrt(1 - B^2))), with
  drho/dB = 1 / (sqrt(1 - B^2) (1 + sqrt(1 - B^2)));
- Brownian: the psi-average and the thermal couple's stresslet are linear in the law and in psi's
  coefficients, whose tangent is :func:`~dynplate.sensitivity.brownian.coefficients_derivative`
  (the couple's part also carries 1/Pe).

[eta] = S_xy / A_p and (S_xx - S_yy) / A_p are then differentiated with the area A_p.
"""

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import jax
import jax.numpy as jnp
import numpy as np

from dynplate.core.platelet import Discretization, Platelet, require_float64
from dynplate.geometry import surface_from_points
from dynplate.geometry.panels import enclosed_area
from dynplate.geometry.shapes import material_profile
from dynplate.runtime.program_cache import persistent_jit
from dynplate.sensitivity.brownian import coefficients_derivative
from dynplate.sensitivity.rigid import DifferentiatedLayout, differentiated_layout
from dynplate.stokes.assembly import assemble_operators
from dynplate.stokes.rigid_body import SymmetricRigidBody, assemble_rigid_body
from dynplate.stokes.solve import (
    FoldedSystems,
    SymmetricFactorization,
    factorize,
    fold_systems,
    solve_even,
    solve_odd,
    solve_odd_resistance,
)
from dynplate.stokes.stresslet import body_stresslet
from dynplate.stokes.symmetry import EVEN, ODD, unfold
from dynplate.suspension.fokker_planck import Drift, OrientationStatistics
from dynplate.suspension.rheology import StressletLaw, brownian_stress, lab_series, psi_average

ASPECT_RATIO, SLIP_LENGTH = "aspect_ratio", "slip_length"


def _law_vector(surface, symmetry, systems: FoldedSystems, slip_length):
    """[S_W, S_E1, S_E2 (body frame), S_rot, zeta_r (> 0), area, Omega(0)] as one vector (20,)."""
    factors = SymmetricFactorization(
        factorize(systems.odd.at(slip_length)),
        factorize(systems.even_base + slip_length * systems.even_slip),
        systems.odd.slip,
    )
    count = surface.nodes.shape[0]
    odd = solve_odd(surface, symmetry, factors.odd, factors.odd_slip_derivative)
    traction_e1 = unfold(odd.traction, symmetry, ODD, count)
    traction_e2 = unfold(solve_even(surface, symmetry, factors), symmetry, EVEN, count)
    torque, rotation = solve_odd_resistance(surface, symmetry, systems.odd, slip_length)
    stresslets = [body_stresslet(surface, t, slip_length) for t in (traction_e1, traction_e2)]
    rotation_stresslet = body_stresslet(surface, unfold(rotation, symmetry, ODD, count), slip_length)
    return jnp.concatenate(
        [
            jnp.zeros(4),
            *(s.ravel() for s in stresslets),
            rotation_stresslet.ravel(),
            jnp.stack([-torque, enclosed_area(surface), odd.omega - 0.5]),
        ]
    )


@persistent_jit(static_argnames="layout")
def _law_tangents(aspect_ratio, slip_length, symmetry, layout: DifferentiatedLayout):
    """(law vector, its derivatives (20, 2) in (a/b, slip)): one forward-mode pass through the assembly
    along a/b; the slip's derivative needs the solves alone (the systems are affine in it)."""

    def assembled(ratio):
        material_s, material_eta = material_profile(layout.profile, ratio)
        surface = surface_from_points(jnp.stack([material_s, material_eta], axis=-1))
        operators = assemble_operators(
            surface,
            near_panels=layout.near_panels,
            levels=layout.levels,
            with_double_layer=True,
            targets=symmetry.region,
            compact=True,
        )
        return surface, fold_systems(surface, symmetry, operators, slip=True)

    body, along = jax.jvp(assembled, (aspect_ratio,), (jnp.ones_like(aspect_ratio),))
    values, by_ratio = jax.jvp(lambda b: _law_vector(b[0], symmetry, b[1], slip_length), (body,), (along,))
    _, by_slip = jax.jvp(
        lambda slip: _law_vector(body[0], symmetry, body[1], slip), (slip_length,), (jnp.ones_like(slip_length),)
    )
    return values, jnp.stack([by_ratio, by_slip], axis=1)


@persistent_jit
def _law_slip_tangent(surface, symmetry, systems: FoldedSystems, slip_length):
    values, derivative = jax.jvp(
        lambda slip: _law_vector(surface, symmetry, systems, slip), (slip_length,), (jnp.ones_like(slip_length),)
    )
    return values, derivative[:, None]


@lru_cache(maxsize=4)
def _symmetric_body(platelet: Platelet, discretization: Discretization) -> SymmetricRigidBody:
    """The quarter-folded body with the double layer (its slip set to 0: the assembly does not depend
    on it), kept for the next evaluation at another slip length."""
    body = assemble_rigid_body(platelet, discretization, with_slip=True)
    assert isinstance(body, SymmetricRigidBody)
    return body


def _law(vector: np.ndarray) -> StressletLaw:
    return StressletLaw(vector[:12].reshape(3, 2, 2), vector[12:16].reshape(2, 2), float(vector[16]), float(vector[17]))


@dataclass(frozen=True)
class LawDerivatives:
    """A rigid platelet's stresslet law and Omega(0), with their tangents along a/b and the slip
    (``tangents``: {"aspect_ratio" | "slip_length": (law tangent, dOmega(0))})."""

    law: StressletLaw
    omega_zero: float
    tangents: dict


def law_derivatives(platelet: Platelet, discretization: Discretization, *, aspect_ratio: bool = True) -> LawDerivatives:
    """The stresslet law of ``platelet`` and its tangents in the slip and, where ``aspect_ratio``, in
    a/b (the costlier pass through the assembly)."""
    require_float64()
    if platelet.shape == "circle":
        raise ValueError("a circle has no aspect ratio")
    slip = jnp.asarray(platelet.slip_length, dtype=float)
    if aspect_ratio:
        layout, symmetry = differentiated_layout(platelet, discretization)
        values, derivatives = _law_tangents(jnp.asarray(platelet.aspect_ratio, dtype=float), slip, symmetry, layout)
        keys: tuple[str, ...] = (ASPECT_RATIO, SLIP_LENGTH)
    else:
        body = _symmetric_body(replace(platelet, slip_length=0.0), discretization)
        values, derivatives = _law_slip_tangent(body.surface, body.symmetry, body.systems, slip)
        keys = (SLIP_LENGTH,)
    values, derivatives = np.asarray(values), np.asarray(derivatives)
    return LawDerivatives(
        _law(values),
        float(values[18]),
        {key: (_law(derivatives[:, k]), float(derivatives[18, k])) for k, key in enumerate(keys)},
    )


def coefficient_derivatives(
    stresslet: np.ndarray, d_stresslet: np.ndarray, area: float, d_area: float
) -> tuple[float, float]:
    """d[eta] and d(normal stress coefficient) from S, dS, A_p, dA_p."""

    def d_ratio(value, d_value):
        return d_value / area - value * d_area / area**2

    return (
        float(d_ratio(stresslet[0, 1], d_stresslet[0, 1])),
        float(d_ratio(stresslet[0, 0] - stresslet[1, 1], d_stresslet[0, 0] - d_stresslet[1, 1])),
    )


def _lab_slope(law: StressletLaw, phi: float) -> np.ndarray:
    """dS_lab/dphi at ``phi``, term by term of its series in 2k phi."""
    cosines, sines = lab_series(law.lab)
    k = 2.0 * np.arange(cosines.shape[0])[:, None, None]
    angle = k * phi
    return np.sum(k * (-cosines * np.sin(angle) + sines * np.cos(angle)), axis=0)


def deterministic_derivative(law: StressletLaw, tangent: StressletLaw, bretherton: float, d_bretherton: float):
    """(d[eta], dN) of the deterministic suspension along a law tangent and dB."""
    if bretherton > 1.0:
        phi_c = 0.5 * math.acos(1.0 / bretherton)
        d_phi = d_bretherton / (2.0 * bretherton * math.sqrt(bretherton**2 - 1.0))
        stresslet = law.lab(phi_c)
        d_stresslet = tangent.lab(phi_c) + _lab_slope(law, phi_c) * d_phi
    else:
        root = math.sqrt((1.0 - bretherton) * (1.0 + bretherton))
        rho = bretherton / (1.0 + root)
        d_rho = d_bretherton / (root * (1.0 + root))
        cosines, _ = lab_series(law.lab)
        d_cosines, _ = lab_series(tangent.lab)
        k = np.arange(cosines.shape[0])
        moments = rho**k
        d_moments = k * rho ** np.maximum(k - 1, 0) * d_rho
        stresslet = np.tensordot(moments, cosines, axes=1)
        d_stresslet = np.tensordot(d_moments, cosines, axes=1) + np.tensordot(moments, d_cosines, axes=1)
    return coefficient_derivatives(stresslet, d_stresslet, law.area, tangent.area)


def averaged_derivative(
    flat: StressletLaw,
    flat_tangent: StressletLaw,
    series: tuple[np.ndarray, np.ndarray],
    d_series: tuple[np.ndarray, np.ndarray],
    drift: Drift,
    statistics: OrientationStatistics,
    dw: np.ndarray,
    d_peclet: float,
):
    """(d[eta], dN) of a Brownian suspension: the psi-average of the hydrodynamic stresslet (its
    cosine and sine coefficients ``series`` in 2k phi, their tangent ``d_series``) plus the thermal
    couple's stresslet of the ``flat`` law (tangent ``flat_tangent``), along the change ``dw`` of the
    drift's complex coefficients and ``d_peclet``."""
    moved = replace(statistics, coefficients=coefficients_derivative(drift, statistics, dw, d_peclet))
    brownian = brownian_stress(flat, statistics)
    stresslet = psi_average(*series, statistics) + brownian
    d_stresslet = (
        psi_average(*d_series, statistics)
        + psi_average(*series, moved)
        + brownian_stress(flat_tangent, statistics)
        + brownian_stress(flat, moved)
        - brownian * d_peclet / statistics.peclet
    )
    return coefficient_derivatives(stresslet, d_stresslet, flat.area, flat_tangent.area)


def brownian_derivative(
    law: StressletLaw,
    tangent: StressletLaw,
    drift: Drift,
    statistics: OrientationStatistics,
    d_bretherton: float,
    d_peclet: float,
):
    """(d[eta], dN) of the rigid Brownian suspension (:func:`~dynplate.suspension.rheology.brownian_rheology`)
    along a law tangent, dB and dPe."""
    dw = np.zeros(drift.harmonics + 1, dtype=complex)
    dw[1] = 0.25 * d_bretherton  # w_1 = B/4 of the rigid drift -1/2 + (B/2) cos 2phi
    return averaged_derivative(
        law, tangent, lab_series(law.lab), lab_series(tangent.lab), drift, statistics, dw, d_peclet
    )


def zero_tangent(law: StressletLaw) -> StressletLaw:
    return StressletLaw(np.zeros_like(law.responses), np.zeros_like(law.rotation), 0.0, 0.0)
