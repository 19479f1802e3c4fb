"""Scenes: everything a run needs, as typed defaults, a TOML file over them and ``--set`` overrides
over that (STYLE.md rule 10). Validation happens here, before any computation: a missing, unknown,
out-of-range or wrongly typed key raises :class:`~dynplate.core.validation.ParameterError` naming it.

TOML layout (all lengths in units of the half-length a, time in 1/shear rate)::

    [platelet]
    shape = "graphene"        # graphene | ellipse | circle              (required)
    aspect_ratio = 10         # a/b > 1; the ellipse's axis ratio; omit for the circle
    layers = 1                # graphene layers n >= 1
    slip_length = 8.0         # lambda/a >= 0                           (required)
    rigidity = "inf"          # sigma-tilde > 0, or "inf" for rigid
    corner_radius_angstrom = 2.5

    [run]
    phi0 = 0.0                # initial angle (radians)
    t_end = 200.0             # final time > 0                          (required)
    max_revolutions = 3       # a tumbling run stops after this many full turns
    steady_tolerance = 1e-10  # |Omega| below this (at a stable root) means aligned
    peclet = 100.0            # rotary Peclet number: simulate runs Langevin paths at it; brownian
                              # and rheology use it where --peclet is not given
    realisations = 256        # ... the paths: how many, from this seed, with this fixed step
    seed = 0
    brownian_dt = 0.01
    perturbation_mode = "C1"  # the dynamic shape mode's seed: a free-beam mode C1, S1, C2, ... (C
    perturbation_amplitude = 1e-3  # symmetric, S antisymmetric deflection), max deflection / a
    initial_shape = "straight"  # the dynamic shape mode's start: "straight" or "quasi_static" (the
                                # quasi-static shape at phi0, the seed added to it)

    [numerics]
    tolerance = 1e-8          # requested accuracy of the headline result (dynplate.core.accuracy); omit for
                              # the fixed discretisation below
    resolution = 6            # see dynplate.core.platelet.Discretization; any of these three given
    joint_levels = 4          # explicitly overrides the tolerance's choice
    nodes_per_panel = 16
    rtol = 1e-10              # diffrax PID controller tolerances
    atol = 1e-12
    max_steps = 100000        # accepted + rejected steps over the whole run
    chunks = 50               # the run is written to disk (and the progress bar moves) this often
    shape_modes = 24          # the dynamic shape mode: Chebyshev modes of the tangent angle
    sensitivities = false     # equilibrium, brownian, rheology: add the exact derivatives of the
                              # results in the scene's parameters (dynplate.sensitivity)
    quasi_static = "direct"   # flexible trajectories: "direct" solves the quasi-static shape in every
                              # right-hand side; "tabulated" tabulates Omega*(phi), theta*(phi) once
                              # and interpolates them (dynplate.dynamics.tabulation)

    [model]                   # flexible bodies only
    tension = true            # axial tension l in the beam
    torque_density = true     # distributed couple q (and q') from the surface traction
    boundary = "full"         # "full": rigid edge pieces load the beam (Eq. 10); "free": Eq. (16);
                              # "unloaded": no edge loads, shear-free ends (B theta''(-L) = q(-L))
    equations = "derived"     # "derived" (dynplate.elastic.beam) or "printed" (the paper's signs, to compare)
    shape_dynamics = "quasi_static"  # or "dynamic": the shape a state (dynplate.coupled.dynamic_shape)

    [flow]                    # the undisturbed flow (dynplate.core.flow); omitted: the paper's shear
    type = "shear"            # shear u = rate (y, 0) | planar_extension u = rate (-x, y) | quiescent
    rate = 1.0                # in units of the reference shear rate that time and rigidity use

    [output]
    file = "outputs/trajectory.h5"   # used when the CLI gets no -o

    [physical]                # instead of platelet.aspect_ratio, layers, slip_length (and rigidity,
    length = "2 um"           # unless "inf"): strings with units, dynplate.core.physical
    layers = 1
    slip_length = "60 nm"
    viscosity = "1 mPa s"
    shear_rate = "1e4 1/s"

One module of a little under 500 lines: the scene's sections, their validation and their TOML in and
out are one schema; most of its length is the sections' checks and this header's layout.
"""

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

