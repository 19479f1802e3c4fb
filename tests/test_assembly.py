"""Layer potentials: near-singular quadrature against closed forms, surface identities on thin bodies,
and the matrix and apply forms agreeing (STYLE.md rule 5)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet
from dynplate.geometry import build_shape, rigid_surface
from dynplate.numerics.legendre import coefficients_matrix, gauss_legendre, legendre_values
from dynplate.stokes.assembly import (
    FAR_FIELD_MARGIN,
    apply_operators,
    assemble_operators,
    near_field,
    near_panel_count,
)
from dynplate.stokes.quadrature import DEFAULT_LEVELS, graded_fractions, near_weights
from dynplate.stokes.solve import factorize, mobility_matrix, shear_gradient_in_body_frame, solve_mobility

ORDER = 16


def log_segment_integrals(x0, d):
    """Closed forms over the segment t in [-1, 1], y = 0, for the target (x0, d):
    int ln r dt and int (t - x0)^2 / r^2 dt."""

    def primitive_log(u):
        return u * 0.5 * np.log(u * u + d * d) - u + d * np.arctan(u / d)

    def primitive_dyad(u):
        return u - d * np.arctan(u / d)

    a, b = -1.0 - x0, 1.0 - x0
    return primitive_log(b) - primitive_log(a), primitive_dyad(b) - primitive_dyad(a)


@pytest.mark.parametrize("distance", [1e-1, 1e-3, 1e-6])
@pytest.mark.parametrize("x0", [0.0, 0.7, 0.999, 1.001])
def test_single_layer_near_a_straight_panel(distance, x0):
    nodes, _ = gauss_legendre(ORDER)
    points = jnp.stack([jnp.asarray(nodes), jnp.zeros(ORDER)], axis=-1)
    coefficients = jnp.asarray(coefficients_matrix(ORDER)) @ points
    target = jnp.array([x0, distance])
    fractions, weights = graded_fractions(DEFAULT_LEVELS, ORDER)
    t_star = jnp.asarray(np.clip(x0, -1.0, 1.0))
    single, _ = near_weights(coefficients, target, t_star, fractions, weights)
    log_integral, dyad_integral = log_segment_integrals(x0, distance)
    expected = (-log_integral + dyad_integral) / (4 * np.pi)
    # Unit density: sum the weights over the panel's nodes. Relative error near machine precision.
    assert float(single[0, 0].sum()) == pytest.approx(expected, rel=1e-13, abs=1e-15)


@pytest.fixture(
    scope="module", params=[10.0, pytest.param(1000.0, marks=pytest.mark.slow)], ids=["a/b=10", "a/b=1000"]
)  # a/b = 1000: 45 s of assembly in the slow set
def thin_body(request):
    surface = rigid_surface(build_shape(Platelet("graphene", request.param)))
    assemble = jax.jit(assemble_operators, static_argnames="near_panels")
    count = near_panel_count(surface)
    return surface, assemble(surface, near_panels=count), count


def test_double_layer_of_constant_is_minus_half(thin_body):
    """Gauss identity D[c] = -c/2 on the surface; a/b = 1000 puts faces 0.002 apart."""
    surface, operators, _ = thin_body
    density = jnp.tile(jnp.array([0.3, -0.7]), surface.nodes.shape[0])
    residual = operators.double_layer @ density + 0.5 * density
    assert float(jnp.abs(residual).max()) < 1e-9  # measured 5e-12 (a/b=10), 1.2e-10 (a/b=1000)


def test_single_layer_of_normal_vanishes(thin_body):
    """Incompressibility: S[n] = 0 on any closed surface (the pressure null space of Sec. III A)."""
    surface, operators, _ = thin_body
    residual = operators.single_layer @ surface.node_normals.reshape(-1)
    assert float(jnp.abs(residual).max()) < 1e-12


def test_matrix_and_apply_forms_agree(thin_body):
    surface, operators, near_panels = thin_body
    count = surface.nodes.shape[0]
    single_density = jax.random.normal(jax.random.PRNGKey(0), (count, 2))
    double_density = jax.random.normal(jax.random.PRNGKey(1), (count, 2))
    single, double = apply_operators(surface, single_density, double_density, near_panels=near_panels)
    np.testing.assert_allclose(single.reshape(-1), operators.single_layer @ single_density.reshape(-1), atol=1e-13)
    np.testing.assert_allclose(double.reshape(-1), operators.double_layer @ double_density.reshape(-1), atol=1e-12)


def test_near_panels_put_the_own_panel_first(thin_body):
    """The graded rule runs on the near panels after the first only, so the first must be the target's
    own (product-integrated) panel, the others the nearest by centre distance, each once."""
    surface, _, _ = thin_body
    order = surface.points.shape[1]
    count = near_panel_count(surface)
    panels = np.asarray(near_field(surface, count).panels)
    own = np.arange(surface.nodes.shape[0]) // order
    np.testing.assert_array_equal(panels[:, 0], own)
    centres = np.asarray(legendre_values(jnp.zeros(()), order) @ surface.coefficients)
    metric = np.linalg.norm(np.asarray(surface.nodes)[:, None] - centres[None], axis=-1)
    nearest = np.argsort(metric / np.asarray(surface.panel_lengths)[None], axis=1)[:, :count]
    np.testing.assert_array_equal(np.sort(panels, axis=1), np.sort(nearest, axis=1))


def test_near_field_check_passes_with_the_chosen_panel_count(thin_body):
    _, operators, _ = thin_body
    assert float(operators.near_field.margin) >= FAR_FIELD_MARGIN


@pytest.mark.parametrize("aspect_ratio", [pytest.param(10.0, marks=pytest.mark.slow), 1000.0])
def test_chosen_near_panel_count_loses_no_accuracy(aspect_ratio):
    """Omega with the fewest graded panels that pass the margin equals Omega with four more, to rounding
    (with slip, the most demanding case: measured <= 1.3e-15 relative)."""
    platelet = Platelet("graphene", aspect_ratio, slip_length=0.05)
    surface = rigid_surface(build_shape(platelet, Discretization()))
    count = near_panel_count(surface)
    assemble = jax.jit(assemble_operators, static_argnames=("near_panels", "with_double_layer"))

    def omega(near_panels):
        operators = assemble(surface, near_panels=near_panels, with_double_layer=True)
        matrix = mobility_matrix(surface, operators, jnp.asarray(0.05), slip=True)
        return float(solve_mobility(surface, factorize(matrix), shear_gradient_in_body_frame(jnp.asarray(0.3))).omega)

    assert count < 8
    assert omega(count) == pytest.approx(omega(count + 4), rel=1e-13)
