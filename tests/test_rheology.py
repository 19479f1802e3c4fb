"""The stresslet and the intrinsic viscosity (issue 12, item 3, deterministic part; check c and the
deterministic half of d).

Slip disk, derived from the stream function: in the pure strain psi = f(r) sin 2theta, f = A r^2 + C +
D / r^2 (a = 1). No penetration: f(1) = 0. Navier slip u_theta = lambda sigma_r-theta at r = 1, with
sigma_r-theta = (f' - f'') sin 2theta there, gives f'(1) (1 + lambda) = lambda f''(1), so D = A / (1 + 4
lambda) and C = -A (2 + 4 lambda) / (1 + 4 lambda). The stresslet is the far-field 1/r term, C: relative
to no slip (C = -2A) it is (1 + 2 lambda) / (1 + 4 lambda), so [eta] = 2 (1 + 2 lambda) / (1 + 4 lambda),
2 without slip (Brady 1984's 2D Einstein coefficient) and 1 for free slip."""

import numpy as np
import pytest

from dynplate import Discretization, Platelet, assemble_rigid_body
from dynplate.brownian import fourier_solution
from dynplate.rheology import deterministic_rheology, stresslet_at, stresslet_law


@pytest.mark.parametrize("slip", [0.0, 0.1, pytest.param(1.0, marks=pytest.mark.slow),
                                  pytest.param(10.0, marks=pytest.mark.slow)])
def test_disk_intrinsic_viscosity(slip):
    """Measured to the last digits printed (1e-15) on resolution 3, and on 2."""
    body = assemble_rigid_body(Platelet("circle", None, slip_length=slip), Discretization(resolution=2))
    law = stresslet_law(body, body.factor(slip), slip)
    assert law.area == pytest.approx(np.pi, rel=1e-14)
    phi = np.array([0.0, 0.4, 1.3])
    np.testing.assert_allclose(law.intrinsic_viscosity(phi), 2 * (1 + 2 * slip) / (1 + 4 * slip), rtol=1e-10)
    np.testing.assert_allclose(law.normal_stress_coefficient(phi), 0.0, atol=1e-12)


def test_two_solve_stresslet_equals_a_direct_solve_at_any_angle():
    platelet = Platelet("graphene", 10.0, slip_length=0.3)
    body = assemble_rigid_body(platelet, Discretization(resolution=2, joint_levels=0, nodes_per_panel=8))
    factorization = body.factor(0.3)
    law = stresslet_law(body, factorization, 0.3)
    for phi in (0.0, 0.3, -1.1, 2.5):
        direct = stresslet_at(body, factorization, 0.3, phi)
        np.testing.assert_allclose(law.lab(phi), direct, atol=1e-12 * np.abs(direct).max())


def test_tumbling_time_average_equals_the_fokker_planck_average_at_large_peclet():
    """A tumbling graphene platelet (a/b 10, no slip): [eta] averaged over the orbit with the time
    spent at each angle equals its average over the Fokker-Planck density at Pe = 1e6 to 1e-4 (the
    Brownian stress, O(1/Pe), is not in either); an aligned one's is [eta] at phi_c."""
    tiny = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)
    for slip in (0.0, 0.8):
        body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=slip), tiny)
        factorization = body.factor(slip)
        law = stresslet_law(body, factorization, slip)
        bretherton = body.law(factorization).bretherton
        rheology = deterministic_rheology(law, bretherton)
        if bretherton < 1:
            density = fourier_solution(bretherton, 1e6)
            phi, psi = density.density_on_grid(4 * density.coefficients.size + 64)
            average = np.sum(psi * law.intrinsic_viscosity(phi)) * np.pi / phi.size
            assert rheology.intrinsic_viscosity == pytest.approx(average, rel=1e-4)
        else:
            phi_c = 0.5 * np.arccos(1 / bretherton)
            assert rheology.intrinsic_viscosity == pytest.approx(float(law.intrinsic_viscosity(phi_c)), rel=1e-14)
        assert rheology.record()["peclet"] is None and rheology.particle_area > 0


def test_rheology_command(tmp_path, capsys):
    import json

    from dynplate.cli import main

    scene = tmp_path / "disk.toml"
    scene.write_text('[platelet]\nshape = "circle"\nslip_length = 1.0\n[run]\nt_end = 1.0\n'
                     '[numerics]\nresolution = 2\n')
    assert main(["rheology", str(scene), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["intrinsic_viscosity"] == pytest.approx(2 * 3 / 5, rel=1e-10)
    assert record["peclet"] is None and record["particle_area"] == pytest.approx(np.pi, rel=1e-12)
    assert record["stresslet_xy"] == pytest.approx(1.2 * np.pi, rel=1e-10)
