"""A flexible platelet below the critical slip tumbles (check f, second part; slow: about 5 minutes on 2
cores). Its period from the trajectory matches the quadrature of 1/|Omega| over the quasi-static
states, an independent computation, and differs from the rigid period by more than that tolerance."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate.core.scene import scene_from_dict
from dynplate.dynamics.period import quasi_static_period
from dynplate.dynamics.vector_field import EQUILIBRIUM_TOLERANCE
from dynplate.elastic.beam_grid import beam_grid
from dynplate.elastic.deformation import deflection
from dynplate.geometry import build_shape
from dynplate.stokes.rigid_body import assemble_rigid_body
from integrators import simulate

pytestmark = pytest.mark.slow

NUMERICS = {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8}


def scene(**run):
    return scene_from_dict(
        {
            "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.0, "rigidity": 1.0},
            "run": {"t_end": 200.0, "phi0": 0.0, "max_revolutions": 2, **run},
            "numerics": {**NUMERICS, "rtol": 1e-4, "atol": 1e-6, "chunks": 4},
        }
    )


def test_flexible_platelet_tumbles_with_the_quasi_static_period(tmp_path):
    flexible = scene()
    trajectory = simulate(flexible, tmp_path / "tumbling.h5")
    assert trajectory.outcome == "tumbling" and trajectory.revolutions == 2
    assert trajectory.branch_jumps == []  # one branch all along: no false jump
    assert np.all(np.isfinite(trajectory.omega)) and np.all(trajectory.omega < 0)
    # Coupling diagnostics of every saved equilibrium: the fixed point sufficed at rigidity 1.
    assert trajectory.coupling_iterations.shape == trajectory.t.shape
    assert trajectory.coupling_iterations.min() >= 1 and not trajectory.coupling_newton.any()
    assert trajectory.coupling_residual.max() <= EQUILIBRIUM_TOLERANCE * 1.1

    direct = quasi_static_period(flexible)  # quadrature refined to its tolerance, 1e-8
    assert direct["converged"]
    # rtol = 1e-4 gives the rigid period to 2e-5; measured here 1e-5 (flexible, rtol 1e-5: 1.2e-5).
    assert trajectory.period == pytest.approx(direct["period"], rel=1e-4)
    assert trajectory.attributes["period_spread"] < 1e-3 * trajectory.period

    body = assemble_rigid_body(flexible.platelet.platelet(), flexible.numerics.discretization())
    rigid_period = body.law(body.factor(0.0)).period
    # Flexibility at rigidity 1 shortens the period by 0.14%: seven times the tolerance above.
    assert (rigid_period - trajectory.period) / rigid_period > 1e-3

    # The recorded shapes are the quasi-static ones: the largest |deflection| over the run equals the
    # largest over the direct samples (the extremes, at phi ~ 0 and pi/2, are on a flat maximum).
    grid = beam_grid(build_shape(flexible.platelet.platelet(), flexible.numerics.discretization()))
    recorded = np.asarray(jax.vmap(lambda theta: deflection(grid, theta))(jnp.asarray(trajectory.theta)))
    assert np.abs(recorded).max() == pytest.approx(np.abs(direct["deflection"]).max(), rel=1e-3)


def test_run_where_the_equilibrium_is_lost_fails_with_a_message(tmp_path, monkeypatch):
    """No quasi-static shape beyond phi = -0.2 (injected). The march before the run finds it and the run
    is refused, naming the angle; without the march (a loss it could miss), steps are rejected down to
    the minimum and the run ends ``failed``, naming that phi, with every accepted step kept and no NaN
    written."""
    import dynplate.dynamics.vector_field as vector_field
    import integrators.preparation as preparation
    from dynplate.core.validation import ComputationError
    from dynplate.coupled.coupling import BEAM_NOT_CONVERGED

    original = vector_field.coupled_map

    def lost_beyond(body, theta, phi, slip_length, rigidity):
        new, omega, status = original(body, theta, phi, slip_length, rigidity)
        return new, omega, jnp.where(phi > -0.2, status, BEAM_NOT_CONVERGED).astype(status.dtype)

    monkeypatch.setattr(vector_field, "coupled_map", lost_beyond)
    jax.clear_caches()  # the right-hand side compiled by the test above must be traced anew
    try:
        with pytest.raises(ComputationError, match=r"no quasi-static shape found at phi = -0\.20"):
            simulate(scene(t_end=40.0), tmp_path / "refused.h5")
        assert not (tmp_path / "refused.h5").exists()
        monkeypatch.setattr(preparation, "check_orbit", lambda *args, **kwargs: None)
        trajectory = simulate(scene(t_end=40.0), tmp_path / "lost.h5")
    finally:
        monkeypatch.undo()
        jax.clear_caches()  # no program traced with the injection outlives this test
    assert trajectory.outcome == "failed"
    assert "no quasi-static shape was found just beyond phi = -0.2" in trajectory.message
    assert trajectory.t.size > 3 and np.all(np.isfinite(trajectory.phi))
    assert np.all(np.isfinite(trajectory.theta)) and trajectory.phi[-1] == pytest.approx(-0.2, abs=1e-3)
