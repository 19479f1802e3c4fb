"""The rigid-body solver against analytic Stokes solutions (checks a-d of the hydrodynamic core)."""

import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body


def jeffery_omega(ratio, phi):
    return -(ratio**2 * np.sin(phi) ** 2 + np.cos(phi) ** 2) / (ratio**2 + 1)


@pytest.mark.parametrize("ratio", [2.0, 5.0, 10.0, pytest.param(20.0, marks=pytest.mark.slow)])
def test_jeffery_no_slip_ellipse(ratio):
    body = assemble_rigid_body(Platelet("ellipse", ratio))
    factorization = body.factor(0.0)
    for phi in (0.0, 0.3, np.pi / 4, 1.2, -2.0):
        omega = float(body.free_motion(factorization, phi).omega)
        # Issue floor 1e-5; measured <= 3.1e-13 relative at the default resolution (the largest at
        # phi = 0, r = 20, where |Omega| = 1/401: 8e-16 absolute), so ten times that.
        assert omega == pytest.approx(jeffery_omega(ratio, phi), rel=3e-12)


@pytest.fixture(scope="module")
def slip_circle():
    return assemble_rigid_body(Platelet("circle", None, slip_length=1.0))


@pytest.mark.parametrize("slip_length", [0.0, 0.1, 1.0, 10.0])
def test_rotating_slip_cylinder_torque(slip_circle, slip_length):
    """|T| = 4 pi Omega R^3 / (R + 2 lambda), R = 1, Omega = 1, quiescent fluid; the torque resists."""
    torque = slip_circle.rotational_resistance(slip_length)
    expected = 4 * np.pi / (1 + 2 * slip_length)
    assert torque < 0
    assert abs(torque) == pytest.approx(expected, rel=4e-13)  # floor 1e-5; measured 3.9e-14


def test_free_slip_circle_rotates_with_half_the_vorticity(slip_circle):
    motion = slip_circle.free_motion(slip_circle.factor(0.5), 0.7)
    assert float(motion.omega) == pytest.approx(-0.5, abs=1e-14)  # measured 7.8e-16
    assert np.abs(np.asarray(motion.translation)).max() < 1e-14  # measured 1e-16


# |T| / 2 pi at the default discretisation, and its measured change to resolution 8 / joint_levels 6
# (without slip: measured with the own panel's product integration, 0, 6.7e-15, 1.3e-15; the values
# moved by 1.1e-14, 1.5e-14, 1.6e-14 from those of the graded own-panel rule, whose weights were off by
# 2e-12 of the largest: the new values equal resolution 8 / joint_levels 6 to rounding).
THIN_BODY_TORQUES = {
    0.0: {
        10.0: (1.0556890862688424, 3e-16),
        100.0: (1.0051420724376081, 6.7e-15),
        1000.0: (1.000510132142923, 1.3e-15),
    },
    0.05: {
        10.0: (0.9883876419267054, 3.1e-11),
        100.0: (0.9926805967097622, 1.1e-10),
        1000.0: (0.999059220930634, 3.0e-11),
    },
}


@pytest.mark.parametrize("slip_length", [0.0, pytest.param(0.05, marks=pytest.mark.slow)])  # 27 s
def test_thin_body_rotational_torque_tends_to_flat_plate(slip_length):
    """Torque on a thin body rotating at unit rate in quiescent fluid -> 2 pi a^2 as b/a -> 0
    (Sherwood & Meeten's flat plate, paper Sec. III A), with and without slip; each value pinned at
    ten times its measured discretisation error (at least 1e-14)."""
    errors = []
    for aspect, (value, measured_error) in THIN_BODY_TORQUES[slip_length].items():
        body = assemble_rigid_body(Platelet("graphene", aspect, slip_length=slip_length))
        ratio = -body.rotational_resistance(slip_length) / (2 * np.pi)
        assert ratio == pytest.approx(value, abs=max(10 * measured_error, 1e-14))
        errors.append(abs(ratio - 1.0))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 2e-3


@pytest.mark.parametrize(("layers", "slip_over_b"), [(1, 0.5), (1, 80.0), (3, 2.0)])
def test_bretherton_structure(layers, slip_over_b):
    """Omega(phi) = -1/2 + (B/2) cos 2 phi for a body with two mirror symmetries (measured deviation
    1.1e-15 over the three bodies)."""
    aspect = 10.0
    platelet = Platelet("graphene", aspect, layers=layers, slip_length=slip_over_b / aspect)
    body = assemble_rigid_body(platelet)
    factorization = body.factor(platelet.slip_length)
    law = body.law(factorization)
    for phi in np.linspace(-np.pi / 2, np.pi / 2, 9) + 0.1:
        omega = float(body.free_motion(factorization, phi).omega)
        assert omega == pytest.approx(law.omega(phi), abs=1e-14)


def test_free_body_does_not_translate_and_carries_no_net_force():
    platelet = Platelet("graphene", 20.0, slip_length=0.05)
    body = assemble_rigid_body(platelet, Discretization(resolution=6))
    motion = body.free_motion(body.factor(platelet.slip_length), 0.4)
    weights = np.asarray(body.surface.node_weights)[:, None]
    # measured 2.4e-16 and 2.9e-15: force-free and not translating to rounding
    assert np.abs(np.asarray(motion.translation)).max() < 1e-14
    assert np.abs((weights * np.asarray(motion.traction)).sum(axis=0)).max() < 3e-14
