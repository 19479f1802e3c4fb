"""The particle stresslet of a rigid platelet in shear and the dilute suspension's intrinsic viscosity
and first normal stress coefficient, deterministic and Brownian.

Stresslet S (2D, per unit depth; eta = shear rate = a = 1) of the traction and the slip velocity
(:func:`dynplate.stokes.stresslet.body_stresslet`: the rigid motion's part integrates to zero).
For a body with two mirror symmetries the responses to the unit flows W, E1, E2
(:data:`dynplate.stokes.rigid_body.UNIT_FLOWS`) give the body-frame stresslet at every phi, S_b(phi) =
S_W + cos 2phi S_E1 + sin 2phi S_E2 (the body-frame shear is W + cos 2phi E1 + sin 2phi E2), and the
lab-frame one is R S_b R^T. In a dilute suspension of area fraction phi_a (number density n = phi_a /
A_p) the particle stress is n S, so

    intrinsic viscosity [eta] = S_xy / A_p,   first normal stress coefficient (S_xx - S_yy) / A_p,

per area fraction, A_p the body's area (1/2 closed integral of x . n dl). Checked: a disk without slip
gives [eta] = 2 (Brady 1984's 2D Einstein coefficient); with slip 2 (1 + 2 lambda) / (1 + 4 lambda),
derived in ``tests/test_rheology.py`` from the stream function.

Brownian suspensions (Pe = shear rate / D_r, :mod:`dynplate.suspension.fokker_planck`). The particle stress is the
psi-average of the free body's stresslet plus the stresslet that the thermal couple
L_B = -kT d(ln psi)/dphi drives: a couple L turns the body at L / zeta_r in quiescent fluid, with the
stresslet (L / zeta_r) S_rot(phi), S_rot that of the unit-rate rotation (body frame
s_rot (e_1 e_2 + e_2 e_1) by the two mirrors; reciprocity gives s_rot = -zeta_r B / 2, tested).
With kT / zeta_r = 1 / Pe and an integration by parts over the periodic phi,

    S_Brownian = -(1/Pe) int S_rot psi' dphi = (1/Pe) < dS_rot / dphi >_psi
               = -(4 s_rot / Pe) (<p p> - I / 2),      p = (cos phi, sin phi),

so it is -2 s_rot <sin 2phi> / Pe in S_xy, positive for B > 0: averaging the free body's stresslet
over psi alone misses it (it stays finite as Pe -> 0, and vanishes as 1/Pe for Pe -> infinity, where
the psi average tends to the deterministic time average over the orbit).
Every lab-frame stresslet here is a trigonometric polynomial of degree 2 in 2phi, so its psi-average
is exact from the moments <cos 2k phi>, <sin 2k phi>, k <= 2 (and k <= 4 for the derivative series).
"""

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from dynplate.geometry.panels import enclosed_area
from dynplate.numerics.orbit_average import rigid_orbit_moments
from dynplate.numerics.trigonometric import trig_interpolant
from dynplate.stokes.rigid_body import AbstractRigidBody
from dynplate.stokes.stresslet import body_stresslet
from dynplate.suspension.fokker_planck import OrientationStatistics

SERIES_SAMPLES = 8  # angles k pi / 8: exact for the degree-2 trigonometric polynomials in 2 phi


def to_lab(phi: np.ndarray, body: np.ndarray) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    rotation = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    return rotation @ body @ np.swapaxes(rotation, -1, -2)


def lab_series(function) -> tuple[np.ndarray, np.ndarray]:
    """Cosine and sine coefficients (k = 0 .. 4, 2, 2) in 2k phi of a lab-frame stresslet law."""
    interpolant = trig_interpolant(function(np.arange(SERIES_SAMPLES) * np.pi / SERIES_SAMPLES))
    return np.asarray(interpolant.cosines), np.asarray(interpolant.sines)


def psi_average(cosines: np.ndarray, sines: np.ndarray, statistics: OrientationStatistics) -> np.ndarray:
    """< sum_k a_k cos 2k phi + b_k sin 2k phi >_psi from psi's coefficients (<e^{2ik phi}> = pi c_-k)."""
    moments = np.pi * statistics.coefficients[: cosines.shape[0]]
    return np.tensordot(moments.real, cosines, axes=1) - np.tensordot(moments.imag, sines, axes=1)


@dataclass(frozen=True)
class StressletLaw:
    """The body-frame stresslets of the unit flows (3, 2, 2: W, E1, E2) and of the unit-rate rotation in
    quiescent fluid (2, 2), the rotational resistance zeta_r (> 0) and the body's area."""

    responses: np.ndarray
    rotation: np.ndarray
    resistance: float
    area: float

    def lab(self, phi: float | np.ndarray) -> np.ndarray:
        """S (..., 2, 2) of the free body in the lab frame at orientation(s) ``phi``."""
        phi = np.asarray(phi, dtype=float)
        body = (
            self.responses[0]
            + np.cos(2 * phi)[..., None, None] * self.responses[1]
            + np.sin(2 * phi)[..., None, None] * self.responses[2]
        )
        return to_lab(phi, body)

    def rotation_lab(self, phi: float | np.ndarray) -> np.ndarray:
        """S_rot (..., 2, 2) in the lab frame: the stresslet per unit rotation rate."""
        phi = np.asarray(phi, dtype=float)
        return to_lab(phi, np.broadcast_to(self.rotation, phi.shape + (2, 2)))

    def intrinsic_viscosity(self, phi) -> np.ndarray:
        return self.lab(phi)[..., 0, 1] / self.area

    def normal_stress_coefficient(self, phi) -> np.ndarray:
        stress = self.lab(phi)
        return (stress[..., 0, 0] - stress[..., 1, 1]) / self.area


