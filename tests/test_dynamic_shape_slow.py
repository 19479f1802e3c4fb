"""Slow studies of the dynamic shape mode (``make test-slow``): the steady state against the
quasi-static equilibrium on a refined grid, the free-plate relaxation rates and the extensional
buckling onset followed to b/a -> 0 against the zero-thickness values, and the quasi-static limit."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from dynplate import Discretization, Platelet
from dynplate.core.flow import Flow
from dynplate.core.model import BeamModel
from dynplate.coupled.coupling import CoupledProblem
from dynplate.coupled.dynamic_shape import dynamic_body, shape_rates
from dynplate.coupled.shape_observation import observe_shape, shape_sampler
from dynplate.elastic.span import chebyshev_coefficients
from dynplate.geometry.shapes import build_shape

pytestmark = pytest.mark.slow

# zero-thickness free plate (Rayleigh-Ritz on the single-layer operator of a segment)
C1_RATE, S1_RATE, EXTENSION_ONSET = 1.9148, 11.027, 0.66415
GRIDS = {  # a/b -> a grid that resolves it (rates converged to 1e-5 at a/b 10 between 96 and 288 nodes)
    10.0: Discretization(resolution=4, joint_levels=2, nodes_per_panel=12),
    30.0: Discretization(resolution=4, joint_levels=2, nodes_per_panel=12),
    100.0: Discretization(resolution=6, joint_levels=3, nodes_per_panel=12),
}
MODES = 24


def _linearisation(aspect_ratio: float, flow: str) -> np.ndarray:
    shape = build_shape(Platelet("graphene", aspect_ratio), GRIDS[aspect_ratio])
    body = dynamic_body(shape, Flow(flow).weights(), slip=False, modes=MODES)
    return np.asarray(jax.jacfwd(lambda c: shape_rates(body, c, 0.0, 1.0))(jnp.zeros(MODES)))


def test_the_steady_state_is_the_quasi_static_equilibrium_to_1e_7():
    """The paper's aligned case on 4/12/2 with 32 modes: phi_c and n0(-1) of the dynamic steady state
    against the quasi-static equilibrium on the same grid (measured 6.1e-8 each)."""
    slip, rigidity, modes = 8.0, 0.1, 32
    platelet, grid = Platelet("graphene", 10.0, 1, slip), GRIDS[10.0]
    problem = CoupledProblem(platelet, grid, BeamModel())
    state = problem.solve(
        rigidity, np.zeros(problem.grid.size), 0.1, find_phi=True, omega_slope=-0.5, tolerance=1e-13, max_iterations=200
    )
    body = dynamic_body(build_shape(platelet, grid), Flow().weights(), slip=True, modes=modes)
    length = body.span.half_length
    c = jnp.asarray(
        chebyshev_coefficients(lambda x: state.phi - problem.grid.interpolate(state.theta, -np.abs(x * length)), modes)
    )
    rates = jax.jit(lambda c: shape_rates(body, c, slip, rigidity))
    jacobian = jax.jit(jax.jacfwd(lambda c: shape_rates(body, c, slip, rigidity)))
    for _ in range(4):
        c = c - jnp.linalg.solve(jacobian(c), rates(c))
    assert float(jnp.max(jnp.abs(rates(c)))) < 1e-11
    record = observe_shape(body, shape_sampler(body.span, build_shape(platelet, grid)), c, slip, rigidity)
    print(
        f"phi_c {float(record['phi']) - state.phi:.2e}, n0(-1) {float(record['deflection'][0]) - state.deflection:.2e}"
    )
    assert float(record["phi"]) == pytest.approx(state.phi, abs=1e-7)
    assert float(record["deflection"][0]) == pytest.approx(state.deflection, abs=1e-7)


def _c_and_s_rates(jacobian: np.ndarray) -> tuple[float, float]:
    values, vectors = np.linalg.eig(jacobian)
    order = np.argsort(-values.real)[1:]  # past the rotation
    odd = np.array([np.linalg.norm(vectors[1::2, k]) > np.linalg.norm(vectors[0::2, k]) for k in order])
    rates = -values.real[order]
    return float(rates[odd][0]), float(rates[~odd][0])


def _extrapolated(thickness: np.ndarray, values: np.ndarray) -> float:
    """value(b/a -> 0) from a fit value0 + A (b/a) + B (b/a)^2 through the three points."""
    return float(np.polyfit(thickness, values, 2)[-1])


def test_free_plate_rates_approach_the_zero_thickness_values():
    """C1 and S1 relaxation rates at a/b 10, 30, 100 rise monotonically toward 1.9148 and 11.027, and
    their quadratic extrapolation in b/a meets them to 0.5 %."""
    ratios = np.array(sorted(GRIDS))
    rates = np.array([_c_and_s_rates(_linearisation(r, "quiescent")) for r in ratios])
    thickness = 1.0 / ratios
    for column, exact, name in ((0, C1_RATE, "C1"), (1, S1_RATE, "S1")):
        values = rates[:, column]
        limit = _extrapolated(thickness, values)
        measured = dict(zip(ratios.tolist(), values.round(5).tolist()))
        print(f"{name}: {measured}, extrapolated {limit:.4f}, zero thickness {exact}")
        assert np.all(np.diff(values) > 0) and np.all(values < exact)
        assert limit == pytest.approx(exact, rel=5e-3)


def test_extensional_buckling_onset_approaches_the_zero_thickness_value():
    """Planar extension along the platelet, no slip: the straight state's C modes (odd alpha) have
    rates J = A_flow + B A_bend (linear in the rigidity at the straight state); the onset is the
    largest B with a zero rate, Lambda_c = rate / B_c. It rises toward 0.66415 as b/a -> 0."""
    onsets = []
    ratios = np.array(sorted(GRIDS))
    for ratio in ratios:
        bending = _linearisation(ratio, "quiescent")
        flow = _linearisation(ratio, "planar_extension") - bending
        odd = np.arange(1, MODES, 2)
        ratio_values = np.linalg.eigvals(-np.linalg.solve(bending[np.ix_(odd, odd)], flow[np.ix_(odd, odd)]))
        real = ratio_values[np.abs(ratio_values.imag) < 1e-8].real
        onsets.append(1.0 / real[real > 0].max())
    onsets = np.array(onsets)
    limit = _extrapolated(1.0 / ratios, onsets)
    print(f"extension onset Lambda_c: {dict(zip(ratios.tolist(), onsets.round(5).tolist()))}, extrapolated {limit:.5f}")
    assert np.all(np.diff(onsets) > 0) and np.all(onsets < EXTENSION_ONSET)
    assert limit == pytest.approx(EXTENSION_ONSET, rel=1e-2)


def test_the_dynamic_shape_tends_to_the_quasi_static_one_like_rigidity_to_the_minus_2():
    """Check e: a/b 10, no slip (tumbling), rigidity 10, 100, 1000, 96 nodes and 16 modes. From the
    quasi-static shape at phi = 0 (:func:`~dynplate.coupled.slaved_shape.slaved_shape`, the same
    discretisation, so the comparison carries no discretisation error) the dynamic run goes 3 shear
    times (rtol 1e-10); its tip deflection n0(-1) against the quasi-static shape's at the same phi
    differs by the shape's lag, falling like rigidity^-2 (measured 7.8e-8, 8.6e-10, 8.6e-12: slope
    -1.98 over 10 ... 1000, -1.96 and -2.00 per decade)."""
    import diffrax

    from dynplate.coupled.dynamic_shape import stepped_shape_rates
    from dynplate.coupled.slaved_shape import slaved_shape

    grid = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    shape = build_shape(Platelet("graphene", 10.0), grid)
    body = dynamic_body(shape, Flow().weights(), slip=False, modes=16)
    sampler = shape_sampler(body.span, shape)
    deflection = jax.jit(lambda c, rigidity: observe_shape(body, sampler, c, 0.0, rigidity)["deflection"][0])
    term = diffrax.ODETerm(lambda t, y, rigidity: stepped_shape_rates(body, y, 0.0, rigidity))

    @jax.jit
    def run(c0, rigidity):
        controller = diffrax.PIDController(rtol=1e-10, atol=1e-10)
        return diffrax.diffeqsolve(
            term,
            diffrax.Kvaerno5(),
            0.0,
            3.0,
            1e-3,
            c0,
            args=rigidity,
            stepsize_controller=controller,
            max_steps=10_000,
        ).ys[-1]

    rigidities = np.array([10.0, 100.0, 1000.0])
    lags = []
    for rigidity in rigidities:
        start = slaved_shape(body, 0.0, 0.0, rigidity)
        assert start.converged, start.message
        c = run(jnp.asarray(start.coefficients), rigidity)
        phi = float(jnp.asarray(body.span.centre) @ c)
        assert -0.2 < phi < -0.05  # it turns (the slow part of the orbit)
        reference = slaved_shape(body, phi, 0.0, rigidity)
        assert reference.converged, reference.message
        lags.append(
            abs(float(deflection(c, rigidity)) - float(deflection(jnp.asarray(reference.coefficients), rigidity)))
        )
    slope = np.polyfit(np.log(rigidities), np.log(lags), 1)[0]
    print(f"lags {lags}, slope {slope:.3f}")
    assert slope == pytest.approx(-2.0, abs=0.1)


def _scene_96(slip_length: float, rigidity: float, run: str, rtol: float, chunks: int) -> str:
    """A dynamic-mode scene on the 96-node grid with 16 shape modes: graphene a/b 10, the given slip,
    rigidity and [run] keys, rtol = atol."""
    return f"""
