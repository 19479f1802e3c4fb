"""Loads from the BIM traction (paper Eqs. 6-8): balance with the whole body, and the torque-density
to normal-load ratio near the centre (check e)."""

import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.beam_grid import beam_grid
from dynplate.loads import beam_loads, half_body_fluid_load


def flat_loads(aspect, slip, phi, discretization=Discretization()):
    body = assemble_rigid_body(Platelet("graphene", aspect, slip_length=slip), discretization)
    motion = body.free_motion(body.factor(slip), phi)
    grid = beam_grid(body.shape)
    theta = jnp.zeros(grid.size)
    return body, grid, motion, beam_loads(grid, body.surface, motion.traction, theta), theta


def test_half_body_load_equals_the_direct_surface_integral():
    """g, q and the edge loads integrate to the force and torque of the traction on the half surface."""
    body, grid, motion, loads, theta = flat_loads(10.0, 0.3, 0.2, Discretization(resolution=4,
                                                                                  joint_levels=2))
    force, torque = half_body_fluid_load(grid, loads, theta)
    nodes = np.asarray(body.surface.nodes)
    weights = np.asarray(body.surface.node_weights)
    traction = np.asarray(motion.traction)
    left = nodes[:, 0] < 0
    direct_force = (weights[left, None] * traction[left]).sum(axis=0)
    direct_torque = (weights[left] * (nodes[left, 0] * traction[left, 1]
                                      - nodes[left, 1] * traction[left, 0])).sum()
    np.testing.assert_allclose(force, direct_force, atol=1e-12)
    assert float(torque) == pytest.approx(direct_torque, abs=1e-12)


def test_torque_density_slope_to_normal_load_ratio_at_the_centre():
    """Rigid flat platelet, no slip, phi = 0: q'(s)/g_n(s) as s -> 0 (both vanish like s), converged in
    resolution to 1%, and smaller at a/b = 100 than at 10 as in the paper (0.45 and 0.09 there;
    measured here -0.3401 and -0.1101 with our signs, see README)."""
    centre_ratio = {}
    for aspect in (10.0, 100.0):
        ratios = []
        for discretization in (Discretization(), Discretization(resolution=8, joint_levels=6)):
            _, _, _, loads, _ = flat_loads(aspect, 0.0, 0.0, discretization)
            ratio = np.asarray(loads.torque_density_slope[-3:] / loads.normal[-3:])
            assert np.ptp(ratio) < 1e-2 * abs(ratio[-1])  # settled to 1% over the last three nodes
            ratios.append(float(ratio[-1]))
        assert ratios[0] == pytest.approx(ratios[1], rel=1e-2)
        centre_ratio[aspect] = ratios[1]
    assert centre_ratio[10.0] < 0 and centre_ratio[100.0] < 0
    assert abs(centre_ratio[100.0]) < 0.5 * abs(centre_ratio[10.0])
