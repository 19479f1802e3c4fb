"""Physical units: a scene's ``[physical]`` section (strings with units, parsed by pint) converted to the
nondimensional numbers the solver sees (CONVENTIONS.md), and results converted back.

    [physical]
    length = "2 um"             # the flake's full lateral length 2a
    layers = 1                  # graphene layers n (shape "graphene"); or
    thickness = "1.2 nm"        #   the full thickness 2b of another body (shape "ellipse")
    slip_length = "60 nm"       # Navier slip length lambda
    viscosity = "1 mPa s"       # eta
    shear_rate = "1e4 1/s"      # gamma-dot
    bending_rigidity = "1.44 eV"  # optional: sigma_B, bending stiffness per unit depth (an energy);
                                # default for graphene: GRAPHENE_BENDING_RIGIDITY
    temperature = "298 K"       # optional: recorded (Brownian work)
    depth = "2 um"              # optional: the body's extent along the vorticity, for per-depth
                                # quantities; recorded

Conversion (paper Sec. II, Eq. 11-12): a = length / 2; b(n) = (n - 1) d_gg / 2 + xi for graphene
(d_gg = 3.35 Angstrom, xi = ``platelet.corner_radius_angstrom``), b = thickness / 2 otherwise;

    aspect_ratio = a / b,   slip_length = lambda / a,   rigidity = sigma_B / (gamma-dot eta a^3),

the last the paper's sigma-tilde (with sigma_B = B b^3 it is Eq. 12, sigma-tilde = B (b/a)^3 /
(gamma-dot eta): its Fig. 2 map, checked in the tests). Results come back as phi_c in degrees, the
period in seconds (period / gamma-dot) and n0(-1) in nanometres (n0(-1) a).

pint is imported only when a scene has a ``[physical]`` section.
"""

import math
from dataclasses import asdict, dataclass
from functools import cache

from dynplate.core.limits import DEFAULT_CORNER_RADIUS_ANGSTROM, INTERLAYER_DISTANCE_ANGSTROM
from dynplate.core.validation import ParameterError, check_integer

# Bending rigidity sigma_B of graphene per unit depth (an energy), by layers, with the source of each.
# The paper (Sec. II A) quotes 1-2 eV for one layer [its Refs. 6, 7] and 36 eV for two [38], and
# sigma_B ~ b^3 for n <= 10 [37]: three to ten layers scale the bilayer's value by (b(n) / b(2))^3.
GRAPHENE_BENDING_RIGIDITY = {
    1: (1.44, "1.44 eV: Wei, Wang, Kysar, Nano Lett. 13, 26 (2013) (single layer, DFT)"),
    2: (35.5, "35.5 eV: Lindahl et al., Nano Lett. 12, 3526 (2012) (bilayer, measured)"),
}
SCALED_LAYERS = 10
# What each key must measure (pint dimensionality) and how it is named in messages.
DIMENSIONS = {
    "length": ("[length]", "a length"),
    "thickness": ("[length]", "a length"),
    "slip_length": ("[length]", "a length"),
    "viscosity": ("[mass] / [length] / [time]", "a dynamic viscosity (Pa s)"),
    "shear_rate": ("1 / [time]", "a rate (1/s)"),
    "bending_rigidity": ("[mass] * [length] ** 2 / [time] ** 2", "an energy (bending stiffness per depth: eV, J)"),
    "temperature": ("[temperature]", "a temperature"),
    "depth": ("[length]", "a length"),
}
SI_UNITS = {
    "length": "m",
    "thickness": "m",
    "slip_length": "m",
    "viscosity": "Pa*s",
    "shear_rate": "1/s",
    "bending_rigidity": "J",
    "temperature": "K",
    "depth": "m",
}
REQUIRED = ("length", "slip_length", "viscosity", "shear_rate")
# The ranges (SI) a [physical] value may take: wide enough for any platelet in any liquid, narrow enough
# that every nondimensional number derived from them is a finite float.
RANGES = {
    "length": (1e-10, 1.0),
    "thickness": (1e-11, 1.0),
    "slip_length": (0.0, 1.0),
    "viscosity": (1e-7, 1e7),
    "shear_rate": (1e-8, 1e10),
    "bending_rigidity": (1e-30, 1e-3),
    "temperature": (1e-3, 1e5),
    "depth": (1e-10, 1.0),
}
ELECTRONVOLT = 1.602176634e-19  # J (exact, SI 2019)


@cache
def _registry():
    import pint

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)  # "25 degC" is 298.15 K


