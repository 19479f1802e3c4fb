"""What can be observed (``--observe NAME=VALUE+-SIGMA``): each observation's name, the result it is
and the command that computes it, checked against the scene before any work."""

import math
import re
from dataclasses import dataclass

from dynplate.core.scene import Scene
from dynplate.core.validation import ParameterError

# name -> (result, task, what it is)
OBSERVABLES = {
    "phi_c": ("phi_c", "equilibrium", "the aligned angle in radians"),
    "phi_c_deg": ("phi_c", "equilibrium", "the aligned angle in degrees"),
    "deflection": ("deflection", "equilibrium", "the edge deflection n0(-1) in units of a"),
    "deflection_nm": ("deflection", "equilibrium", "the edge deflection in nm ([physical])"),
    "period": ("period", "period", "the tumbling period, in 1/shear rate (a flexible one's quasi-static)"),
    "period_s": ("period", "period", "the tumbling period in seconds ([physical])"),
    "mean_cos_2phi": ("mean_cos_2phi", "brownian", "<cos 2phi> of the Brownian orientation distribution"),
    "order_parameter": ("order_parameter", "brownian", "the order parameter |<e^{2i phi}>| (Brownian)"),
    "intrinsic_viscosity": ("intrinsic_viscosity", "rheology", "[eta] per area fraction"),
}
PHYSICAL_ONLY = ("deflection_nm", "period_s")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_PATTERN = re.compile(rf"^\s*([a-z_0-9]+)\s*=\s*({_NUMBER})\s*(?:\+-|\+/-|±)\s*({_NUMBER})\s*$")


@dataclass(frozen=True)
class Observation:
    """One measurement: the observable's ``name``, its ``value`` and standard deviation ``sigma`` (> 0)."""

    name: str
    value: float
    sigma: float

    @property
    def result(self) -> str:
        return OBSERVABLES[self.name][0]

    @property
    def task(self) -> str:
        return OBSERVABLES[self.name][1]


def parse_observation(text: str) -> Observation:
    """``NAME=VALUE+-SIGMA`` (also ``+/-`` or ``±``) -> an Observation; ParameterError naming what is
    wrong."""
    match = _PATTERN.match(text)
    if match is None:
        raise ParameterError(f"--observe {text!r}: expected NAME=VALUE+-SIGMA, e.g. phi_c_deg=2.0+-0.3")
    name, value, sigma = match.group(1), float(match.group(2)), float(match.group(3))
    return observation(name, value, sigma)


def observation(name: str, value: float, sigma: float) -> Observation:
    if name not in OBSERVABLES:
        raise ParameterError(f"observation {name!r}: unknown; choose one of {', '.join(OBSERVABLES)}")
    if not math.isfinite(value):
        raise ParameterError(f"observation {name} = {value!r}: must be a finite number")
    if not (math.isfinite(sigma) and sigma > 0.0):
        raise ParameterError(f"observation {name}: SIGMA = {sigma!r} must be a finite number > 0")
    return Observation(name, float(value), float(sigma))


def check_observations(scene: Scene, observations: list[Observation], peclet: float | None = None) -> None:
    """Each observation must be one the scene's platelet and flow can produce: ParameterError otherwise."""
    if not observations:
        raise ParameterError("no observation: give at least one --observe NAME=VALUE+-SIGMA")
    names = [o.name for o in observations]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ParameterError(f"observation {repeated[0]!r} given twice: combine the measurements into one")
    if not scene.flow.is_shear:
        raise ParameterError(
            f"flow.type = {scene.flow.type!r}, flow.rate = {scene.flow.rate:g}: observations are fitted in the "
            'shear at rate 1 (flow.type = "shear", flow.rate = 1)'
        )
    for o in observations:
        if o.name in PHYSICAL_ONLY and scene.physical is None:
            raise ParameterError(f"observation {o.name!r} is in physical units: the scene has no [physical] section")
        if o.task == "brownian" and peclet is None and scene.run.peclet is None:
            if scene.physical is None or scene.physical.temperature_K is None or scene.physical.depth_m is None:
                raise ParameterError(
                    f"observation {o.name!r} needs a Peclet number: give run.peclet, or physical.temperature "
                    "and physical.depth"
                )
        if (
            o.name in ("phi_c", "phi_c_deg")
            and not -math.pi / 2 < (math.radians(o.value) if o.name == "phi_c_deg" else o.value) < math.pi / 2
        ):
            raise ParameterError(f"observation {o.name} = {o.value:g}: an orientation lies in (-90, 90) degrees")
