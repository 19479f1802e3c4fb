"""Seeds of the dynamic shape mode: the free-beam modes (kept free of JAX so that scenes validate
before any heavy import).

A free-free Euler-Bernoulli beam on s in [-L, L] (w'' = w''' = 0 at both ends) has, besides the rigid
translation and rotation, the bending modes w_k with w'''' = (kappa_k / L)^4 w:

- C modes (symmetric deflection, the "C" shape), w(x) = cos(kappa x) / cos(kappa) + cosh(kappa x) / cosh(kappa),
  tan kappa + tanh kappa = 0: kappa = 2.3650, 5.4978, ...;
- S modes (antisymmetric deflection, the "S" shape), w(x) = sin(kappa x) / sin(kappa) + sinh(kappa x) / sinh(kappa),
  tan kappa - tanh kappa = 0: kappa = 3.9266, 7.0686, ...

with x = s / L. They are orthogonal to each other and to the rigid motions (1 and x), so the projection
of a deflection on them ignores where the body is and how it is turned. A seed "C1" of amplitude A is the
shape whose deflection is A w_C1 / max |w_C1| (A in units of the half-length a).
"""

import math
import re

import numpy as np

from dynplate.core.validation import ParameterError

DEFAULT_SHAPE_MODES = 24
SHAPE_MODES_RANGE = (8, 64)
MAX_MODE_NUMBER = 8
_MODE = re.compile(r"^([CS])([1-9][0-9]*)$")


def check_perturbation_mode(name: str, mode: object) -> str:
    """``mode`` if it names a free-beam mode C1 ... C8, S1 ... S8; else a ParameterError."""
    match = _MODE.match(mode) if isinstance(mode, str) else None
    if match is None or int(match.group(2)) > MAX_MODE_NUMBER:
        raise ParameterError(
            f"{name} = {mode!r} is not a free-beam mode: give C1 ... C{MAX_MODE_NUMBER} (symmetric "
            f"deflection) or S1 ... S{MAX_MODE_NUMBER} (antisymmetric)"
        )
    return mode


def mode_names(count: int = 2) -> tuple[str, ...]:
    """C1, S1, C2, S2, ... (``count`` of each), in the order of their wavenumbers."""
    return tuple(f"{kind}{k}" for k in range(1, count + 1) for kind in "CS")


def mode_wavenumber(mode: str) -> float:
    """kappa of a free-beam mode (its root, by bisection on the bracket ((j - 1/4) pi, (j + 1/4) pi)
    where C_j and S_j lie near (j - 1/4) pi and (j + 1/4) pi)."""
    kind, number = _MODE.match(check_perturbation_mode("mode", mode)).groups()
    j = int(number)
    if kind == "C":
        centre, function = (j - 0.25) * math.pi, lambda k: math.tan(k) + math.tanh(k)
    else:
        centre, function = (j + 0.25) * math.pi, lambda k: math.tan(k) - math.tanh(k)
    low, high = centre - 0.2, centre + 0.2
    for _ in range(200):
        middle = 0.5 * (low + high)
        if (function(low) < 0) == (function(middle) < 0):
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def mode_shape(mode: str, x, derivative: bool = False):
    """w(x) of a free-beam mode on x = s / L in [-1, 1] (numpy), normalised to max |w| = 1, or its
    derivative dw/dx of that normalised shape."""
    kappa = mode_wavenumber(mode)
    x = np.asarray(x, dtype=float)
    grid = np.linspace(-1.0, 1.0, 2001)

    def w(points, d):
        k = kappa
        if mode[0] == "C":
            return (
                np.cos(k * points) / np.cos(k) + np.cosh(k * points) / np.cosh(k)
                if not d
                else k * (-np.sin(k * points) / np.cos(k) + np.sinh(k * points) / np.cosh(k))
            )
        return (
            np.sin(k * points) / np.sin(k) + np.sinh(k * points) / np.sinh(k)
            if not d
            else k * (np.cos(k * points) / np.sin(k) + np.cosh(k * points) / np.sinh(k))
        )

    return w(x, derivative) / np.max(np.abs(w(grid, False)))
