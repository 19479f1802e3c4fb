"""The accuracy a user asks for: the cheapest discretisation whose headline result meets a tolerance.

A ladder is a list of discretisations (rungs), each several times more accurate than the one before,
with the error it was measured to have (``examples/accuracy_calibration.py``: against a much finer
discretisation, at a few aspect ratios a/b and interpolated in log a/b between them). :func:`refine`
starts at the first rung whose calibrated error meets the tolerance T, evaluates it and the next rung, and takes the
difference of the two as the error estimate of the finer one (a-posteriori: with each rung at least
twice as accurate as the one before, |v_{k+1} - v_k| bounds the error of v_{k+1}); while the estimate
exceeds T it climbs one more rung. The result, its ``error_estimate``, the rung it came from and every
rung evaluated are reported, and ``converged`` is false (with the reason) when the ladder ends first.

Tolerances are relative to the headline value, except for Omega, which vanishes at an aligned state:
its tolerance is absolute, in units of the shear rate (the scale of Omega, -1/2 for a circle).
"""

import math
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from dynplate.core.platelet import Discretization

Result = TypeVar("Result")


@dataclass(frozen=True)
class Rung:
    """One discretisation of a ladder and its calibrated errors, by quantity (omega: absolute;
    critical_slip, equilibrium, period: relative), one per calibration aspect ratio of the ladder."""

    discretization: Discretization
    expected_error: Mapping[str, tuple[float, ...]]


@dataclass(frozen=True)
class Ladder:
    """Rungs from coarse to fine, calibrated at ``aspect_ratios`` (a/b)."""

    rungs: tuple[Rung, ...]
    aspect_ratios: tuple[float, ...]

    def expected_error(self, index: int, quantity: str, aspect_ratio: float) -> float:
        """Calibrated error of rung ``index``, interpolated linearly in log a/b between the
        calibration aspect ratios (the end values outside them)."""
        import numpy as np  # here, not at import: the command line loads this module before parsing

        errors = self.rungs[index].expected_error[quantity]
        if len(errors) == 1:
            return errors[0]
        logs = np.log(self.aspect_ratios)
        return float(np.exp(np.interp(math.log(aspect_ratio), logs, np.log(errors))))


def _rung(resolution: int, joint_levels: int, nodes_per_panel: int = 16, **errors) -> Rung:
    return Rung(
        Discretization(resolution, nodes_per_panel, joint_levels),
        {k: (v,) if isinstance(v, float) else tuple(v) for k, v in errors.items()},
    )


# Rigid platelets, measured at a/b = 10, 30, 100, 1000 against resolution 24 / joint_levels 11
# (a/b = 20 and 300 are held out for the tests): Omega(0) with slip lambda = b, absolute; lambda_c,
# relative (also used for the rigid phi_c, which follows from the same Omega(0)). The a/b = 1000 floor
# of lambda_c, ~1.2e-10, is the reference's own.
RIGID_LADDER = Ladder(
    (
        _rung(3, 1, omega=(2.7e-8, 8.7e-9, 2.3e-9, 1.5e-10), critical_slip=(1.0e-6, 1.6e-6, 2.6e-6, 5.1e-6)),
        _rung(4, 2, omega=(2.4e-9, 1.4e-9, 3.6e-10, 2.2e-11), critical_slip=(9.0e-8, 2.7e-7, 4.1e-7, 7.6e-7)),
        _rung(6, 3, omega=(2.5e-10, 1.1e-10, 5.0e-11, 2.9e-12), critical_slip=(9.4e-9, 2.0e-8, 5.6e-8, 1.0e-7)),
        _rung(6, 4, omega=(6.4e-11, 2.7e-11, 1.3e-11, 7.4e-13), critical_slip=(2.4e-9, 5.1e-9, 1.4e-8, 2.6e-8)),
        _rung(8, 5, omega=(8.8e-12, 4.8e-12, 1.1e-12, 1.2e-13), critical_slip=(3.3e-10, 8.8e-10, 1.3e-9, 4.4e-9)),
        _rung(10, 6, omega=(1.4e-12, 6.3e-13, 2.1e-13, 1.3e-14), critical_slip=(5.3e-11, 1.2e-10, 2.4e-10, 4.9e-10)),
        _rung(12, 7, omega=(2.9e-13, 1.0e-13, 2.9e-14, 4.7e-15), critical_slip=(1.1e-11, 1.8e-11, 3.3e-11, 1.9e-10)),
        _rung(14, 8, omega=(5.3e-14, 2.1e-14, 5.4e-15, 3.9e-15), critical_slip=(2.0e-12, 3.8e-12, 6.1e-12, 1.3e-10)),
        _rung(16, 9, omega=(1.3e-14, 3.8e-15, 6.7e-16, 3.0e-15), critical_slip=(5.0e-13, 6.7e-13, 3.5e-13, 1.2e-10)),
    ),
    aspect_ratios=(10.0, 30.0, 100.0, 1000.0),
)

