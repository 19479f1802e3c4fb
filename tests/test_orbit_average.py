"""Time averages over a tumbling orbit as B -> 1: exact for the rigid law (the Poisson kernel's
moments), adaptive with an honest error estimate otherwise. Before, 4096 fixed angles gave the mean
rate 0.6% off at 1 - B = 1e-6, 28% at 1e-7 and 97% at 1e-10, unflagged."""

import math

import numpy as np
import pytest

from dynplate.numerics.orbit_average import mean_rotation_rate, orbit_average, rigid_mean_rate, rigid_orbit_moments
from dynplate.suspension.fokker_planck import Drift, deterministic_rate
from dynplate.suspension.rheology import StressletLaw, deterministic_rheology


def rigid_omega(bretherton: float):
    return lambda phi: -0.5 + 0.5 * bretherton * np.cos(2 * phi)


@pytest.mark.parametrize("gap", [1e-1, 1e-3, 1e-6, 1e-7, 1e-10, 1e-14])
def test_rigid_orbit_rate_and_moments_are_exact_up_to_b_1(gap):
    """-sqrt(1 - B^2) / 2 and <cos 2k phi> = rho^k at 1 - B = gap: against the adaptive quadrature
    where it converges (to 1e-12, to 1e-10 for the rate at 1e-7 where 2^20 angles leave 5e-11), and
    rho -> 1 (the moments of a body resting at phi = 0) as the gap closes."""
    bretherton = 1.0 - gap
    gap = 1.0 - bretherton  # the gap B holds (exact: Sterbenz)
    assert deterministic_rate(bretherton) == rigid_mean_rate(bretherton)
    assert rigid_mean_rate(bretherton) == pytest.approx(-0.5 * math.sqrt(gap * (2 - gap)), rel=1e-15)
    moments = rigid_orbit_moments(bretherton, 3)
    assert moments[0] == 1.0 and 0 < moments[3] < moments[2] < moments[1] < 1.0
    assert 1.0 - moments[1] == pytest.approx(math.sqrt(2 * gap), rel=2 * math.sqrt(gap) + 1e-6)
    if gap >= 1e-7:
        numeric = orbit_average(
            lambda phi: np.stack([np.cos(2 * k * phi) for k in range(4)], -1), rigid_omega(bretherton)
        )
        assert numeric.converged and np.max(np.abs(numeric.value - moments)) < 1e-12
        rate = mean_rotation_rate(rigid_omega(bretherton))
        assert abs(rate.value / rigid_mean_rate(bretherton) - 1) < (1e-12 if gap >= 1e-6 else 1e-10)


def test_the_adaptive_rate_flags_what_it_cannot_resolve():
    """A drift given as plain coefficients (no closed form) at 1 - B = 1e-10: the quadrature says it
    did not converge (estimate 1e-3 with 2^20 angles) and deterministic_rate refuses to answer, where
    4096 angles used to give a value 97% off without a word."""
    from dynplate.core.validation import ComputationError

    rigid = Drift.rigid(1.0 - 1e-10)
    plain = Drift.tabulated(rigid.cosines, rigid.sines)
    rate = mean_rotation_rate(plain)
    assert not rate.converged and rate.error_estimate > 1e-6
    with pytest.raises(ComputationError, match="known only to"):
        deterministic_rate(plain)
    close = Drift.tabulated(Drift.rigid(0.999).cosines, Drift.rigid(0.999).sines)
    assert deterministic_rate(close) == pytest.approx(rigid_mean_rate(0.999), rel=1e-12)


def test_tumbling_stresslet_average_uses_the_exact_moments():
    """A synthetic stresslet law (degree 2 in 2 phi): its orbit average at B = 0.9 equals the adaptive
    quadrature of the lab stresslet weighted by 1 / |Omega| to 1e-12, and at 1 - B = 1e-12 it tends to
    the stresslet at phi = 0 (the body lingers there), within sqrt(2e-12) scale."""
    responses = np.array([[[0.0, 1.0], [1.0, 0.0]], [[2.0, 0.3], [0.3, -2.0]], [[0.4, -1.0], [-1.0, -0.4]]])
    law = StressletLaw(responses, np.array([[0.0, 0.1], [0.1, 0.0]]), 2.0 * math.pi, 0.5)
    average = deterministic_rheology(law, 0.9).stresslet
    numeric = orbit_average(lambda phi: law.lab(phi), rigid_omega(0.9))
    assert numeric.converged and np.max(np.abs(average - numeric.value)) < 1e-12
    limit = deterministic_rheology(law, 1.0 - 1e-12).stresslet
    assert np.max(np.abs(limit - law.lab(0.0))) < 10 * math.sqrt(2e-12)
