"""dynplate infer: round trips (observations made by dynplate from known parameters fitted back),
standard errors against the spread of noisy refits, what the data cannot determine or the model cannot
produce, and bad input refused by name before any work."""

import subprocess
import sys

import numpy as np
import pytest

from dynplate.api.inference import infer, sensitivities
from dynplate.cli import main
from dynplate.core.scene import load_scene
from dynplate.inference.fit import least_squares, uncertainty
from dynplate.inference.forward import ForwardModel
from dynplate.inference.observations import observation
from dynplate.inference.parameters import fit_parameter

GRID = "\n[numerics]\nresolution = 4\nnodes_per_panel = 8\njoint_levels = 2\n"
RIGID = (
    '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = {slip!r}\nrigidity = "inf"\n[run]\nt_end = 10.0\n'
)


def _scene(tmp_path, text: str, name: str = "scene.toml") -> str:
    path = tmp_path / name
    path.write_text(text + GRID)
    return str(path)


def _predicted(scene: str, name: str, key: str) -> float:
    """What dynplate itself predicts for the observable ``name`` at the scene's values."""
    loaded = load_scene(scene)
    model = ForwardModel(loaded, [fit_parameter(loaded, key)], [observation(name, 0.0, 1.0)])
    from dynplate.inference.parameters import current_value

    return float(model(np.array([current_value(loaded, p) for p in model.parameters])).values[0])


def test_one_slip_length_from_phi_c_round_trip(tmp_path):
    truth = _scene(tmp_path, RIGID.format(slip=0.5), "truth.toml")
    phi_c = _predicted(truth, "phi_c", "platelet.slip_length")
    start = _scene(tmp_path, RIGID.format(slip=3.0))
    record = infer(start, {"phi_c": (phi_c, 1e-3)}, ["platelet.slip_length"]).to_dict()
    assert record["converged"] is True, record["message"]
    assert abs(record["fit"]["platelet.slip_length"] - 0.5) < 1e-6 * 0.5
    assert abs(record["observations"][0]["residual"]) < 1e-6
    assert record["standard_errors"]["platelet.slip_length"] > 0.0


FLEXIBLE = (
    '[platelet]\nshape = "graphene"\naspect_ratio = 10\nslip_length = {slip!r}\nrigidity = {rigidity!r}\n'
    "[run]\nt_end = 10.0\n"
)


@pytest.mark.slow  # about 100 s: a stable state by continuation at each of ~10 evaluations
def test_slip_and_rigidity_together_from_phi_c_and_deflection_round_trip(tmp_path):
    """The paper case (slip 8, rigidity 0.1) on a coarse grid: its phi_c and n0(-1), fitted from slip 6
    and rigidity 0.15, give both back."""
    truth = load_scene(_scene(tmp_path, FLEXIBLE.format(slip=8.0, rigidity=0.1), "truth.toml"))
    keys = ["platelet.slip_length", "platelet.rigidity"]
    model = ForwardModel(
        truth, [fit_parameter(truth, k) for k in keys], [observation("phi_c", 0, 1), observation("deflection", 0, 1)]
    )
    phi_c, deflection = model(np.array([8.0, 0.1])).values
    start = _scene(tmp_path, FLEXIBLE.format(slip=6.0, rigidity=0.15))
    record = infer(start, {"phi_c": (phi_c, 1e-3), "deflection": (deflection, 1e-3)}, keys).to_dict()
    assert record["converged"] is True, record["message"]
    assert abs(record["fit"]["platelet.slip_length"] / 8.0 - 1) < 1e-6
    assert abs(record["fit"]["platelet.rigidity"] / 0.1 - 1) < 1e-6
    assert -1 < record["correlations"]["platelet.slip_length"]["platelet.rigidity"] < 1


