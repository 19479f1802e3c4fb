"""What a dynamic-shape run file says (``analyze``): the outcome, the period, the free-beam mode
amplitudes and their fitted exponential rates, the power-balance health figure, the largest deflection
and when it occurred, the C1 mode's growth in each compressional passage, and the dilute suspension's
[eta] and N1 coefficient from the recorded stresslet (at rest, or time-averaged over whole
revolutions). Numpy and scipy only."""

import json
import math

import numpy as np
from scipy.interpolate import CubicSpline

from dynplate.core.flow import Flow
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


def compression_passages(run: ShapeRun, amplitudes: dict[str, np.ndarray]) -> list[dict]:
    """The saved states' runs in which the flow compresses the platelet along its length (the axial
    strain rate t . E . t < 0 at its orientation phi, t = (cos phi, sin phi): in the shear the quarter
    -pi/2 < phi < 0 mod pi), each with its start and end times, the C1 amplitude (in a) at entry, its
    largest and at exit, ``growth`` = largest / entry, the largest tip deflection and whether the
    passage ended before the run did."""
    flow = json.loads(run.attributes.get("flow", '{"type": "shear", "rate": 1.0}'))
    gradient = Flow(flow["type"], flow["rate"]).gradient()
    strain = 0.5 * (gradient + gradient.T)
    phi = run["phi"]
    tangent = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    compressed = np.einsum("ti,ij,tj->t", tangent, strain, tangent) < 0.0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], compressed.astype(int), [0]])))
    c1, tips = np.abs(amplitudes["C1"]), np.abs(run["deflection"]).max(axis=1)
    passages = []
    for start, stop in zip(edges[::2], edges[1::2]):
        entry = c1[start]
        passages.append(
            {
                "t_start": float(run["t"][start]),
                "t_end": float(run["t"][stop - 1]),
                "c1_entry": float(entry),
                "c1_max": float(c1[start:stop].max()),
                "c1_exit": float(c1[stop - 1]),
                "growth": float(c1[start:stop].max() / entry) if entry > FIT_FLOOR else None,
                "max_deflection": float(tips[start:stop].max()),
                "complete": bool(stop < phi.size and start > 0),
            }
        )
    return passages


def time_average(t: np.ndarray, values: np.ndarray, start: float, end: float) -> tuple[np.ndarray, float]:
    """The mean of ``values`` (T, ...) over [start, end] from the not-a-knot cubic spline through the
    saved states, and an error estimate: its difference from the same mean through every other state
    (the spline's error falls like h^4, so this bounds the finer one's generously)."""
    if end <= start:
        raise ValueError(f"time_average: empty window [{start:g}, {end:g}]")
    mean = CubicSpline(t, values, axis=0).integrate(start, end) / (end - start)
    coarse = CubicSpline(t[::2], values[::2], axis=0).integrate(start, end) / (end - start)
    return mean, float(np.max(np.abs(mean - coarse)))


def shape_rheology(run: ShapeRun) -> dict:
    """[eta] = <S_xy> / A_p and the first normal stress coefficient <S_xx - S_yy> / A_p per area fraction
    (:mod:`dynplate.suspension.rheology`), A_p the body's area: at the final state of a run at rest, else
    averaged over the whole revolutions after the first (the seed's transient; the one revolution of a
    run that has only one), between the turn levels the period counts."""
    t, stresslet = run["t"], run["stresslet"]
    area = float(run.attributes["particle_area"])
    coefficients = np.stack([stresslet[:, 1], stresslet[:, 0] - stresslet[:, 2]], axis=1) / area
    levels = json.loads(run.attributes.get("turn_levels", "[]"))
    turns = (len(levels) - 1) // 2
    if run.outcome == "aligned":
        mean, error, window, motion = coefficients[-1], 0.0, [float(t[-1])] * 2, "at rest (the final state)"
    elif turns >= 1 and t.size >= 8:
        used = turns - 1 if turns >= 2 else 1
        window = [float(levels[-1 - 2 * used]), float(levels[-1])]
        mean, error = time_average(t, coefficients, *window)
        motion = f"time average over the last {used} revolution{'s' if used > 1 else ''}"
    else:
        return {"rheology_motion": "neither at rest nor one whole revolution: no average"}
    return {
        "intrinsic_viscosity": float(mean[0]),
        "normal_stress_coefficient": float(mean[1]),
        "rheology_error_estimate": error,
        "rheology_window": window,
        "rheology_motion": motion,
        "particle_area": area,
    }


def _finite(value) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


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
        "period": _finite(period),
        "period_error_estimate": _finite(attributes.get("period_error_estimate")),
        "half_turn_times": json.loads(attributes.get("half_turn_times", "[]")),
        "perturbation_mode": attributes.get("perturbation_mode"),
        "initial_shape": attributes.get("initial_shape", "straight"),
        "perturbation_amplitude": attributes.get("perturbation_amplitude"),
        "mode_growth_rates": {name: growth_rate(t, values) for name, values in amplitudes.items()},
        "mode_amplitudes_final": {name: float(values[-1]) for name, values in amplitudes.items()} if t.size else {},
        "compression_passages": compression_passages(run, amplitudes) if t.size else [],
        "max_power_residual": float(np.max(run["power_residual"])) if t.size else None,
        "max_deflection": float(tips[largest].max()) if largest is not None else None,
        "max_deflection_time": float(t[largest]) if largest is not None else None,
        "deflection_final": float(run["deflection"][-1, 0]) if t.size else None,
        "phi_final": float(run["phi"][-1]) if t.size else None,
        "steps": attributes.get("steps"),
        "rejected_steps": attributes.get("rejected_steps"),
        "wall_time_s": attributes.get("wall_time_s"),
        **(shape_rheology(run) if t.size else {}),
    }
