"""What analyze reads from a dynamic-shape run (dynplate.dynamics.shape_analysis): the compressional
passages of a synthetic record, in the shear and in planar extension."""

import json

import numpy as np
import pytest

from dynplate.dynamics.shape_analysis import compression_passages
from dynplate.io.shape_file import ShapeRun


def _run(phi, flow="shear"):
    t = np.linspace(0.0, 1.0, phi.size)
    data = {"t": t, "phi": phi, "deflection": np.stack([np.sin(phi) ** 2, -(np.sin(phi) ** 2)], axis=1)}
    attributes = {"flow": json.dumps({"type": flow, "rate": 1.0}), "outcome": "tumbling"}
    return ShapeRun(path=None, attributes=attributes, data=data)


def test_the_shears_compressional_quarters_are_the_passages():
    """phi from 0.1 down to -2 pi + 0.1 (one turn): the shear compresses the platelet for
    -pi/2 < phi < 0 and -3 pi/2 < phi < -pi, so two passages; C1 = exp(-phi) grows in both by
    exp(pi/2) (to the saved states' spacing), the largest deflection in each is sin^2 at its deepest."""
    phi = np.linspace(0.1, 0.1 - 2 * np.pi, 4001)
    passages = compression_passages(_run(phi), {"C1": np.exp(-phi)})
    assert len(passages) == 2 and all(p["complete"] for p in passages)
    for passage in passages:
        assert passage["growth"] == pytest.approx(np.exp(np.pi / 2), rel=5e-3)
        assert passage["max_deflection"] == pytest.approx(1.0, abs=1e-5)
    assert passages[0]["t_start"] == pytest.approx(0.1 / (2 * np.pi), abs=1e-3)


def test_planar_extension_compresses_along_x_and_an_open_passage_is_marked():
    """u = (-x, y) compresses a platelet along x (|phi| < pi/4 mod pi): from phi = 0.5 to -0.5 the
    passage begins at phi = pi/4 and the run ends inside it."""
    phi = np.linspace(0.5, -0.5, 1001)
    passages = compression_passages(_run(phi, "planar_extension"), {"C1": np.full(phi.size, 1e-3)})
    assert len(passages) == 1 and not passages[0]["complete"]
    assert passages[0]["growth"] == pytest.approx(1.0)
    assert compression_passages(_run(phi, "quiescent"), {"C1": np.ones(phi.size)}) == []