@pytest.mark.slow  # about 70 s: one continuation, then a corrected stable state at each evaluation
def test_a_flexible_aspect_ratio_from_phi_c_round_trip(tmp_path):
    """A flexible platelet's a/b (slip 8, rigidity 0.1, the coarsest grid): its phi_c at a/b 10, fitted
    from a/b 10.5, gives a/b back (the Jacobian through the body moved with a/b)."""
    tiny = "\n[numerics]\nresolution = 2\nnodes_per_panel = 8\njoint_levels = 0\n"
    truth = tmp_path / "truth.toml"
    truth.write_text(FLEXIBLE.format(slip=8.0, rigidity=0.1) + tiny)
    phi_c = _predicted(str(truth), "phi_c", "platelet.aspect_ratio")
    start = tmp_path / "start.toml"
    start.write_text(FLEXIBLE.format(slip=8.0, rigidity=0.1).replace("aspect_ratio = 10", "aspect_ratio = 10.5") + tiny)
    record = infer(str(start), {"phi_c": (phi_c, 1e-3)}, ["platelet.aspect_ratio"]).to_dict()
    assert record["converged"] is True, record["message"]
    assert abs(record["fit"]["platelet.aspect_ratio"] / 10.0 - 1) < 1e-6


@pytest.mark.slow  # about 5 minutes: a quasi-static period to 1e-9 and its derivatives at each evaluation
def test_a_flexible_slip_length_from_the_period_round_trip(tmp_path):
    """A tumbling flexible platelet (rigidity 1, the coarsest grid): its quasi-static period at slip
    0.02, fitted from slip 0.03, gives the slip back (the period to 1e-9 at each evaluation)."""
    tiny = "\n[numerics]\nresolution = 2\nnodes_per_panel = 8\njoint_levels = 0\ntolerance = 1e-9\n"
    truth = tmp_path / "truth.toml"
    truth.write_text(FLEXIBLE.format(slip=0.02, rigidity=1.0) + tiny)
    period = _predicted(str(truth), "period", "platelet.slip_length")
    start = tmp_path / "start.toml"
    start.write_text(FLEXIBLE.format(slip=0.03, rigidity=1.0) + tiny)
    record = infer(str(start), {"period": (period, 1e-3 * period)}, ["platelet.slip_length"]).to_dict()
    assert record["converged"] is True, record["message"]
    assert abs(record["fit"]["platelet.slip_length"] / 0.02 - 1) < 1e-6


def test_standard_error_matches_the_spread_of_noisy_refits(tmp_path):
    """200 refits of phi_c + Gaussian noise (sigma 2e-3 rad, seed 0): the spread of the fitted slip
    lengths against the Gauss-Newton standard error, within 20 %."""
    scene = load_scene(_scene(tmp_path, RIGID.format(slip=0.5)))
    parameter = fit_parameter(scene, "platelet.slip_length")
    sigma = 2e-3
    model = ForwardModel(scene, [parameter], [observation("phi_c", 0.0, sigma)])
    truth = float(model(np.array([0.5])).values[0])
    model.observations = [observation("phi_c", truth, sigma)]
    exact = least_squares(model, np.array([0.5]))
    reported = uncertainty(model, exact.prediction.jacobian).standard_errors[0]
    noise = np.random.default_rng(0).normal(0.0, sigma, 200)
    fitted = []
    for kick in noise:
        model.observations = [observation("phi_c", truth + kick, sigma)]
        found = least_squares(model, np.array([0.5]))
        assert found.converged
        fitted.append(found.values[0])
    spread = float(np.std(fitted, ddof=1))
    assert abs(spread / reported - 1.0) < 0.2, (spread, reported)


def test_a_parameter_the_data_do_not_move_is_not_fitted(tmp_path):
    text = RIGID.format(slip=0.5).replace("t_end = 10.0", "t_end = 10.0\npeclet = 100.0")
    scene = _scene(tmp_path, text)
    record = infer(scene, {"phi_c": (0.2, 0.01)}, ["run.peclet"]).to_dict()
    assert record["converged"] is False and "do not depend on run.peclet" in record["message"]
    two = infer(scene, {"phi_c": (0.2, 0.01)}, ["platelet.slip_length", "platelet.aspect_ratio"]).to_dict()
    assert two["converged"] is False and "1 observation(s) cannot determine 2 parameters" in two["message"]


def test_an_angle_the_model_cannot_reach_is_said_plainly(tmp_path):
    """A rigid a/b 10 platelet's phi_c grows with the slip toward a limit below 30 degrees: an observed
    40 degrees is not fitted to noise."""
    record = infer(_scene(tmp_path, RIGID.format(slip=0.5)), {"phi_c_deg": (40.0, 0.5)}, ["platelet.slip_length"])
    assert record["converged"] is False
    assert "cannot produce phi_c_deg" in record["message"], record["message"]