# Flexible platelets (the beam grid follows the surface panels), measured at a/b = 10 against
# resolution 14 / 8 nodes per panel / joint_levels 8 (examples/accuracy_calibration.py --flexible):
# the paper case at rigidity 1 and 0.1 (equilibrium: the largest of the relative errors of phi_c and
# n0(-1)) and the tumbling platelet without slip at phi = 0.3 (Omega relative, used for the period and,
# as an upper bound with |Omega| < 1, for Omega absolute). Each rung is 6-10 times more accurate than
# the one before. 8-node panels: per coupled map they cost 2-4 times less than 16-node panels of the
# same accuracy (the flexible error comes from the panel size, not the order: e.g. 544 nodes of 8
# give n0(-1) to 1.5e-7 at 45-60 ms a map, 640 of 16 to 4.3e-7 at 137 ms).
FLEXIBLE_LADDER = Ladder(
    (
        _rung(2, 0, 8, omega=4.7e-5, equilibrium=4.5e-4, critical_slip=4.5e-4, period=4.7e-5),
        _rung(3, 1, 8, omega=4.2e-6, equilibrium=6.5e-5, critical_slip=6.5e-5, period=4.2e-6),
        _rung(4, 2, 8, omega=4.8e-7, equilibrium=5.7e-6, critical_slip=5.7e-6, period=4.8e-7),
        _rung(6, 3, 8, omega=4.2e-8, equilibrium=6.0e-7, critical_slip=6.0e-7, period=4.2e-8),
        _rung(6, 4, 8, omega=1.0e-8, equilibrium=1.5e-7, critical_slip=1.5e-7, period=1.0e-8),
        _rung(8, 5, 8, omega=1.3e-9, equilibrium=2.1e-8, critical_slip=2.1e-8, period=1.3e-9),
        _rung(10, 6, 8, omega=2.0e-10, equilibrium=3.3e-9, critical_slip=3.3e-9, period=2.0e-10),
        _rung(12, 7, 8, omega=3.1e-11, equilibrium=5.7e-10, critical_slip=5.7e-10, period=3.1e-11),
    ),
    aspect_ratios=(10.0,),
)


def discretization_fields(discretization: Discretization) -> dict:
    """``resolution``, ``nodes_per_panel`` and ``joint_levels`` of a record."""
    return {
        "resolution": discretization.resolution,
        "nodes_per_panel": discretization.nodes_per_panel,
        "joint_levels": discretization.joint_levels,
    }


def fixed_record(discretization: Discretization, explicit: bool) -> dict:
    """The accuracy fields of a result computed on a given discretisation (no tolerance applied)."""
    return {
        "error_estimate": None,
        "discretization_choice": "explicit" if explicit else "default",
        **discretization_fields(discretization),
    }


