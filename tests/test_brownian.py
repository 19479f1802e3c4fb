"""Brownian orientation statistics (issue 12, item 1, check a): the steady Fokker-Planck density of
a rigid platelet by Fourier-Galerkin against the flux quadrature, and its limits: small B (first
order, derived in dynplate.suspension.fokker_planck's tests below), Pe -> infinity below B = 1 (Jeffery's density),
B > 1 (concentrated at phi_c), B = 1 (the Pe^(-1/3) boundary layer); and the `brownian` command."""

import json
import math

import numpy as np
import pytest

from dynplate.cli import main
from dynplate.core.validation import ParameterError
from dynplate.suspension.fokker_planck import (
    BOLTZMANN,
    Drift,
    barrier,
    deterministic_rate,
    fourier_solution,
    quadrature_solution,
)


@pytest.mark.parametrize("bretherton", [0.5, 1.0, 1.5])
@pytest.mark.parametrize("peclet", [1.0, 10.0, 100.0])
def test_fourier_and_quadrature_solutions_agree(bretherton, peclet):
    """Measured: at most 7.3e-13 of the peak density."""
    statistics = fourier_solution(bretherton, peclet)
    phi, psi = quadrature_solution(bretherton, peclet)
    assert np.max(np.abs(statistics.density(phi) - psi)) <= 1e-10 * psi.max()
    assert np.trapezoid(np.append(psi, psi[0]), np.append(phi, math.pi)) == pytest.approx(1.0, rel=1e-12)


def test_small_bretherton_parameter_first_order():
    """psi = 1/pi + B psi_1: with Omega = -1/2 + (B/2) cos 2phi and D = 1/Pe, psi_1 = a cos 2phi +
    b sin 2phi solves d/dphi(-psi_1/2 + cos 2phi / (2 pi)) = D psi_1'' for a = 1/(pi (1 + 16 D^2)),
    b = 4 D a, so <cos 2phi> = (B/2) Pe^2 / (Pe^2 + 16) and <sin 2phi> = 2 B Pe / (Pe^2 + 16), up to
    O(B^3) (measured relative 8.8e-10 and 4.9e-11 at B = 1e-4)."""
    for peclet in (0.3, 3.0, 30.0):
        b = 1e-4
        statistics = fourier_solution(b, peclet)
        assert statistics.mean_cos_2phi == pytest.approx(0.5 * b * peclet**2 / (peclet**2 + 16), rel=1e-7)
        assert statistics.mean_sin_2phi == pytest.approx(2 * b * peclet / (peclet**2 + 16), rel=1e-7)


def test_large_peclet_below_one_gives_the_jeffery_density():
    """B < 1, Pe -> infinity: psi -> sqrt(1 - B^2) / (pi (1 - B cos 2phi)) (time spent at each angle
    ~ 1/|Omega|), <cos 2phi> -> (1 - sqrt(1 - B^2)) / B (measured 5.5e-10 off at Pe = 1e6)."""
    b = 0.9
    statistics = fourier_solution(b, 1e6)
    phi = np.linspace(0.0, math.pi, 50)
    jeffery = math.sqrt(1 - b * b) / (math.pi * (1 - b * np.cos(2 * phi)))
    np.testing.assert_allclose(
        statistics.density(phi), jeffery, rtol=1e-4
    )  # measured 5e-5: O(1/Pe) where |Omega| is least
    assert statistics.mean_cos_2phi == pytest.approx((1 - math.sqrt(1 - b * b)) / b, abs=1e-8)
    assert statistics.mean_rotation_rate == pytest.approx(-0.5 * math.sqrt(1 - b * b), rel=1e-6)


@pytest.mark.parametrize("bretherton", [1.2, 2.0])
def test_above_one_the_density_concentrates_at_phi_c(bretherton):
    phi_c = 0.5 * math.acos(1 / bretherton)
    statistics = fourier_solution(bretherton, 1e6)
    assert statistics.most_probable_phi == pytest.approx(phi_c, abs=1e-6)
    assert statistics.mean_cos_2phi == pytest.approx(1 / bretherton, rel=1e-9)
    assert abs(statistics.mean_rotation_rate) < 1e-12  # exponentially rare escapes over the barrier


