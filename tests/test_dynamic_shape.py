"""The dynamic shape mode (dynplate.coupled.dynamic_shape): the span's geometry, the right-hand side's
exact power balance, its linearisation against the integrator's Jacobian, free-plate relaxation rates,
the steady state against the quasi-static equilibrium, and a whole run through the command line.

All on the coarsest graphene grid (a/b 10, 96 surface nodes) with 16 shape modes, so that the tests
share their compilations."""

import json

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet
from dynplate.cli import main
from dynplate.core.flow import Flow
from dynplate.core.model import BeamModel
from dynplate.core.perturbation import mode_shape, mode_wavenumber
from dynplate.core.validation import ParameterError
from dynplate.coupled.coupling import CoupledProblem, bent_free_motion
from dynplate.coupled.dynamic_shape import dynamic_body, shape_motion, shape_rates, stepped_shape_rates
from dynplate.coupled.shape_observation import mode_amplitudes, observe_shape, seed_coefficients, shape_sampler
from dynplate.elastic.beam import solve_beam
from dynplate.elastic.span import chebyshev_coefficients
from dynplate.geometry.body import rigid_surface
from dynplate.geometry.shapes import build_shape
from dynplate.numerics.legendre import gauss_legendre
from dynplate.stokes.stresslet import body_stresslet
from dynplate.suspension.rheology import to_lab

TINY = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
MODES = 16
QUIESCENT = Flow("quiescent").weights()
SHEAR = Flow("shear").weights()


@eqx.filter_jit
def _rates(body, c, slip_length, rigidity, stepped=False):
    """dc/dt compiled once per body layout (eager, every primitive would compile on its own)."""
    return (stepped_shape_rates if stepped else shape_rates)(body, c, slip_length, rigidity)


@eqx.filter_jit
def _jacobian(body, c, slip_length, rigidity, stepped=False):
    """d(dc/dt)/dc, exact or the integrator's (``stepped``), compiled once per body layout."""
    return jax.jacfwd(lambda x: _rates(body, x, slip_length, rigidity, stepped))(c)


def rates_at(body, c, slip_length: float, rigidity: float, stepped: bool = False):
    return _rates(
        body, jnp.asarray(c), jnp.asarray(slip_length, dtype=float), jnp.asarray(rigidity, dtype=float), stepped
    )


def jacobian_at(body, c, slip_length: float, rigidity: float, stepped: bool = False):
    return _jacobian(
        body, jnp.asarray(c), jnp.asarray(slip_length, dtype=float), jnp.asarray(rigidity, dtype=float), stepped
    )


def _body(slip_length: float, flow) -> tuple:
    platelet = Platelet("graphene", 10.0, 1, slip_length)
    return platelet, dynamic_body(build_shape(platelet, TINY), flow, slip=slip_length > 0, modes=MODES)


def _bent(body, amplitude: float = 0.05) -> jnp.ndarray:
    """A generic bent state: neither symmetric nor antisymmetric, turned by 0.4."""
    return jnp.asarray(chebyshev_coefficients(lambda x: 0.4 + amplitude * (np.sin(1.3 * x + 0.2) + 0.5 * x**3), MODES))


def test_the_straight_span_is_the_undeformed_surface():
    platelet, body = _body(0.0, QUIESCENT)
    points = body.span.surface_points(jnp.zeros(MODES))
    assert float(jnp.max(jnp.abs(points - rigid_surface(build_shape(platelet, TINY)).points))) < 1e-14


def test_the_centreline_keeps_its_length():
    """The span is inextensible by construction: the centreline from -L to L has length 2L whatever
    the shape (measured on a fine polyline through x0(s))."""
    _, body = _body(0.0, QUIESCENT)
    sampler = shape_sampler(body.span, build_shape(Platelet("graphene", 10.0), TINY))
    c = _bent(body, amplitude=0.3)
    s = np.linspace(-body.span.half_length, body.span.half_length, 4001)
    from dynplate.elastic.span import integration_matrix

    centreline = integration_matrix(s / body.span.half_length, body.span.sample_angle.shape[0], body.span.half_length)
    samples = np.asarray(body.span.sample_angle @ np.asarray(c))
    points = centreline @ np.stack([np.cos(samples), np.sin(samples)], axis=-1)
    length = np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))
    assert length == pytest.approx(2 * body.span.half_length, rel=1e-7)
    assert sampler.s.size == 64


