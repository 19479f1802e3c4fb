"""The scene parameters a fit may vary (``--fit KEY``): their allowed ranges, the unconstrained
coordinate the least-squares solver moves in, and the scene with new values.

Every parameter is positive, so the solver moves u = ln(x - low) where the range is (low, inf), and
u = logit of ln x's position in (ln low, ln high) where both ends are finite: each step stays inside
the range without a constraint (bounds respected by construction), and a parameter spanning decades
(a slip length in metres, a Peclet number) is moved in relative terms.
"""

import math
from dataclasses import dataclass, replace

from dynplate.core.limits import MAXIMUM_ASPECT_RATIO
from dynplate.core.physical import RANGES, SI_UNITS
from dynplate.core.scene import Scene, scene_with_physical
from dynplate.core.validation import ParameterError


@dataclass(frozen=True)
class FitParameter:
    """One ``--fit`` key: its scene key, SI unit (None: nondimensional) and the open range (low, high)."""

    key: str
    unit: str | None
    low: float
    high: float

    def to_free(self, value: float) -> float:
        if math.isinf(self.high):
            return math.log(value - self.low)
        position = (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return math.log(position / (1.0 - position))

    def from_free(self, u: float) -> float:
        if math.isinf(self.high):
            return self.low + math.exp(u)
        position = 1.0 / (1.0 + math.exp(-u))
        return math.exp(math.log(self.low) + position * (math.log(self.high) - math.log(self.low)))

    def slope(self, u: float) -> float:
        """dx/du."""
        if math.isinf(self.high):
            return math.exp(u)
        position = 1.0 / (1.0 + math.exp(-u))
        return self.from_free(u) * (math.log(self.high) - math.log(self.low)) * position * (1.0 - position)


NONDIMENSIONAL = {
    "platelet.slip_length": FitParameter("platelet.slip_length", None, 0.0, math.inf),
    "platelet.rigidity": FitParameter("platelet.rigidity", None, 0.0, math.inf),
    "platelet.aspect_ratio": FitParameter("platelet.aspect_ratio", None, 1.0, MAXIMUM_ASPECT_RATIO),
    "run.peclet": FitParameter("run.peclet", None, 1e-4, 1e9),
}
PHYSICAL = {
    f"physical.{name}": FitParameter(f"physical.{name}", SI_UNITS[name], *RANGES[name])
    for name in ("length", "thickness", "viscosity", "shear_rate", "bending_rigidity", "temperature", "depth")
} | {"physical.slip_length": FitParameter("physical.slip_length", "m", 0.0, math.inf)}
FIT_KEYS = (*NONDIMENSIONAL, *PHYSICAL)


def fit_parameter(scene: Scene, key: str) -> FitParameter:
    """The parameter ``key`` of ``scene``; ParameterError for an unknown key, or one the scene does not
    have in that form (a nondimensional key of a scene in physical units, or the reverse)."""
    if key not in FIT_KEYS:
        raise ParameterError(f"--fit {key!r}: unknown parameter; choose one of {', '.join(FIT_KEYS)}")
    if key in PHYSICAL:
        if scene.physical is None:
            raise ParameterError(f"--fit {key!r}: the scene has no [physical] section; fit platelet.* keys")
        name = key.split(".", 1)[1]
        if name in ("temperature", "depth") and getattr(scene.physical, f"{name}_{SI_UNITS[name]}", None) is None:
            raise ParameterError(f"--fit {key!r}: the scene's [physical] section does not give physical.{name}")
        if name == "thickness" and "thickness" not in scene.physical.inputs:
            raise ParameterError(f"--fit {key!r}: the scene gives graphene layers, not a thickness")
        if name == "bending_rigidity" and scene.platelet.is_rigid:
            raise ParameterError(f"--fit {key!r}: the scene's platelet is rigid (platelet.rigidity = inf)")
        return PHYSICAL[key]
    if scene.physical is not None and key != "run.peclet":
        raise ParameterError(
            f"--fit {key!r}: the scene gives its platelet in physical units; fit physical.{key.split('.', 1)[1]}"
            if key != "platelet.rigidity"
            else f"--fit {key!r}: the scene gives its platelet in physical units; fit physical.bending_rigidity"
        )
    if key == "platelet.rigidity" and scene.platelet.is_rigid:
        raise ParameterError(
            "--fit 'platelet.rigidity': the scene's platelet is rigid (platelet.rigidity = inf); give it a "
            "finite rigidity to start from"
        )
    if key == "platelet.aspect_ratio" and scene.platelet.shape == "circle":
        raise ParameterError("--fit 'platelet.aspect_ratio': a circle has none")
    if key == "run.peclet" and scene.run.peclet is None:
        raise ParameterError("--fit 'run.peclet': the scene gives no run.peclet to start from")
    return NONDIMENSIONAL[key]


def current_value(scene: Scene, parameter: FitParameter) -> float:
    """The scene's value of ``parameter`` (SI for a physical one)."""
    section, name = parameter.key.split(".", 1)
    if section == "physical":
        assert scene.physical is not None
        physical = scene.physical
        return {
            "length": 2.0 * physical.half_length_m,
            "thickness": 2.0 * physical.half_thickness_m,
            "slip_length": physical.slip_length_m,
            "viscosity": physical.viscosity_Pa_s,
            "shear_rate": physical.shear_rate_per_s,
            "bending_rigidity": physical.bending_rigidity_J,
            "temperature": physical.temperature_K,
            "depth": physical.depth_m,
        }[name]
    return float(getattr(getattr(scene, section), name))


def scene_at(scene: Scene, values: dict) -> Scene:
    """``scene`` with the parameters ``values`` ({key: value}, SI for physical keys) set."""
    physical = {key.split(".", 1)[1]: value for key, value in values.items() if key.startswith("physical.")}
    if physical:
        scene = scene_with_physical(scene, {name: f"{value!r} {SI_UNITS[name]}" for name, value in physical.items()})
    for key, value in values.items():
        section, name = key.split(".", 1)
        if section in ("platelet", "run"):
            scene = replace(scene, **{section: replace(getattr(scene, section), **{name: value})})
    return scene
