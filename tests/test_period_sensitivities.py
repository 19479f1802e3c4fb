"""The quasi-static tumbling period of a flexible platelet differentiated in the slip, the rigidity and
a/b (dynplate.sensitivity.quasi_static) against the period recomputed at each parameter +- h on the same
quadrature angles (check: 1e-6 relative, as every sensitivity)."""

import json

import pytest
from differences import relative, settled_difference

from dynplate.cli import main
from dynplate.core.scene import scene_from_dict
from dynplate.dynamics.period import quasi_static_period
from dynplate.sensitivity.tasks import period_with_sensitivities

pytestmark = pytest.mark.xdist_group("period_sensitivities")
SCENE = {
    "platelet": {"shape": "graphene", "aspect_ratio": 10.0, "slip_length": 0.02, "rigidity": 1.0},
    "run": {"t_end": 100.0},
    "numerics": {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8},
}
POINTS = 8  # the quadrature held at these angles, so that every period is the same discrete sum
TOLERANCE = 1e-10  # each state solved to 1e-11


def _period(section: str, key: str, value: float, sensitivities: bool = False) -> dict:
    tables = {name: dict(table) for name, table in SCENE.items()}
    tables[section][key] = value
    compute = period_with_sensitivities if sensitivities else quasi_static_period
    return compute(scene_from_dict(tables), points=POINTS, tolerance=TOLERANCE, max_points=POINTS)


@pytest.mark.slow  # 60 s: thirteen periods; the fast suite checks the record and the interpolation
def test_the_period_in_the_slip_the_rigidity_and_the_aspect_ratio():
    """The derivatives of the period on POINTS angles against the period recomputed on them at each
    parameter +- h (measured agreement: 1.5e-10 in the slip, 1.1e-8 in the rigidity, 7e-11 in a/b)."""
    record = _period("platelet", "rigidity", 1.0, sensitivities=True)
    assert record["period"] is not None and record["points"] == POINTS
    sensitivities = record["sensitivities"]
    assert sensitivities["solve_residual"] < 1e-10 and sensitivities["angles_differentiated"] == POINTS
    assert sensitivities["parameters"] == {
        "platelet.aspect_ratio": 10.0,
        "platelet.slip_length": 0.02,
        "platelet.rigidity": 1.0,
    }
    for key, value in (("slip_length", 0.02), ("rigidity", 1.0), ("aspect_ratio", 10.0)):
        numeric = settled_difference(lambda v: _period("platelet", key, v)["period"], value, first_step=1e-3)
        exact = sensitivities["derivatives"]["period"][f"platelet.{key}"]
        print(f"dT/d({key}) {exact:.10e} ({numeric:.10e})")
        assert relative(exact, numeric) < 1e-6


def test_the_period_command_reports_its_sensitivities(tmp_path, capsys, monkeypatch):
    """``period --sensitivities`` adds the record, keyed as the scene names the parameters, from
    dOmega*/dp at its states (a stand-in for them here, 1 in each parameter: dT/dp is then
    -2 pi mean(sign(Omega*) / Omega*^2) for every parameter; the true derivatives are checked above)."""
    import numpy as np

    from dynplate.sensitivity import quasi_static

    monkeypatch.setattr(
        quasi_static,
        "state_tangents",
        lambda p, thetas, *_: quasi_static.StateTangents(
            np.ones((len(thetas), 3)), np.zeros((len(thetas), 3, 2, 2)), 0.0
        ),
    )
    scene = tmp_path / "scene.toml"
    scene.write_text(
        '[platelet]\nshape = "graphene"\naspect_ratio = 10.0\nslip_length = 0.02\nrigidity = 1.0\n'
        "[run]\nt_end = 100.0\n[numerics]\nresolution = 2\njoint_levels = 0\nnodes_per_panel = 8\n"
    )
    command = ["period", str(scene), "--points", str(POINTS), "--tolerance", "0.1", "--sensitivities", "--json"]
    assert main(command) == 0
    record = json.loads(capsys.readouterr().out)
    assert set(record["sensitivities"]["derivatives"]["period"]) == {
        "platelet.aspect_ratio",
        "platelet.slip_length",
        "platelet.rigidity",
    }
    omegas = np.array(record["omega"])
    expected = -2 * np.pi * np.mean(np.sign(omegas) / omegas**2)
    assert record["points"] == len(omegas)
    for value in record["sensitivities"]["derivatives"]["period"].values():
        assert value == pytest.approx(expected, rel=1e-12)


