"""The stresslet along a dynamic-shape run (dynplate.coupled.dynamic_shape, dynplate.stokes.stresslet)
and its averages (dynplate.dynamics.shape_analysis): the far field of the deforming body's disturbance,
the rigid limit, the quasi-static steady state, and the time average over whole revolutions."""

import jax.numpy as jnp
import numpy as np
import pytest
from far_field import extrapolated_modes

from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.core.flow import Flow
from dynplate.coupled.dynamic_shape import dynamic_body, shape_motion
from dynplate.coupled.slaved_shape import slaved_shape
from dynplate.dynamics.shape_analysis import shape_rheology, time_average
from dynplate.elastic.span import chebyshev_coefficients
from dynplate.geometry.panels import surface_from_points
from dynplate.geometry.shapes import build_shape
from dynplate.io.shape_file import ShapeRun
from dynplate.stokes.stresslet import body_stresslet
from dynplate.suspension.rheology import stresslet_at

TINY = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
MODES = 16
SHEAR = Flow("shear").weights()


def _body(slip_length: float):
    platelet = Platelet("graphene", 10.0, 1, slip_length)
    return platelet, dynamic_body(build_shape(platelet, TINY), SHEAR, slip=slip_length > 0, modes=MODES)


def test_the_deforming_bodys_stresslet_is_its_far_field_coefficient():
    """A bent, flexible platelet with slip in shear (rigidity 0.1: its shape changes at rates of the
    flow's order): the recorded stresslet, with the deformation velocity's part, is the coefficient of
    the disturbance's far field, u_r -> -(n . S . n) / (2 pi r); the cos 2theta and sin 2theta modes of
    r u_r at r = 50, 100, 200 extrapolated twice (the bent body has no point symmetry, so r^-2 terms
    are there as well) give it to 1e-8 of |S|. The surface motion's own part, the body's strain rate
    integrated over its area, is zero for this inextensible bending (each cross-section moves rigidly
    and symmetric about its centreline point: the fibres at +-n stretch and shrink alike) and is, to
    the quadrature's error."""
    slip, rigidity = 0.5, 0.1
    _, body = _body(slip)
    c = jnp.asarray(chebyshev_coefficients(lambda x: 0.4 + 0.08 * (np.sin(1.3 * x + 0.2) + 0.5 * x**3), MODES))
    motion = shape_motion(body, c, slip, rigidity)
    surface = surface_from_points(body.span.surface_points(c))
    traction, velocity = np.asarray(motion.traction), np.asarray(motion.velocity)
    tangent = np.asarray(surface.node_tangents)
    fluid_velocity = velocity + slip * np.sum(traction * tangent, axis=1)[:, None] * tangent
    stresslet = np.asarray(motion.stresslet)
    expected = np.array([-(stresslet[0, 0] - stresslet[1, 1]) / (4 * np.pi), -stresslet[0, 1] / (2 * np.pi)])
    _, extrapolated = extrapolated_modes(surface, traction, fluid_velocity)
    scale = np.abs(stresslet).max()
    print(f"far field - stresslet: {np.abs(extrapolated - expected).max() / scale:.2e} of |S|")
    np.testing.assert_allclose(extrapolated, expected, atol=1e-8 * scale)
    rigid_part = np.asarray(body_stresslet(surface, motion.traction, slip))
    deformation = np.abs(rigid_part - stresslet).max() / scale
    print(f"the surface motion's part: {deformation:.2e} of |S|")
    assert deformation < 1e-8  # measured 9e-10
    np.testing.assert_allclose(stresslet, stresslet.T, atol=1e-14 * scale)


def test_a_stiff_platelet_has_the_rigid_stresslet():
    """At phi = 0.3 on its quasi-static shape, a stiff platelet's stresslet tends to the rigid solver's
    (the same surface nodes) like 1 / rigidity: the shape's deflection is O(1/B). (At the straight
    state it would not: there the elastic force is zero whatever B, so the body deforms freely for an
    instant, and its stresslet differs by ~1%.)"""
    slip, phi = 0.5, 0.3
    platelet, body = _body(slip)
    rigid_body = assemble_rigid_body(platelet, TINY)
    rigid = stresslet_at(rigid_body, rigid_body.factor(slip), slip, phi)
    errors = []
    for rigidity in (1e3, 1e5):
        shape = slaved_shape(body, phi, slip, rigidity)
        assert shape.converged, shape.message
        c = jnp.asarray(shape.coefficients)
        errors.append(np.abs(np.asarray(shape_motion(body, c, slip, rigidity).stresslet) - rigid).max())
    print(f"dynamic - rigid at rigidity 1e3, 1e5: {errors[0]:.2e}, {errors[1]:.2e} (|S| {np.abs(rigid).max():.3f})")
    assert errors[1] < 1e-6 * np.abs(rigid).max()
    assert 50 < errors[0] / errors[1] < 200  # 1 / B


def _run(t, stresslet, outcome="tumbling", levels=()):
    import json

    data = {"t": t, "stresslet": stresslet}
    attributes = {"particle_area": 2.0, "turn_levels": json.dumps(list(levels)), "outcome": outcome}
    return ShapeRun(path=None, attributes=attributes, data=data)


def test_time_averages_are_over_whole_revolutions_after_the_first():
    """A synthetic record S_xy = 1 + sin(2 pi t / P) + t / 100, N1 part cos^2: the average over the last
    two of three revolutions is the exact mean there (a spline through 40 states per revolution: to
    1e-6, measured 4e-7, its error estimate above the error and below 1e-4); one revolution is averaged over itself;
    a run at rest reports its final state; fewer states than one revolution, no average."""
    period = 3.0
    t = np.linspace(0.0, 3 * period, 121)
    xy = 1 + np.sin(2 * np.pi * t / period) + t / 100
    normal = np.cos(2 * np.pi * t / period) ** 2
    stresslet = np.stack([normal, xy, np.zeros_like(t)], axis=1)
    levels = [0.0, 1.5, 3.0, 4.5, 6.0, 7.5, 9.0]
    result = shape_rheology(_run(t, stresslet, levels=levels))
    # over [3, 9]: <1 + t/100> = 1.06, <sin> = 0, <cos^2> = 1/2; divided by the area 2
    assert result["rheology_window"] == [3.0, 9.0]
    assert result["intrinsic_viscosity"] == pytest.approx(1.06 / 2, abs=1e-6)
    assert result["normal_stress_coefficient"] == pytest.approx(0.5 / 2, abs=1e-6)
    error = max(abs(result["intrinsic_viscosity"] - 0.53), abs(result["normal_stress_coefficient"] - 0.25))
    assert error <= result["rheology_error_estimate"] < 1e-4
    one = shape_rheology(_run(t, stresslet, levels=levels[:3]))
    assert one["rheology_window"] == [0.0, 3.0] and one["rheology_motion"].endswith("1 revolution")
    at_rest = shape_rheology(_run(t, stresslet, outcome="aligned"))
    assert at_rest["intrinsic_viscosity"] == pytest.approx(xy[-1] / 2, rel=1e-15)
    assert "intrinsic_viscosity" not in shape_rheology(_run(t, stresslet, outcome="incomplete", levels=[0.0, 1.5]))
    with pytest.raises(ValueError, match="empty window"):
        time_average(t, stresslet, 2.0, 2.0)
