"""Parameter checks that run before any computation.

Every check raises :class:`ParameterError` (a ``ValueError``) whose message names the parameter, the
value received and the allowed range, so that a user can fix the input without reading the code.
"""

import math
from collections.abc import Iterable
from pathlib import Path


class ParameterError(ValueError):
    """A parameter is outside its allowed range or of the wrong type."""


def _finite_number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    value = float(value)
    if math.isnan(value):
        raise ParameterError(f"{name} is NaN; it must be a finite number")
    return value


def check_real(
    name: str,
    value: object,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    minimum_inclusive: bool = True,
    allow_inf: bool = False,
) -> float:
    """Return ``value`` as a float after checking it lies in the given range.

    Raises
    ------
    ParameterError
        If ``value`` is not a real number, is NaN, is infinite (unless ``allow_inf``) or lies outside
        ``[minimum, maximum]`` (``(minimum, maximum]`` when ``minimum_inclusive`` is False).
    """
    number = _finite_number(name, value)
    low = "-inf" if minimum is None else f"{minimum:g}"
    high = "inf" if maximum is None else f"{maximum:g}"
    bracket = "[" if minimum_inclusive else "("
    allowed = f"{bracket}{low}, {high}]"
    if math.isinf(number) and not allow_inf:
        raise ParameterError(f"{name} = {number} is not finite; allowed range {allowed}")
    too_low = minimum is not None and (number < minimum or (not minimum_inclusive and number == minimum))
    too_high = maximum is not None and number > maximum
    if too_low or too_high:
        raise ParameterError(f"{name} = {number:g} is outside the allowed range {allowed}")
    return number


def check_integer(name: str, value: object, *, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int after checking it is an integer in ``[minimum, maximum]``.

    A float with an integral value (``3.0``) is accepted; ``2.5``, ``True`` or ``"3"`` are not.
    """
    high = "inf" if maximum is None else str(maximum)
    allowed = f"integers in [{minimum}, {high}]"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be an integer, got {value!r}; allowed: {allowed}")
    if isinstance(value, float) and (math.isnan(value) or not value.is_integer()):
        raise ParameterError(f"{name} = {value!r} is not an integer; allowed: {allowed}")
    number = int(value)
    if number < minimum or (maximum is not None and number > maximum):
        raise ParameterError(f"{name} = {number} is outside the allowed range: {allowed}")
    return number


def check_period_options(points: object, tolerance: object) -> tuple[int, float]:
    """The initial number of angles (even, in PERIOD_POINTS_RANGE) and the relative tolerance of a
    quasi-static period (in TOLERANCE_RANGE)."""
    from dynplate.core.limits import PERIOD_POINTS_RANGE

    points = check_integer("points", points, minimum=PERIOD_POINTS_RANGE[0], maximum=PERIOD_POINTS_RANGE[1])
    if points % 2:
        raise ParameterError(f"points = {points} must be even (the error estimate uses every other one)")
    return points, check_tolerance("tolerance", tolerance)


def check_tolerance(name: str, value: object) -> float:
    """A requested accuracy, in TOLERANCE_RANGE."""
    from dynplate.core.limits import TOLERANCE_RANGE

    return check_real(name, value, minimum=TOLERANCE_RANGE[0], maximum=TOLERANCE_RANGE[1])


def check_choice(name: str, value: object, choices: Iterable[str]) -> str:
    """Return ``value`` after checking it is one of ``choices``."""
    options = tuple(choices)
    if value not in options:
        raise ParameterError(f"{name} = {value!r} is not one of {', '.join(map(repr, options))}")
    return str(value)


class ComputationError(RuntimeError):
    """A computation that was started could not produce its result (no quasi-static shape at the
    start of a run, a solver that did not converge where a result is required). The CLI exits 1 on it,
    not 2: the input was valid."""


FIGURE_SUFFIXES = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")


def check_figure_path(name: str, path: str | Path) -> Path:
    """``path`` if matplotlib can write its suffix (FIGURE_SUFFIXES), else a ParameterError naming
    ``name``: checked before any work."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FIGURE_SUFFIXES:
        raise ParameterError(
            f"{name} {str(path)!r}: the figure's suffix must be one of {', '.join('.' + s for s in FIGURE_SUFFIXES)}"
        )
    return Path(path)
