"""Bad input gets a clear error naming the parameter and its allowed range (check g)."""

import math

import pytest

from dynplate import Discretization, ParameterError, Platelet
from dynplate.geometry import build_shape


@pytest.mark.parametrize(
    ("kwargs", "named", "allowed"),
    [
        ({"aspect_ratio": 1.0}, "aspect_ratio", "(1, "),
        ({"aspect_ratio": 0.5}, "aspect_ratio", "(1, "),
        ({"aspect_ratio": math.nan}, "aspect_ratio", "NaN"),
        ({"aspect_ratio": math.inf}, "aspect_ratio", "not finite"),
        ({"slip_length": -0.1}, "slip_length", "[0, inf]"),
        ({"slip_length": math.nan}, "slip_length", "NaN"),
        ({"layers": 1.5}, "layers", "integers in [1, 100]"),
        ({"layers": 0}, "layers", "integers in [1, 100]"),
        ({"layers": "2"}, "layers", "integers in [1, 100]"),
        ({"shape": "square"}, "shape", "'graphene', 'ellipse', 'circle'"),
        ({"shape": "ellipse", "layers": 2}, "layers", "'graphene' only"),
        ({"shape": "circle", "aspect_ratio": 3.0}, "aspect_ratio", "must be 1"),
    ],
)
def test_platelet_rejects_bad_input(kwargs, named, allowed):
    with pytest.raises(ParameterError) as error:
        Platelet(**kwargs)
    assert named in str(error.value)
    assert allowed in str(error.value)


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"resolution": 1}, "resolution"),
        ({"resolution": 2.5}, "resolution"),
        ({"resolution": math.nan}, "resolution"),
        ({"nodes_per_panel": 2}, "nodes_per_panel"),
    ],
)
def test_discretization_rejects_bad_input(kwargs, named):
    with pytest.raises(ParameterError, match=named):
        Discretization(**kwargs)


def test_valid_input_is_normalised():
    platelet = Platelet("graphene", 10, layers=2.0, slip_length=0)
    assert platelet.layers == 2 and isinstance(platelet.layers, int)
    assert platelet.half_thickness == pytest.approx(0.1)
    assert Platelet("circle", None).aspect_ratio == 1.0


def test_shape_builder_takes_validated_parameters():
    with pytest.raises(ParameterError, match="resolution"):
        build_shape(Platelet("graphene", 10), Discretization(resolution=1))
    with pytest.raises(ParameterError, match="aspect_ratio is required"):
        build_shape(Platelet("ellipse", None))