def parse_quantity(key: str, text: object) -> float:
    """The value of ``physical.<key>`` in SI units (``SI_UNITS``); ParameterError for a non-string,
    an unknown unit, the wrong dimension, or a value that is not finite and > 0 (a slip length may be
    0)."""
    name = f"physical.{key}"
    dimension, described = DIMENSIONS[key]
    if not isinstance(text, str):
        raise ParameterError(f"{name} = {text!r}: give a string with units, e.g. {_example(key)!r}")
    registry = _registry()
    try:  # pint raises several kinds of error (undefined unit, syntax, overflow) for bad text
        quantity = registry.Quantity(text)
        matches = bool(quantity.check(dimension))
        value = float(quantity.to(SI_UNITS[key]).magnitude) if matches else math.nan
    except Exception as error:
        raise ParameterError(
            f"{name} = {text!r}: not a quantity with known units ({error}); e.g. {_example(key)!r}"
        ) from None
    if not matches:
        raise ParameterError(
            f"{name} = {text!r} has dimension {quantity.dimensionality}; expected {described}, e.g. {_example(key)!r}"
        )
    if key == "slip_length" and value == 0.0:
        return value  # no slip
    low, high = RANGES[key]
    if not (math.isfinite(value) and value > 0.0 and low <= value <= high):
        raise ParameterError(
            f"{name} = {text!r} = {value:g} {SI_UNITS[key]}: must lie in [{low:g}, {high:g}] "
            f"{SI_UNITS[key]}" + (" (or be 0: no slip)" if key == "slip_length" else "")
        )
    return value


def _example(key: str) -> str:
    return {
        "length": "2 um",
        "thickness": "1.2 nm",
        "slip_length": "60 nm",
        "viscosity": "1 mPa s",
        "shear_rate": "1e4 1/s",
        "bending_rigidity": "1.44 eV",
        "temperature": "298 K",
        "depth": "2 um",
    }[key]


def graphene_bending_rigidity(layers: int, corner_radius_angstrom: float) -> tuple[float, str]:
    """sigma_B of n-layer graphene in J (per unit depth) and where the value comes from."""
    if layers in GRAPHENE_BENDING_RIGIDITY:
        value, source = GRAPHENE_BENDING_RIGIDITY[layers]
        return value * ELECTRONVOLT, source
    if layers > SCALED_LAYERS:
        raise ParameterError(
            f"physical.layers = {layers}: no default bending rigidity beyond "
            f"{SCALED_LAYERS} layers (sigma_B ~ b^3 holds for n <= {SCALED_LAYERS}); give "
            "physical.bending_rigidity"
        )
    ratio = _graphene_half_thickness(layers, corner_radius_angstrom) / _graphene_half_thickness(
        2, corner_radius_angstrom
    )
    value = GRAPHENE_BENDING_RIGIDITY[2][0] * ratio**3
    return value * ELECTRONVOLT, (
        f"{value:.4g} eV: the bilayer's 35.5 eV (Lindahl et al. 2012) scaled by (b(n) / b(2))^3 (paper Sec. II A)"
    )


def _graphene_half_thickness(layers: int, corner_radius_angstrom: float) -> float:
    """b(n) in metres."""
    return ((layers - 1) * INTERLAYER_DISTANCE_ANGSTROM / 2 + corner_radius_angstrom) * 1e-10


@dataclass(frozen=True)
class PhysicalScene:
    """A ``[physical]`` section resolved: the inputs as given and what they mean nondimensionally.

    half_length_m (a), half_thickness_m (b), shear_rate_per_s, viscosity_Pa_s, shear_stress_Pa
    (gamma-dot eta), bending_rigidity_J (sigma_B) and its source; aspect_ratio, slip_length (lambda /
    a), rigidity (sigma-tilde) are what the solver gets."""

    inputs: dict
    half_length_m: float
    half_thickness_m: float
    slip_length_m: float
    shear_rate_per_s: float
    viscosity_Pa_s: float
    shear_stress_Pa: float
    bending_rigidity_J: float
    bending_rigidity_source: str
    aspect_ratio: float
    slip_length: float
    rigidity: float
    temperature_K: float | None
    depth_m: float | None

    def record(self) -> dict:
        """The resolved section as plain JSON values (a rigid body's infinite rigidity left out)."""
        return {
            key: value
            for key, value in asdict(self).items()
            if value is not None and not (isinstance(value, float) and not math.isfinite(value))
        }

    def results(self, **values) -> dict:
        return physical_results(self.record(), **values)