[platelet]
shape = "graphene"
aspect_ratio = 10.0
slip_length = {slip_length}
rigidity = {rigidity}

[run]
{run}

[model]
shape_dynamics = "dynamic"

[numerics]
resolution = 2
joint_levels = 0
nodes_per_panel = 8
shape_modes = 16
rtol = {rtol}
atol = {rtol}
chunks = {chunks}
"""


BUCKLING_RUN = """t_end = 100.0
max_revolutions = 1
perturbation_mode = "C1"
perturbation_amplitude = 1e-3"""


def test_halving_the_tolerance_moves_the_period_less_than_its_error_estimate(tmp_path):
    """Check f on the buckling case (a/b 10, no slip, rigidity 0.1, C1 seed), one revolution at rtol 1e-4
    and 5e-5: the period moves by less than the first run's error estimate (measured 6.3e-5 against
    2.4e-3, the second's 1.6e-3), and the power balance holds at every saved state to 1e-8."""
    from dynplate.cli import main
    from dynplate.dynamics.shape_analysis import shape_summary
    from dynplate.io.shape_file import read_shape_run

    summaries = []
    for rtol in (1e-4, 5e-5):
        scene, output = tmp_path / f"buckling_{rtol:g}.toml", tmp_path / f"buckling_{rtol:g}.h5"
        scene.write_text(_scene_96(0.0, 0.1, BUCKLING_RUN, rtol, chunks=50))
        assert main(["simulate", str(scene), "-o", str(output)]) == 0
        summaries.append(shape_summary(read_shape_run(output)))
    coarse, fine = summaries
    print({key: [s[key] for s in summaries] for key in ("period", "period_error_estimate", "max_power_residual")})
    assert coarse["outcome"] == fine["outcome"] == "tumbling"
    assert abs(coarse["period"] - fine["period"]) < coarse["period_error_estimate"]
    assert fine["period_error_estimate"] < coarse["period_error_estimate"]
    assert max(coarse["max_power_residual"], fine["max_power_residual"]) < 1e-8