from dynplate.core.flow import Flow
from dynplate.core.limits import (
    DEFAULT_CORNER_RADIUS_ANGSTROM,
    DEFAULT_JOINT_LEVELS,
    DEFAULT_NODES_PER_PANEL,
    DEFAULT_RESOLUTION,
    QUASI_STATIC_MODES,
)
from dynplate.core.model import BeamModel
from dynplate.core.perturbation import DEFAULT_SHAPE_MODES, SHAPE_MODES_RANGE, check_perturbation_mode
from dynplate.core.physical import PhysicalScene, resolve_physical
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.validation import ParameterError, check_integer, check_real, check_tolerance

INITIAL_SHAPES = ("straight", "quasi_static")  # where a dynamic-shape run starts (run.initial_shape)


@dataclass(frozen=True)
class PlateletSection:
    shape: str = "graphene"
    aspect_ratio: float | None = None
    layers: int = 1
    slip_length: float = 0.0
    rigidity: float = math.inf
    corner_radius_angstrom: float = DEFAULT_CORNER_RADIUS_ANGSTROM

    def __post_init__(self) -> None:
        rigidity = self.rigidity
        if isinstance(rigidity, str):
            if rigidity.strip().lower() not in ("inf", "infinity"):
                raise ParameterError(f'platelet.rigidity = {rigidity!r}: give a number > 0 or "inf"')
            rigidity = math.inf
        rigidity = check_real("platelet.rigidity", rigidity, minimum=0.0, minimum_inclusive=False, allow_inf=True)
        object.__setattr__(self, "rigidity", rigidity)
        platelet = self.platelet()
        object.__setattr__(self, "aspect_ratio", platelet.aspect_ratio)
        object.__setattr__(self, "layers", platelet.layers)
        object.__setattr__(self, "slip_length", platelet.slip_length)

    def platelet(self) -> Platelet:
        return Platelet(self.shape, self.aspect_ratio, self.layers, self.slip_length, self.corner_radius_angstrom)

    @property
    def is_rigid(self) -> bool:
        return math.isinf(self.rigidity)


@dataclass(frozen=True)
class RunSection:
    """``peclet``: rotary Peclet number (None: deterministic): a Brownian run's Langevin paths
    (integrators.langevin) use it with ``realisations``, ``seed`` and the fixed step ``brownian_dt``,
    and the brownian and rheology commands where --peclet is not given. ``perturbation_mode``,
    ``perturbation_amplitude`` and ``initial_shape``: the dynamic shape mode's seed and start."""

    phi0: float = 0.0
    t_end: float = 200.0
    max_revolutions: int = 3
    steady_tolerance: float = 1e-10
    peclet: float | None = None
    realisations: int = 256
    seed: int = 0
    brownian_dt: float = 0.01
    perturbation_mode: str | None = None
    perturbation_amplitude: float = 1e-3
    initial_shape: str = "straight"

    def __post_init__(self) -> None:
        if self.initial_shape not in INITIAL_SHAPES:
            raise ParameterError(
                f"run.initial_shape = {self.initial_shape!r}: expected one of {', '.join(map(repr, INITIAL_SHAPES))}"
            )
        if self.perturbation_mode is not None:
            check_perturbation_mode("run.perturbation_mode", self.perturbation_mode)
        object.__setattr__(
            self,
            "perturbation_amplitude",
            check_real("run.perturbation_amplitude", self.perturbation_amplitude, minimum=0.0, maximum=0.5),
        )
        if self.peclet is not None:
            object.__setattr__(self, "peclet", check_real("run.peclet", self.peclet, minimum=1e-4, maximum=1e9))
        object.__setattr__(
            self, "realisations", check_integer("run.realisations", self.realisations, minimum=2, maximum=10**6)
        )
        object.__setattr__(self, "seed", check_integer("run.seed", self.seed, minimum=0, maximum=2**31 - 1))
        object.__setattr__(
            self, "brownian_dt", check_real("run.brownian_dt", self.brownian_dt, minimum=1e-6, maximum=1.0)
        )
        object.__setattr__(self, "phi0", check_real("run.phi0", self.phi0))
        object.__setattr__(self, "t_end", check_real("run.t_end", self.t_end, minimum=0.0, minimum_inclusive=False))
        object.__setattr__(
            self,
            "max_revolutions",
            check_integer("run.max_revolutions", self.max_revolutions, minimum=1, maximum=100000),
        )
        object.__setattr__(
            self,
            "steady_tolerance",
            check_real(
                "run.steady_tolerance", self.steady_tolerance, minimum=0.0, minimum_inclusive=False, maximum=1e-2
            ),
        )


