"""Slow studies of the dynamic shape mode (``make test-slow``): the steady state against the
quasi-static equilibrium on a refined grid, the free-plate relaxation rates and the extensional
buckling onset followed to b/a -> 0 against the zero-thickness values."""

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