def test_sensitivities_api(tmp_path):
    result = sensitivities(_scene(tmp_path, RIGID.format(slip=0.5)), "equilibrium")
    assert result["converged"] is True and result["phi_c"] > 0
    assert set(result["derivatives"]["phi_c"]) == {"platelet.aspect_ratio", "platelet.slip_length"}


@pytest.mark.slow  # a few minutes: a quasi-static table and its tangents at each evaluation
def test_flexible_slip_and_rigidity_from_brownian_order_and_viscosity_round_trip(tmp_path):
    """A flexible platelet at Pe 10 (the coarsest grid): its <cos 2phi> and Brownian [eta] at slip
    0.02 and rigidity 1, fitted from slip 0.03 and rigidity 1.5, give both back (the Jacobian through
    the quasi-static table: dOmega*/dp and dS*/dp at each of its states)."""
    tiny = "\n[numerics]\nresolution = 2\nnodes_per_panel = 8\njoint_levels = 0\n"
    truth = tmp_path / "truth.toml"
    truth.write_text(FLEXIBLE.format(slip=0.02, rigidity=1.0) + tiny)
    loaded = load_scene(str(truth))
    names = ("mean_cos_2phi", "intrinsic_viscosity")
    model = ForwardModel(
        loaded,
        [fit_parameter(loaded, "platelet.slip_length"), fit_parameter(loaded, "platelet.rigidity")],
        [observation(name, 0.0, 1.0) for name in names],
        peclet=10.0,
    )
    values = model(np.array([0.02, 1.0])).values
    start = tmp_path / "start.toml"
    start.write_text(FLEXIBLE.format(slip=0.03, rigidity=1.5) + tiny)
    observed = {name: (float(v), 1e-3 * abs(float(v))) for name, v in zip(names, values)}
    record = infer(str(start), observed, ["platelet.slip_length", "platelet.rigidity"], peclet=10.0).to_dict()
    assert record["converged"] is True, record["message"]
    assert abs(record["fit"]["platelet.slip_length"] / 0.02 - 1) < 1e-6
    assert abs(record["fit"]["platelet.rigidity"] / 1.0 - 1) < 1e-6


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--observe", "angle=2+-0.3", "--fit", "platelet.slip_length"], "observation 'angle': unknown"),
        (["--observe", "phi_c_deg=2+-0", "--fit", "platelet.slip_length"], "SIGMA = 0.0 must be"),
        (["--observe", "phi_c_deg=2+--1", "--fit", "platelet.slip_length"], "SIGMA = -1.0 must be"),
        (["--observe", "phi_c_deg=2", "--fit", "platelet.slip_length"], "expected NAME=VALUE+-SIGMA"),
        (["--observe", "phi_c_deg=2+-0.3", "--fit", "platelet.slip"], "--fit 'platelet.slip': unknown parameter"),
        (["--observe", "phi_c_deg=2+-0.3", "--fit", "platelet.rigidity"], "rigid (platelet.rigidity = inf)"),
        (["--observe", "phi_c_deg=2+-0.3", "--fit", "physical.slip_length"], "no [physical] section"),
        (["--observe", "period_s=2+-0.3", "--fit", "platelet.slip_length"], "period_s' is in physical units"),
        (["--observe", "mean_cos_2phi=0.5+-0.1", "--fit", "platelet.slip_length"], "needs a Peclet number"),
        (["--observe", "phi_c=0.1+-0.01"], "no parameter to fit"),
        (["--fit", "platelet.slip_length"], "no observation"),
        (
            ["--observe", "phi_c=0.1+-0.01", "--fit", "platelet.slip_length", "--profile", "run.peclet", "-o", "x.png"],
            "--profile 'run.peclet'",
        ),
    ],
)
def test_bad_input_is_named_with_exit_2(tmp_path, capsys, extra, named):
    assert main(["infer", _scene(tmp_path, RIGID.format(slip=0.5)), *extra]) == 2
    assert named in capsys.readouterr().err


def test_bad_input_is_refused_before_jax_loads(tmp_path):
    scene = _scene(tmp_path, RIGID.format(slip=0.5))
    argv = ["infer", scene, "--observe", "phi_c=0.1+-0", "--fit", "platelet.slip_length"]
    code = (
        "import sys\nfrom dynplate.cli import main\nstatus = main(%r)\n"
        "print(status, [m for m in ('jax', 'scipy.linalg') if m in sys.modules])" % (argv,)
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[0] == "2 []", out.stderr