@dataclass(frozen=True)
class NumericsSection:
    """Discretisation and integrator settings. ``resolution``, ``joint_levels``, ``nodes_per_panel``:
    None means the default (or, with ``tolerance`` set, the choice of :mod:`dynplate.core.accuracy`)."""

    resolution: int | None = None
    joint_levels: int | None = None
    nodes_per_panel: int | None = None
    tolerance: float | None = None
    rtol: float = 1e-10
    atol: float = 1e-12
    max_steps: int = 100000
    chunks: int = 50
    quasi_static: str = "direct"
    shape_modes: int = DEFAULT_SHAPE_MODES
    sensitivities: bool = False

    def __post_init__(self) -> None:
        self.discretization()
        if not isinstance(self.sensitivities, bool):
            raise ParameterError(f"numerics.sensitivities = {self.sensitivities!r}: give true or false")
        object.__setattr__(
            self,
            "shape_modes",
            check_integer(
                "numerics.shape_modes", self.shape_modes, minimum=SHAPE_MODES_RANGE[0], maximum=SHAPE_MODES_RANGE[1]
            ),
        )
        if self.quasi_static not in QUASI_STATIC_MODES:
            raise ParameterError(
                f"numerics.quasi_static = {self.quasi_static!r}: choose one of "
                f"{', '.join(repr(m) for m in QUASI_STATIC_MODES)}"
            )
        if self.tolerance is not None:
            object.__setattr__(self, "tolerance", check_tolerance("numerics.tolerance", self.tolerance))
        object.__setattr__(self, "rtol", check_real("numerics.rtol", self.rtol, minimum=1e-14, maximum=1e-2))
        object.__setattr__(self, "atol", check_real("numerics.atol", self.atol, minimum=1e-16, maximum=1e-2))
        object.__setattr__(
            self, "max_steps", check_integer("numerics.max_steps", self.max_steps, minimum=10, maximum=10**8)
        )
        object.__setattr__(self, "chunks", check_integer("numerics.chunks", self.chunks, minimum=1, maximum=10000))

    def discretization(self) -> Discretization:
        """The explicit discretisation, with defaults for the values not given."""
        return Discretization(
            DEFAULT_RESOLUTION if self.resolution is None else self.resolution,
            DEFAULT_NODES_PER_PANEL if self.nodes_per_panel is None else self.nodes_per_panel,
            DEFAULT_JOINT_LEVELS if self.joint_levels is None else self.joint_levels,
        )

    @property
    def explicit_discretization(self) -> bool:
        """Some discretisation value was given: it overrides the choice by ``tolerance``."""
        return any(v is not None for v in (self.resolution, self.joint_levels, self.nodes_per_panel))

    @property
    def refines(self) -> bool:
        """The discretisation is to be chosen by ``tolerance``."""
        return self.tolerance is not None and not self.explicit_discretization