def test_a_stiff_platelet_turns_with_the_rigid_period():
    """Check d: rigidity 1e4, no slip, a/b 10 (tumbling), 96 nodes and 16 modes, from the quasi-static
    shape at phi = 0 for exactly the rigid solver's period on the same nodes (rtol 1e-6): phi returns
    to -2 pi to 2.5e-8, a time error of 2.5e-8 of the period (its distance from the rigid one: the
    flexible correction is O(rigidity^-2))."""
    import diffrax

    from dynplate import assemble_rigid_body
    from dynplate.coupled.dynamic_shape import stepped_shape_rates
    from dynplate.coupled.slaved_shape import slaved_shape

    rigidity = 1e4
    grid = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    platelet = Platelet("graphene", 10.0)
    body = dynamic_body(build_shape(platelet, grid), Flow().weights(), slip=False, modes=16)
    rigid = assemble_rigid_body(platelet, grid)
    law = rigid.law(rigid.factor(0.0))
    start = slaved_shape(body, 0.0, 0.0, rigidity)
    assert start.converged, start.message
    solution = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, args: stepped_shape_rates(body, y, 0.0, rigidity)),
        diffrax.Kvaerno5(),
        0.0,
        law.period,
        1e-3,
        jnp.asarray(start.coefficients),
        stepsize_controller=diffrax.PIDController(rtol=1e-6, atol=1e-6),
        max_steps=20_000,
    )
    phi = float(jnp.asarray(body.span.centre) @ solution.ys[-1])
    relative_time_error = abs(phi + 2 * np.pi) / abs(law.omega(0.0)) / law.period
    print(f"phi(T) + 2 pi = {phi + 2 * np.pi:.3e}: {relative_time_error:.2e} of the period")
    assert relative_time_error < 1e-6


