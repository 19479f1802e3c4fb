"""The free motion's forward derivative (moving the surface without differentiating the assembly or
its LU, :mod:`dynplate.stokes.free_motion`) against forward mode through the assembly and the
factorisation, along the shape, a/b, the slip length and the orientation at once: the layer
potentials' tangents on fixed densities for the whole surface and the half, and the half system's
solution, each the same to rounding."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import BeamModel, Discretization, Platelet
from dynplate.coupled.coupling import CoupledProblem, flexible_body
from dynplate.elastic.deformation import deformed_surface
from dynplate.geometry.shapes import profile_layout
from dynplate.sensitivity.flexible_geometry import body_at_aspect_ratio
from dynplate.stokes.assembly import assemble_operators
from dynplate.stokes.free_motion import _solved, free_motion
from dynplate.stokes.kernels import double_layer_kernel, single_layer_kernel
from dynplate.stokes.solve import gradient_in_body_frame
from dynplate.stokes.surface_tangent import _integrand_gradients, layer_tangents

COARSE = Discretization(resolution=2, nodes_per_panel=8, joint_levels=0)
PLATELET = Platelet("graphene", 10.0, slip_length=0.5)
# measured, of the largest component: layer tangents 1e-15 to 1e-14; the half system's solution 8e-14
# (the LU solve amplifies the rounding by the system's condition; the whole system without slip, a
# first-kind equation, reaches 1.4e-11 there, which is why the operators are compared before the solve)
ROUNDING = 1e-11
LAYER_ROUNDING = 1e-13


def test_the_graded_rules_point_gradients_are_its_integrands_derivatives():
    def integrand(r, velocity, weight, single_density, double_density):
        speed = jnp.sqrt(velocity @ velocity)
        normal = jnp.stack([velocity[1], -velocity[0]]) / speed
        return jnp.concatenate(
            [
                weight * speed * single_layer_kernel(r) @ single_density,
                weight * speed * double_layer_kernel(r, normal) @ double_density,
            ]
        )

    rng = np.random.default_rng(3)
    for _ in range(5):
        args = [jnp.asarray(rng.normal(size=size)) for size in (2, 2, (), 2, 2)]
        by_hand = _integrand_gradients(*args)
        automatic = jax.jacfwd(integrand, argnums=(0, 1))(*args)
        for hand, auto in zip(by_hand, automatic):
            assert float(jnp.max(jnp.abs(hand - auto))) <= 1e-14 * max(1.0, float(jnp.max(jnp.abs(auto))))


def _moved(body, layout, inputs):
    """The body's surface at (shape, a/b) = inputs[:-3], inputs[-3], with the gradient at phi = inputs[-1]."""
    shape, aspect_ratio, phi = inputs[:-3], inputs[-3], inputs[-1]
    moved = body_at_aspect_ratio(body, layout, aspect_ratio)
    return moved, deformed_surface(moved.shape, moved.grid, shape), gradient_in_body_frame(moved.flow_weights, phi)


@pytest.fixture(scope="module")
def case():
    problem = CoupledProblem(PLATELET, COARSE, BeamModel())
    layout = profile_layout(problem.platelet, problem.discretization)
    rng = np.random.default_rng(7)
    inputs = np.concatenate(
        [0.05 * rng.normal(size=problem.grid.size), [PLATELET.aspect_ratio, PLATELET.slip_length, 0.4]]
    )
    return problem, layout, jnp.asarray(inputs), jnp.asarray(rng.normal(size=inputs.shape))


@pytest.mark.slow  # the operators' check; the half system's solution below is the fast suite's
@pytest.mark.parametrize("half", [True, False])
def test_the_layer_tangents_are_the_assembled_operators_tangents(case, half):
    problem, layout, inputs, direction = case
    body = flexible_body(problem.shape, problem.model, slip=True, flow=problem.flow)
    rng = np.random.default_rng(11)
    _, surface, _ = _moved(body, layout, inputs)
    single_density = jnp.asarray(rng.normal(size=surface.nodes.shape))
    double_density = jnp.asarray(rng.normal(size=surface.nodes.shape))
    targets = body.symmetry.region if half else jnp.arange(surface.nodes.shape[0])
    config = {"near_panels": body.near_panels, "levels": body.near_levels, "targets": targets}

    def applied(x):
        operators = assemble_operators(_moved(body, layout, x)[1], **config)
        return operators.single_layer @ single_density.reshape(-1), operators.double_layer @ double_density.reshape(-1)

    reference = jax.jit(lambda d: jax.jvp(applied, (inputs,), (d,))[1])(direction)
    near = assemble_operators(surface, **config).near_field

    def tangent(d):
        moved_surface = jax.jvp(lambda x: _moved(body, layout, x)[1], (inputs,), (d,))[1]
        return layer_tangents(
            surface,
            moved_surface,
            targets,
            near,
            body.near_levels,
            single_density,
            double_density,
            with_double_layer=True,
        )

    found = jax.jit(tangent)(direction)
    for name, mine, theirs in zip(("single", "double"), found, reference):
        scale = float(jnp.max(jnp.abs(theirs)))
        error = float(jnp.max(jnp.abs(mine.reshape(-1) - theirs))) / scale
        print(f"{'half' if half else 'whole'} surface, {name} layer: {error:.2e}")
        assert scale > 0.0 and error <= LAYER_ROUNDING


def test_the_free_motions_derivative_is_that_through_the_assembly(case):
    problem, layout, inputs, direction = case
    body = flexible_body(problem.shape, problem.model, slip=True, flow=problem.flow)

    def motion(x, through_assembly):
        moved, surface, gradient = _moved(body, layout, x)
        args = (surface, gradient, x[-2], moved.symmetry, moved.near_panels, moved.near_levels, moved.slip)
        found = _solved(*args)[2] if through_assembly else free_motion(*args)[0]
        return jnp.concatenate([found.traction.reshape(-1), found.translation, found.omega[None]])

    value, tangent = jax.jit(jax.jvp, static_argnums=0)(lambda x: motion(x, False), (inputs,), (direction,))
    reference_value, reference = jax.jit(jax.jvp, static_argnums=0)(lambda x: motion(x, True), (inputs,), (direction,))
    scale = float(jnp.max(jnp.abs(reference)))
    print(f"half system with slip: {float(jnp.max(jnp.abs(tangent - reference))) / scale:.2e}")
    assert scale > 0.0
    assert float(jnp.max(jnp.abs(value - reference_value))) <= 1e-13 * float(jnp.max(jnp.abs(reference_value)))
    assert float(jnp.max(jnp.abs(tangent - reference))) <= ROUNDING * scale