@dataclass(frozen=True)
class Refinement(Generic[Result]):
    """The outcome of :func:`refine`.

    result : the evaluation at the finest rung reached.
    discretization : that rung's discretisation.
    error_estimate : estimated error of the headline values there (relative, or absolute for Omega);
        None when fewer than two rungs could be evaluated.
    converged : the estimate met the tolerance;  message : why not, otherwise.
    rungs : every rung evaluated: its discretisation, headline values and wall time.
    """

    result: Result
    discretization: Discretization
    error_estimate: float | None
    converged: bool
    message: str
    rungs: tuple[dict, ...]

    def record(self) -> dict:
        """JSON-ready summary: the chosen discretisation, the estimate and the rungs tried."""
        return {
            "error_estimate": self.error_estimate,
            "discretization_choice": "tolerance",
            **discretization_fields(self.discretization),
            "rungs": list(self.rungs),
            "tolerance_met": self.converged,
            "tolerance_message": self.message,
        }


def starting_rung(ladder: Ladder, quantity: str, tolerance: float, aspect_ratio: float) -> int:
    """Index of the first rung whose calibrated error of ``quantity`` at ``aspect_ratio`` is at most
    ``tolerance`` (the last but one when none is)."""
    for index in range(len(ladder.rungs) - 1):
        if ladder.expected_error(index, quantity, aspect_ratio) <= tolerance:
            return index
    return len(ladder.rungs) - 2


def _difference(finer: Sequence[float], coarser: Sequence[float], relative: bool) -> float:
    errors = [abs(f - c) / (abs(f) if relative and f != 0.0 else 1.0) for f, c in zip(finer, coarser)]
    return max(errors)


def refine(
    evaluate: Callable[[Any], Result],
    headline: Callable[[Result], Sequence[float] | None],
    ladder: Ladder,
    quantity: str,
    tolerance: float,
    aspect_ratio: float,
    *,
    relative: bool = True,
    start: int | None = None,
    prepare: Callable[[Discretization], Any] | None = None,
) -> Refinement[Result]:
    """Climb ``ladder`` from the calibrated start until the headline values of two successive rungs
    differ by at most ``tolerance``.

    ``evaluate`` computes the result at a discretisation; ``headline`` extracts the values the
    tolerance applies to, or None when the result has none (not converged): the refinement then stops
    with ``converged`` False and the result's own reason is left in it.

    ``prepare`` (optional) is the part of an evaluation that needs the discretisation alone (assembling
    a body); ``evaluate`` then receives its result instead of the discretisation. The second rung, which
    every refinement evaluates, is prepared in a background thread while the first is prepared and
    evaluated: its programs load and its operators assemble on the second core (a rung's wall time
    counts what is left to wait for). Later rungs, needed only when an estimate fails, are prepared
    in turn.
    """
    index = starting_rung(ladder, quantity, tolerance, aspect_ratio) if start is None else start
    climb = ladder.rungs[index:]
    rungs: list[dict] = []
    previous: Sequence[float] | None = None
    estimate: float | None = None
    result = None
    with ThreadPoolExecutor(max_workers=1) as background:
        ahead: Future | None = None
        for position, rung in enumerate(climb):
            began = time.perf_counter()
            d = rung.discretization
            if prepare is None:
                argument = d
            else:
                if previous is None and position + 1 < len(climb):
                    ahead, waiting = background.submit(prepare, climb[position + 1].discretization), ahead
                else:
                    ahead, waiting = None, ahead
                argument = prepare(d) if waiting is None else waiting.result()
            result = evaluate(argument)
            values = headline(result)
            rungs.append(
                {
                    **discretization_fields(d),
                    "values": None if values is None else list(values),
                    "wall_time_s": time.perf_counter() - began,
                }
            )
            if values is None or not all(math.isfinite(v) for v in values):
                return Refinement(
                    result,
                    d,
                    estimate,
                    False,
                    f"no result at resolution {d.resolution}, joint_levels {d.joint_levels}",
                    tuple(rungs),
                )
            if previous is not None:
                estimate = _difference(values, previous, relative)
                if estimate <= tolerance:
                    return Refinement(result, d, estimate, True, "tolerance met", tuple(rungs))
            previous = values
    return Refinement(
        result,
        ladder.rungs[-1].discretization,
        estimate,
        False,
        f"tolerance {tolerance:g} not met by the finest rung (estimate {estimate:.2g}): the "
        "discretisation error floor, or a tolerance below what float64 allows here",
        tuple(rungs),
    )
