"""A flexible trajectory reaches the stable state of the direct solve (check f, first part; slow:
about 4 minutes on 2 cores, most of it compiling the flexible right-hand side)."""

import jax.numpy as jnp
import pytest

from dynplate.core.scene import scene_from_dict
from dynplate.coupled.stable_state import stable_state
from dynplate.elastic.beam_grid import beam_grid
from dynplate.elastic.deformation import deflection
from dynplate.geometry import build_shape
from integrators import simulate

pytestmark = pytest.mark.slow


def test_flexible_trajectory_reaches_the_direct_equilibrium(tmp_path):
    scene = scene_from_dict(
        {
            "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 8.0, "rigidity": 1.0},
            "run": {"t_end": 40.0, "phi0": 0.2, "steady_tolerance": 1e-7},
            "numerics": {
                "resolution": 2,
                "joint_levels": 0,
                "nodes_per_panel": 8,
                "rtol": 1e-6,
                "atol": 1e-8,
                "chunks": 4,
            },
        }
    )
    trajectory = simulate(scene, tmp_path / "flexible.h5")
    direct = stable_state(scene)
    assert trajectory.outcome == "aligned" and direct["converged"]
    # |Omega| < 1e-7 with dOmega/dphi ~ -0.74 leaves phi within ~1.4e-7 of the root (measured 1e-7).
    assert trajectory.phi_c == pytest.approx(direct["phi_c"], abs=3e-7)
    grid = beam_grid(build_shape(scene.platelet.platelet(), scene.numerics.discretization()))
    final = float(deflection(grid, jnp.asarray(trajectory.theta[-1])))
    assert final == pytest.approx(direct["deflection"], rel=2e-6)  # measured 1.4e-7 relative
    assert trajectory.centerline.shape == (trajectory.t.size, 2 * grid.size, 2)