def test_at_one_the_boundary_layer_scales_as_the_inverse_cube_root():
    """B = 1: 1 - <cos 2phi> and the mean rotation rate -(1 - <cos 2phi>)/2 fall as Pe^(-1/3)
    (measured slopes -0.3333332 and -0.33333333 per decade from Pe = 1e4 to 1e6)."""
    pecl = np.array([1e4, 1e5, 1e6])
    gap = np.array([1 - fourier_solution(1.0, p).mean_cos_2phi for p in pecl])
    rates = np.array([fourier_solution(1.0, p).mean_rotation_rate for p in pecl])
    np.testing.assert_allclose(np.diff(np.log(gap)) / np.log(10.0), -1 / 3, atol=1e-5)
    np.testing.assert_allclose(rates, -0.5 * gap, rtol=1e-12)


@pytest.mark.parametrize("bretherton", [-0.5, 0.5, 1.0, 3.0])
def test_every_peclet_number_is_finite(bretherton):
    """Pe from 1e-2 to 1e6 without overflow; the moments stay in [-1, 1] and the mean rotation rate is
    -1/2 + (B/2) <cos 2phi>."""
    for peclet in np.geomspace(1e-2, 1e6, 9):
        s = fourier_solution(bretherton, peclet)
        values = [s.mean_cos_2phi, s.mean_sin_2phi, s.mean_cos_4phi, s.mean_sin_4phi]
        assert all(math.isfinite(v) and abs(v) <= 1 + 1e-12 for v in values)
        assert s.mean_rotation_rate == pytest.approx(-0.5 + 0.5 * bretherton * s.mean_cos_2phi, abs=1e-15)


@pytest.mark.parametrize("peclet", [0.0, -1.0, math.nan, math.inf])
def test_bad_peclet_number_is_named(peclet):
    with pytest.raises(ParameterError, match="peclet"):
        fourier_solution(0.5, peclet)


SCENE = (
    '[platelet]\nshape = "graphene"\nrigidity = "inf"\n{platelet}[run]\nt_end = 1.0\n'
    "[numerics]\nresolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n{physical}"
)


