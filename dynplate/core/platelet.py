"""What is simulated: the platelet's physical parameters and the discretisation, validated on construction.

Nondimensional (CONVENTIONS.md): lengths by the half-length a, so ``slip_length`` is lambda/a and the
half-thickness is b/a = 1/aspect_ratio. Light: nothing here imports JAX until it computes, so bad input
is rejected at once.
"""

from dataclasses import dataclass
from typing import cast

from dynplate.core.limits import (
    CORNER_RADIUS_RANGE_ANGSTROM,
    DEFAULT_CORNER_RADIUS_ANGSTROM,
    DEFAULT_JOINT_LEVELS,
    DEFAULT_NODES_PER_PANEL,
    DEFAULT_RESOLUTION,
    JOINT_LEVELS_RANGE,
    MAXIMUM_ASPECT_RATIO,
    MAXIMUM_LAYERS,
    NODES_PER_PANEL_RANGE,
    RESOLUTION_RANGE,
    SHAPES,
)
from dynplate.core.validation import ParameterError, check_choice, check_integer, check_real


@dataclass(frozen=True)
class Platelet:
    """A rigid platelet's shape and surface slip.

    Parameters
    ----------
    shape : "graphene", "ellipse" or "circle".
    aspect_ratio : a/b in (1, 1e4]; for the ellipse the axis ratio r (semi-axes 1 and 1/r); must be 1
        (or None) for the circle.
    layers : graphene layers n in [1, 100] (graphene only).
    slip_length : lambda/a >= 0 (Navier slip, paper Eq. 3).
    corner_radius_angstrom : graphene corner radius xi in Angstrom (default 2.5).
    """

    shape: str = "graphene"
    aspect_ratio: float | None = 10.0
    layers: int = 1
    slip_length: float = 0.0
    corner_radius_angstrom: float = DEFAULT_CORNER_RADIUS_ANGSTROM

    def __post_init__(self) -> None:
        shape = check_choice("shape", self.shape, SHAPES)
        if shape == "circle":
            if self.aspect_ratio is not None and check_real("aspect_ratio", self.aspect_ratio) != 1.0:
                raise ParameterError(
                    f"aspect_ratio = {self.aspect_ratio:g} for shape 'circle'; it must be 1 or omitted"
                )
            object.__setattr__(self, "aspect_ratio", 1.0)
        else:
            if self.aspect_ratio is None:
                raise ParameterError(
                    f"aspect_ratio is required for shape {shape!r}: a number in (1, {MAXIMUM_ASPECT_RATIO:g}]"
                )
            value = check_real(
                "aspect_ratio", self.aspect_ratio, minimum=1.0, minimum_inclusive=False, maximum=MAXIMUM_ASPECT_RATIO
            )
            object.__setattr__(self, "aspect_ratio", value)
        layers = check_integer("layers", self.layers, minimum=1, maximum=MAXIMUM_LAYERS)
        if shape != "graphene" and layers != 1:
            raise ParameterError(f"layers = {layers} applies to shape 'graphene' only; use 1 for {shape!r}")
        object.__setattr__(self, "layers", layers)
        object.__setattr__(self, "slip_length", check_real("slip_length", self.slip_length, minimum=0.0))
        low, high = CORNER_RADIUS_RANGE_ANGSTROM
        object.__setattr__(
            self,
            "corner_radius_angstrom",
            check_real("corner_radius_angstrom", self.corner_radius_angstrom, minimum=low, maximum=high),
        )

    @property
    def ratio(self) -> float:
        """a/b, always a number once constructed (1 for the circle)."""
        return cast(float, self.aspect_ratio)

    @property
    def half_thickness(self) -> float:
        """b/a."""
        return 1.0 / self.ratio

    @property
    def has_slip(self) -> bool:
        return self.slip_length > 0.0


@dataclass(frozen=True)
class Discretization:
    """Boundary discretisation.

    resolution : panels on each half of each flat face (graphene) or per quadrant (ellipse, circle),
        graded toward the edges; every panel shrinks like 1/resolution.
    nodes_per_panel : Gauss-Legendre nodes per panel.
    joint_levels : dyadic refinements, toward each joint of a graphene profile where the curvature
        jumps (face to corner arc), of the panels that meet there. The slip traction is not smooth at
        a joint, so the error falls like 4^-joint_levels (and like resolution^-2), see docs/theory/method.md.
    """

    resolution: int = DEFAULT_RESOLUTION
    nodes_per_panel: int = DEFAULT_NODES_PER_PANEL
    joint_levels: int = DEFAULT_JOINT_LEVELS

    def __post_init__(self) -> None:
        for name, (low, high) in (
            ("resolution", RESOLUTION_RANGE),
            ("nodes_per_panel", NODES_PER_PANEL_RANGE),
            ("joint_levels", JOINT_LEVELS_RANGE),
        ):
            object.__setattr__(self, name, check_integer(name, getattr(self, name), minimum=low, maximum=high))


def require_float64() -> None:
    """Raise unless JAX runs in float64: dynplate's accuracy claims assume it."""
    import jax

    if not jax.config.read("jax_enable_x64"):
        raise RuntimeError(
            "dynplate needs float64: call dynplate.enable_float64() (or set JAX_ENABLE_X64=1) before computing"
        )


def enable_float64() -> None:
    """Switch JAX to float64 (``jax_enable_x64``); call once before using dynplate. Called before JAX's
    first computation, it also sets XLA's CPU compiler to its faster-compiling emitters
    (:mod:`dynplate.runtime.xla_flags`)."""
    import jax

    from dynplate.runtime.xla_flags import use_fast_cpu_compiler

    use_fast_cpu_compiler()
    jax.config.update("jax_enable_x64", True)