def stresslet_law(body: AbstractRigidBody, factorization, slip_length: float) -> StressletLaw:
    """The stresslets of ``body`` from its system ``factorization`` factored at ``slip_length`` (the
    one its Bretherton law comes from; module docstring)."""
    field = body.field(factorization)
    responses = [body_stresslet(body.surface, traction, slip_length) for traction in field.traction_responses]
    torque, traction = body.rotation_response(slip_length)
    rotation = body_stresslet(body.surface, jnp.asarray(traction), slip_length)
    area = float(enclosed_area(body.surface))
    return StressletLaw(np.asarray(jnp.stack(responses)), np.asarray(rotation), -torque, area)


def stresslet_at(body: AbstractRigidBody, factorization, slip_length: float, phi: float) -> np.ndarray:
    """S (2, 2), lab frame, from a direct solve of the free body at ``phi`` (no superposition)."""
    motion = body.free_motion(factorization, phi)
    c, s = np.cos(phi), np.sin(phi)
    rotation = np.array([[c, -s], [s, c]])
    return rotation @ np.asarray(body_stresslet(body.surface, motion.traction, slip_length)) @ rotation.T


@dataclass(frozen=True)
class SuspensionRheology:
    """The dilute suspension's coefficients (per area fraction) from the mean particle stresslet
    (lab frame, hydrodynamic plus Brownian; ``brownian_stresslet`` is the thermal couple's part, zero
    for the deterministic motion: at phi_c when it aligns, time-averaged over the orbit when it
    tumbles)."""

    stresslet: np.ndarray
    brownian_stresslet: np.ndarray
    particle_area: float
    peclet: float | None
    motion: str

    @property
    def intrinsic_viscosity(self) -> float:
        return float(self.stresslet[0, 1] / self.particle_area)

    @property
    def normal_stress_coefficient(self) -> float:
        return float((self.stresslet[0, 0] - self.stresslet[1, 1]) / self.particle_area)

    def record(self) -> dict:
        brownian = self.brownian_stresslet
        return {
            "intrinsic_viscosity": self.intrinsic_viscosity,
            "normal_stress_coefficient": self.normal_stress_coefficient,
            "brownian_intrinsic_viscosity": float(brownian[0, 1] / self.particle_area),
            "brownian_normal_stress_coefficient": float((brownian[0, 0] - brownian[1, 1]) / self.particle_area),
            "particle_area": self.particle_area,
            "peclet": self.peclet,
            "motion": self.motion,
            "stresslet_xx": float(self.stresslet[0, 0]),
            "stresslet_xy": float(self.stresslet[0, 1]),
            "stresslet_yy": float(self.stresslet[1, 1]),
        }


def deterministic_rheology(law: StressletLaw, bretherton: float) -> SuspensionRheology:
    """Aligned (B > 1): the stresslet at phi_c; tumbling: its average over the orbit weighted by the
    time spent at each angle, 1 / |Omega(phi)|, exact from the orbit's moments
    (:func:`dynplate.numerics.orbit_average.rigid_orbit_moments`) up to B = 1."""
    if bretherton > 1.0:
        phi_c = 0.5 * np.arccos(1.0 / bretherton)
        stresslet, motion = law.lab(phi_c), "aligned"
    else:  # the stresslet's series in 2k phi against the orbit's exact moments
        cosines, _ = lab_series(law.lab)
        moments = rigid_orbit_moments(bretherton, cosines.shape[0] - 1)
        stresslet = np.tensordot(moments, cosines, axes=1)
        motion = "tumbling (time average over the orbit)"
    return SuspensionRheology(stresslet, np.zeros((2, 2)), law.area, None, motion)


def brownian_stress(law: StressletLaw, statistics: OrientationStatistics) -> np.ndarray:
    """The thermal couple's stresslet (1/Pe) < dS_rot / dphi >_psi (module docstring)."""
    cosines, sines = lab_series(law.rotation_lab)
    k = 2.0 * np.arange(cosines.shape[0])[:, None, None]
    return psi_average(k * sines, -k * cosines, statistics) / statistics.peclet


def brownian_rheology(law: StressletLaw, statistics: OrientationStatistics) -> SuspensionRheology:
    """The psi-average of the free body's stresslet plus the thermal couple's (module docstring), at
    the Peclet number of ``statistics`` (the steady distribution of this body's drift)."""
    hydrodynamic = psi_average(*lab_series(law.lab), statistics)
    brownian = brownian_stress(law, statistics)
    return SuspensionRheology(
        hydrodynamic + brownian, brownian, law.area, statistics.peclet, "Brownian (Fokker-Planck average)"
    )
