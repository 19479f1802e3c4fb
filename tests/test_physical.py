"""Physical units (issue 11, item 1, check a): pint parsing and its errors, the conversion to a/b,
lambda/a and sigma-tilde (checked against the paper's Eq. 12 and Fig. 2), a physical scene equal to its
nondimensional twin, and results reported back in degrees, seconds and nanometres."""

import json
import math

import pytest

from dynplate.cli import main
from dynplate.core.physical import ELECTRONVOLT, graphene_bending_rigidity, parse_quantity, physical_results
from dynplate.core.scene import scene_from_dict, scene_from_toml, scene_to_toml
from dynplate.core.validation import ParameterError
from dynplate.coupled.stable_state import stable_state
from dynplate.io.trajectory import read_attributes

GRAPHENE = {"length": "2 um", "layers": 1, "slip_length": "60 nm", "viscosity": "1 mPa s", "shear_rate": "1e4 1/s"}
COARSE = {"resolution": 2, "joint_levels": 0, "nodes_per_panel": 8}  # equality, not accuracy, is tested


def physical_scene(physical=None, platelet=None, **sections):
    return scene_from_dict(
        {
            "platelet": {"shape": "graphene", **(platelet or {})},
            "physical": {**GRAPHENE, **(physical or {})},
            "run": {"t_end": 100.0},
            **sections,
        }
    )


@pytest.mark.parametrize(
    "key, texts, si",
    [
        ("length", ["2 um", "2000 nm", "2e-6 m", "20000 angstrom", "2 µm"], 2e-6),
        ("viscosity", ["1 mPa s", "1 cP", "0.001 Pa*s", "1e-3 kg/(m s)"], 1e-3),
        ("shear_rate", ["1e4 1/s", "1e4 s^-1", "10 1/ms", "1e4 Hz"], 1e4),
        ("bending_rigidity", ["1.44 eV", f"{1.44 * ELECTRONVOLT} J"], 1.44 * ELECTRONVOLT),
        ("temperature", ["298.15 K", "25 degC"], 298.15),
    ],
)
def test_units_parse_to_the_same_si_value(key, texts, si):
    for text in texts:
        assert parse_quantity(key, text) == pytest.approx(si, rel=1e-12), text


def test_results_come_back_in_physical_units():
    scene = physical_scene(platelet={"rigidity": "inf"})
    record = scene.physical.record()
    out = physical_results(record, phi_c=0.1, period=40.0, deflection=-0.05)
    assert out["phi_c_deg"] == pytest.approx(math.degrees(0.1), rel=1e-15)
    assert out["period_s"] == pytest.approx(40.0 / 1e4, rel=1e-15)
    assert out["deflection_nm"] == pytest.approx(-0.05 * 1000.0, rel=1e-12)  # a = 1 um
    # round trip: nondimensional values times the scales give the inputs back
    assert scene.platelet.slip_length * record["half_length_m"] == pytest.approx(60e-9, rel=1e-14)
    assert scene.platelet.aspect_ratio * record["half_thickness_m"] == pytest.approx(1e-6, rel=1e-14)