@pytest.mark.parametrize("slip_length", [0.0, 0.5])
def test_power_balance_holds_in_every_right_hand_side(slip_length):
    """The bending power B c . G dc/dt equals the traction's work on the body int f . u_body dl (the
    virtual-work rows make them one number, to the solve's rounding), for a bent body in shear."""
    _, body = _body(slip_length, SHEAR)
    motion = jax.jit(lambda c: shape_motion(body, c, slip_length, 0.3))(_bent(body))
    bending, fluid = float(motion.bending_power), float(motion.fluid_power)
    print(f"slip {slip_length}: bending power {bending:.6e}, fluid power {fluid:.6e}")
    assert abs(bending) > 1e-4
    assert abs(bending - fluid) < 1e-10 * abs(bending)
    assert float(jnp.max(jnp.abs(motion.translation))) < 1.0  # a bounded drift, no blow-up


def test_the_integrators_jacobian_is_exact_at_rest_and_close_elsewhere():
    """The frozen-operator Jacobian of stepped_shape_rates equals the exact one at the straight state in
    quiescent fluid (nothing moves, so the operators' change multiplies zero), and in shear at a bent
    state it leaves out only the hydrodynamic interactions' change (a few 1e-3 of the largest entry)."""
    _, quiet = _body(0.0, QUIESCENT)
    straight = jnp.zeros(MODES)
    exact = jacobian_at(quiet, straight, 0.0, 1.0)
    stepped = jacobian_at(quiet, straight, 0.0, 1.0, stepped=True)
    assert float(jnp.max(jnp.abs(exact - stepped))) < 1e-9 * float(jnp.max(jnp.abs(exact)))
    _, shear = _body(0.0, SHEAR)
    bent = _bent(shear)
    exact = jacobian_at(shear, bent, 0.0, 1.0)
    stepped = jacobian_at(shear, bent, 0.0, 1.0, stepped=True)
    relative = float(jnp.max(jnp.abs(exact - stepped))) / float(jnp.max(jnp.abs(exact)))
    print(f"frozen-operator Jacobian, bent state in shear: {relative:.2e} of the largest entry")
    assert relative < 2e-2
    np.testing.assert_allclose(
        rates_at(shear, bent, 0.0, 1.0), rates_at(shear, bent, 0.0, 1.0, stepped=True), rtol=0, atol=1e-15
    )


def test_free_plate_relaxation_rates_lie_below_the_zero_thickness_values():
    """Quiescent fluid: the straight plate's linearisation has the free-plate relaxation rates. The
    slowest symmetric-deflection (C) and antisymmetric (S) rates at a/b 10, in units of
    sigma_B / (eta a^3), lie O(b/a) below the zero-thickness values 1.9148 and 11.027 (the slow suite
    follows them to b/a -> 0); a rigid rotation costs nothing (a zero rate), and the C modes are odd
    in alpha, the S modes even."""
    _, body = _body(0.0, QUIESCENT)
    jacobian = np.asarray(jacobian_at(body, jnp.zeros(MODES), 0.0, 1.0))
    values, vectors = np.linalg.eig(jacobian)
    order = np.argsort(-values.real)
    rates = -values.real[order]
    odd = [np.linalg.norm(vectors[1::2, k]) > np.linalg.norm(vectors[0::2, k]) for k in order]
    assert abs(rates[0]) < 1e-8 and not odd[0]  # the rotation: alpha shifted uniformly (even)
    c1 = rates[1:][np.array(odd[1:])][0]
    s1 = rates[1:][~np.array(odd[1:])][0]
    print(f"a/b 10, 96 nodes: C1 {c1:.5f}, S1 {s1:.5f}")
    assert 1.60 < c1 < 1.9148 and 8.5 < s1 < 11.027
    assert np.max(np.abs(values.imag)) < 1e-8 * np.max(np.abs(values.real))  # a relaxation: real rates


