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
from dynplate.suspension.fokker_planck import fourier_solution
from dynplate.suspension.rheology import (
    StressletLaw,
    brownian_rheology,
    deterministic_rheology,
    stresslet_at,
    stresslet_law,
)

TINY = Discretization(resolution=2, joint_levels=0, nodes_per_panel=8)


def _graphene_law(slip: float):
    """(body, factorization, stresslet law, B) of graphene a/b 10 on the 96-node grid."""
    body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=slip), TINY)
    factorization = body.factor(slip)
    return body, factorization, stresslet_law(body, factorization, slip), body.law(factorization).bretherton


@pytest.mark.parametrize(
    "slip", [0.0, 0.1, pytest.param(1.0, marks=pytest.mark.slow), pytest.param(10.0, marks=pytest.mark.slow)]
)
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
    for slip in (0.0, 0.8):
        _, _, law, bretherton = _graphene_law(slip)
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
    scene.write_text(
        '[platelet]\nshape = "circle"\nslip_length = 1.0\n[run]\nt_end = 1.0\n[numerics]\nresolution = 2\n'
    )
    assert main(["rheology", str(scene), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["intrinsic_viscosity"] == pytest.approx(2 * 3 / 5, rel=1e-10)
    assert record["peclet"] is None and record["particle_area"] == pytest.approx(np.pi, rel=1e-12)
    assert record["stresslet_xy"] == pytest.approx(1.2 * np.pi, rel=1e-10)


def test_the_stresslet_is_the_far_field_coefficient_of_the_bim_velocity():
    """Check c: far from a force- and torque-free body the disturbance is the stresslet's,
    u_r = -(n . S . n) / (2 pi r) + O(r^-3) (the point symmetry removes the r^-2 terms), so the cos 2theta
    and sin 2theta modes of r u_r tend to -(S_xx - S_yy) / (4 pi) and -S_xy / (2 pi). Two Richardson
    steps from r = 50, 100, 200 give them to 1e-10 of |S| (measured 1e-14), for the free body with
    slip at two angles and for the rotating body (its rotlet is tangential)."""
    import jax.numpy as jnp
    from far_field import extrapolated_modes

    from dynplate.stokes.stresslet import body_stresslet

    slip = 0.8
    body = assemble_rigid_body(Platelet("graphene", 10.0, slip_length=slip), TINY)
    factorization = body.factor(slip)
    tractions = [np.asarray(body.free_motion(factorization, phi).traction) for phi in (0.3, -1.0)]
    for traction in [*tractions, body.rotation_response(slip)[1]]:
        stresslet = np.asarray(body_stresslet(body.surface, jnp.asarray(traction), slip))
        expected = np.array([-(stresslet[0, 0] - stresslet[1, 1]) / (4 * np.pi), -stresslet[0, 1] / (2 * np.pi)])
        tangent = np.asarray(body.surface.node_tangents)
        slip_velocity = slip * np.sum(traction * tangent, axis=1)[:, None] * tangent
        modes, extrapolated = extrapolated_modes(body.surface, traction, slip_velocity)
        np.testing.assert_allclose(extrapolated, expected, atol=1e-10 * np.abs(stresslet).max())
        assert np.max(np.abs(modes[0] - expected)) > 1e-6 * np.abs(stresslet).max()  # the r^-3 terms are there


def test_the_rotation_stresslet_obeys_reciprocity():
    """The stresslet of the unit-rate rotation is s_rot (e_1 e_2 + e_2 e_1) with s_rot = -zeta_r B / 2
    (reciprocal theorem: the couple-strain coupling is the strain-rotation one). Without slip it holds
    to rounding (measured 2e-11 on 192 nodes, 4e-13 on 384); with slip to the discretisation error,
    falling with the grid (measured 2.4e-7, 2.9e-8, 2.6e-9 on 192, 384, 640 nodes)."""
    errors = {}
    for slip in (0.0, 0.8):
        for resolution, levels in ((2, 0), (3, 1)):
            body = assemble_rigid_body(
                Platelet("graphene", 10.0, slip_length=slip), Discretization(resolution=resolution, joint_levels=levels)
            )
            factorization = body.factor(slip)
            law = stresslet_law(body, factorization, slip)
            bretherton = body.law(factorization).bretherton
            assert abs(law.rotation[0, 0]) + abs(law.rotation[1, 1]) < 1e-12 * abs(law.rotation[0, 1])
            assert law.rotation[0, 1] == pytest.approx(law.rotation[1, 0], rel=1e-14)
            errors[slip, resolution] = abs(law.rotation[0, 1] / (-0.5 * law.resistance * bretherton) - 1)
    assert errors[0.0, 2] < 1e-10 and errors[0.0, 3] < 1e-12
    assert errors[0.8, 2] < 1e-6 and errors[0.8, 3] < errors[0.8, 2] / 4


def test_brownian_stress_of_a_disk_vanishes():
    """A disk's rotation drives no stresslet, so its Brownian [eta] is the deterministic slip-disk value at
    every Pe."""
    slip = 0.3
    body = assemble_rigid_body(Platelet("circle", None, slip_length=slip), Discretization(resolution=2))
    law = stresslet_law(body, body.factor(slip), slip)
    for peclet in (0.01, 1.0, 1e4):
        rheology = brownian_rheology(law, fourier_solution(0.0, peclet))
        assert rheology.intrinsic_viscosity == pytest.approx(2 * (1 + 2 * slip) / (1 + 4 * slip), rel=1e-10)
        assert np.abs(rheology.brownian_stresslet).max() < 1e-12


def test_brownian_stress_against_its_definition_and_the_small_b_formula():
    """The thermal couple's stresslet from the moments equals its definition -(1/Pe) int S_rot psi' dphi
    evaluated on a grid (psi' spectrally) to 1e-12; with s_rot = -zeta_r B / 2 and the first-order
    moments in B (tests/test_brownian.py) its [eta] part is 2 zeta_r B^2 / ((Pe^2 + 16) A_p) and its
    normal stress part zeta_r B^2 Pe / ((Pe^2 + 16) A_p), to O(B^2) relative."""
    _, _, law, bretherton = _graphene_law(0.8)
    for peclet in (0.5, 3.0, 40.0):
        statistics = fourier_solution(bretherton, peclet)
        phi, psi = statistics.density_on_grid(4 * statistics.coefficients.size + 64)
        k = np.fft.fftfreq(phi.size, d=1.0 / phi.size) * 2
        slope = np.real(np.fft.ifft(1j * k * np.fft.fft(psi)))
        direct = -np.einsum("k,kij->ij", slope, law.rotation_lab(phi)) * (np.pi / phi.size) / peclet
        rheology = brownian_rheology(law, statistics)
        np.testing.assert_allclose(rheology.brownian_stresslet, direct, atol=1e-12 * np.abs(direct).max())
    small = StressletLaw(law.responses, np.array([[0.0, -0.5 * 2.5 * 1e-3], [-0.5 * 2.5 * 1e-3, 0.0]]), 2.5, 0.7)
    for peclet in (0.3, 3.0, 30.0):
        record = brownian_rheology(small, fourier_solution(1e-3, peclet)).record()
        scale = 2.5 * 1e-6 / ((peclet**2 + 16) * 0.7)
        assert record["brownian_intrinsic_viscosity"] == pytest.approx(2 * scale, rel=1e-5)
        assert record["brownian_normal_stress_coefficient"] == pytest.approx(scale * peclet, rel=1e-5)


def test_brownian_rheology_tends_to_the_deterministic_one():
    """Pe = 1e6: the Fokker-Planck average with the Brownian stress equals the deterministic [eta] and
    normal stress coefficient (time average when tumbling, phi_c when aligned) to 1e-4; the Brownian part
    is O(1/Pe). The tumbling platelet's normal stress coefficient, zero on the orbit, is O(1/Pe) too
    (measured 182 / Pe from Pe = 1e4 to 1e7), so it is held to 1e-3 absolute. At Pe = 0.01 the Brownian
    stress is finite (zeta_r B^2 / 8 / A_p as Pe -> 0, small B) and raises [eta]."""
    for slip in (0.0, 0.8):
        _, _, law, bretherton = _graphene_law(slip)
        deterministic = deterministic_rheology(law, bretherton)
        brownian = brownian_rheology(law, fourier_solution(bretherton, 1e6))
        assert brownian.intrinsic_viscosity == pytest.approx(deterministic.intrinsic_viscosity, rel=1e-4)
        assert brownian.normal_stress_coefficient == pytest.approx(
            deterministic.normal_stress_coefficient, rel=1e-4, abs=1e-3
        )
        assert abs(brownian.record()["brownian_intrinsic_viscosity"]) < 1e-4
        slow = brownian_rheology(law, fourier_solution(bretherton, 0.01)).record()
        assert slow["brownian_intrinsic_viscosity"] > 0.1 * slow["intrinsic_viscosity"] > 0


def test_rheology_command_brownian_sweeps_and_physical_units(tmp_path, capsys):
    """`rheology --peclet` prints the contract with the Brownian parts; a [physical] scene with
    temperature and depth is Brownian by itself, with the viscosity increment eta [eta] in Pa s;
    --peclet-sweep and --slip-sweep draw their plots, the slip sweep's B crossing 1 where the
    deterministic [eta] drops; bad options are named."""
    import json

    from dynplate.cli import main

    scene = tmp_path / "platelet.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.8\n'
        'rigidity = "inf"\n[run]\nt_end = 1.0\n[numerics]\nresolution = 2\njoint_levels = 0\n'
        "nodes_per_panel = 8\n"
    )
    assert main(["rheology", str(scene), "--peclet", "30", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    for key in (
        "intrinsic_viscosity",
        "particle_area",
        "normal_stress_coefficient",
        "peclet",
        "stresslet_xx",
        "stresslet_xy",
        "stresslet_yy",
        "brownian_intrinsic_viscosity",
        "order_parameter",
    ):
        assert np.isfinite(record[key]), key
    assert record["peclet"] == 30.0 and record["motion"].startswith("Brownian")
    figure = tmp_path / "pe.png"
    assert main(["rheology", str(scene), "--peclet-sweep", "0.1", "1e4", "7", "-o", str(figure), "--json"]) == 0
    sweep = json.loads(capsys.readouterr().out)["peclet_sweep"]
    assert figure.stat().st_size > 10_000 and len(sweep["intrinsic_viscosity"]) == 7
    assert sweep["intrinsic_viscosity"][-1] == pytest.approx(sweep["deterministic_intrinsic_viscosity"], rel=1e-2)
    figure = tmp_path / "slip.png"
    assert main(["rheology", str(scene), "--slip-sweep", "0.01", "10", "6", "-o", str(figure), "--json"]) == 0
    sweep = json.loads(capsys.readouterr().out)["slip_sweep"]
    bretherton = np.array(sweep["bretherton"])
    assert figure.stat().st_size > 10_000 and bretherton[0] < 1 < bretherton[-1]
    assert sweep["intrinsic_viscosity"][-1] < sweep["intrinsic_viscosity"][0]
    physical = tmp_path / "physical.toml"
    physical.write_text(
        '[platelet]\nshape = "graphene"\nrigidity = "inf"\n[physical]\nlength = "20 nm"\n'
        'layers = 1\nslip_length = "5 nm"\nviscosity = "1 mPa s"\nshear_rate = "1e6 1/s"\n'
        'temperature = "300 K"\ndepth = "20 nm"\n[run]\nt_end = 1.0\n'
        "[numerics]\nresolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"
    )
    assert main(["rheology", str(physical), "--json"]) == 0
    twin = json.loads(capsys.readouterr().out)
    assert twin["peclet"] > 0 and twin["physical"]["viscosity_increment_Pa_s"] == pytest.approx(
        1e-3 * twin["intrinsic_viscosity"], rel=1e-12
    )
    assert twin["physical"]["rotary_diffusivity_per_s"] == pytest.approx(1e6 / twin["peclet"], rel=1e-12)
    for bad in (
        ["--peclet", "-1"],
        ["--slip-sweep", "1", "10", "3"],
        ["--slip-sweep", "1", "10", "3", "--peclet-sweep", "1", "10", "3", "-o", "x.png"],
    ):
        assert main(["rheology", str(scene), *bad, "--json"]) == 2, bad


def test_time_average_along_a_simulated_trajectory_equals_the_fokker_planck_average(tmp_path, capsys):
    """Check d, on a trajectory: `simulate` a tumbling platelet (a/b 10, no slip) to the HDF5 file, take
    [eta](phi(t)) along its saved rows over one revolution between recorded half turns (a cubic spline
    in t, integrated exactly), and compare with the Fokker-Planck average with the Brownian stress at
    Pe = 1e6: equal to 1e-4 (measured 4.9e-8, the spline through the rows and the O(1/Pe^2) gap of
    1.5e-8 together)."""
    import h5py
    from scipy.interpolate import CubicSpline

    from dynplate.cli import main

    scene = tmp_path / "tumbling.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.0\n'
        'rigidity = "inf"\n[run]\nt_end = 2000.0\nmax_revolutions = 2\n[numerics]\nresolution = 2\n'
        "joint_levels = 0\nnodes_per_panel = 8\nrtol = 1e-10\natol = 1e-12\n"
    )
    out = tmp_path / "tumbling.h5"
    assert main(["simulate", str(scene), "-o", str(out), "--json"]) == 0
    capsys.readouterr()
    with h5py.File(out, "r") as file:
        t, phi = file["trajectory/t"][...], file["trajectory/phi"][...]
        turns = file["events/half_turn_times"][...]
    body, factorization, law, _ = _graphene_law(0.0)
    inside = (t >= turns[0] - 2.0) & (t <= turns[2] + 2.0)
    spline = CubicSpline(t[inside], law.intrinsic_viscosity(phi[inside]))
    along = spline.integrate(turns[0], turns[2]) / (turns[2] - turns[0])
    brownian = brownian_rheology(law, fourier_solution(body.law(factorization).bretherton, 1e6))
    assert along == pytest.approx(brownian.intrinsic_viscosity, rel=1e-4)


FLEXIBLE_SCENE = (
    '[platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.0\nrigidity = {rigidity}\n'
    "[run]\nt_end = 1.0\n[numerics]\nresolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"
)


def test_flexible_rheology_on_the_quasi_static_manifold(tmp_path, capsys):
    """A flexible platelet's stresslet from each bent shape of its table (`rheology` of a flexible
    scene): the tumbling [eta] tends to the rigid one as rigidity^-2 and the normal stress coefficient,
    which the rigid orbit averages to zero, as 1/rigidity (measured gaps 2.05e-3, 2.03e-5, 2.03e-7 and
    coefficients -1.5e-3, -1.88e-4, -1.88e-5 at rigidity 1, 10, 100: the ratios from 10 to 100 held to
    100 and 10 within 5%); the Brownian average at Pe = 1e6 equals the deterministic one to 1e-4; the
    flat shape's stresslet equals the rigid law's at any angle to 1e-12."""
    import json

    import jax.numpy as jnp

    from dynplate.cli import main
    from dynplate.core.scene import load_scene
    from dynplate.suspension.flexible_rheology import _bent_stresslets
    from dynplate.suspension.rheology import to_lab
    from dynplate.suspension.scene_drift import scene_drift

    def rheology(rigidity, *extra):
        path = tmp_path / f"flexible_{rigidity}.toml"
        path.write_text(FLEXIBLE_SCENE.format(rigidity=rigidity))
        assert main(["rheology", str(path), *extra, "--json"]) == 0
        return json.loads(capsys.readouterr().out)

    rigid = rheology('"inf"')
    records = {rigidity: rheology(rigidity) for rigidity in (10.0, 100.0)}
    gaps = {k: r["intrinsic_viscosity"] - rigid["intrinsic_viscosity"] for k, r in records.items()}
    assert gaps[10.0] / gaps[100.0] == pytest.approx(100.0, rel=0.05)
    assert records[10.0]["normal_stress_coefficient"] / records[100.0]["normal_stress_coefficient"] == pytest.approx(
        10.0, rel=0.05
    )
    assert abs(records[100.0]["normal_stress_coefficient"]) > 1e-6 > abs(rigid["normal_stress_coefficient"])
    assert records[10.0]["motion"].startswith("tumbling") and records[10.0]["stresslet_error_estimate"] < 1e-6
    brownian = rheology(10.0, "--peclet", "1e6")
    assert brownian["intrinsic_viscosity"] == pytest.approx(records[10.0]["intrinsic_viscosity"], rel=1e-4)
    stiff = scene_drift(load_scene(tmp_path / "flexible_10.0.toml"))
    phis = np.array([0.0, 0.7, -1.2])
    flat = np.asarray(
        _bent_stresslets(
            stiff.problem.body, jnp.zeros((3, stiff.problem.grid.size)), jnp.asarray(phis), jnp.asarray(0.0)
        )
    )
    np.testing.assert_allclose(to_lab(phis, flat), stiff.flat_law.lab(phis), atol=1e-12 * np.abs(flat).max())


@pytest.mark.parametrize("bretherton", [0.7, 1.3])
def test_tabulated_rheology_derivatives_reduce_to_the_rigid_closed_forms(bretherton):
    """The flexible suspension's derivatives (tabulated stresslets, the drift's root or the orbit's
    trapezoidal average, the Fokker-Planck tangent) against the rigid ones (phi_c in closed form, the
    orbit's exact moments) on a table made from a rigid law, with a random tangent law and dB per
    parameter: deterministic to 1e-10, Brownian (Pe 5) to 1e-10, aligned (B = 1.3) and tumbling
    (B = 0.7)."""
    from types import SimpleNamespace

    from dynplate.numerics.trigonometric import trig_interpolant
    from dynplate.sensitivity.flexible_rheology import flexible_rheology_derivatives
    from dynplate.sensitivity.quasi_static import PARAMETERS, StateTangents
    from dynplate.sensitivity.rheology import (
        LawDerivatives,
        brownian_derivative,
        deterministic_derivative,
        zero_tangent,
    )
    from dynplate.suspension.flexible_rheology import TabulatedStresslet
    from dynplate.suspension.fokker_planck import Drift

    generator = np.random.default_rng(7)

    def random_law(area):
        symmetric = generator.normal(size=(4, 2, 2))
        symmetric = symmetric + np.swapaxes(symmetric, 1, 2)
        return StressletLaw(symmetric[:3], symmetric[3], 1.0, area)

    law = random_law(2.0)
    tangents = {name: random_law(generator.normal()) for name in ("slip_length", "aspect_ratio")}
    d_bretherton = dict(zip(PARAMETERS, generator.normal(size=3)))
    angles = np.arange(32) * np.pi / 32

    def body_frame(chosen):
        return (
            chosen.responses[0]
            + np.cos(2 * angles)[:, None, None] * chosen.responses[1]
            + np.sin(2 * angles)[:, None, None] * chosen.responses[2]
        )

    omega = -0.5 + 0.5 * bretherton * np.cos(2 * angles)
    samples = law.lab(angles)
    interpolant = trig_interpolant(omega)
    table = SimpleNamespace(angles=angles, omega=omega, omega_interpolant=lambda: interpolant)
    drift = SimpleNamespace(
        table=table,
        drift=Drift.tabulated(interpolant.cosines, interpolant.sines),
        bent_stresslets=TabulatedStresslet(angles, samples, trig_interpolant(samples), 0.0),
    )
    law_tangents = {**tangents, "rigidity": zero_tangent(law)}
    state = StateTangents(
        np.stack([0.5 * d_bretherton[name] * np.cos(2 * angles) for name in PARAMETERS], axis=1),
        np.stack([body_frame(law_tangents[name]) for name in PARAMETERS], axis=1),
        0.0,
    )
    flat = LawDerivatives(law, 0.5 * (bretherton - 1.0), {name: (t, 0.0) for name, t in tangents.items()})
    found = flexible_rheology_derivatives(drift, state, flat, None)
    for name in PARAMETERS:
        expected = deterministic_derivative(law, law_tangents[name], bretherton, d_bretherton[name])
        np.testing.assert_allclose(found[name], expected, rtol=1e-10, atol=1e-12)
    statistics = fourier_solution(drift.drift, 5.0)
    found = flexible_rheology_derivatives(drift, state, flat, statistics)
    rigid_statistics = fourier_solution(bretherton, 5.0)
    for name in (*PARAMETERS, "peclet"):
        expected = brownian_derivative(
            law,
            law_tangents.get(name, zero_tangent(law)),
            Drift.rigid(bretherton),
            rigid_statistics,
            d_bretherton.get(name, 0.0),
            1.0 if name == "peclet" else 0.0,
        )
        np.testing.assert_allclose(found[name], expected, rtol=1e-10, atol=1e-12)


@pytest.mark.slow  # 1-2 minutes each: a quasi-static table for each difference
@pytest.mark.parametrize(
    "slip, peclet, motion",
    [(0.02, None, "tumbling"), (0.3, None, "aligned"), (0.02, 10.0, "Brownian")],
)
def test_flexible_rheology_sensitivities_equal_settled_differences(tmp_path, slip, peclet, motion):
    """[eta] and the normal stress coefficient of a flexible platelet (a/b 10, rigidity 1) differentiated
    through its tabulated stresslets (dS*/dp and dOmega*/dp at every state of the table) against the
    rheology recomputed, table and all, at each parameter +- h (1e-6 relative); Pe as well where
    Brownian."""
    from differences import relative, settled_difference

    from dynplate.api.suspension import rheology

    scene = tmp_path / "flexible.toml"
    scene.write_text(FLEXIBLE_SCENE.format(rigidity=1.0).replace("slip_length = 0.0", f"slip_length = {slip}"))
    record = rheology(str(scene), peclet=peclet, sensitivities=True).to_dict()
    assert record["motion"].startswith(motion)
    sensitivities = record["sensitivities"]
    assert "not_differentiated" not in sensitivities and sensitivities["solve_residual"] < 1e-10

    def coefficients(key, value):
        overrides, at = ([f"platelet.{key}={value!r}"], peclet) if key != "peclet" else ([], value)
        found = rheology(str(scene), peclet=at, overrides=overrides).to_dict()
        return np.array([found["intrinsic_viscosity"], found["normal_stress_coefficient"]])

    parameters = {"slip_length": slip, "rigidity": 1.0, "aspect_ratio": 10.0}
    if peclet is not None:
        parameters["peclet"] = peclet
    for key, value in parameters.items():
        # settled to 5e-7: the aligned d[eta]/d(rigidity) is ~1e-3 of [eta] itself, so rounding
        # (eps [eta] / h) keeps consecutive differences 1e-7 to 7e-7 apart (measured)
        numeric = settled_difference(lambda v: coefficients(key, v), value, first_step=1e-3, settle=5e-7)
        name = "run.peclet" if key == "peclet" else f"platelet.{key}"
        derivatives = sensitivities["derivatives"]
        exact = [derivatives["intrinsic_viscosity"][name], derivatives["normal_stress_coefficient"][name]]
        error = max(relative(e, n) for e, n in zip(exact, numeric))
        print(f"d([eta], N)/d({key}) {exact}: {error:.1e} from the differences")
        assert error < 1e-6
