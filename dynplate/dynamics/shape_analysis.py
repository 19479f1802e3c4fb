"""What a dynamic-shape run file says (``analyze``): the outcome, the period, the free-beam mode
amplitudes and their fitted exponential rates, the power-balance health figure, the largest deflection
and when it occurred. Numpy only."""

import json
import math

import numpy as np

from dynplate.core.perturbation import mode_names
from dynplate.coupled.shape_observation import mode_amplitudes
from dynplate.io.shape_file import ShapeRun
from dynplate.numerics.legendre import gauss_legendre

ANALYSED_MODES = mode_names(2)  # C1, S1, C2, S2
FIT_FLOOR = 1e-12  # amplitudes below this (in a) are rounding, left out of the fits


def growth_rate(t: np.ndarray, amplitude: np.ndarray) -> float | None:
    """The least-squares exponential rate of |amplitude|(t) (positive: growth) over the run's second
    half (where a seed's faster modes have died out and the slowest one of its kind is left), from the
    saved states whose amplitude is above FIT_FLOOR; None with fewer than three."""
    usable = (np.abs(amplitude) > FIT_FLOOR) & (t >= 0.5 * t[-1])
    if np.count_nonzero(usable) < 3:
        return None
    return float(np.polyfit(t[usable], np.log(np.abs(amplitude[usable])), 1)[0])


def shape_amplitudes(run: ShapeRun) -> dict[str, np.ndarray]:
    x = np.asarray(gauss_legendre(run["s"].size)[0])
    return mode_amplitudes(x, run["s_weights"], run["centreline"], ANALYSED_MODES)


def shape_summary(run: ShapeRun) -> dict:
    t = run["t"]
    amplitudes = shape_amplitudes(run)
    tips = np.abs(run["deflection"]) if t.size else np.zeros((0, 2))
    largest = int(np.argmax(tips.max(axis=1))) if t.size else None
    attributes = run.attributes
    period = attributes.get("period")
    return {
        "outcome": run.outcome,
        "message": attributes.get("message"),
        "shape_dynamics": "dynamic",
        "saved": int(t.size),
        "t_final": float(t[-1]) if t.size else None,
        "revolutions": attributes.get("revolutions"),
        "period": None if period is None or not math.isfinite(period) else float(period),
        "half_turn_times": json.loads(attributes.get("half_turn_times", "[]")),
        "perturbation_mode": attributes.get("perturbation_mode"),
        "perturbation_amplitude": attributes.get("perturbation_amplitude"),
        "mode_growth_rates": {name: growth_rate(t, values) for name, values in amplitudes.items()},
        "mode_amplitudes_final": {name: float(values[-1]) for name, values in amplitudes.items()} if t.size else {},
        "max_power_residual": float(np.max(run["power_residual"])) if t.size else None,
        "max_deflection": float(tips[largest].max()) if largest is not None else None,
        "max_deflection_time": float(t[largest]) if largest is not None else None,
        "deflection_final": float(run["deflection"][-1, 0]) if t.size else None,
        "phi_final": float(run["phi"][-1]) if t.size else None,
        "steps": attributes.get("steps"),
        "rejected_steps": attributes.get("rejected_steps"),
        "wall_time_s": attributes.get("wall_time_s"),
    }