def test_the_period_derivative_interpolates_dOmega_between_the_angles_it_computes(monkeypatch):
    """dOmega*/dp is computed on every (N/K)th angle and interpolated by its Fourier series: for a
    smooth pi-periodic stand-in (exp(cos 2 phi) and kin) on N = 128 angles, dT equals the sum over all
    angles to 1e-12 from K = 32 (K = 16 and 32 agree to 1.7e-11, within the tolerance 1e-10), each
    computed angle once."""
    import numpy as np

    from dynplate.sensitivity import quasi_static

    phis = np.arange(128) * np.pi / 128
    omegas = -0.5 + 0.3 * np.cos(2 * phis)
    calls = []

    def stand_in(problem, thetas, angles, slip, rigidity):
        calls.append(len(angles))
        columns = [np.exp(np.cos(2 * angles)), np.sin(2 * angles) ** 2, np.cos(4 * angles + 0.3)]
        return quasi_static.StateTangents(np.stack(columns, axis=1), np.zeros((len(angles), 3, 2, 2)), 0.0)

    monkeypatch.setattr(quasi_static, "state_tangents", stand_in)
    found = quasi_static.period_derivatives(None, np.zeros((128, 1)), phis, omegas, 0.0, 1.0, 1e-10)
    assert found.nodes == 32 and sum(calls) == found.nodes  # 8, 16, 32: each angle computed once
    exact = stand_in(None, None, phis, 0.0, 1.0).omega
    full = 2 * np.pi * np.mean((-np.sign(omegas) / omegas**2)[:, None] * exact, axis=0)
    np.testing.assert_allclose(list(found.period.values()), full, rtol=1e-12)


def test_a_singular_shape_solve_is_an_error_naming_the_angle_not_nan(monkeypatch):
    """A state whose I - dG/dtheta is singular (non-finite derivatives, stood in here) stops the
    derivatives with the angle named, instead of reporting NaN."""
    from types import SimpleNamespace

    import numpy as np

    from dynplate.core.validation import ComputationError
    from dynplate.sensitivity import quasi_static

    def stand_in(body, theta, phi, *scalars, layout):
        bad = float(phi) > 1.0
        return np.full(3, np.nan if bad else 1.0), np.zeros((3, 2, 2)), 0.0

    monkeypatch.setattr(quasi_static, "_state_tangent", stand_in)
    monkeypatch.setattr(quasi_static, "with_slip", lambda problem: None)
    monkeypatch.setattr(quasi_static, "profile_layout", lambda *args: None)
    problem = SimpleNamespace(platelet=SimpleNamespace(aspect_ratio=10.0), discretization=None)
    phis = np.array([0.0, 0.8, 1.2, 2.0])
    found = quasi_static.state_tangents(problem, np.zeros((2, 3)), phis[:2], 0.0, 1.0)
    assert np.all(found.omega == 1.0)
    with pytest.raises(ComputationError, match="phi = 1.2"):
        quasi_static.state_tangents(problem, np.zeros((4, 3)), phis, 0.0, 1.0)


def test_a_geometrically_converging_period_derivative_stops_a_doubling_sooner(monkeypatch):
    """Where each doubling cuts dT's change by more than 1/GEOMETRIC_RATE, the finer dT's error is
    estimated at the observed rate: for analytic stand-ins (poles off the real axis) on N = 128 angles
    and tolerance 1e-8, K = 32 is accepted with an estimate that bounds its true error, where the change
    alone (K = 16 to 32) would have asked for K = 64; a slowly converging stand-in (|sin phi|, a
    doubling halves the change) keeps the change as its estimate."""
    import numpy as np

    from dynplate.sensitivity import quasi_static

    phis = np.arange(128) * np.pi / 128
    omegas = -0.5 + 0.3 * np.cos(2 * phis)
    weights = -np.sign(omegas) / omegas**2
    geometric = quasi_static.GEOMETRIC_RATE

    def derivatives_of(columns, tolerance, rate):
        def stand_in(problem, thetas, angles, slip, rigidity):
            values = np.stack([column(angles) for column in columns], axis=1)
            return quasi_static.StateTangents(values, np.zeros((len(angles), 3, 2, 2)), 0.0)

        monkeypatch.setattr(quasi_static, "state_tangents", stand_in)
        monkeypatch.setattr(quasi_static, "GEOMETRIC_RATE", rate)  # 0: the change alone
        found = quasi_static.period_derivatives(None, np.zeros((128, 1)), phis, omegas, 0.0, 1.0, tolerance)
        full = 2 * np.pi * np.mean(weights[:, None] * stand_in(None, None, phis, 0.0, 1.0).omega, axis=0)
        return found, np.max(np.abs(np.array(list(found.period.values())) - full) / np.abs(full))

    analytic = [
        lambda a: 1 / (1.6 - np.cos(2 * a)),
        lambda a: 1 / (1.9 - np.cos(2 * a + 0.4)),
        lambda a: np.exp(np.cos(2 * a)),
    ]
    found, error = derivatives_of(analytic, 1e-8, geometric)
    assert found.nodes == 32 and error <= found.error_estimate <= 1e-8
    assert derivatives_of(analytic, 1e-8, 0.0)[0].nodes == 64

    slow = [lambda a: np.abs(np.sin(a)), lambda a: np.abs(np.sin(a)) + 1, lambda a: np.abs(np.cos(a)) + 2]
    found, _ = derivatives_of(slow, 1e-2, geometric)
    alone, _ = derivatives_of(slow, 1e-2, 0.0)
    assert (found.nodes, found.error_estimate) == (alone.nodes, alone.error_estimate)
    assert found.nodes == 64 and 0 < found.error_estimate <= 1e-2