def physical_results(
    record: dict,
    *,
    phi_c: float | None = None,
    period: float | None = None,
    deflection: float | None = None,
    peclet: float | None = None,
    intrinsic_viscosity: float | None = None,
    normal_stress_coefficient: float | None = None,
) -> dict:
    """The resolved section (``record``, :meth:`PhysicalScene.record`) with the results given in
    physical units: ``phi_c_deg``, ``period_s`` (period / gamma-dot), ``deflection_nm`` (n0(-1) a),
    ``rotary_diffusivity_per_s`` (D_r = gamma-dot / Pe), and per unit area fraction phi_a of platelets
    the suspension's viscosity increment ``viscosity_increment_Pa_s`` (eta [eta]: the suspension's
    viscosity is eta + phi_a times it) and first normal stress difference
    ``normal_stress_difference_Pa`` (eta gamma-dot times the coefficient)."""
    shear_rate, viscosity = record["shear_rate_per_s"], record["viscosity_Pa_s"]
    out = {
        "phi_c_deg": None if phi_c is None else math.degrees(phi_c),
        "period_s": None if period is None else period / shear_rate,
        "deflection_nm": None if deflection is None else deflection * record["half_length_m"] * 1e9,
        "rotary_diffusivity_per_s": None if peclet is None else shear_rate / peclet,
        "viscosity_increment_Pa_s": None if intrinsic_viscosity is None else viscosity * intrinsic_viscosity,
        "normal_stress_difference_Pa": (
            None if normal_stress_coefficient is None else viscosity * shear_rate * normal_stress_coefficient
        ),
    }
    return {**record, **{key: value for key, value in out.items() if value is not None}}


def resolve_physical(
    table: dict, shape: str, corner_radius_angstrom: float = DEFAULT_CORNER_RADIUS_ANGSTROM, *, rigid: bool = False
) -> PhysicalScene:
    """The ``[physical]`` table of a scene (raw TOML values) resolved for a body of ``shape``;
    ``rigid``: the scene makes the body rigid (``platelet.rigidity = "inf"``), so no bending rigidity
    is needed or reported."""
    valid = (*DIMENSIONS, "layers")
    unknown = sorted(set(table) - set(valid))
    if unknown:
        raise ParameterError(
            f"unknown key(s) {', '.join(f'physical.{k}' for k in unknown)}; valid keys in "
            f"[physical]: {', '.join(valid)}"
        )
    for key in REQUIRED:
        if key not in table:
            raise ParameterError(f"missing required key physical.{key} (e.g. {_example(key)!r})")
    values = {key: parse_quantity(key, text) for key, text in table.items() if key != "layers"}
    a = values["length"] / 2.0
    if shape == "graphene":
        if "thickness" in table:
            raise ParameterError(
                f"physical.thickness = {table['thickness']!r} with shape 'graphene': give "
                "physical.layers (the half-thickness is b(n) = (n - 1) d_gg / 2 + xi)"
            )
        layers = check_integer("physical.layers", table.get("layers", 1), minimum=1, maximum=100)
        b = _graphene_half_thickness(layers, corner_radius_angstrom)
    else:
        if "layers" in table:
            raise ParameterError(
                f"physical.layers = {table['layers']!r} applies to shape 'graphene'; give "
                f"physical.thickness for shape {shape!r}"
            )
        if "thickness" not in table:
            raise ParameterError(
                f"missing required key physical.thickness for shape {shape!r} (its full thickness 2b, e.g. '1.2 nm')"
            )
        layers, b = None, values["thickness"] / 2.0
    if rigid:
        rigidity_J, source = math.inf, "rigid: platelet.rigidity = inf"
    elif "bending_rigidity" in values:
        rigidity_J, source = values["bending_rigidity"], "given"
    elif shape == "graphene":
        rigidity_J, source = graphene_bending_rigidity(layers, corner_radius_angstrom)
    else:
        rigidity_J, source = math.inf, f"none given for shape {shape!r}: rigid"
    stress = values["shear_rate"] * values["viscosity"]
    return PhysicalScene(
        inputs=dict(table),
        half_length_m=a,
        half_thickness_m=b,
        slip_length_m=values["slip_length"],
        shear_rate_per_s=values["shear_rate"],
        viscosity_Pa_s=values["viscosity"],
        shear_stress_Pa=stress,
        bending_rigidity_J=rigidity_J,
        bending_rigidity_source=source,
        aspect_ratio=a / b,
        slip_length=values["slip_length"] / a,
        rigidity=rigidity_J / (stress * a**3),
        temperature_K=values.get("temperature"),
        depth_m=values.get("depth"),
    )
