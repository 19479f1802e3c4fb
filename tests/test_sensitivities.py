"""Exact sensitivities against central finite differences whose step is refined until they settle
(check: 1e-6 relative), on the discretisation the results are computed on."""

import math
from dataclasses import replace

import numpy as np
import pytest
from differences import relative, settled_difference

from dynplate.core.platelet import Discretization, Platelet
from dynplate.geometry.shapes import _graphene_layout
from dynplate.sensitivity.brownian import statistics_derivative
from dynplate.sensitivity.rigid import rigid_derivatives
from dynplate.stokes.critical_slip import critical_slip_length
from dynplate.stokes.rigid_body import assemble_odd_body
from dynplate.suspension.fokker_planck import Drift, fourier_solution, order_parameter

# one worker runs them all: the differentiated programs compile once per process
pytestmark = pytest.mark.xdist_group("sensitivities")
PAPER = Platelet("graphene", 10.0, 1, 8.0)  # a/b 10, lambda-tilde 8 (paper Sec. IV)
GRID = Discretization(4, 8, 2)
AGREEMENT = 1e-6


@pytest.fixture(scope="module")
def odd_body():
    return assemble_odd_body(PAPER, GRID)


def test_bretherton_and_aligned_angle_in_the_slip(odd_body):
    exact = rigid_derivatives(PAPER, GRID, aspect_ratio=False)

    def omega_zero(slip):
        return float(odd_body.solve_at(slip).omega)

    def phi_c(slip):
        w = omega_zero(slip)
        return 0.5 * math.atan(2 * math.sqrt(w * (1 + w)))

    assert relative(exact.bretherton, 1 + 2 * omega_zero(PAPER.slip_length)) < 1e-13
    d_bretherton = settled_difference(lambda s: 1 + 2 * omega_zero(s), PAPER.slip_length)
    assert relative(exact.bretherton_derivative()["slip_length"], d_bretherton) < AGREEMENT
    d_phi = settled_difference(phi_c, PAPER.slip_length)
    assert relative(exact.aligned_angle_derivative()["slip_length"], d_phi) < AGREEMENT


def test_the_slip_alone_and_the_pass_through_the_assembly_agree():
    slip_only = rigid_derivatives(PAPER, GRID, aspect_ratio=False)
    both = rigid_derivatives(PAPER, GRID)
    assert relative(both.omega_zero_derivative["slip_length"], slip_only.omega_zero_derivative["slip_length"]) < 1e-10
    assert relative(both.resistance_derivative["slip_length"], slip_only.resistance_derivative["slip_length"]) < 1e-10
    assert relative(both.resistance, slip_only.resistance) < 1e-12


def test_critical_slip_in_the_aspect_ratio():
    """dlambda_c/d(a/b) by the implicit function theorem against lambda_c re-solved at a/b +- h (the
    panel layout is the same there: the derivative is that of the discretised lambda_c)."""
    platelet = replace(PAPER, slip_length=0.0)

    def lambda_c(aspect_ratio):
        moved = replace(platelet, aspect_ratio=aspect_ratio)
        assert _graphene_layout(aspect_ratio, 1, 2.5, GRID.resolution) == _graphene_layout(
            10.0, 1, 2.5, GRID.resolution
        )
        found = critical_slip_length(moved, GRID, relative_tolerance=1e-15)
        assert found.converged
        return found.slip_length

    root = lambda_c(10.0)
    exact = rigid_derivatives(replace(platelet, slip_length=root), GRID).critical_slip_derivative()["aspect_ratio"]
    assert relative(exact, settled_difference(lambda_c, 10.0, first_step=1e-3)) < AGREEMENT


def test_order_parameter_in_the_peclet_number():
    drift, peclet = Drift.rigid(1.05), 300.0
    statistics = fourier_solution(drift, peclet)
    exact = statistics_derivative(drift, statistics, d_peclet=1.0)

    def moment(name):
        return lambda pe: getattr(fourier_solution(drift, pe), name)

    for name in ("mean_cos_2phi", "mean_sin_2phi", "mean_rotation_rate"):
        assert relative(exact[name], settled_difference(moment(name), peclet)) < AGREEMENT, name
    order = settled_difference(lambda pe: order_parameter(fourier_solution(drift, pe)), peclet)
    assert relative(exact["order_parameter"], order) < AGREEMENT