@dataclass(frozen=True)
class OutputSection:
    file: str = "outputs/trajectory.h5"

    def __post_init__(self) -> None:
        if not isinstance(self.file, str) or not self.file:
            raise ParameterError(f"output.file = {self.file!r}: give a non-empty path string")


@dataclass(frozen=True)
class Scene:
    """A complete, validated description of one run. ``physical``: the ``[physical]`` section it was
    given in, resolved (:mod:`dynplate.core.physical`); the platelet section then holds its nondimensional
    values, which alone define the run (``physical`` is left out of comparisons and of
    :func:`scene_to_toml`)."""

    platelet: PlateletSection = field(default_factory=PlateletSection)
    run: RunSection = field(default_factory=RunSection)
    numerics: NumericsSection = field(default_factory=NumericsSection)
    model: BeamModel = field(default_factory=BeamModel)
    flow: Flow = field(default_factory=Flow)
    output: OutputSection = field(default_factory=OutputSection)
    physical: PhysicalScene | None = field(default=None, compare=False)


REQUIRED = {"platelet": ("shape", "slip_length"), "run": ("t_end",)}
_SECTION_TYPES = {
    "platelet": PlateletSection,
    "run": RunSection,
    "numerics": NumericsSection,
    "model": BeamModel,
    "flow": Flow,
    "output": OutputSection,
}
_EXPECTED_TYPES = {  # what a TOML value may be, by key: catches "aspect_ratio = 'ten'" early
    "shape": (str,),
    "file": (str,),
    "rigidity": (int, float, str),
    "layers": (int, float),
    "max_revolutions": (int, float),
    "resolution": (int, float),
    "joint_levels": (int, float),
    "nodes_per_panel": (int, float),
    "max_steps": (int, float),
    "chunks": (int, float),
    "realisations": (int, float),
    "seed": (int, float),
    "tension": (bool,),
    "torque_density": (bool,),
    "boundary": (str,),
    "equations": (str,),
    "quasi_static": (str,),
    "type": (str,),
    "shape_dynamics": (str,),
    "perturbation_mode": (str,),
    "initial_shape": (str,),
    "shape_modes": (int, float),
    "sensitivities": (bool,),
}
# Keys written to a scene's TOML only where they differ from their default, so that the text of a scene
# that does not use them stays what it was before they existed (resume and sweep keys compare it).
OPTIONAL_KEYS = {
    ("run", "perturbation_mode"): None,
    ("run", "perturbation_amplitude"): 1e-3,
    ("run", "initial_shape"): "straight",
    ("numerics", "shape_modes"): DEFAULT_SHAPE_MODES,
    ("numerics", "sensitivities"): False,
    ("model", "shape_dynamics"): "quasi_static",
}


def _section_from_table(name: str, table: object):
    cls = _SECTION_TYPES[name]
    if not isinstance(table, dict):
        raise ParameterError(f"[{name}] must be a table of keys, got {table!r}")
    valid = [f.name for f in fields(cls)]
    unknown = sorted(set(table) - set(valid))
    if unknown:
        raise ParameterError(
            f"unknown key(s) {', '.join(f'{name}.{k}' for k in unknown)}; valid keys in [{name}]: {', '.join(valid)}"
        )
    for key, value in table.items():
        expected = _EXPECTED_TYPES.get(key, (int, float))
        if (isinstance(value, bool) and bool not in expected) or not isinstance(value, expected):
            kinds = " or ".join(t.__name__ for t in expected)
            raise ParameterError(f"{name}.{key} = {value!r} has type {type(value).__name__}; expected {kinds}")
    try:
        return cls(**table)
    except ParameterError as error:
        message = str(error)
        raise ParameterError(message if message.startswith(f"{name}.") else f"{name}.{message}") from None


BROWNIAN_RUN_KEYS = ("realisations", "seed", "brownian_dt")
# The [platelet] keys that [physical] sets (a scene gives them in one style only).
PHYSICAL_KEYS = ("aspect_ratio", "slip_length", "layers")


