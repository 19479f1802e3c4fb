"""What a dynamic-shape run records of each saved state, and the seed it starts from.

The shape is read in the body frame of the quasi-static convention (the tangent at the centre:
phi = alpha(0), theta(s) = phi - alpha(s), CONVENTIONS.md) at ``SAMPLE_POINTS`` Gauss-Legendre points of
the span (so that projections on the free-beam modes are integrals with spectral accuracy): theta,
the centreline (s0, n0) in that frame, and the deflection n0(+-1) of the two tips (the centreline
continued over the edge pieces, as the paper's n0(-1)).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from dynplate.core.perturbation import mode_shape
from dynplate.coupled.dynamic_shape import DynamicBody, shape_motion
from dynplate.elastic.span import (
    FaceCut,
    Span,
    chebyshev_coefficients,
    chebyshev_values,
    face_cut,
    integration_matrix,
)
from dynplate.geometry.shapes import BodyShape
from dynplate.numerics.legendre import gauss_legendre

SAMPLE_POINTS = 64


class ShapeSampler(eqx.Module):
    """Fixed maps from the state c to the shape at the sample points, and the faces' cut for the
    tension at the face nodes (numpy leaves)."""

    s: np.ndarray
    weights: np.ndarray
    angle: np.ndarray
    centreline: np.ndarray
    cut: FaceCut
    cut_angle: np.ndarray


def shape_sampler(span: Span, shape: BodyShape, points: int = SAMPLE_POINTS) -> ShapeSampler:
    x, w = gauss_legendre(points)
    samples = span.sample_angle.shape[0]
    cut = face_cut(shape)
    return ShapeSampler(
        s=span.half_length * np.asarray(x),
        weights=span.half_length * np.asarray(w),
        angle=chebyshev_values(np.asarray(x), span.modes),
        centreline=integration_matrix(np.asarray(x), samples, span.half_length),
        cut=cut,
        cut_angle=chebyshev_values(cut.s / span.half_length, span.modes),
    )


def tension_of(sampler: ShapeSampler, surface_weights, traction, c):
    """The axial tension l(s) = N(s) . t(s) at the face nodes: N(s) = -(the fluid force on the part of
    the body before s), the force the part beyond s exerts on it (a massless body: every part is in
    balance), from the traction per unit s of the two faces over each s, g = f+ dl+/ds + f- dl-/ds,
    integrated from the left edge piece's force."""
    cut = sampler.cut
    load = (
        traction[cut.top] * surface_weights[cut.top, None] + traction[cut.bottom] * surface_weights[cut.bottom, None]
    ) / jnp.asarray(cut.ds)[:, None]
    edge_force = jnp.sum(traction[cut.left_edge] * surface_weights[cut.left_edge, None], axis=0)
    internal = -(edge_force[None, :] + jnp.asarray(cut.cumulative) @ load)
    alpha = jnp.asarray(sampler.cut_angle) @ c
    return internal[:, 0] * jnp.cos(alpha) + internal[:, 1] * jnp.sin(alpha)


def _rotate(vectors, angle):
    c, s = jnp.cos(angle), jnp.sin(angle)
    return jnp.stack([c * vectors[..., 0] + s * vectors[..., 1], -s * vectors[..., 0] + c * vectors[..., 1]], axis=-1)


def observe_shape(body: DynamicBody, sampler: ShapeSampler, c, slip_length, rigidity) -> dict:
    """The record of one state (pure and traceable): phi, Omega = dphi/dt, theta and the body-frame
    centreline at the sample points, the tips' deflection n0(-1), n0(1), the bending energy, its rate,
    the traction's work rate on the body, the power-balance residual (their difference over the
    larger of |bending power| and the dissipation scale, module :mod:`dynplate.coupled.dynamic_shape`),
    |dc/dt|, the midpoint velocity, the near-field margin, the lab-frame stresslet (S_xx, S_xy, S_yy)
    and the tension at the face nodes."""
    span = body.span
    motion = shape_motion(body, c, slip_length, rigidity)
    centre = jnp.asarray(span.centre)
    phi = centre @ c
    alpha = jnp.asarray(sampler.angle) @ c
    tangent_samples = jnp.stack(
        [jnp.cos(jnp.asarray(span.sample_angle) @ c), jnp.sin(jnp.asarray(span.sample_angle) @ c)], axis=-1
    )
    centreline = _rotate(jnp.asarray(sampler.centreline) @ tangent_samples, phi)
    ends = span.centreline_ends(c)
    end_angles = jnp.asarray(span.ends) @ c
    tips = ends + span.corner_radius * jnp.stack(
        [jnp.array([-1.0, 1.0]) * jnp.cos(end_angles), jnp.array([-1.0, 1.0]) * jnp.sin(end_angles)], axis=-1
    )
    deflection = _rotate(tips, phi)[:, 1]
    residual = jnp.abs(motion.bending_power - motion.fluid_power) / jnp.maximum(
        jnp.abs(motion.bending_power), jnp.finfo(float).tiny
    )
    return {
        "phi": phi,
        "coefficients": c,
        "omega": centre @ motion.rates,
        "theta": phi - alpha,
        "centreline": centreline,
        "deflection": deflection,
        "bending_energy": motion.bending_energy,
        "bending_power": motion.bending_power,
        "fluid_power": motion.fluid_power,
        "power_residual": residual,
        "shape_rate": jnp.max(jnp.abs(motion.rates[1:])),
        "translation": motion.translation,
        "margin": motion.margin,
        "stresslet": motion.stresslet.reshape(-1)[jnp.array([0, 1, 3])],
        "tension": tension_of(sampler, motion.surface_weights, motion.traction, c),
    }


def seed_coefficients(span: Span, phi0: float, mode: str | None, amplitude: float) -> np.ndarray:
    """The state of a straight platelet at phi0, bent by ``amplitude`` (max deflection / a) of the
    free-beam ``mode`` (None: straight): alpha(s) = phi0 + A w'(s) with w the mode normalised to
    max |w| = 1 (:func:`dynplate.core.perturbation.mode_shape`; d/ds = (1/L) d/dx)."""
    coefficients = np.zeros(span.modes)
    coefficients[0] = phi0
    if mode is not None and amplitude > 0.0:
        coefficients += chebyshev_coefficients(
            lambda x: amplitude * mode_shape(mode, x, derivative=True) / span.half_length, span.modes
        )
    return coefficients


def mode_amplitudes(x: np.ndarray, weights: np.ndarray, centreline: np.ndarray, modes) -> dict:
    """Projections of the body-frame deflection n0(s) (rows of ``centreline`` (T, S, 2), at the points
    x = s / L with quadrature ``weights``) on the free-beam modes: a_k(t) = int n0 w_k ds / int w_k^2 ds
    (orthogonal to the rigid motions, so the frame's choice does not enter)."""
    result = {}
    for name in modes:
        shape = mode_shape(name, x)
        result[name] = (centreline[..., 1] @ (weights * shape)) / float(weights @ shape**2)
    return result