def test_physical_graphene_scene_equals_its_nondimensional_twin(tmp_path, capsys):
    """2 um long single-layer graphene, slip 60 nm, 1 mPa s, 1e4 1/s: a/b = 1 um / 2.5 Angstrom = 4000,
    lambda/a = 0.06 (lambda/b = 240: it aligns); rigid here, so that the twin runs in seconds. The
    physical scene goes through the CLI (`equilibrium --json`: phi_c also in degrees)."""
    physical = physical_scene(platelet={"rigidity": "inf"}, numerics=COARSE)
    assert physical.platelet.aspect_ratio == pytest.approx(4000.0, rel=1e-15)
    assert physical.platelet.slip_length == pytest.approx(0.06, rel=1e-15) and physical.platelet.is_rigid
    assert scene_from_toml(scene_to_toml(physical)) == physical  # the resolved scene alone defines the run
    path = tmp_path / "graphene.toml"
    path.write_text(
        '[platelet]\nshape = "graphene"\nrigidity = "inf"\n[physical]\n'
        + "".join(f"{k} = {json.dumps(v)}\n" for k, v in GRAPHENE.items())
        + "[run]\nt_end = 100.0\n[numerics]\n"
        + "".join(f"{k} = {v}\n" for k, v in COARSE.items())
    )
    assert main(["equilibrium", str(path), "--json"]) == 0
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    twin = stable_state(
        scene_from_dict(
            {
                "platelet": {"shape": "graphene", "aspect_ratio": 4000.0, "slip_length": 0.06},
                "run": {"t_end": 100.0},
                "numerics": COARSE,
            }
        )
    )
    assert record["converged"] and twin["converged"]
    assert record["phi_c"] == pytest.approx(twin["phi_c"], rel=1e-12)
    assert record["physical"]["phi_c_deg"] == pytest.approx(math.degrees(record["phi_c"]), rel=1e-15)
    assert record["physical"]["aspect_ratio"] == pytest.approx(4000.0, rel=1e-15)


def test_flexible_rigidity_from_graphene_bending_rigidity():
    """Without platelet.rigidity the bending rigidity sets sigma-tilde = sigma_B / (gamma-dot eta a^3):
    1.44 eV / (1e4 1/s x 1 mPa s x (1 um)^3) = 0.02307 for one layer (default, with its source)."""
    scene = physical_scene()
    assert scene.platelet.rigidity == pytest.approx(1.44 * ELECTRONVOLT / (10.0 * 1e-18), rel=1e-12)
    assert "Wei" in scene.physical.bending_rigidity_source
    bilayer, source = graphene_bending_rigidity(2, 2.5)
    assert bilayer == pytest.approx(35.5 * ELECTRONVOLT) and "Lindahl" in source
    three, _ = graphene_bending_rigidity(3, 2.5)
    assert three == pytest.approx(bilayer * ((3.35 + 2.5) / (1.675 + 2.5)) ** 3, rel=1e-12)
    given = physical_scene({"bending_rigidity": "2.88 eV"})
    assert given.platelet.rigidity == pytest.approx(2 * scene.platelet.rigidity, rel=1e-12)


def test_rigidity_map_of_the_paper_fig_2():
    """Eq. (12): with sigma_B = B b^3, sigma-tilde = B (b/a)^3 / (gamma-dot eta). Fig. 2's marks:
    single-layer graphene as the paper takes it (b = 0.5 nm, a = 0.5 um, a/b = 1000) at the
    exfoliation stress 10 Pa has sigma-tilde = 23 for B = 2.3e11 Pa; at 2e4 Pa the sigma-tilde = 1
    line lies at a/b = (B / gamma-dot eta)^(1/3) = 226 (B = 2.3e11) to 327 (B = 7e11), the paper's "a/b
    ~ 300". (The paper's sentence has the sides swapped: below that a/b sigma-tilde > 1, rigid.)"""

    def rigidity(aspect, stress, modulus):
        b = 0.5e-9
        scene = scene_from_dict(
            {
                "platelet": {"shape": "ellipse"},
                "run": {"t_end": 1.0},
                "physical": {
                    "length": f"{2 * aspect * b} m",
                    "thickness": f"{2 * b} m",
                    "slip_length": "1 nm",
                    "viscosity": "1 Pa s",
                    "shear_rate": f"{stress} 1/s",
                    "bending_rigidity": f"{modulus * b**3} J",
                },
            }
        )
        return scene.platelet.rigidity

    assert rigidity(1000.0, 10.0, 2.3e11) == pytest.approx(23.0, rel=1e-12)
    # the thresholds as the docstring quotes them, to their four digits (the scene's conversion,
    # through pint and the graphene-free ellipse path, is what is tested)
    for modulus, threshold in ((2.3e11, 225.74), (7e11, 327.1)):
        assert rigidity(threshold, 2e4, modulus) == pytest.approx(1.0, rel=1e-3)
        assert rigidity(0.5 * threshold, 2e4, modulus) > 1.0 > rigidity(2 * threshold, 2e4, modulus)