def test_moments_in_the_bretherton_parameter():
    drift = Drift.rigid(0.9)  # tumbling: the mean rate is far from zero
    statistics = fourier_solution(drift, 50.0)
    exact = statistics_derivative(drift, statistics, d_cosines=np.array([0.0, 0.5]))
    for name in ("mean_cos_2phi", "mean_rotation_rate"):
        numeric = settled_difference(lambda b: getattr(fourier_solution(Drift.rigid(b), 50.0), name), 0.9)
        assert relative(exact[name], numeric) < AGREEMENT, name


def _scene(tmp_path, text: str) -> str:
    path = tmp_path / "scene.toml"
    path.write_text(text + "\n[run]\nt_end = 10.0\n[numerics]\nresolution = 4\nnodes_per_panel = 8\njoint_levels = 2\n")
    return str(path)


PAPER_FLEXIBLE = '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 8.0\nrigidity = 0.1\n'


def test_flexible_stable_state_in_the_slip_the_rigidity_and_the_aspect_ratio(tmp_path):
    """dphi_c and dn0(-1) of the paper case in the slip, the rigidity and a/b (implicit function theorem;
    along a/b the body moves on its panel layout), as ``equilibrium --sensitivities`` reports them,
    against the stable state re-solved at each parameter +- h from the state (the coarsest grid)."""
    from dynplate.api.flexible import equilibrium
    from dynplate.core.model import BeamModel
    from dynplate.coupled.coupling import CoupledProblem
    from dynplate.geometry.shapes import profile_layout

    scene = tmp_path / "scene.toml"
    scene.write_text(
        PAPER_FLEXIBLE + "[run]\nt_end = 10.0\n[numerics]\nresolution = 2\nnodes_per_panel = 8\njoint_levels = 0\n"
    )
    record = equilibrium(str(scene), sensitivities=True).to_dict()
    sensitivities = record["sensitivities"]
    assert sensitivities["krylov_residual"] < 1e-10 and "not_differentiated" not in sensitivities
    tiny = Discretization(2, 8, 0)
    problem = CoupledProblem(PAPER, tiny, BeamModel())

    def solved(on: CoupledProblem, rigidity: float, slip: float | None, start):
        found = on.solve(
            rigidity,
            start.theta if start else np.zeros(on.grid.size),
            start.phi if start else record["phi_c"],
            find_phi=True,
            omega_slope=-0.5,
            tolerance=1e-13,
            max_iterations=200,
            slip_length=slip,
        )
        assert found.converged
        return found

    state = solved(problem, 0.1, None, None)
    assert state.phi == pytest.approx(record["phi_c"], abs=1e-9)

    def moved(key: str):
        def at(value: float) -> np.ndarray:
            if key == "aspect_ratio":
                other = replace(PAPER, aspect_ratio=value)
                assert profile_layout(other, tiny) == profile_layout(PAPER, tiny)  # the layout differentiated on
                on = CoupledProblem(other, tiny, BeamModel())
                found = solved(on, 0.1, None, state)
            else:
                on = problem
                found = solved(on, value if key == "rigidity" else 0.1, value if key == "slip_length" else None, state)
            return np.array([found.phi, on.deflection(found.theta)])

        return at

    for key, value in (("slip_length", 8.0), ("rigidity", 0.1), ("aspect_ratio", 10.0)):
        numeric = settled_difference(moved(key), value, first_step=1e-3)
        for k, name in enumerate(("phi_c", "deflection")):
            exact = sensitivities["derivatives"][name][f"platelet.{key}"]
            print(f"d{name}/d({key}) {exact:.10e} ({numeric[k]:.10e})")
            assert relative(exact, numeric[k]) < AGREEMENT


def test_physical_units_by_the_chain_rule(tmp_path):
    """dphi_c_deg/d(physical.slip_length) and d/d(physical.length) of a rigid flake in physical units
    against the equilibrium re-solved with the inputs moved (the scene's strings rewritten)."""
    from dynplate.api.flexible import equilibrium

    def scene_at(slip_nm: float, length_nm: float) -> str:
        return _scene(
            tmp_path,
            '[platelet]\nshape = "graphene"\nrigidity = "inf"\n[physical]\n'
            f'length = "{length_nm!r} nm"\nlayers = 1\nslip_length = "{slip_nm!r} nm"\n'
            'viscosity = "1 mPa s"\nshear_rate = "1e3 1/s"\n',
        )

    # a 5 nm flake: a/b = 10, the panel layout (and compiled program) of the tests above
    record = equilibrium(scene_at(0.25, 5.0), sensitivities=True).to_dict()
    physical = record["sensitivities"]["physical_derivatives"]["phi_c_deg"]
    assert record["sensitivities"]["physical_units"]["physical.slip_length"] == "m"
    by_slip = settled_difference(lambda nm: equilibrium(scene_at(nm, 5.0)).to_dict()["physical"]["phi_c_deg"], 0.25)
    assert relative(physical["physical.slip_length"] * 1e-9, by_slip) < AGREEMENT
    by_length = settled_difference(
        lambda nm: equilibrium(scene_at(0.25, nm)).to_dict()["physical"]["phi_c_deg"], 5.0, first_step=1e-4
    )
    assert relative(physical["physical.length"] * 1e-9, by_length) < AGREEMENT


