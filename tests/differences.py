"""Central differences refined until they settle: what the exact sensitivities are checked against."""

import numpy as np


def settled_difference(function, x: float, first_step: float = 1e-2, settle: float = 1e-7):
    """Central differences (f(x + h) - f(x - h)) / 2h with h = first_step |x| / 10^k, k = 0, 1, ...,
    until two in a row agree to ``settle`` (relative; every component of an f with several): the
    truncation error (~h^2) has fallen below it and rounding (~eps / h) has not yet risen above it."""
    previous = None
    for k in range(6):
        h = first_step * abs(x) / 10**k
        estimate = (function(x + h) - function(x - h)) / (2 * h)
        if previous is not None and np.all(np.abs(estimate - previous) <= settle * np.abs(estimate)):
            return estimate
        previous = estimate
    raise AssertionError(f"the finite differences did not settle: last {previous}")


def relative(a: float, b: float) -> float:
    return abs(a - b) / abs(b)
