"""Loads from the BIM traction (paper Eqs. 6-8): balance with the whole body, and the torque-density
to normal-load ratio near the centre (check e)."""

import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.elastic.beam_grid import beam_grid
from dynplate.elastic.flat_loads import flat_loads as centre_loads
from dynplate.elastic.loads import beam_loads, half_body_fluid_load


def flat_loads(aspect, slip, phi, discretization=Discretization()):
    body = assemble_rigid_body(Platelet("graphene", aspect, slip_length=slip), discretization)
    motion = body.free_motion(body.factor(slip), phi)
    grid = beam_grid(body.shape)
    theta = jnp.zeros(grid.size)
    return body, grid, motion, beam_loads(grid, body.surface, motion.traction, theta), theta


def test_half_body_load_equals_the_direct_surface_integral():
    """g, q and the edge loads integrate to the force and torque of the traction on the half surface."""
    body, grid, motion, loads, theta = flat_loads(10.0, 0.3, 0.2, Discretization(resolution=4, joint_levels=2))
    force, torque = half_body_fluid_load(grid, loads, theta)
    nodes = np.asarray(body.surface.nodes)
    weights = np.asarray(body.surface.node_weights)
    traction = np.asarray(motion.traction)
    left = nodes[:, 0] < 0
    direct_force = (weights[left, None] * traction[left]).sum(axis=0)
    direct_torque = (weights[left] * (nodes[left, 0] * traction[left, 1] - nodes[left, 1] * traction[left, 0])).sum()
    np.testing.assert_allclose(force, direct_force, atol=1e-12)
    assert float(torque) == pytest.approx(direct_torque, abs=1e-12)


@pytest.mark.parametrize(
    ("aspect", "expected"), [(10.0, -0.3401), pytest.param(100.0, -0.1101, marks=pytest.mark.slow)]
)
def test_torque_density_slope_to_normal_load_ratio_at_the_centre(aspect, expected):
    """Rigid flat platelet, no slip, phi = 0: q'(s)/g_n(s) as s -> 0 (both vanish like s; q''(0)/g_n'(0) from
    the last panel's polynomial), the README's -0.3401 (a/b = 10) and -0.1101 (a/b = 100) to the 1e-4 claimed
    (paper: 0.45 and 0.09, with its signs; see README). The default and resolution 8 / joint_levels 6 agree to
    1.9e-5 and 2.4e-7 (measured)."""
    ratios = [
        centre_loads(Platelet("graphene", aspect), discretization, phi=0.0).centre_ratio
        for discretization in (Discretization(), Discretization(resolution=8, joint_levels=6))
    ]
    assert ratios[0] == pytest.approx(ratios[1], rel=4e-5)
    assert ratios[1] == pytest.approx(expected, rel=1e-4)