@pytest.mark.parametrize(
    ("slip", "peclet"),
    [(8.0, None), (0.02, None), (8.0, 30.0)],
    ids=["aligned", "tumbling", "brownian"],
)
def test_intrinsic_viscosity_in_the_slip_and_the_aspect_ratio(slip, peclet):
    """d[eta] and dN of the deterministic (aligned, tumbling) and Brownian suspension against the
    rheology re-solved at slip +- h and a/b +- h; and in Pe."""
    from dynplate.sensitivity.rheology import brownian_derivative, deterministic_derivative, law_derivatives
    from dynplate.stokes.rigid_body import assemble_rigid_body
    from dynplate.suspension.rheology import brownian_rheology, deterministic_rheology, stresslet_law

    def coefficients(aspect_ratio: float, slip_length: float, pe: float | None) -> np.ndarray:
        platelet = replace(PAPER, aspect_ratio=aspect_ratio, slip_length=slip_length)
        body = assemble_rigid_body(platelet, GRID, with_slip=True)
        factors = body.factor(slip_length)
        law, bretherton = stresslet_law(body, factors, slip_length), body.law(factors).bretherton
        found = (
            deterministic_rheology(law, bretherton)
            if pe is None
            else brownian_rheology(law, fourier_solution(Drift.rigid(bretherton), pe))
        )
        return np.array([found.intrinsic_viscosity, found.normal_stress_coefficient])

    laws = law_derivatives(replace(PAPER, slip_length=slip), GRID)
    bretherton = 1 + 2 * laws.omega_zero
    drift = Drift.rigid(bretherton)
    statistics = None if peclet is None else fourier_solution(drift, peclet)
    assert (bretherton > 1) == (slip == 8.0)
    for key, value, index in (("slip_length", slip, 1), ("aspect_ratio", 10.0, 0)):
        tangent, d_omega = laws.tangents[key]
        if peclet is None:
            exact = deterministic_derivative(laws.law, tangent, bretherton, 2 * d_omega)
        else:
            exact = brownian_derivative(laws.law, tangent, drift, statistics, 2 * d_omega, 0.0)
        for k in range(2):  # [eta], then N1's coefficient (zero by symmetry when tumbling)
            if peclet is None and slip < 1 and k == 1:
                assert abs(exact[k]) < 1e-10
                continue

            def moved(x, k=k, index=index):
                point = [10.0, slip]
                point[index] = x
                return coefficients(*point, peclet)[k]

            assert relative(exact[k], settled_difference(moved, value, first_step=1e-3)) < AGREEMENT, (key, k)
    if peclet is not None:
        from dynplate.sensitivity.rheology import zero_tangent

        exact = brownian_derivative(laws.law, zero_tangent(laws.law), drift, statistics, 0.0, 1.0)
        numeric = settled_difference(lambda pe: coefficients(10.0, slip, pe)[0], peclet)
        assert relative(exact[0], numeric) < AGREEMENT


def test_holding_the_graded_rules_centre_changes_the_derivatives_by_rounding(monkeypatch):
    """Derivatives hold t*, the closest point of a panel where the graded rule is centred, where it is
    (the integral does not depend on it): carried through the Newton steps instead, dOmega(0)/d(a/b)
    and the resistance's change by less than 1e-10 relative, far inside the 1e-6 of the checks above."""
    import jax

    from dynplate.stokes import assembly, quadrature

    held = rigid_derivatives(PAPER, GRID)
    monkeypatch.setattr(assembly, "closest_parameter", quadrature.closest_parameter_newton)
    jax.clear_caches()  # the differentiated programs are traced again with the tangent carried
    try:
        carried = rigid_derivatives(PAPER, GRID)
    finally:
        monkeypatch.undo()
        jax.clear_caches()
    for name in ("omega_zero_derivative", "resistance_derivative"):
        exact, other = getattr(held, name)["aspect_ratio"], getattr(carried, name)["aspect_ratio"]
        print(f"{name}: held {exact:.15e}, carried {other:.15e}")
        assert exact != 0.0 and relative(exact, other) < 1e-10
