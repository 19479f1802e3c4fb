"""Shapes: perimeters, enclosed areas, outward normals, symmetry and the centerline map."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.special import ellipe

from dynplate.geometry import build_shape, place_on_centerline, rigid_surface, surface_from_points


def area_and_perimeter(surface):
    x, y = surface.nodes[:, 0], surface.nodes[:, 1]
    n = surface.node_normals
    w = surface.node_weights
    area = 0.5 * jnp.sum(w * (x * n[:, 0] + y * n[:, 1]))  # divergence theorem, needs outward n
    return float(area), float(w.sum())


@pytest.mark.parametrize("ratio", [1.0, 5.0, 100.0])
def test_ellipse_area_perimeter(ratio):
    shape = build_shape("circle" if ratio == 1.0 else "ellipse", ratio if ratio > 1 else None)
    area, perimeter = area_and_perimeter(rigid_surface(shape))
    b = 1.0 / ratio
    assert area == pytest.approx(np.pi * b, rel=1e-13)
    assert perimeter == pytest.approx(4.0 * ellipe(1.0 - b * b), rel=1e-13)


@pytest.mark.parametrize(("aspect", "layers"), [(10.0, 1), (1000.0, 1), (10.0, 3)])
def test_graphene_area_perimeter(aspect, layers):
    shape = build_shape("graphene", aspect, layers=layers)
    b, xi, length = shape.half_thickness, shape.corner_radius, shape.slender_half_length
    area, perimeter = area_and_perimeter(rigid_surface(shape))
    flat = b - xi
    expected_area = 4 * length * b + np.pi * xi**2 + 4 * xi * flat
    expected_perimeter = 4 * length + 2 * np.pi * xi + 4 * flat
    assert area == pytest.approx(expected_area, rel=1e-12)
    assert perimeter == pytest.approx(expected_perimeter, rel=1e-12)
    assert length == pytest.approx(1 - xi) and (layers > 1 or xi == pytest.approx(b))


def test_graphene_layers_follow_interlayer_distance():
    shape = build_shape("graphene", 10.0, layers=3)
    # b(3) = 3.35 + 2.5 Angstrom, so xi / b = 2.5 / 5.85
    assert shape.corner_radius / shape.half_thickness == pytest.approx(2.5 / 5.85)


def test_profile_is_mirror_symmetric():
    shape = build_shape("graphene", 50.0, layers=2)
    points = np.asarray(rigid_surface(shape).nodes)
    for mirror in (np.array([1.0, -1.0]), np.array([-1.0, 1.0])):
        mirrored = points * mirror
        distance = np.min(np.linalg.norm(points[:, None, :] - mirrored[None], axis=-1), axis=1)
        assert distance.max() < 1e-14


def test_panels_are_graded_toward_the_edges():
    shape = build_shape("graphene", 100.0, resolution=8, joint_levels=3)
    lengths = np.asarray(rigid_surface(shape).panel_lengths)
    face = lengths[: 2 * 8 + 6]  # bottom face, left edge to right edge, 3 joint panels at each end
    assert np.allclose(face, face[::-1])
    assert np.allclose(face[1:4] / face[:3], [1.0, 2.0, 2.0])  # dyadic toward the joint
    assert face[3] < face[10] / 10  # graded toward the edge


def test_bent_centerline_keeps_thickness_and_rigid_edges():
    """A circular-arc centerline theta = kappa s: faces stay at distance eta from it, edges rigid."""
    shape = build_shape("graphene", 10.0)
    kappa, length = 0.3, shape.slender_half_length

    def arc(s):
        x0 = jnp.stack([jnp.sin(kappa * s) / kappa, (jnp.cos(kappa * s) - 1.0) / kappa], axis=-1)
        return x0, kappa * s

    points = place_on_centerline(shape.material_s, shape.material_eta, length, arc)
    centre = jnp.array([0.0, -1.0 / kappa])
    radius = jnp.linalg.norm(points - centre, axis=-1)
    slender = np.abs(shape.material_s) <= length
    np.testing.assert_allclose(radius[slender], 1.0 / kappa + shape.material_eta[slender], atol=1e-14)
    # Faces at eta = +-b have arc lengths 2L (1 +- kappa b): the perimeter is that of the flat body.
    _, bent = area_and_perimeter(surface_from_points(points))
    _, flat = area_and_perimeter(rigid_surface(shape))
    assert bent == pytest.approx(flat, rel=1e-12)


@pytest.mark.parametrize("layers", [1, 2, 5])
@pytest.mark.parametrize("joint_levels", [0, 1, 4])
def test_panels_have_positive_length_and_close_up(layers, joint_levels):
    shape = build_shape("graphene", 30.0, layers=layers, resolution=2, joint_levels=joint_levels)
    surface = rigid_surface(shape)
    assert float(surface.panel_lengths.min()) > 0.0
    # consecutive panels meet: the last node of each panel is close to the first of the next
    points = np.asarray(surface.points)
    gaps = np.linalg.norm(np.roll(points[:, 0], -1, axis=0) - points[:, -1], axis=-1)
    assert gaps.max() < 2 * float(surface.panel_lengths.max()) * 0.01