def test_a_run_settles_at_the_steady_state(tmp_path):
    """Check a by a run: the paper's aligned case (a/b 10, slip 8, rigidity 0.1) on 96 nodes and 16
    modes, started at its quasi-static shape at phi0 = 0.3, away from the equilibrium, integrated by
    ``simulate`` (rtol 1e-6) until |dc/dt| and |Omega| fall below 1e-9: it ends aligned at the steady
    state that Newton finds on the same grid, phi_c and n0(-1) to 1e-7 (measured 3.0e-11 and 3.2e-12;
    the run 30 shear times, about 150 s). That
    steady state is the quasi-static equilibrium to 6.1e-8 on the refined grid (the first test here)."""
    from dynplate.core.scene import scene_from_toml
    from dynplate.coupled.slaved_shape import slaved_shape
    from dynplate.io.shape_file import read_shape_run
    from integrators.shape_dynamics import simulate_shape

    slip, rigidity = 8.0, 0.1
    run = 't_end = 100.0\nphi0 = 0.3\ninitial_shape = "quasi_static"\nsteady_tolerance = 1e-9'
    text = _scene_96(slip, rigidity, run, 1e-6, chunks=20)
    output = tmp_path / "settle.h5"
    summary = simulate_shape(scene_from_toml(text), output)
    assert summary.outcome == "aligned", summary.message
    grid = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    platelet = Platelet("graphene", 10.0, 1, slip)
    body = dynamic_body(build_shape(platelet, grid), Flow().weights(), slip=True, modes=16)
    rates = jax.jit(lambda c: shape_rates(body, c, slip, rigidity))
    jacobian = jax.jit(jax.jacfwd(lambda c: shape_rates(body, c, slip, rigidity)))
    c = jnp.asarray(slaved_shape(body, summary.phi_final, slip, rigidity).coefficients)
    for _ in range(6):  # Newton on dc/dt = 0 (phi free) from the slaved shape at the run's end
        c = c - jnp.linalg.solve(jacobian(c), rates(c))
    assert float(jnp.max(jnp.abs(rates(c)))) < 1e-12
    steady = observe_shape(body, shape_sampler(body.span, build_shape(platelet, grid)), c, slip, rigidity)
    run = read_shape_run(output)
    phi_error = float(run["phi"][-1]) - float(steady["phi"])
    deflection_error = float(run["deflection"][-1, 0]) - float(steady["deflection"][0])
    print(f"run's end - steady state: phi_c {phi_error:.2e}, n0(-1) {deflection_error:.2e}")
    assert abs(phi_error) < 1e-7 and abs(deflection_error) < 1e-7
