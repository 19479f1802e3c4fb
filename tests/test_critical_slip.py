"""Rigid-limit critical slip length of graphene-like platelets (paper Sec. IV A: ~0.83).

The values are pinned at about ten times their measured discretisation error (the change from the
default discretisation to resolution 8 / joint_levels 6, README validation table).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet, critical_slip_length
from dynplate.stokes.critical_slip import typical_critical_slip_over_b
from dynplate.stokes.rigid_body import OddRigidBody, assemble_odd_body, assemble_rigid_body

# lambda_c / b at the default discretisation, and its measured change to resolution 8 / joint_levels 6.
SINGLE_LAYER = {
    10.0: (0.812245627005394, 2.3e-9),
    20.0: (0.7905864187325248, 4.3e-9),
    50.0: (0.7789799742376708, 5.6e-9),
    100.0: (0.7753232613126357, 1.4e-8),
}
LAYERS_AT_10 = {1: (0.812245627005394, 2.3e-9), 2: (1.1552147746279744, 6.8e-9), 3: (1.4485533766906173, 1.0e-8)}


@pytest.mark.parametrize(
    "aspect", [a if a == 10.0 else pytest.param(a, marks=pytest.mark.slow) for a in sorted(SINGLE_LAYER)]
)
def test_single_layer_critical_slip_is_pinned(aspect):
    value, measured_error = SINGLE_LAYER[aspect]
    result = critical_slip_length(Platelet("graphene", aspect))
    assert result.converged and abs(result.omega_residual) < 1e-14
    assert 0.75 < result.slip_over_b < 0.92  # the paper's ~0.83 (issue range)
    assert result.slip_over_b == pytest.approx(value, rel=10 * measured_error)


@pytest.mark.slow  # 28 s; the hard cases pin lambda_c on two grids in the fast set
def test_critical_slip_is_resolved_at_the_default_discretisation():
    """a/b = 100, the worst case: default against resolution 8 / joint_levels 6, measured 1.4e-8
    relative (the issue's floor is 1e-4)."""
    platelet = Platelet("graphene", 100.0)
    default = critical_slip_length(platelet).slip_over_b
    fine = critical_slip_length(platelet, Discretization(resolution=8, joint_levels=6)).slip_over_b
    assert default == pytest.approx(fine, rel=1.5e-7)


@pytest.mark.parametrize("layers", sorted(LAYERS_AT_10))
def test_critical_slip_grows_with_layers(layers):
    value, measured_error = LAYERS_AT_10[layers]
    result = critical_slip_length(Platelet("graphene", 10.0, layers=layers))
    # The pins rise by 0.34 and 0.29: a marked increase with n (the paper: "slightly").
    assert result.slip_over_b == pytest.approx(value, rel=10 * measured_error)


def test_critical_slip_reports_failure_for_a_body_that_never_aligns():
    """A circle rotates at -1/2 at every slip length: an explicit status and message, not a number."""
    result = critical_slip_length(Platelet("circle", None), Discretization(resolution=2))
    assert not result.converged
    assert "tumbles at every slip length" in result.message


def test_critical_slip_stops_on_a_non_finite_omega(monkeypatch):
    """A NaN Omega(0) (here injected at the second slip length) ends the root solve with converged =
    False and a message, instead of a ValueError from the bracket search."""
    real = OddRigidBody.solve_at
    calls = []

    def poisoned(self, slip_length):
        calls.append(1)
        solve = real(self, slip_length)
        return solve if len(calls) == 1 else eqx.tree_at(lambda s: s.omega, solve, jnp.asarray(np.nan))

    monkeypatch.setattr(OddRigidBody, "solve_at", poisoned)
    result = critical_slip_length(Platelet("graphene", 10.0), Discretization(resolution=2, joint_levels=0))
    assert not result.converged and np.isnan(result.slip_length)
    assert "not finite" in result.message


def test_newton_on_the_folded_system_equals_a_bracketing_solve_on_the_full_one():
    """The fast path (Newton in the slip length on the quarter-folded system) against the path it
    replaced (Brent's method on Omega(0) of the whole system): lambda_c to 1e-10 relative."""
    from scipy.optimize import brentq

    from dynplate.stokes.rigid_body import assemble_rigid_body

    platelet, discretization = Platelet("graphene", 10.0), Discretization(resolution=3, joint_levels=1)
    full = assemble_rigid_body(platelet, discretization, with_slip=True, symmetric=False)

    def omega_zero(slip: float) -> float:
        return float(full.free_motion(full.factor(slip), 0.0).omega)

    b = platelet.half_thickness
    reference = brentq(omega_zero, 0.5 * b, 1.5 * b, xtol=1e-16, rtol=1e-14)
    newton = critical_slip_length(platelet, discretization)
    assert newton.converged
    assert newton.slip_length == pytest.approx(reference, rel=1e-10)


def test_newton_stops_at_the_rounding_floor_of_the_root():
    """A Newton step below the root's rounding error (from the solve's health) is noise: Newton ends
    there instead of solving once more."""
    from dynplate.stokes.critical_slip import _newton_from

    calls = []

    def line(x: float) -> tuple[float, float]:
        calls.append(x)
        return x - 1.0, 1.0

    assert _newton_from(line, 1.0 + 1e-6, 1e-12)[0] == 1.0 and len(calls) == 2
    calls.clear()
    assert _newton_from(line, 1.0 + 1e-6, 1e-12, lambda: 1e-5)[0] == 1.0 and len(calls) == 1


@pytest.mark.parametrize("aspect", [30.0, 1000.0])
def test_newton_from_a_coarser_root_equals_the_bracketed_search(aspect):
    """Issue 8 check a: the warm start (Newton from the coarser rung's root, as critical_slip_to_tolerance
    climbs the ladder) and the default start (Newton from the fitted typical lambda_c/b) give the bracketed search's
    lambda_c to 1e-10 relative (measured 4.8e-14 at a/b 30 and 9.3e-12 at a/b 1000, where |Omega(0)|
    reaches its rounding floor 3e-16 and the steps stop shrinking), in 2-4 and 2-4 evaluations
    instead of about 7; a guess that sends Newton below zero falls back to the bracket."""
    platelet = Platelet("graphene", aspect, 1, 0.0)
    coarse = critical_slip_length(platelet, Discretization(3, 16, 1))
    fine = Discretization(4, 16, 2)
    bracketed = critical_slip_length(platelet, fine, guess=50.0 * coarse.slip_length)
    assert bracketed.message == "converged" and bracketed.health is not None
    warm = critical_slip_length(platelet, fine, guess=coarse.slip_length)
    assert warm.converged and warm.message == "converged (Newton from the coarser grid's root)"
    assert warm.slip_length == pytest.approx(bracketed.slip_length, rel=1e-10)
    assert warm.health is not None and abs(warm.omega_residual) < 1e-13
    default = critical_slip_length(platelet, fine)
    typical = typical_critical_slip_over_b(aspect)
    assert default.converged and default.message == f"converged (Newton from the typical lambda/b = {typical:.6f})"
    assert typical == pytest.approx(bracketed.slip_over_b, abs=1e-5)  # the fit, this grid's error aside
    assert default.slip_length == pytest.approx(bracketed.slip_length, rel=1e-10)
    assert warm.evaluations <= 4 and default.evaluations <= 4 < bracketed.evaluations
    assert default.health is not None and abs(default.omega_residual) < 1e-13


@pytest.mark.parametrize("aspect", [30.0, 1000.0])
def test_the_odd_body_is_the_folded_body_s_odd_system(aspect):
    """The critical slip length's own assembly (the odd class alone, folded as it is assembled, in one
    program) equals the odd system of the folded body (assembled, then folded) to rounding, and so
    does its Omega(0)."""
    platelet, discretization = Platelet("graphene", aspect), Discretization(3, 16, 1)
    odd = assemble_odd_body(platelet, discretization)
    folded = assemble_rigid_body(platelet, discretization, with_slip=True)
    for ours, theirs in ((odd.system.base, folded.systems.odd.base), (odd.system.slip, folded.systems.odd.slip)):
        theirs = np.asarray(theirs)
        np.testing.assert_allclose(np.asarray(ours), theirs, rtol=0.0, atol=1e-15 * np.abs(theirs).max())
    slip = platelet.half_thickness
    omega = float(odd.solve_at(slip).omega)
    assert omega == pytest.approx(folded.law(folded.factor(slip)).omega_zero, abs=1e-14)
    assert odd.quadrature_resolved == folded.quadrature_resolved
