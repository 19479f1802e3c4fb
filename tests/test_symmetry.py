"""The quarter-folded solver against the full system (the path it replaces): Omega at any angle, the
traction on every node, the rotational resistance, and dOmega/d(slip) from the same factors."""

import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.geometry import build_shape, rigid_surface
from dynplate.stokes.symmetry import EVEN, ODD, quarter_symmetry, unfold

BODIES = [
    (Platelet("graphene", 10.0, slip_length=0.05), Discretization(resolution=3, joint_levels=1)),
    (Platelet("graphene", 30.0, layers=3, slip_length=0.02), Discretization(resolution=3, joint_levels=1)),
    (Platelet("graphene", 1000.0, slip_length=1e-3), Discretization(resolution=3, joint_levels=1)),
    (Platelet("ellipse", 4.0), Discretization(resolution=3)),
    (Platelet("circle", None, slip_length=0.3), Discretization(resolution=2)),
]
IDS = ["graphene a/b=10", "graphene n=3", "graphene a/b=1000", "ellipse", "slip circle"]


# a/b = 1000 (22 s of assembly) in the slow set; the fold itself is the same code at every a/b
@pytest.fixture(
    scope="module",
    ids=IDS,
    params=[pytest.param(k, marks=pytest.mark.slow) if k == 2 else k for k in range(len(BODIES))],
)
def pair(request):
    platelet, discretization = BODIES[request.param]
    full = assemble_rigid_body(platelet, discretization, symmetric=False)
    folded = assemble_rigid_body(platelet, discretization)
    return platelet, full, folded


def test_folded_omega_and_traction_equal_the_full_solve(pair):
    platelet, full, folded = pair
    full_factors, folded_factors = full.factor(platelet.slip_length), folded.factor(platelet.slip_length)
    for phi in (0.0, 0.37, -1.1, 2.6):
        a, b = full.free_motion(full_factors, phi), folded.free_motion(folded_factors, phi)
        assert float(b.omega) == pytest.approx(float(a.omega), abs=1e-12)  # measured <= 9.4e-16
        # The traction of the two exact rewritings differs by rounding amplified by the conditioning of
        # the thin body's first-kind system: measured 1.6e-11 (a/b = 10) to 4.3e-9 (a/b = 1000)
        # relative to its largest value.
        scale = float(jnp.abs(a.traction).max())
        np.testing.assert_allclose(b.traction, a.traction, atol=4e-8 * scale)
        assert float(jnp.abs(a.translation).max()) < 1e-12  # U = 0, as the folded path assumes


def test_folded_rotational_resistance_equals_the_full_one(pair):
    platelet, full, folded = pair
    expected = full.rotational_resistance(platelet.slip_length)
    # measured <= 8.2e-15
    assert folded.rotational_resistance(platelet.slip_length) == pytest.approx(expected, rel=1e-13)


def test_slip_derivative_of_omega_from_the_same_factors(pair):
    """dOmega(0)/d(slip) = -(A^-1 A1 z)_Omega against a central difference of the folded Omega(0)."""
    platelet, _, folded = pair
    if not platelet.has_slip:
        pytest.skip("no double layer assembled")
    slip = platelet.slip_length
    omega, derivative = folded.omega_zero(folded.factor(slip))

    def central(step: float) -> float:
        above = folded.omega_zero(folded.factor(slip + step))[0]
        below = folded.omega_zero(folded.factor(slip - step))[0]
        return (above - below) / (2 * step)

    # Richardson-extrapolated central differences, truncation ~ (step / slip)^4. A small step is
    # rounding-bound here: at a/b = 1000 the plain difference with step 1e-4 slip scatters by 1e-7
    # relative between two roundings of the same Omega (measured), so the step stays at 1e-3 slip.
    step = 1e-3 * slip
    difference = (4 * central(step) - central(2 * step)) / 3
    assert derivative == pytest.approx(difference, rel=2e-8, abs=1e-10)
    if platelet.shape == "circle":
        assert abs(derivative) < 1e-13  # Omega = -1/2 at every slip length
    else:
        assert derivative > 0  # slip weakens the rotation


def test_quarter_maps_cover_the_surface_and_unfold_inverts_the_symmetry():
    surface = rigid_surface(build_shape(Platelet("graphene", 20.0, layers=2), Discretization(resolution=2)))
    symmetry = quarter_symmetry(surface)
    nodes = np.asarray(surface.nodes)
    assert 4 * symmetry.region.size == nodes.shape[0]
    assert np.all(nodes[np.asarray(symmetry.region)] > 0)
    for operation, images in zip(symmetry.operations, np.asarray(symmetry.images)):  # g(x_q) is a node
        np.testing.assert_allclose(
            nodes[images],
            nodes[np.asarray(symmetry.region)] @ np.asarray(operation).T,
            rtol=0.0,
            atol=1e-12 * np.abs(nodes).max(),
        )
    values = np.random.default_rng(0).normal(size=(symmetry.region.size, 2))
    for characters in (ODD, EVEN):
        full = np.asarray(unfold(jnp.asarray(values), symmetry, characters, nodes.shape[0]))
        mirror_x = np.asarray(symmetry.images[1])  # f(M_x x) = chi_x M_x f(x)
        expected = characters[1] * values * np.array([-1.0, 1.0])
        np.testing.assert_allclose(full[mirror_x], expected, atol=0)
    with pytest.raises(ValueError, match="mirror"):
        shifted = surface.__class__(
            surface.points + 0.01, surface.coefficients, surface.tangent, surface.normal, surface.weights
        )
        quarter_symmetry(shifted)


@pytest.mark.parametrize("characters", [ODD, EVEN])
def test_folding_while_assembling_equals_assembling_then_folding(characters):
    """dynplate.stokes.folded_assembly: the region's folded S and D built without the (2T, 2N) rows
    equal fold(assemble_operators(rows)) to rounding (1e-15 of the largest entry), on a thin body
    whose targets have near panels across the symmetry axes (a/b = 1000)."""
    import jax

    from dynplate.stokes.assembly import assemble_operators, near_levels, near_panel_count
    from dynplate.stokes.folded_assembly import assemble_folded_operators
    from dynplate.stokes.symmetry import fold

    surface = rigid_surface(build_shape(Platelet("graphene", 1000.0), Discretization(3, 16, 1)))
    symmetry = quarter_symmetry(surface)
    near_panels = near_panel_count(surface)
    levels = near_levels(surface, near_panels)
    rows = assemble_operators(surface, near_panels=near_panels, levels=levels, targets=symmetry.region)
    single, double, near = jax.jit(
        lambda s, y: assemble_folded_operators(s, y, characters, near_panels=near_panels, levels=levels)
    )(surface, symmetry)
    for ours, operator in ((single, rows.single_layer), (double, rows.double_layer)):
        theirs = np.asarray(fold(operator, symmetry, characters))
        np.testing.assert_allclose(np.asarray(ours), theirs, rtol=0.0, atol=1e-15 * np.abs(theirs).max())
    assert float(near.margin) == float(rows.near_field.margin)