@pytest.mark.parametrize(
    "physical, platelet, named",
    [
        ({"length": "8 Pa"}, {}, "physical.length = '8 Pa' has dimension"),
        ({"viscosity": "1 mPa"}, {}, "expected a dynamic viscosity"),
        ({"length": "2 furlongs per fortnight"}, {}, "has dimension [length] / [time]"),
        ({"slip_length": "3 blargs"}, {}, "not a quantity with known units"),
        ({"length": 2.0}, {}, "give a string with units"),
        ({"length": "-2 um"}, {}, "must lie in"),
        ({"length": "inf um"}, {}, "must lie in"),
        ({"colour": "red"}, {}, "unknown key(s) physical.colour"),
        ({}, {"aspect_ratio": 10.0}, "not both"),
        ({}, {"slip_length": 0.1}, "not both"),
        ({}, {"rigidity": 0.5}, 'only "inf"'),
        ({"thickness": "1 nm"}, {}, "give physical.layers"),
        ({"layers": 40}, {}, "no default bending rigidity beyond 10 layers"),
    ],
)
def test_bad_physical_input_is_named(physical, platelet, named):
    with pytest.raises(ParameterError) as error:
        physical_scene(physical, platelet)
    assert named in str(error.value)


def test_simulate_reports_the_period_in_seconds(tmp_path, capsys):
    """An r = 5 ellipse 1 um long and 200 nm thick at 100 1/s, without slip, tumbles with Jeffery's
    period 2 pi (r + 1/r) / gamma-dot, in seconds in the JSON and the file's attributes."""
    scene = tmp_path / "ellipse.toml"
    scene.write_text(
        '[platelet]\nshape = "ellipse"\nrigidity = "inf"\n[physical]\nlength = "1 um"\n'
        'thickness = "200 nm"\nslip_length = "0 nm"\nviscosity = "1 mPa s"\n'
        'shear_rate = "100 1/s"\n[run]\nt_end = 80.0\nmax_revolutions = 1\n'
        "[numerics]\nresolution = 2\njoint_levels = 0\n"
    )
    assert main(["simulate", str(scene), "-o", str(tmp_path / "e.h5"), "--json"]) == 0
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert record["outcome"] == "tumbling"
    assert record["physical"]["period_s"] == pytest.approx(record["period"] / 100.0, rel=1e-15)
    assert record["physical"]["period_s"] == pytest.approx(2 * math.pi * 5.2 / 100.0, rel=1e-5)
    recorded = json.loads(read_attributes(tmp_path / "e.h5")[0]["physical"])
    assert recorded["inputs"]["thickness"] == "200 nm" and recorded["aspect_ratio"] == pytest.approx(5.0)


def test_a_rigid_thick_graphene_scene_needs_no_bending_rigidity():
    """12 layers (no default bending rigidity beyond 10) with platelet.rigidity = "inf": accepted
    (before: refused for want of a bending rigidity), and its physical record reports no flexible
    rigidity (before: the graphene default's)."""
    scene = physical_scene({"layers": 12}, {"rigidity": "inf"})
    assert scene.platelet.is_rigid
    record = scene.physical.record()
    assert "rigidity" not in record and "bending_rigidity_J" not in record
    assert record["bending_rigidity_source"].startswith("rigid")
    one = physical_scene({}, {"rigidity": "inf"}).physical.record()
    assert "rigidity" not in one


@pytest.mark.parametrize(
    "key, text",
    [("length", "1e300 m"), ("viscosity", "1e-300 Pa s"), ("shear_rate", "1e30 1/s"), ("bending_rigidity", "1e200 J")],
)
def test_quantities_outside_their_range_are_named_not_overflowed(key, text):
    """Before: length = "1e300 m" raised OverflowError from a^3."""
    with pytest.raises(ParameterError, match=f"physical.{key} = .*must lie in"):
        physical_scene({key: text})
