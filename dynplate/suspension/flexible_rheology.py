"""The dilute suspension of flexible platelets on their quasi-static manifold: the stresslet of each
bent shape theta*(phi) of the quasi-static table (:mod:`dynplate.dynamics.tabulation`), from the BIM traction
on that shape (:func:`dynplate.coupled.coupling.bent_free_motion`) and the stresslet of
:mod:`dynplate.suspension.rheology`, interpolated in phi like the table itself.

As in the quasi-static model (paper Sec. III), the surface moves rigidly at each instant: the shape's
own rate of change, Omega d(theta*)/dphi, adds nothing to the traction or to the stresslet. The
particle area is the flat body's (the beam is inextensible). Averages: at the stable angle where the
drift Omega*(phi) has one, else over the orbit weighted by 1 / |Omega*| (deterministic); over the
Fokker-Planck density of the same drift (Brownian), with the thermal couple's stresslet of the flat
body (the approximation that also takes D_r from the flat body; exact as the deflection goes to 0).
"""

from dataclasses import dataclass

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jax import lax

from dynplate.core.validation import ComputationError
from dynplate.coupled.coupling import CoupledProblem, bent_free_motion
from dynplate.dynamics.tabulation import QuasiStaticTable
from dynplate.numerics.orbit_average import orbit_average
from dynplate.numerics.trigonometric import TrigInterpolant, interpolation_error, trig_interpolant
from dynplate.stokes.stresslet import body_stresslet
from dynplate.suspension.fokker_planck import Drift, OrientationStatistics
from dynplate.suspension.rheology import (
    StressletLaw,
    SuspensionRheology,
    brownian_stress,
    psi_average,
    to_lab,
)


@eqx.filter_jit
def _bent_stresslets(body, thetas, phis, slip_length):
    """Body-frame stresslets (n, 2, 2) of the free bodies bent to ``thetas`` (n, M) at ``phis``."""

    def one(carry, inputs):
        theta, phi = inputs
        surface, motion, _ = bent_free_motion(body, theta, phi, slip_length)
        return carry, body_stresslet(surface, motion.traction, slip_length)

    return lax.scan(one, None, (thetas, phis))[1]


@dataclass(frozen=True)
class TabulatedStresslet:
    """Lab-frame stresslets at the table's angles, their pi-periodic interpolant and its
    interpolation error estimate (absolute, :mod:`dynplate.numerics.trigonometric`)."""

    angles: np.ndarray
    samples: np.ndarray
    interpolant: TrigInterpolant
    error_estimate: float

    def at(self, phi) -> np.ndarray:
        return self.interpolant.at(np.atleast_1d(phi)).reshape(np.shape(phi) + (2, 2))


def tabulated_stresslet(problem: CoupledProblem, table: QuasiStaticTable, slip_length: float) -> TabulatedStresslet:
    """The stresslet of every bent shape of ``table`` (one compiled BIM solve per angle)."""
    body_frame = np.asarray(
        _bent_stresslets(
            problem.body, jnp.asarray(table.theta), jnp.asarray(table.angles), jnp.asarray(slip_length, dtype=float)
        )
    )
    samples = to_lab(table.angles, body_frame)
    return TabulatedStresslet(table.angles, samples, trig_interpolant(samples), interpolation_error(samples))


def tabulated_rheology(
    stresslet: TabulatedStresslet, drift: Drift, flat: StressletLaw, statistics: OrientationStatistics | None = None
) -> SuspensionRheology:
    """Deterministic (``statistics`` None) or Brownian rheology of the flexible platelet (module
    docstring); ``flat`` gives the particle area and the thermal couple's stresslet."""
    if statistics is None:
        stable = drift.stable_roots()
        if stable:
            mean, motion = stresslet.at(stable[0]), "aligned (the quasi-static shape at phi_c)"
        else:
            average = orbit_average(stresslet.at, drift)
            if not average.converged:
                raise ComputationError(
                    f"the orbit average of the stresslet is known only to "
                    f"{average.error_estimate:.2g} (relative) with {average.points} "
                    "angles: the orbit's bottleneck is too narrow"
                )
            mean, motion = average.value, "tumbling (time average over the orbit of quasi-static shapes)"
        return SuspensionRheology(mean, np.zeros((2, 2)), flat.area, None, motion)
    brownian = brownian_stress(flat, statistics)
    hydrodynamic = psi_average(
        np.asarray(stresslet.interpolant.cosines), np.asarray(stresslet.interpolant.sines), statistics
    )
    return SuspensionRheology(
        hydrodynamic + brownian,
        brownian,
        flat.area,
        statistics.peclet,
        "Brownian (Fokker-Planck average over quasi-static shapes)",
    )