def _with_physical(data: dict) -> tuple[dict, PhysicalScene]:
    """The scene data with the [platelet] values that its [physical] section implies."""
    platelet = data.get("platelet", {})
    mixed = [key for key in PHYSICAL_KEYS if key in platelet]
    if mixed:
        raise ParameterError(
            f"[physical] and platelet.{', platelet.'.join(mixed)} both given: a scene "
            "gives the platelet's size and slip either in physical units ([physical]) or "
            "nondimensionally ([platelet]), not both"
        )
    rigidity = platelet.get("rigidity")
    if rigidity is not None and not (
        isinstance(rigidity, str) and rigidity.strip().lower() in ("inf", "infinity") or rigidity == math.inf
    ):
        raise ParameterError(
            f'platelet.rigidity = {rigidity!r} with [physical]: only "inf" (a rigid '
            "body) may be given there; physical.bending_rigidity sets a flexible one"
        )
    shape = platelet.get("shape")
    if not isinstance(shape, str):
        raise ParameterError(f"platelet.shape = {shape!r}: required with [physical] (graphene, ellipse)")
    corner = platelet.get("corner_radius_angstrom", DEFAULT_CORNER_RADIUS_ANGSTROM)
    rigid = rigidity is not None
    physical = resolve_physical(
        data["physical"],
        shape,
        corner if isinstance(corner, (int, float)) else DEFAULT_CORNER_RADIUS_ANGSTROM,
        rigid=rigid,
    )
    implied = {"aspect_ratio": physical.aspect_ratio, "slip_length": physical.slip_length}
    if shape == "graphene":
        implied["layers"] = data["physical"].get("layers", 1)
    if rigidity is None:
        implied["rigidity"] = physical.rigidity
    rest = {key: value for key, value in data.items() if key != "physical"}
    return {**rest, "platelet": {**platelet, **implied}}, physical


def scene_from_dict(data: dict) -> Scene:
    """Validate a nested dict (parsed TOML) into a :class:`Scene`."""
    unknown = sorted(set(data) - set(_SECTION_TYPES) - {"physical"})
    if unknown:
        raise ParameterError(
            f"unknown section(s) {', '.join(f'[{s}]' for s in unknown)}; valid sections: "
            f"{', '.join(f'[{s}]' for s in (*_SECTION_TYPES, 'physical'))}"
        )
    for name, table in data.items():
        if not isinstance(table, dict):
            raise ParameterError(f"[{name}] = {table!r}: a section must be a table of key = value lines")
    physical = None
    if "physical" in data:
        data, physical = _with_physical(data)
    for section, keys in REQUIRED.items():
        for key in keys:
            if key not in data.get(section, {}):
                raise ParameterError(f"missing required key {section}.{key}")
    if data["platelet"].get("shape") != "circle" and "aspect_ratio" not in data["platelet"]:
        raise ParameterError("missing required key platelet.aspect_ratio (a/b > 1; omit only for a circle)")
    sections = {name: _section_from_table(name, data.get(name, {})) for name in _SECTION_TYPES}
    _check_shape_dynamics(sections)
    return Scene(**sections, physical=physical)


def _check_shape_dynamics(sections: dict) -> None:
    """The dynamic shape mode needs a flexible graphene platelet; a seed needs the dynamic mode."""
    platelet, model, run = sections["platelet"], sections["model"], sections["run"]
    if model.shape_dynamics == "dynamic":
        if platelet.is_rigid:
            raise ParameterError(
                'model.shape_dynamics = "dynamic" needs a flexible platelet: platelet.rigidity = inf '
                "(rigid); give a finite rigidity > 0, or drop shape_dynamics"
            )
        if platelet.shape != "graphene":
            raise ParameterError(
                f'model.shape_dynamics = "dynamic" needs shape "graphene" (a slender span to bend); '
                f"got {platelet.shape!r}"
            )
    elif run.perturbation_mode is not None:
        raise ParameterError(
            f"run.perturbation_mode = {run.perturbation_mode!r} seeds the dynamic shape mode: set "
            'model.shape_dynamics = "dynamic" (the quasi-static shape has no state to seed)'
        )
    elif run.initial_shape != "straight":
        raise ParameterError(
            f"run.initial_shape = {run.initial_shape!r} starts the dynamic shape mode: set "
            'model.shape_dynamics = "dynamic" (the quasi-static mode is always at its quasi-static shape)'
        )