def test_the_steady_state_is_the_quasi_static_equilibrium():
    """The paper's aligned case (a/b 10, slip 8, rigidity 0.1): Newton on dc/dt = 0 from the
    quasi-static equilibrium converges, to a state whose phi_c and n0(-1) are the quasi-static ones to
    the two discretisations' difference on this coarse grid (3e-6 at 16 modes; the slow suite refines
    both to 1e-7)."""
    slip, rigidity = 8.0, 0.1
    platelet, body = _body(slip, SHEAR)
    problem = CoupledProblem(platelet, TINY, BeamModel())
    state = problem.solve(
        rigidity, np.zeros(problem.grid.size), 0.1, find_phi=True, omega_slope=-0.5, tolerance=1e-13, max_iterations=200
    )
    assert state.converged
    grid, length = problem.grid, body.span.half_length
    c = jnp.asarray(
        chebyshev_coefficients(lambda x: state.phi - grid.interpolate(state.theta, -np.abs(x * length)), MODES)
    )
    residuals = []
    for _ in range(4):
        r = rates_at(body, c, slip, rigidity)
        residuals.append(float(jnp.max(jnp.abs(r))))
        c = c - jnp.linalg.solve(jacobian_at(body, c, slip, rigidity), r)
    assert residuals[-1] < 1e-11 and residuals[1] < 1e-3 * residuals[0]  # Newton: quadratic from there
    sampler = shape_sampler(body.span, build_shape(platelet, TINY))
    record = observe_shape(body, sampler, c, slip, rigidity)
    # the tension, recovered from the traction by the force balance of the part before each s, is the
    # quasi-static beam's (its Lagrange multiplier there too) at the left half's beam nodes
    beam = solve_beam(problem.grid, problem.loads(state.theta, state.phi), rigidity, BeamModel())
    left = sampler.cut.s < 0
    np.testing.assert_allclose(sampler.cut.s[left], problem.grid.s, atol=1e-14)
    tension = np.asarray(record["tension"])
    scale = np.abs(beam.tension).max()
    print(f"tension: max {scale:.4e}, dynamic - quasi-static {np.abs(tension[left] - beam.tension).max():.2e}")
    assert np.abs(tension[left] - np.asarray(beam.tension)).max() < 1e-4 * scale  # measured 1.2e-5
    np.testing.assert_allclose(tension[~left][::-1], tension[left], atol=1e-9 * scale)  # even in s
    print(f"phi_c dynamic {float(record['phi']):.9f}, quasi-static {state.phi:.9f}")
    assert float(record["phi"]) == pytest.approx(state.phi, abs=1e-5)
    assert float(record["deflection"][0]) == pytest.approx(state.deflection, abs=1e-5)
    deflection = np.asarray(record["deflection"])
    assert deflection[1] == pytest.approx(-deflection[0], abs=1e-12)  # the half-turn symmetry, not imposed
    # at rest the stresslet is the quasi-static shape's (the rheology of the aligned flexible platelet)
    surface, motion, _ = bent_free_motion(problem.body, jnp.asarray(state.theta), state.phi, slip)
    quasi_static = to_lab(state.phi, np.asarray(body_stresslet(surface, motion.traction, slip)))
    dynamic = np.asarray(record["stresslet"])
    print(f"stresslet dynamic {dynamic}, quasi-static {quasi_static.reshape(-1)[[0, 1, 3]]}")
    np.testing.assert_allclose(dynamic, quasi_static.reshape(-1)[[0, 1, 3]], atol=1e-5 * np.abs(quasi_static).max())


