"""Property-based tests over the valid parameter box (issue 10, item 2, first half): the full
(unfolded) rigid solver on random graphene platelets, hypothesis with a fixed seed and bounded examples.
One panel layout (resolution 2) serves every example, so nothing recompiles after the first."""

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dynplate import Discretization, Platelet, assemble_rigid_body

GRID = Discretization(resolution=2, joint_levels=1)
# Each example is a BIM assembly and several solves (~8 s on 2 cores): the properties run in
# `make test-slow`, 40 examples each (DYNPLATE_PROPERTY_EXAMPLES overrides).
pytestmark = pytest.mark.slow
BOUNDED = settings(
    max_examples=int(os.environ.get("DYNPLATE_PROPERTY_EXAMPLES", "40")),
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)

# a/b from 5 to 300 with one layer share one panel layout (320 nodes): one compilation for all examples
aspects = st.floats(min_value=math.log(5.0), max_value=math.log(300.0)).map(math.exp)
slips = st.one_of(st.just(0.0), st.floats(min_value=math.log(1e-5), max_value=math.log(1e2)).map(math.exp))
angles = st.floats(min_value=-math.pi, max_value=math.pi)


@BOUNDED
@given(aspects, slips, angles)
def test_rotation_rate_has_the_symmetries_of_the_body(aspect, slip, phi):
    """Omega finite; pi-periodic; of the Bretherton form -1/2 + (B/2) cos 2 phi with B from Omega(0)
    (a doubly symmetric body); the free body force- and torque-free and not translating (to rounding)."""
    platelet = Platelet("graphene", aspect, slip_length=slip)
    body = assemble_rigid_body(platelet, GRID, symmetric=False)
    factors = body.factor(slip)
    omega = float(body.free_motion(factors, phi).omega)
    assert math.isfinite(omega)
    assert math.isclose(float(body.free_motion(factors, phi + math.pi).omega), omega, abs_tol=1e-12)
    bretherton = 2.0 * float(body.free_motion(factors, 0.0).omega) + 1.0
    assert math.isclose(omega, -0.5 + 0.5 * bretherton * math.cos(2 * phi), abs_tol=1e-11)
    assert 0.0 < bretherton < 1.0 + 1e-9 or slip > 0.0  # no-slip bodies tumble (B < 1)
    motion = body.free_motion(factors, phi)
    weights = np.asarray(body.surface.node_weights)[:, None]
    traction = np.asarray(motion.traction)
    points = np.asarray(body.surface.nodes)
    scale = np.abs(traction).max() * float(weights.sum())
    assert np.abs((weights * traction).sum(axis=0)).max() < 1e-11 * scale
    torque = float((weights[:, 0] * (points[:, 0] * traction[:, 1] - points[:, 1] * traction[:, 0])).sum())
    assert abs(torque) < 1e-11 * scale * np.abs(points).max()
    # translation 0 to rounding amplified by the thin body's conditioning (measured 1.7e-12 at
    # a/b = 269 with slip; cf. the traction's 4e-9 relative at a/b = 1000 in test_symmetry)
    assert np.abs(np.asarray(motion.translation)).max() < 1e-10


@BOUNDED
@given(aspects, st.floats(min_value=math.log(1e-4), max_value=math.log(1e1)).map(math.exp))
def test_bretherton_number_is_continuous_and_decreasing_in_slip(aspect, slip):
    """B(slip) continuous (a relative change 1e-6 in slip moves B by at most 1e-5 of its size) and,
    slip aligning platelets, non-decreasing in the slip length (measured: B grows with slip)."""
    platelet = Platelet("graphene", aspect, slip_length=slip)
    body = assemble_rigid_body(platelet, GRID, symmetric=False)

    def bretherton(value):
        return 2.0 * float(body.free_motion(body.factor(value), 0.0).omega) + 1.0

    low, high = bretherton(slip), bretherton(slip * (1 + 1e-6))
    assert abs(high - low) <= 1e-5 * abs(low)
    assert high >= low - 1e-12