def _parse_override(text: str) -> tuple[str, str, object]:
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise ParameterError(f"--set {text!r}: expected section.key=value, e.g. platelet.slip_length=0.5")
    dotted, raw = text.split("=", 1)
    section, key = dotted.strip().split(".", 1)
    try:
        value = tomllib.loads(f"value = {raw.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()  # a bare word such as ellipse is a string
    return section, key, value


def load_scene(path: str | Path, overrides: tuple[str, ...] = ()) -> Scene:
    """Read a TOML scene file, apply ``section.key=value`` overrides, validate."""
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"scene file {str(path)!r} is a directory; give a TOML file")
    if not path.is_file():
        raise ParameterError(f"scene file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as error:
        raise ParameterError(f"scene file {str(path)!r} is not UTF-8 text: {error}") from None
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"scene file {str(path)!r} is not valid TOML: {error}") from None
    for text in overrides:
        section, key, value = _parse_override(text)
        table = data.setdefault(section, {})
        if not isinstance(table, dict):
            raise ParameterError(f"--set {text!r}: [{section}] in the scene file is {table!r}, not a table")
        table[key] = value
    return scene_from_dict(data)


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return "inf" if math.isinf(value) else repr(value)
    return str(value)


def scene_to_toml(scene: Scene) -> str:
    """The fully resolved scene as TOML text (reads back to an equal Scene)."""
    lines = []
    for name, section in asdict(scene).items():
        if name == "physical" or (name == "flow" and scene.flow == Flow()):
            continue  # the default shear is left out: a shear scene's text is what it was before flows
        lines.append(f"[{name}]")
        for key, value in section.items():
            if name == "run" and section["peclet"] is None and key in BROWNIAN_RUN_KEYS:
                continue  # a deterministic run's text stays what it was before Brownian runs existed
            if (name, key) in OPTIONAL_KEYS and value == OPTIONAL_KEYS[(name, key)]:
                continue
            if value is not None:
                lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def scene_with_physical(scene: Scene, changes: dict) -> Scene:
    """A scene in physical units with some of its [physical] inputs replaced (``changes``: {key: text
    with units}) and everything they imply resolved again."""
    if scene.physical is None:
        raise ParameterError("the scene has no [physical] section to change")
    data = tomllib.loads(scene_to_toml(scene))
    platelet = {key: value for key, value in data["platelet"].items() if key not in (*PHYSICAL_KEYS, "rigidity")}
    if scene.physical.bending_rigidity_source.startswith("rigid:"):
        platelet["rigidity"] = "inf"
    data["platelet"] = platelet
    data["physical"] = {**scene.physical.inputs, **changes}
    return scene_from_dict(data)


def with_discretization(scene: Scene, discretization: Discretization) -> Scene:
    """The scene with an explicit discretisation (its tolerance kept, as a record of why)."""
    return replace(
        scene,
        numerics=replace(
            scene.numerics,
            resolution=discretization.resolution,
            joint_levels=discretization.joint_levels,
            nodes_per_panel=discretization.nodes_per_panel,
        ),
    )


def with_tolerance(scene: Scene, tolerance: float | None) -> Scene:
    """The scene with ``numerics.tolerance`` replaced (unchanged for None), checked."""
    if tolerance is None:
        return scene
    return replace(scene, numerics=replace(scene.numerics, tolerance=tolerance))


def scene_from_toml(text: str) -> Scene:
    return scene_from_dict(tomllib.loads(text))