def test_seeds_are_the_free_beam_modes():
    """A C1 seed of amplitude A projects on C1 with amplitude A and on S1 with none; the modes are
    orthogonal to the rigid motions (1, x)."""
    assert mode_wavenumber("C1") == pytest.approx(2.365020372, abs=1e-8)
    assert mode_wavenumber("S1") == pytest.approx(3.926602312, abs=1e-8)
    x, w = gauss_legendre(64)
    for mode in ("C1", "S1", "C2"):
        shape = mode_shape(mode, np.asarray(x))
        assert abs(np.sum(w * shape)) < 1e-12 and abs(np.sum(w * shape * x)) < 1e-12
    _, body = _body(0.0, QUIESCENT)
    sampler = shape_sampler(body.span, build_shape(Platelet("graphene", 10.0), TINY))
    c = jnp.asarray(seed_coefficients(body.span, 0.3, "C1", 1e-3))
    record = observe_shape(body, sampler, c, 0.0, 1.0)
    amplitudes = mode_amplitudes(np.asarray(x), sampler.weights, np.asarray(record["centreline"])[None], ("C1", "S1"))
    assert float(record["phi"]) == pytest.approx(0.3, abs=1e-15)
    assert amplitudes["C1"][0] == pytest.approx(1e-3, rel=1e-6)
    assert abs(amplitudes["S1"][0]) < 1e-12


QUIESCENT_SCENE = """
[platelet]
shape = "graphene"
aspect_ratio = 10.0
slip_length = 0.0
rigidity = 1.0

[run]
t_end = 1.5
perturbation_mode = "C1"
perturbation_amplitude = 1e-3

[model]
shape_dynamics = "dynamic"

[flow]
type = "quiescent"

[numerics]
resolution = 2
joint_levels = 0
nodes_per_panel = 8
shape_modes = 16
rtol = 1e-9
atol = 1e-9
chunks = 3
"""