def test_brownian_command_prints_its_contract(tmp_path, capsys):
    """Nondimensional scene with --peclet; the physical twin (a = 1 um, depth 2 um, 298.15 K, 1 mPa s,
    1e3 1/s) takes Pe = shear rate zeta_r eta a^2 depth / (k T) itself."""
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(platelet="aspect_ratio = 4000.0\nslip_length = 0.06\n", physical=""))
    assert main(["brownian", str(scene), "--peclet", "1e3", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    for key in (
        "peclet",
        "bretherton",
        "rotational_resistance",
        "mean_cos_2phi",
        "mean_sin_2phi",
        "mean_cos_4phi",
        "mean_sin_4phi",
        "most_probable_phi",
        "mean_rotation_rate",
    ):
        assert math.isfinite(record[key]), key
    expected = fourier_solution(record["bretherton"], 1e3)
    assert record["mean_cos_2phi"] == expected.mean_cos_2phi and record["rotational_resistance"] > 0
    physical = tmp_path / "physical.toml"
    physical.write_text(
        SCENE.format(
            platelet="",
            physical=(
                '[physical]\nlength = "2 um"\nlayers = 1\nslip_length = "60 nm"\nviscosity = "1 mPa s"\n'
                'shear_rate = "1e3 1/s"\ntemperature = "298.15 K"\ndepth = "2 um"\n'
            ),
        )
    )
    assert main(["brownian", str(physical), "--json"]) == 0
    twin = json.loads(capsys.readouterr().out)
    zeta = twin["rotational_resistance"] * 1e-3 * (1e-6) ** 2 * 2e-6
    assert twin["peclet"] == pytest.approx(1e3 * zeta / (BOLTZMANN * 298.15), rel=1e-12)
    assert twin["rotational_resistance"] == pytest.approx(record["rotational_resistance"], rel=1e-12)
    assert main(["brownian", str(scene), "--json"]) == 2  # no Pe and no physical inputs to make one


def test_escapes_over_the_barrier_follow_kramers():
    """B > 1: the mean rotation rate is minus pi times the escape rate over the barrier Delta V =
    sqrt(B^2 - 1)/2 - arccos(1/B)/2 of V (V' = -Omega; checked against the integral of Omega between the
    roots), so ln |<Omega>| falls with slope -Delta V in Pe (Kramers, prefactor independent of Pe): the
    measured slope between Pe = 200 and 400 at B = 1.25 is within 1% of it. The critical Pe is 1/Delta V."""
    from scipy.integrate import quad

    from dynplate.suspension.fokker_planck import critical_peclet

    b = 1.25
    phi_c = 0.5 * math.acos(1 / b)
    height = quad(lambda phi: -0.5 + 0.5 * b * math.cos(2 * phi), -phi_c, phi_c, epsabs=1e-14)[0]
    assert barrier(b) == pytest.approx(height, rel=1e-12) and critical_peclet(b) == 1 / barrier(b)
    assert barrier(1.0) is None and critical_peclet(0.5) is None
    rates = [abs(fourier_solution(b, p).mean_rotation_rate) for p in (200.0, 400.0)]
    assert (math.log(rates[1]) - math.log(rates[0])) / 200.0 == pytest.approx(-height, rel=1e-2)


def test_peclet_sweep_plot(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(platelet="aspect_ratio = 10.0\nslip_length = 8.0\n", physical=""))
    figure = tmp_path / "pe.png"
    assert (
        main(
            [
                "brownian",
                str(scene),
                "--peclet",
                "100",
                "--peclet-sweep",
                "0.1",
                "1e5",
                "13",
                "-o",
                str(figure),
                "--json",
            ]
        )
        == 0
    )
    sweep = json.loads(capsys.readouterr().out)["peclet_sweep"]
    order = np.array(sweep["order_parameter"])
    assert figure.stat().st_size > 10_000 and np.all(np.diff(order) > 0) and order[-1] > 0.999
    assert sweep["peclet"][0] < sweep["critical_peclet"] < sweep["peclet"][-1]
    assert main(["brownian", str(scene), "--peclet", "1", "--peclet-sweep", "1", "10", "3", "--json"]) == 2


def test_langevin_paths_match_the_fokker_planck_solution(tmp_path, capsys):
    """`simulate` of a scene with run.peclet: 128 Langevin paths (diffrax ShARK, fixed seed) of a
    B = 1.25 platelet (a/b 10, lambda/a 8) at Pe = 30; after the burn-in their moments and mean
    rotation rate lie within 4 standard errors of the Fokker-Planck values (measured within 1 with 256
    paths), the histogram of phi mod pi within 4 of the density's bin probabilities, and xarray opens
    the file with t and realisation as coordinates."""
    import xarray as xr

    scene = tmp_path / "brownian.toml"
    scene.write_text(
        SCENE.format(platelet="aspect_ratio = 10.0\nslip_length = 8.0\n", physical="").replace(
            "t_end = 1.0", "t_end = 100.0\npeclet = 30.0\nrealisations = 128\nseed = 7\nbrownian_dt = 0.05"
        )
    )
    out = tmp_path / "brownian.h5"
    assert main(["simulate", str(scene), "-o", str(out), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    for key in ("mean_cos_2phi", "mean_sin_2phi", "mean_cos_4phi", "mean_sin_4phi", "mean_rotation_rate"):
        assert abs(record[key] - record["fokker_planck"][key]) < 4 * record[key + "_error"], key
    with xr.open_dataset(out, group="brownian", engine="h5netcdf") as paths:
        assert paths.phi.dims == ("t", "realisation") and paths.phi.shape[1] == 128
        phi = np.mod(paths.phi.values[paths.t.values >= 10.0], np.pi)
    density = fourier_solution(record["bretherton"], 30.0)
    edges = np.linspace(0.0, np.pi, 13)
    fine = np.linspace(0.0, np.pi, 12 * 64, endpoint=False) + np.pi / (12 * 128)
    expected = density.density(fine).reshape(12, 64).mean(axis=1) * np.pi / 12
    per_path = np.stack([np.histogram(phi[:, k], edges)[0] / phi.shape[0] for k in range(phi.shape[1])])
    error = per_path.std(axis=0, ddof=1) / np.sqrt(per_path.shape[0])
    assert np.all(np.abs(per_path.mean(axis=0) - expected) < 4 * error + 1e-12)


# A non-sinusoidal drift with two roots (an aligning platelet whose Omega has higher harmonics, as a
# flexible platelet's quasi-static Omega*(phi) does).
SKEWED = dict(cosines=[-0.5, 0.6, 0.15, -0.04], sines=[0.0, 0.1, -0.05, 0.02])


@pytest.mark.parametrize("peclet", [1.0, 10.0, 100.0])
def test_a_general_drift_by_fourier_and_by_quadrature(peclet):
    """The banded Galerkin solve of a drift with three harmonics against the flux quadrature: the
    densities agree to 1e-10 of the peak (measured 5.1e-14), and the mean rotation rate pi sum w_m c_-m
    equals the quadrature's int Omega psi dphi."""
    drift = Drift.tabulated(**SKEWED)
    statistics = fourier_solution(drift, peclet)
    phi, psi = quadrature_solution(drift, peclet)
    assert np.max(np.abs(statistics.density(phi) - psi)) <= 1e-10 * psi.max()
    assert statistics.mean_rotation_rate == pytest.approx(np.mean(drift(phi) * psi) * math.pi, abs=1e-10)
    assert statistics.bretherton is None and statistics.record()["bretherton"] is None


def test_the_general_barrier_and_rate_reduce_to_the_rigid_closed_forms():
    """A rigid drift entered as plain coefficients (no B attached) goes through the root finding and
    the potential: its barrier, stable root and deterministic rate equal the closed forms to 1e-12."""
    for b in (0.4, 0.95, 1.2, 3.0, -2.0):
        rigid = Drift.rigid(b)
        plain = Drift.tabulated(rigid.cosines, rigid.sines)
        if abs(b) > 1:
            assert barrier(plain) == pytest.approx(barrier(b), rel=1e-12)
            (root,) = plain.stable_roots()
            expected = 0.5 * math.acos(1 / b) if b > 0 else 0.5 * math.acos(1 / b) - math.pi
            assert math.cos(2 * root) == pytest.approx(math.cos(2 * expected), abs=1e-12)
            assert deterministic_rate(plain) == 0.0
        else:
            assert barrier(plain) is None and plain.stable_roots() == []
            assert deterministic_rate(plain) == pytest.approx(-0.5 * math.sqrt(1 - b * b), rel=1e-12)


def test_kramers_escapes_over_a_general_barrier():
    """The skewed drift: ln |<Omega>| falls with slope -Delta V in Pe, Delta V from its potential
    between its roots (the lower of the two climbs), within 1% between Pe = 100 and 200 (measured
    0.19%; by Pe = 400 the rate, 6e-16, is below rounding)."""
    drift = Drift.tabulated(**SKEWED)
    height = barrier(drift)
    stable, unstable = drift.roots()
    assert len(stable) == len(unstable) == 1 and 0 < height < 1
    rates = [abs(fourier_solution(drift, p).mean_rotation_rate) for p in (100.0, 200.0)]
    assert (math.log(rates[1]) - math.log(rates[0])) / 100.0 == pytest.approx(-height, rel=1e-2)


FLEXIBLE = (
    '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = 0.0\nrigidity = 1.0\n[run]\nt_end = 1.0\n'
    "[numerics]\nresolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"
)


def test_flexible_platelet_brownian_statistics(tmp_path, capsys):
    """A flexible platelet (a/b 10, no slip, rigidity 1): the drift is its quasi-static table's
    Omega*(phi) (bretherton null, the table described, held to 1e-9); its mean rotation rate differs
    from the flat body's rigid drift's (measured by 2.2e-4 at Pe = 1e6, against the table's 1e-9); at
    Pe = 1e6 it is the deterministic one of the table, -pi / int_0^pi dphi / |Omega*|, to 1e-5."""
    scene = tmp_path / "flexible.toml"
    scene.write_text(FLEXIBLE)
    assert main(["brownian", str(scene), "--peclet", "1e6", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["bretherton"] is None and record["quasi_static"] == "tabulated"
    assert record["table_error_estimate"] <= 1e-9 and record["critical_peclet"] is None
    assert main(["brownian", str(scene), "--peclet", "1e6", "--set", "platelet.rigidity=inf", "--json"]) == 0
    rigid = json.loads(capsys.readouterr().out)
    assert abs(record["mean_rotation_rate"] - rigid["mean_rotation_rate"]) > 1e-5
    from dynplate.core.scene import load_scene
    from dynplate.suspension.scene_drift import scene_drift

    drift = scene_drift(load_scene(scene)).drift
    assert record["mean_rotation_rate"] == pytest.approx(deterministic_rate(drift), rel=1e-5)


@pytest.mark.slow  # 16 s; the flexible statistics are checked fast above
def test_flexible_mean_rate_at_large_peclet_is_the_quasi_static_period(tmp_path, capsys):
    """Two paths, one answer: the flexible platelet's Fokker-Planck mean rotation rate at Pe = 1e6
    (drift from the quasi-static table) against -2 pi / T with T from `dynplate period` (its own
    quadrature of 1 / |Omega*| at directly solved angles), to 1e-7 (measured 9.6e-9: the Brownian
    correction and the two quadratures' tolerances)."""
    scene = tmp_path / "flexible.toml"
    scene.write_text(FLEXIBLE)
    assert main(["brownian", str(scene), "--peclet", "1e6", "--json"]) == 0
    rate = json.loads(capsys.readouterr().out)["mean_rotation_rate"]
    assert main(["period", str(scene), "--json"]) == 0
    period = json.loads(capsys.readouterr().out)["period"]
    assert rate == pytest.approx(-2 * math.pi / period, rel=1e-7)


@pytest.mark.slow
def test_flexible_langevin_paths_match_the_fokker_planck_solution(tmp_path, capsys):
    """`simulate` of the flexible scene with run.peclet = 30: 128 paths with the table's drift; moments
    and mean rotation rate within 4 standard errors of the Fokker-Planck values with the same drift
    (measured within 1.5), and the drift's coefficients in the file (25 s)."""
    import h5py

    scene = tmp_path / "flexible.toml"
    scene.write_text(
        FLEXIBLE.replace(
            "t_end = 1.0", "t_end = 100.0\npeclet = 30.0\nrealisations = 128\nseed = 3\nbrownian_dt = 0.05"
        )
    )
    out = tmp_path / "flexible.h5"
    assert main(["simulate", str(scene), "-o", str(out), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["bretherton"] is None
    for key in ("mean_cos_2phi", "mean_sin_2phi", "mean_cos_4phi", "mean_sin_4phi", "mean_rotation_rate"):
        assert abs(record[key] - record["fokker_planck"][key]) < 4 * record[key + "_error"], key
    with h5py.File(out, "r") as file:
        assert file.attrs["quasi_static"] == "tabulated" and file.attrs["drift_cosines"].size > 8
        assert "bretherton" not in file.attrs


def test_run_peclet_is_used_wherever_a_peclet_number_is(tmp_path, capsys):
    """A scene with [run] peclet = 30: `brownian` uses it (before: refused the scene) and `rheology`
    gives the Brownian result at it (before: silently the deterministic one); --peclet still wins."""
    scene = tmp_path / "scene.toml"
    scene.write_text(
        SCENE.format(platelet="aspect_ratio = 10.0\nslip_length = 8.0\n", physical="").replace(
            "t_end = 1.0", "t_end = 1.0\npeclet = 30.0"
        )
    )
    assert main(["brownian", str(scene), "--json"]) == 0
    statistics = json.loads(capsys.readouterr().out)
    assert statistics["peclet"] == 30.0
    assert statistics["mean_cos_2phi"] == fourier_solution(statistics["bretherton"], 30.0).mean_cos_2phi
    assert main(["rheology", str(scene), "--json"]) == 0
    rheology = json.loads(capsys.readouterr().out)
    assert rheology["peclet"] == 30.0 and rheology["mean_cos_2phi"] == statistics["mean_cos_2phi"]
    assert rheology["brownian_intrinsic_viscosity"] != 0.0
    assert main(["brownian", str(scene), "--peclet", "100", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["peclet"] == 100.0


def test_an_unresolved_density_is_refused_not_returned(capsys, monkeypatch, tmp_path):
    """B = 1000 at Pe = 1e9: 2^20 modes do not resolve the peak, so converged is false and every
    moment NaN (before: <cos 2phi> 0.025 for 0.001, a mean rate of +12, a negative density); the
    command prints null moments with converged false and exits 1."""
    statistics = fourier_solution(1000.0, 1e9)
    assert not statistics.converged and statistics.tail > 1e-3
    assert all(math.isnan(value) for value in (statistics.mean_cos_2phi, statistics.mean_rotation_rate))
    import dynplate.suspension.scene_drift as suspension

    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(platelet="aspect_ratio = 10.0\nslip_length = 8.0\n", physical=""))
    real = suspension.scene_drift

    def steep(scene):
        drift = real(scene)
        return suspension.SceneDrift(
            Drift.rigid(1000.0),
            drift.resistance,
            drift.body,
            drift.factorization,
            drift.slip_length,
            {**drift.record, "bretherton": 1000.0},
        )

    monkeypatch.setattr(suspension, "scene_drift", steep)
    assert main(["brownian", str(scene), "--peclet", "1e9", "--json"]) == 1
    record = json.loads(capsys.readouterr().out)
    assert record["converged"] is False and record["mean_cos_2phi"] is None


def test_numerics_tolerance_chooses_the_grid_of_brownian_and_rheology(tmp_path, capsys):
    """numerics.tolerance = 1e-6 (before: ignored by both, no accuracy fields): the grid is chosen on
    the accuracy ladder and its error estimate reported within the tolerance."""
    scene = tmp_path / "scene.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 8.0\n[run]\nt_end = 1.0\n'
        "[numerics]\ntolerance = 1e-6\n"
    )
    for command in ("brownian", "rheology"):
        assert main([command, str(scene), "--peclet", "100", "--json"]) == 0
        record = json.loads(capsys.readouterr().out)
        assert record["discretization_choice"] == "tolerance" and 0 < record["error_estimate"] <= 1e-6


@pytest.mark.slow  # about 1 minute: a quasi-static table for each of twelve differences
def test_flexible_statistics_in_the_slip_the_rigidity_and_the_aspect_ratio(tmp_path):
    """<cos 2phi> of a flexible platelet (slip 0.02, rigidity 1, Pe 10) differentiated through its
    quasi-static drift (dOmega*/dp at the table's angles, carried to the drift's Fourier coefficients)
    against the statistics recomputed, table and all, at each parameter +- h (1e-6 relative)."""
    from differences import relative, settled_difference

    from dynplate.api.suspension import brownian

    text = FLEXIBLE.replace("slip_length = 0.0", "slip_length = 0.02")
    scene = tmp_path / "flexible.toml"
    scene.write_text(text)
    record = brownian(str(scene), peclet=10.0, sensitivities=True).to_dict()
    sensitivities = record["sensitivities"]
    assert "not_differentiated" not in sensitivities and sensitivities["solve_residual"] < 1e-10
    for key, value in (("slip_length", 0.02), ("rigidity", 1.0), ("aspect_ratio", 10.0)):
        numeric = settled_difference(
            lambda v: brownian(str(scene), peclet=10.0, overrides=[f"platelet.{key}={v!r}"]).to_dict()["mean_cos_2phi"],
            value,
            first_step=1e-3,
        )
        exact = sensitivities["derivatives"]["mean_cos_2phi"][f"platelet.{key}"]
        print(f"d<cos 2phi>/d({key}) {exact:.10e} ({numeric:.10e})")
        assert relative(exact, numeric) < 1e-6
