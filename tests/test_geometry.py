"""Shapes: perimeters, enclosed areas, outward normals, symmetry and the centerline map."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.special import ellipe, fresnel

from dynplate import Discretization, Platelet
from dynplate.elastic.beam_grid import beam_grid
from dynplate.elastic.deformation import centerline, deflection, deflection_of, deformed_surface
from dynplate.geometry import build_shape, rigid_surface


def shape_of(shape, aspect=None, **options):
    layers = options.pop("layers", 1)
    return build_shape(Platelet(shape, aspect, layers), Discretization(**options))


def area_and_perimeter(surface):
    x, y = surface.nodes[:, 0], surface.nodes[:, 1]
    n = surface.node_normals
    w = surface.node_weights
    area = 0.5 * jnp.sum(w * (x * n[:, 0] + y * n[:, 1]))  # divergence theorem, needs outward n
    return float(area), float(w.sum())


@pytest.mark.parametrize("ratio", [1.0, 5.0, 100.0])
def test_ellipse_area_perimeter(ratio):
    shape = shape_of("circle" if ratio == 1.0 else "ellipse", ratio if ratio > 1 else None)
    area, perimeter = area_and_perimeter(rigid_surface(shape))
    b = 1.0 / ratio
    assert area == pytest.approx(np.pi * b, rel=1e-13)
    assert perimeter == pytest.approx(4.0 * ellipe(1.0 - b * b), rel=1e-13)


@pytest.mark.parametrize(("aspect", "layers"), [(10.0, 1), (1000.0, 1), (10.0, 3)])
def test_graphene_area_perimeter(aspect, layers):
    shape = shape_of("graphene", aspect, layers=layers)
    b, xi, length = shape.half_thickness, shape.corner_radius, shape.slender_half_length
    area, perimeter = area_and_perimeter(rigid_surface(shape))
    flat = b - xi
    expected_area = 4 * length * b + np.pi * xi**2 + 4 * xi * flat
    expected_perimeter = 4 * length + 2 * np.pi * xi + 4 * flat
    assert area == pytest.approx(expected_area, rel=1e-12)
    assert perimeter == pytest.approx(expected_perimeter, rel=1e-12)
    assert length == pytest.approx(1 - xi) and (layers > 1 or xi == pytest.approx(b))


def test_graphene_layers_follow_interlayer_distance():
    shape = shape_of("graphene", 10.0, layers=3)
    # b(3) = 3.35 + 2.5 Angstrom, so xi / b = 2.5 / 5.85
    assert shape.corner_radius / shape.half_thickness == pytest.approx(2.5 / 5.85)


def test_profile_is_mirror_symmetric():
    shape = shape_of("graphene", 50.0, layers=2)
    points = np.asarray(rigid_surface(shape).nodes)
    for mirror in (np.array([1.0, -1.0]), np.array([-1.0, 1.0])):
        mirrored = points * mirror
        distance = np.min(np.linalg.norm(points[:, None, :] - mirrored[None], axis=-1), axis=1)
        assert distance.max() < 1e-14


def test_panels_are_graded_toward_the_edges():
    shape = shape_of("graphene", 100.0, resolution=8, joint_levels=3)
    lengths = np.asarray(rigid_surface(shape).panel_lengths)
    face = lengths[: 2 * 8 + 6]  # bottom face, left edge to right edge, 3 joint panels at each end
    assert np.allclose(face, face[::-1])
    assert np.allclose(face[1:4] / face[:3], [1.0, 2.0, 2.0])  # dyadic toward the joint
    assert face[3] < face[10] / 10  # graded toward the edge


def test_bent_surface_keeps_thickness_and_rigid_edges():
    """An S-shaped centerline theta = c s^2 (even, as in shear): face nodes stay at eta along the
    centerline's normal, the edge pieces move rigidly with the end frame, and the perimeter is that of
    the flat body (each face's length changes by -+ h theta(-L) on one half and +- on the other)."""
    shape = shape_of("graphene", 10.0)
    grid = beam_grid(shape)
    theta = 0.3 * jnp.asarray(grid.s) ** 2
    surface = deformed_surface(shape, grid, theta)
    points = np.asarray(surface.nodes)
    x0 = np.asarray(centerline(grid, theta))
    bottom = points[grid.bottom_nodes] - x0
    normal = np.stack([np.sin(theta), np.cos(theta)], axis=-1)
    np.testing.assert_allclose(bottom, -grid.half_thickness[:, None] * normal, atol=1e-14)
    # Edge nodes keep their distances to the end of the slender region, x0(-L) = centerline end.
    flat = np.asarray(rigid_surface(shape).nodes)
    end_flat = np.array([-shape.slender_half_length, 0.0])
    tangent = np.array([np.cos(grid.left_end @ theta), -np.sin(grid.left_end @ theta)])
    end_bent = -(grid.weights @ np.stack([np.cos(theta), -np.sin(theta)], axis=-1))
    edge = grid.left_edge_nodes
    np.testing.assert_allclose(
        np.linalg.norm(points[edge] - end_bent, axis=-1), np.linalg.norm(flat[edge] - end_flat, axis=-1), atol=1e-14
    )
    assert np.all((points[edge] - end_bent) @ tangent < 1e-14)  # still beyond the end
    _, bent_perimeter = area_and_perimeter(surface)
    _, flat_perimeter = area_and_perimeter(rigid_surface(shape))
    assert bent_perimeter == pytest.approx(flat_perimeter, rel=1e-12)


def test_deflection_of_a_parabolic_tangent_angle():
    """theta = c s^2: n0(-1) = int_{-L}^0 sin(c s^2) ds + xi sin(c L^2), the integral a Fresnel one;
    the numpy evaluation equals the traceable one."""
    shape = shape_of("graphene", 10.0)
    grid = beam_grid(shape)
    c, length, xi = 0.4, shape.slender_half_length, shape.corner_radius
    theta = c * np.asarray(grid.s) ** 2
    fresnel_sine, _ = fresnel(length * np.sqrt(2.0 * c / np.pi))
    exact = np.sqrt(np.pi / (2.0 * c)) * fresnel_sine + xi * np.sin(c * length**2)
    assert deflection_of(grid, theta) == pytest.approx(exact, rel=1e-12)
    assert deflection_of(grid, theta) == pytest.approx(float(deflection(grid, jnp.asarray(theta))), rel=1e-15)


@pytest.mark.parametrize("layers", [1, 2, 5])
@pytest.mark.parametrize("joint_levels", [0, 1, 4])
def test_panels_have_positive_length_and_close_up(layers, joint_levels):
    shape = shape_of("graphene", 30.0, layers=layers, resolution=2, joint_levels=joint_levels)
    surface = rigid_surface(shape)
    assert float(surface.panel_lengths.min()) > 0.0
    # consecutive panels meet: the last node of each panel is close to the first of the next
    points = np.asarray(surface.points)
    gaps = np.linalg.norm(np.roll(points[:, 0], -1, axis=0) - points[:, -1], axis=-1)
    assert gaps.max() < 2 * float(surface.panel_lengths.max()) * 0.01