def test_a_quiescent_run_relaxes_at_the_linear_rate(tmp_path, capsys):
    """simulate, analyze, plot and animate on a relaxing C1 seed: the fitted C1 rate is the
    linearisation's slowest C rate (to 1e-4), the power balance holds at every saved state, S1 stays
    zero, and the figure and the GIF are written."""
    scene = tmp_path / "relax.toml"
    scene.write_text(QUIESCENT_SCENE)
    output = tmp_path / "relax.h5"
    assert main(["simulate", str(scene), "-o", str(output), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["outcome"] == "incomplete" and record["shape_dynamics"] == "dynamic"
    assert main(["analyze", str(output), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    _, body = _body(0.0, QUIESCENT)
    values = np.linalg.eigvals(np.asarray(jacobian_at(body, jnp.zeros(MODES), 0.0, 1.0)))
    slowest_c = sorted(-values.real)[1]
    print(f"fitted C1 rate {summary['mode_growth_rates']['C1']:.6f}, linear {-slowest_c:.6f}")
    assert summary["mode_growth_rates"]["C1"] == pytest.approx(-slowest_c, rel=1e-4)
    assert summary["max_power_residual"] < 1e-8
    assert summary["mode_amplitudes_final"]["S1"] == pytest.approx(0.0, abs=1e-14)
    assert "intrinsic_viscosity" not in summary and summary["rheology_motion"].startswith("neither")
    # the largest tip deflection is the seed's (relaxing from there): n0(+-1) of C1 relative to the
    # centre's tangent, w(L) - w(0) plus the edge piece's xi continuing the end slope (x = s / L)
    length = body.span.half_length
    tip = mode_shape("C1", 1.0) - mode_shape("C1", 0.0) + (1 - length) / length * mode_shape("C1", 1.0, derivative=True)
    assert summary["max_deflection_time"] == 0.0
    assert summary["max_deflection"] == pytest.approx(1e-3 * tip, rel=1e-3)
    figure, animation = tmp_path / "relax.png", tmp_path / "relax.gif"
    assert main(["plot", str(output), "-o", str(figure)]) == 0
    assert main(["animate", str(output), "-o", str(animation), "--frames", "5"]) == 0
    assert figure.stat().st_size > 10_000 and animation.read_bytes()[:6] == b"GIF89a"
    import h5py

    with h5py.File(output, "r") as file:  # plain h5py reads it, units on every dataset
        group = file["shape_dynamics"]
        assert group["theta"].shape == (group["t"].shape[0], 64)
        assert group["bending_energy"].attrs["units"] == "eta*shear_rate*a^2"
        assert file.attrs["perturbation_mode"] == "C1"
        assert group["stresslet"].shape == (group["t"].shape[0], 3) and file.attrs["particle_area"] > 0


@pytest.mark.parametrize(
    "override, named",
    [
        ("run.perturbation_mode='X1'", "run.perturbation_mode = 'X1' is not a free-beam mode"),
        ("run.perturbation_mode='C9'", "run.perturbation_mode = 'C9' is not a free-beam mode"),
        ("run.perturbation_amplitude=-0.1", "run.perturbation_amplitude"),
        ("numerics.shape_modes=4", "numerics.shape_modes"),
        ("platelet.rigidity='inf'", 'model.shape_dynamics = "dynamic" needs a flexible platelet'),
        ("model.shape_dynamics='wobbly'", "shape_dynamics = 'wobbly' is not one of"),
        ("model.tension=false", "takes the complete model"),
        ("flow.type='vortex'", "flow.type"),
        ("flow.rate=1e9", "flow.rate"),
        ("run.initial_shape='bent'", "run.initial_shape = 'bent': expected one of 'straight', 'quasi_static'"),
    ],
)
def test_bad_dynamic_input_is_named_before_any_work(tmp_path, capsys, override, named):
    scene = tmp_path / "bad.toml"
    scene.write_text(QUIESCENT_SCENE)
    output = tmp_path / "bad.h5"
    assert main(["simulate", str(scene), "-o", str(output), "--set", override]) == 2
    assert named in capsys.readouterr().err
    assert not output.exists()


def test_a_seed_needs_the_dynamic_mode(tmp_path, capsys):
    scene = tmp_path / "seeded.toml"
    scene.write_text(QUIESCENT_SCENE.replace('shape_dynamics = "dynamic"', 'shape_dynamics = "quasi_static"'))
    assert main(["simulate", str(scene), "-o", str(tmp_path / "x.h5")]) == 2
    assert "run.perturbation_mode = 'C1' seeds the dynamic shape mode" in capsys.readouterr().err


def test_a_quasi_static_start_needs_the_dynamic_mode(tmp_path, capsys):
    scene = tmp_path / "start.toml"
    text = QUIESCENT_SCENE.replace('shape_dynamics = "dynamic"', 'shape_dynamics = "quasi_static"')
    scene.write_text(text.replace('perturbation_mode = "C1"\n', 'initial_shape = "quasi_static"\n'))
    assert main(["simulate", str(scene), "-o", str(tmp_path / "x.h5")]) == 2
    assert "run.initial_shape = 'quasi_static' starts the dynamic shape mode" in capsys.readouterr().err


def test_a_run_can_start_at_the_quasi_static_shape(tmp_path, monkeypatch):
    """run.initial_shape = "quasi_static" (the paper's aligned case, away from its equilibrium): the
    first state is the quasi-static shape at phi0 (the deformation rates zero to 1e-10 of Omega, the
    body turning rigidly), with the seed added where one is given; a phi0 where Newton fails is refused
    by name before a file exists (the Newton failure stood in for; a real one in the slow suite)."""
    from dynplate.core.scene import scene_from_toml
    from dynplate.io.shape_file import read_shape_run
    from integrators.shape_dynamics import simulate_shape

    slip, rigidity, phi0 = 8.0, 0.1, 0.3
    text = (
        QUIESCENT_SCENE.replace('type = "quiescent"', 'type = "shear"')
        .replace("slip_length = 0.0", f"slip_length = {slip}")
        .replace("rigidity = 1.0", f"rigidity = {rigidity}")
        .replace("t_end = 1.5", f't_end = 1e-3\nphi0 = {phi0}\ninitial_shape = "quasi_static"')
        .replace("chunks = 3", "chunks = 1")
    )
    _, body = _body(slip, SHEAR)
    output = tmp_path / "start.h5"
    simulate_shape(scene_from_toml(text), output)
    run = read_shape_run(output)
    assert run.attributes["initial_shape"] == "quasi_static"
    first = np.asarray(run["coefficients"][0])
    rates = np.asarray(rates_at(body, first - seed_coefficients(body.span, 0.0, "C1", 1e-3), slip, rigidity))
    print(f"|dc_k/dt| (k >= 1) {np.abs(rates[1:]).max():.1e} at the start less its seed, Omega {rates[0]:.4f}")
    assert float(body.span.centre @ first) == pytest.approx(phi0, abs=1e-12)
    assert np.abs(rates[1:]).max() < 1e-10 * abs(rates[0])
    # where Newton fails (a stand-in here; a real case in the slow suite) the run is refused by name
    import integrators.shape_dynamics as shape_dynamics
    from dynplate.coupled.slaved_shape import SlavedShape

    failed = SlavedShape(first, 1.1, 30, False, "max |F| = 1.1 after 30 Newton steps")
    monkeypatch.setattr(shape_dynamics, "slaved_shape", lambda *args, **kwargs: failed)
    with pytest.raises(ParameterError, match="no quasi-static shape found at run.phi0 = 0.3"):
        simulate_shape(scene_from_toml(text), tmp_path / "never.h5")
    assert not (tmp_path / "never.h5").exists()


@pytest.mark.slow  # 35 s: thirty Newton steps that do not converge
def test_a_quasi_static_start_where_newton_fails_is_refused_before_a_file_exists(tmp_path):
    """A soft plate without slip in the compressional quadrant (rigidity 0.02, phi0 = 2; measured:
    Newton stalls at max |F| 1.1): refused by name, no file written."""
    from dynplate.core.scene import scene_from_toml
    from integrators.shape_dynamics import simulate_shape

    text = (
        QUIESCENT_SCENE.replace('type = "quiescent"', 'type = "shear"')
        .replace("rigidity = 1.0", "rigidity = 0.02")
        .replace("t_end = 1.5", 't_end = 1e-3\nphi0 = 2.0\ninitial_shape = "quasi_static"')
        .replace("chunks = 3", "chunks = 1")
    )
    with pytest.raises(ParameterError, match="no quasi-static shape found at run.phi0 = 2"):
        simulate_shape(scene_from_toml(text), tmp_path / "never.h5")
    assert not (tmp_path / "never.h5").exists()


def test_animate_refuses_what_it_cannot_show(tmp_path, capsys):
    assert main(["animate", str(tmp_path / "none.h5"), "-o", str(tmp_path / "a.gif")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["animate", str(tmp_path / "none.h5"), "-o", str(tmp_path / "a.png")]) == 2
    assert "give a path ending in .gif" in capsys.readouterr().err


@pytest.mark.slow  # two runs of their own compiled program in a fresh process: ~3 min of the CI budget
@pytest.mark.parametrize("rigidity", [2.0, 1.2])
def test_planar_extension_buckles_above_the_onset_and_not_below(tmp_path, rigidity):
    """Compression along the platelet (planar extension u = (-x, y), no slip), C1 seed: the straight
    state's C modes have rates linear in the rigidity, J = A_flow + B A_bend; on this grid the onset is
    Lambda_c = 1 / B_c = 0.6334 (it rises to 0.6552 at a/b 100 and toward the zero-thickness 0.66415 as
    b/a -> 0, in the slow suite). A run at rigidity 2 (Lambda 0.5) relaxes, one at 1.2 (Lambda 0.83)
    buckles, each at the slowest C rate of its linearisation (to 1e-3 relative)."""
    from dynplate.core.scene import scene_from_toml
    from dynplate.dynamics.shape_analysis import shape_summary
    from dynplate.io.shape_file import read_shape_run
    from integrators.shape_dynamics import simulate_shape

    text = QUIESCENT_SCENE.replace('type = "quiescent"', 'type = "planar_extension"')
    text = text.replace("rigidity = 1.0", f"rigidity = {rigidity}").replace("t_end = 1.5", "t_end = 3.0")
    output = tmp_path / "extension.h5"
    simulate_shape(scene_from_toml(text), output)
    rate = shape_summary(read_shape_run(output))["mode_growth_rates"]["C1"]
    _, body = _body(0.0, Flow("planar_extension").weights())
    jacobian = np.asarray(jacobian_at(body, jnp.zeros(MODES), 0.0, rigidity))
    odd = np.arange(1, MODES, 2)
    linear = float(np.max(np.linalg.eigvals(jacobian[np.ix_(odd, odd)]).real))
    print(f"rigidity {rigidity}: fitted C1 rate {rate:.6f}, linearisation {linear:.6f}")
    assert (rate > 0) == (rigidity < 1 / 0.6334) and (linear > 0) == (rate > 0)
    assert rate == pytest.approx(linear, rel=1e-3)


def _interrupt_after(t_stop: float):
    def progress(_fraction: float, message: str) -> None:  # the chunk loop reports "t = ..., ..."
        if float(message[4:].split(",")[0]) > t_stop:
            raise KeyboardInterrupt

    return progress


def test_an_interrupted_dynamic_run_resumes_to_the_uninterrupted_state(tmp_path, capsys):
    """The quiescent relaxation, interrupted after its first chunk (t = 0.5) and resumed from the
    command line, ends where the uninterrupted run ends (to rounding: it carries on the step size, the
    time error and the steps), with every state saved once, the resume time recorded and its steps added; another
    scene, or a run with nothing left to do, is refused by name, and a larger run.t_end goes on."""
    from dynplate.api.runs import simulate
    from dynplate.core.scene import load_scene
    from dynplate.io.shape_file import read_shape_run

    scene = tmp_path / "relax.toml"
    scene.write_text(QUIESCENT_SCENE)
    whole, cut = tmp_path / "whole.h5", tmp_path / "cut.h5"
    simulate(load_scene(scene), whole)
    with pytest.raises(KeyboardInterrupt):
        simulate(load_scene(scene), cut, progress=_interrupt_after(0.4))
    stopped = read_shape_run(cut)
    assert stopped.outcome == "interrupted" and stopped["t"][-1] == pytest.approx(0.5)
    assert main(["simulate", str(scene), "--resume", str(cut), "--set", "platelet.rigidity=2"]) == 2
    assert "written for another scene" in capsys.readouterr().err
    assert main(["simulate", str(scene), "--resume", str(cut), "--json"]) == 0
    capsys.readouterr()
    resumed, reference = read_shape_run(cut), read_shape_run(whole)
    assert resumed.outcome == reference.outcome == "incomplete"
    np.testing.assert_allclose(resumed["t"], reference["t"], rtol=1e-14)
    scale = np.abs(reference["coefficients"][-1]).max()
    np.testing.assert_allclose(resumed["coefficients"], reference["coefficients"], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(resumed["time_error"], reference["time_error"], rtol=1e-10)
    assert json.loads(resumed.attributes["resumed_at"]) == [pytest.approx(0.5)]
    assert resumed.attributes["steps"] > stopped.attributes["steps"] > 0
    assert main(["simulate", str(scene), "--resume", str(cut)]) == 2
    assert "raise run.t_end above 1.5" in capsys.readouterr().err
    assert main(["simulate", str(scene), "--resume", str(cut), "--set", "run.t_end=2.0"]) == 0
    assert read_shape_run(cut)["t"][-1] == pytest.approx(2.0, rel=1e-15)
