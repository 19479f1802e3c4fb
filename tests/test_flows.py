"""Linear flows other than the shear (dynplate.core.flow): planar extension u = rate (-x, y) and a
quiescent fluid, for rigid bodies and the quasi-static flexible model.

Checked against what linearity and symmetry fix: the body-frame gradient is R^T G R; a rigid body's
Omega in extension equals a direct BIM solve in that flow and rate B sin 2phi with the B of its shear
law; its trajectory follows tan phi = tan phi0 exp(2 rate B t) to the extension axis; a flexible
platelet there is straight, and a very stiff one turns as the rigid one. The commands defined in
shear alone refuse another flow by name, before any work."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.cli import main
from dynplate.core.flow import SHEAR, Flow
from dynplate.core.scene import scene_from_dict, scene_from_toml, scene_to_toml
from dynplate.core.validation import ParameterError
from dynplate.coupled.coupling import CoupledProblem
from dynplate.dynamics.vector_field import rigid_rhs, rigid_traction
from dynplate.stokes.rigid_body import UNIT_FLOWS
from dynplate.stokes.solve import gradient_in_body_frame, shear_gradient_in_body_frame, solve_mobility
from integrators import simulate

COARSE = {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8}
EXTENSION = Flow("planar_extension", 2.0)


def rotated(gradient: np.ndarray, phi: float) -> np.ndarray:
    rotation = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    return rotation.T @ gradient @ rotation


def test_flow_gradients_and_their_body_frame():
    np.testing.assert_array_equal(SHEAR.gradient(), [[0.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(EXTENSION.gradient(), [[-2.0, 0.0], [0.0, 2.0]])
    np.testing.assert_array_equal(Flow("quiescent").gradient(), np.zeros((2, 2)))
    for flow in (SHEAR, EXTENSION, Flow("shear", 0.3)):
        np.testing.assert_allclose(np.einsum("k,kij->ij", flow.weights(), UNIT_FLOWS), flow.gradient(), atol=1e-15)
        for phi in (0.0, 0.3, -1.1, 2.8):
            body = np.asarray(gradient_in_body_frame(jnp.asarray(flow.weights()), jnp.asarray(phi)))
            np.testing.assert_allclose(body, rotated(flow.gradient(), phi), atol=1e-15)
    for phi in (0.3, -1.1):
        np.testing.assert_allclose(
            gradient_in_body_frame(jnp.asarray(SHEAR.weights()), jnp.asarray(phi)),
            shear_gradient_in_body_frame(jnp.asarray(phi)),
            atol=1e-15,
        )


def test_rigid_rate_in_extension_equals_a_direct_solve_and_the_bretherton_form():
    """Omega and the traction in planar extension from the three unit-flow responses equal a direct
    full solve in that flow, and Omega = rate B sin 2phi with the B of the shear law (linearity)."""
    platelet = Platelet("graphene", 20.0, slip_length=0.05)
    full = assemble_rigid_body(platelet, Discretization(**COARSE), symmetric=False)
    full_factors = full.factor(0.05)
    body = assemble_rigid_body(platelet, Discretization(**COARSE))
    factors = body.factor(0.05)
    field = body.field(factors).in_flow(EXTENSION.weights())
    bretherton = body.law(factors).bretherton
    for phi in (0.0, 0.4, -1.3, 2.9):
        direct = solve_mobility(full.surface, full_factors, jnp.asarray(rotated(EXTENSION.gradient(), phi)))
        omega = float(rigid_rhs(0.0, jnp.asarray(phi), field))
        assert omega == pytest.approx(float(direct.omega), abs=1e-13)
        assert omega == pytest.approx(EXTENSION.rate * bretherton * math.sin(2 * phi), abs=1e-13)
        np.testing.assert_allclose(rigid_traction(jnp.asarray(phi), field), direct.traction, atol=1e-11)
    quiet = body.field(factors).in_flow(Flow("quiescent").weights())
    assert float(rigid_rhs(0.0, jnp.asarray(0.4), quiet)) == 0.0


def scene(flow: dict, **platelet):
    return scene_from_dict(
        {
            "platelet": {"shape": "ellipse", "aspect_ratio": 3.0, "slip_length": 0.0, **platelet},
            "run": {"t_end": 20.0, "phi0": 0.3},
            "flow": flow,
            "numerics": {**COARSE, "rtol": 1e-10, "atol": 1e-12},
        }
    )


def test_rigid_trajectory_in_extension_turns_to_the_extension_axis(tmp_path):
    trajectory = simulate(scene({"type": "planar_extension", "rate": 2.0}), tmp_path / "extension.h5")
    bretherton = trajectory.attributes["bretherton"]
    exact = np.arctan(math.tan(0.3) * np.exp(2 * 2.0 * bretherton * trajectory.t))
    assert np.max(np.abs(trajectory.phi - exact)) < 1e-8  # measured 5e-10
    assert trajectory.outcome == "aligned" and trajectory.phi_c == pytest.approx(math.pi / 2, abs=1e-9)
    assert trajectory.attributes["omega_slope"] == pytest.approx(-2 * 2.0 * bretherton, rel=1e-6)
    assert trajectory.to_dict()["flow"] == "planar extension at rate 2"


def test_a_rigid_platelet_in_quiescent_fluid_stays_at_rest(tmp_path):
    trajectory = simulate(scene({"type": "quiescent"}), tmp_path / "quiescent.h5")
    assert trajectory.outcome == "incomplete" and "at rest at phi = 0.3" in trajectory.message
    np.testing.assert_array_equal(trajectory.phi, 0.3)


def test_a_flexible_platelet_in_extension_is_straight_on_the_axis_and_stiff_ones_turn_as_rigid():
    platelet = Platelet("graphene", 10.0, slip_length=0.0)
    problem = CoupledProblem(platelet, Discretization(**COARSE), scene({}).model, flow=EXTENSION)
    flat = np.zeros(problem.grid.size)
    on_axis = problem.solve(1.0, flat, math.pi / 2, find_phi=False, omega_slope=1.0)
    assert on_axis.converged and np.max(np.abs(on_axis.theta)) < 1e-10 and abs(on_axis.omega) < 1e-10
    bent = problem.solve(1.0, flat, 0.7, find_phi=False, omega_slope=1.0)
    assert bent.converged and np.max(np.abs(bent.theta)) > 1e-3  # loaded off the axes
    rigid = assemble_rigid_body(platelet, Discretization(**COARSE))
    bretherton = rigid.law(rigid.factor(0.0)).bretherton
    stiff = problem.solve(1e6, flat, 0.7, find_phi=False, omega_slope=1.0)
    assert stiff.omega == pytest.approx(EXTENSION.rate * bretherton * math.sin(1.4), rel=1e-5)


def test_a_shear_scene_writes_no_flow_section_and_another_flow_reads_back():
    assert "[flow]" not in scene_to_toml(scene({}))
    extension = scene({"type": "planar_extension", "rate": 2.0})
    assert "[flow]" in scene_to_toml(extension) and scene_from_toml(scene_to_toml(extension)) == extension


@pytest.mark.parametrize(
    "flow, named",
    [({"type": "couette"}, "flow.type = 'couette'"), ({"rate": 0.0}, "flow.rate = 0"), ({"rate": 1e9}, "flow.rate")],
)
def test_bad_flows_are_named(flow, named):
    with pytest.raises(ParameterError, match=named.replace(".", r"\.")):
        scene(flow)


SHEAR_ONLY = [
    ["equilibrium"],
    ["period"],
    ["brownian", "--peclet", "10"],
    ["rheology"],
]


@pytest.mark.parametrize("command", SHEAR_ONLY, ids=lambda c: c[0])
def test_commands_defined_in_shear_refuse_another_flow(command, tmp_path, capsys):
    path = tmp_path / "extension.toml"
    path.write_text(scene_to_toml(scene({"type": "planar_extension"}, rigidity=1.0, shape="graphene")))
    assert main([command[0], str(path), *command[1:]]) == 2
    error = capsys.readouterr().err
    assert "flow.type = 'planar_extension'" in error and "defined in the shear" in error


def test_a_brownian_run_and_a_sweep_task_in_another_flow_are_refused(tmp_path):
    import dynplate as dp
    from dynplate.sweeps.definition import load_sweep

    brownian = scene_to_toml(scene({"type": "quiescent"})).replace("[run]", "[run]\npeclet = 10.0")
    with pytest.raises(ParameterError, match="a Brownian run"):
        dp.simulate(scene_from_toml(brownian), tmp_path / "paths.h5")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        'task = "omega"\n[base.platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 0.0\n'
        '[base.run]\nt_end = 1.0\n[base.flow]\ntype = "planar_extension"\n'
        '[axes]\n"platelet.slip_length" = [0.0, 0.1]\n'
    )
    with pytest.raises(ParameterError, match="the sweep's omega task"):
        load_sweep(sweep)
