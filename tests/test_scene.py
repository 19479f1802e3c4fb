"""Scene files: layered defaults, TOML, overrides, and clear errors for bad keys (check e)."""

import math

import pytest

from dynplate import ParameterError
from dynplate.core.scene import Scene, load_scene, scene_from_dict, scene_from_toml, scene_to_toml

MINIMAL = {"platelet": {"shape": "graphene", "aspect_ratio": 10, "slip_length": 8.0}, "run": {"t_end": 50.0}}


def with_change(section, key, value):
    data = {name: dict(table) for name, table in MINIMAL.items()}
    data.setdefault(section, {})[key] = value
    return data


def test_minimal_scene_gets_defaults():
    scene = scene_from_dict(MINIMAL)
    assert scene.platelet.is_rigid and scene.platelet.layers == 1
    assert scene.run.phi0 == 0.0 and scene.numerics.discretization().resolution == 6


def test_rigidity_accepts_inf_string_and_numbers():
    assert math.isinf(scene_from_dict(with_change("platelet", "rigidity", "inf")).platelet.rigidity)
    assert scene_from_dict(with_change("platelet", "rigidity", 0.1)).platelet.rigidity == 0.1


def test_toml_round_trip():
    scene = scene_from_dict(with_change("run", "max_revolutions", 7))
    assert scene_from_toml(scene_to_toml(scene)) == scene


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"platelet": {"shape": "graphene", "aspect_ratio": 10}, "run": {"t_end": 1.0}},
            "missing required key platelet.slip_length",
        ),
        (
            {"platelet": {"shape": "graphene", "slip_length": 1.0}, "run": {"t_end": 1.0}},
            "missing required key platelet.aspect_ratio",
        ),
        ({"platelet": {"shape": "graphene", "aspect_ratio": 10, "slip_length": 1.0}}, "missing required key run.t_end"),
        (with_change("platelet", "slip", 1.0), "valid keys in [platelet]: shape, aspect_ratio"),
        (with_change("numerics", "tolerance", 1.0), "numerics.tolerance = 1 is outside the allowed range"),
        (with_change("numerics", "precision", 1.0), "unknown key(s) numerics.precision"),
        ({**MINIMAL, "solver": {}}, "unknown section(s) [solver]"),
        (with_change("platelet", "aspect_ratio", 0.5), "platelet.aspect_ratio = 0.5 is outside"),
        (with_change("platelet", "slip_length", -1.0), "platelet.slip_length = -1 is outside"),
        (with_change("run", "t_end", 0.0), "run.t_end = 0 is outside"),
        (with_change("numerics", "resolution", 1), "numerics.resolution = 1 is outside"),
        (with_change("platelet", "rigidity", -2.0), "platelet.rigidity = -2 is outside"),
        (with_change("platelet", "rigidity", "soft"), "platelet.rigidity = 'soft'"),
        (with_change("platelet", "aspect_ratio", "ten"), "platelet.aspect_ratio = 'ten' has type str"),
        (with_change("run", "max_revolutions", True), "run.max_revolutions = True has type bool"),
        (with_change("platelet", "layers", 2.5), "layers = 2.5 is not an integer"),
        (with_change("platelet", "shape", "disk"), "shape = 'disk' is not one of"),
    ],
)
def test_bad_scenes_are_rejected_with_the_key_named(data, message):
    with pytest.raises(ParameterError) as error:
        scene_from_dict(data)
    assert message in str(error.value)


def test_load_scene_with_overrides(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(scene_to_toml(scene_from_dict(MINIMAL)))
    scene = load_scene(path, ("platelet.slip_length=0.5", "platelet.shape=ellipse", "run.phi0=1e-3"))
    assert scene.platelet.slip_length == 0.5 and scene.platelet.shape == "ellipse"
    assert scene.run.phi0 == 1e-3
    with pytest.raises(ParameterError, match="expected section.key=value"):
        load_scene(path, ("slip_length=0.5",))
    with pytest.raises(ParameterError, match="does not exist"):
        load_scene(tmp_path / "missing.toml")


def test_example_scenes_are_valid():
    from pathlib import Path

    scenes = sorted((Path(__file__).resolve().parents[1] / "examples" / "scenes").glob("*.toml"))
    assert len(scenes) >= 3
    for path in scenes:
        assert isinstance(load_scene(path), Scene)


def test_tolerance_chooses_the_discretisation_unless_one_is_given():
    refined = scene_from_dict(with_change("numerics", "tolerance", 1e-8))
    assert refined.numerics.refines and refined.numerics.tolerance == 1e-8
    explicit = scene_from_dict({**MINIMAL, "numerics": {"tolerance": 1e-8, "joint_levels": 2}})
    assert explicit.numerics.explicit_discretization and not explicit.numerics.refines
    assert explicit.numerics.discretization().joint_levels == 2
    assert scene_from_toml(scene_to_toml(refined)) == refined
