"""The particle stresslet of a rigid platelet in shear and the dilute suspension's intrinsic viscosity
(issue 12, item 3, deterministic part).

Stresslet (2D, per unit depth; eta = shear rate = a = 1):

    S_ij = closed integral of [ (x_i f_j + x_j f_i) / 2 - (u_i n_j + u_j n_i) ] dl,

f = sigma . n the traction on the body (n outward), u the fluid velocity on the surface. The rigid
motion's part of u integrates to zero (its gradient is antisymmetric), so only the slip velocity
u_sl = lambda (f . t) t remains in the second term. For a body with two mirror symmetries the
responses to the unit flows W, E1, E2 (:data:`dynplate.rigid.UNIT_FLOWS`) give the body-frame
stresslet at every phi, S_b(phi) = S_W + cos 2phi S_E1 + sin 2phi S_E2 (the body-frame shear is
W + cos 2phi E1 + sin 2phi E2), and the lab-frame one is R S_b R^T. In a dilute suspension of area
fraction phi_a (number density n = phi_a / A_p) the particle stress is n S, so

    intrinsic viscosity [eta] = S_xy / A_p,   first normal stress coefficient (S_xx - S_yy) / A_p,

per area fraction, A_p the body's area (1/2 closed integral of x . n dl). Checked: a disk without slip
gives [eta] = 2 (Brady 1984's 2D Einstein coefficient); with slip 2 (1 + 2 lambda) / (1 + 4 lambda),
derived in ``tests/test_rheology.py`` from the stream function.
"""

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from .rigid import AbstractRigidBody


@dataclass(frozen=True)
class StressletLaw:
    """The body-frame stresslets of the unit flows (3, 2, 2: W, E1, E2) and the body's area."""

    responses: np.ndarray
    area: float

    def lab(self, phi: float | np.ndarray) -> np.ndarray:
        """S (..., 2, 2) in the lab frame at orientation(s) ``phi``."""
        phi = np.asarray(phi, dtype=float)
        body = (self.responses[0] + np.cos(2 * phi)[..., None, None] * self.responses[1]
                + np.sin(2 * phi)[..., None, None] * self.responses[2])
        c, s = np.cos(phi), np.sin(phi)
        rotation = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
        return rotation @ body @ np.swapaxes(rotation, -1, -2)

    def intrinsic_viscosity(self, phi) -> np.ndarray:
        return self.lab(phi)[..., 0, 1] / self.area

    def normal_stress_coefficient(self, phi) -> np.ndarray:
        stress = self.lab(phi)
        return (stress[..., 0, 0] - stress[..., 1, 1]) / self.area


def _stresslet(surface, traction, slip_length: float):
    """S (2, 2) of the traction (N, 2) on ``surface``, both in the body frame (module docstring)."""
    x, n = surface.nodes, surface.node_normals
    t = surface.tangent.reshape(-1, 2)
    w = surface.weights.reshape(-1)
    moment = jnp.einsum("n,ni,nj->ij", w, x, traction)
    slip_velocity = slip_length * jnp.sum(traction * t, axis=1)[:, None] * t
    velocity = jnp.einsum("n,ni,nj->ij", w, slip_velocity, n)
    return 0.5 * (moment + moment.T) - (velocity + velocity.T)


def stresslet_law(body: AbstractRigidBody, factorization, slip_length: float) -> StressletLaw:
    """The stresslets of ``body`` from its system ``factorization`` factored at ``slip_length`` (the
    one its Bretherton law comes from; module docstring)."""
    field = body.field(factorization)
    responses = [_stresslet(body.surface, traction, slip_length) for traction in field.traction_responses]
    x, n, w = body.surface.nodes, body.surface.node_normals, body.surface.weights.reshape(-1)
    area = 0.5 * float(jnp.sum(w * jnp.sum(x * n, axis=1)))
    return StressletLaw(np.asarray(jnp.stack(responses)), area)


def stresslet_at(body: AbstractRigidBody, factorization, slip_length: float, phi: float) -> np.ndarray:
    """S (2, 2), lab frame, from a direct solve of the free body at ``phi`` (no superposition)."""
    motion = body.free_motion(factorization, phi)
    c, s = np.cos(phi), np.sin(phi)
    rotation = np.array([[c, -s], [s, c]])
    return rotation @ np.asarray(_stresslet(body.surface, motion.traction, slip_length)) @ rotation.T


ORBIT_POINTS = 4096  # trapezoidal points over a half turn (spectral for the periodic integrand)


@dataclass(frozen=True)
class DeterministicRheology:
    """The dilute suspension's coefficients (per area fraction) of a platelet following its
    deterministic motion: at phi_c when it aligns, time-averaged over the orbit when it tumbles."""

    intrinsic_viscosity: float
    normal_stress_coefficient: float
    stresslet: np.ndarray  # lab frame, aligned or time-averaged
    particle_area: float
    motion: str

    def record(self) -> dict:
        return {"intrinsic_viscosity": self.intrinsic_viscosity,
                "normal_stress_coefficient": self.normal_stress_coefficient,
                "particle_area": self.particle_area, "peclet": None, "motion": self.motion,
                "stresslet_xx": float(self.stresslet[0, 0]), "stresslet_xy": float(self.stresslet[0, 1]),
                "stresslet_yy": float(self.stresslet[1, 1])}


def deterministic_rheology(law: StressletLaw, bretherton: float) -> DeterministicRheology:
    """Aligned (B > 1): the stresslet at phi_c; tumbling: its average over the orbit weighted by the
    time spent at each angle, 1 / |Omega(phi)|."""
    if bretherton > 1.0:
        phi_c = 0.5 * np.arccos(1.0 / bretherton)
        stresslet, motion = law.lab(phi_c), "aligned"
    else:
        phi = np.arange(ORBIT_POINTS) * np.pi / ORBIT_POINTS
        weights = 1.0 / np.abs(-0.5 + 0.5 * bretherton * np.cos(2 * phi))
        stresslet = np.einsum("k,kij->ij", weights, law.lab(phi)) / weights.sum()
        motion = "tumbling (time average over the orbit)"
    return DeterministicRheology(float(stresslet[0, 1] / law.area),
                                 float((stresslet[0, 0] - stresslet[1, 1]) / law.area), stresslet, law.area,
                                 motion)
