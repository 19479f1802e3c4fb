"""Pictures of a sweep (``dynplate plot-sweep``): for two axes of an omega or simulate sweep the
aligned/tumbling phase diagram (three axes: one per value of the third, the layers of an atlas), the
aligned cells coloured by phi_c (degrees) and the tumbling ones by the period, with the rigid critical
slip curve lambda_c(a/b) on top where the axes are the aspect ratio and a slip length, and for the
other tasks a map of their headline variable; for one axis the curves of the task's variables
(``TASK_VARIABLES``) that hold data. A sweep with nothing to draw is refused (ComputationError), never
drawn as empty panels."""

import json
import math
from pathlib import Path

import numpy as np

from dynplate.core.validation import ComputationError, ParameterError
from dynplate.plots.figure import new_figure, save_figure

CRITICAL_POINTS = 24  # aspect ratios on the critical curve (geometric over the axis' range)
LABELS = {
    "platelet.aspect_ratio": "aspect ratio a/b",
    "platelet.slip_over_b": "slip length lambda/b",
    "platelet.slip_length": "slip length lambda/a",
    "platelet.rigidity": "rigidity sigma-tilde",
    "platelet.layers": "layers n",
}
# What each task's curves (one axis) and map (two axes, the first) show, with their labels.
TASK_VARIABLES = {
    "omega": ("phi_c", "period"),
    "simulate": ("phi_c", "period"),
    "equilibrium": ("phi_c", "deflection"),
    "critical-slip": ("critical_slip_over_b", "critical_slip"),
}
VARIABLE_LABELS = {
    "phi_c": "phi_c (degrees)",
    "period": "period x shear rate",
    "deflection": "deflection n0(-1) / a",
    "critical_slip_over_b": "critical slip lambda_c / b",
    "critical_slip": "critical slip lambda_c / a",
}


def _edges(values: np.ndarray) -> np.ndarray:
    """Cell edges around the axis values: geometric midpoints on a geometric axis (so that a log axis
    draws every cell its own width), arithmetic ones otherwise; one value gets a cell of +-50%."""
    values = np.asarray(values, dtype=float)
    if values.size == 1:
        return np.array([0.5 * values[0], 1.5 * values[0]]) if values[0] else np.array([-0.5, 0.5])
    if _geometric(values) or (values.size == 2 and np.all(values > 0)):
        middle = np.sqrt(values[1:] * values[:-1])
        return np.concatenate([[values[0] ** 2 / middle[0]], middle, [values[-1] ** 2 / middle[-1]]])
    middle = 0.5 * (values[1:] + values[:-1])
    return np.concatenate([[2 * values[0] - middle[0]], middle, [2 * values[-1] - middle[-1]]])


def _shown(name: str, values: np.ndarray) -> np.ndarray:
    return np.degrees(values) if name == "phi_c" else values


def _geometric(values: np.ndarray) -> bool:
    return (
        values.size > 2
        and bool(np.all(values > 0))
        and np.allclose(np.diff(np.log(values)), np.log(values[1] / values[0]), rtol=1e-6)
    )


def critical_curve(base: dict, aspects: np.ndarray, slip_axis: str) -> np.ndarray:
    """lambda_c of the rigid base platelet at each aspect ratio, as lambda/b (``slip_axis`` =
    platelet.slip_over_b) or lambda/a (platelet.slip_length), on the base scene's discretisation."""
    from dynplate.core.scene import scene_from_dict
    from dynplate.stokes.critical_slip import critical_slip_length

    values = []
    for aspect in aspects:
        tables = json.loads(json.dumps(base))
        platelet = tables.setdefault("platelet", {})
        platelet.update(aspect_ratio=float(aspect), slip_length=platelet.get("slip_length", 0.0))
        platelet.pop("rigidity", None)
        scene = scene_from_dict({**tables, "run": tables.get("run", {"t_end": 1.0})})
        result = critical_slip_length(scene.platelet.platelet(), scene.numerics.discretization())
        values.append(result.slip_over_b if slip_axis == "platelet.slip_over_b" else result.slip_length)
    return np.asarray(values)


def plot_sweep(path: str | Path, output: str | Path, *, draw_critical: bool = True) -> dict:
    """Write :func:`sweep_figure` to ``output``; returns {"figure", "critical_curve"} (the curve's
    aspect ratios and slips, where drawn)."""
    figure, record = sweep_figure(path, draw_critical=draw_critical)
    save_figure(figure, output)
    return {"figure": str(output), **record}


def sweep_figure(path: str | Path, *, draw_critical: bool = True):
    """The sweep's figure (module docstring) and a record of what it drew beyond the file."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as dataset:
            dataset = dataset.load()
    except (OSError, ValueError) as error:
        raise ParameterError(f"plot-sweep: {str(path)!r} is not a NetCDF file ({error})") from None
    if "axes" not in dataset.attrs or dataset.attrs.get("task") not in TASK_VARIABLES:
        raise ParameterError(f"plot-sweep: {str(path)!r} is not a sweep file written by dynplate sweep")
    axes = json.loads(dataset.attrs["axes"])
    task = dataset.attrs["task"]
    record: dict = {}
    variables = [name for name in TASK_VARIABLES[task] if np.any(np.isfinite(dataset[name].values))]
    if not variables:
        outcomes = sorted(set(dataset["outcome"].values.astype(str).ravel()) - {""}) or ["none run"]
        raise ComputationError(
            f"the sweep holds no {' or '.join(TASK_VARIABLES[task])} to draw (outcomes: "
            f"{', '.join(outcomes)}); see its message variable"
        )
    if len(axes) == 1:
        figure = _curves(dataset, axes[0], variables, task)
    elif len(axes) == 2:
        figure = (
            _phase_diagram(dataset, axes, draw_critical, record)
            if task in ("omega", "simulate")
            else _map(dataset, axes, variables[0], task)
        )
    elif len(axes) == 3 and task in ("omega", "simulate"):
        figure = _faceted(dataset, axes, draw_critical, record)
    else:
        raise ParameterError(
            f"plot-sweep draws one or two axes (three for an omega or simulate sweep: one phase diagram "
            f"per value of the third); this sweep has {len(axes)}: {', '.join(axes)}"
        )
    return figure, record


def _curves(dataset, key: str, variables: list[str], task: str):
    x = dataset[key].values
    figure, panels = new_figure(
        len(variables), 1, figsize=(6, 3 * len(variables) + 0.5), sharex=True, squeeze=False, layout="tight"
    )
    for panel, name in zip(panels[:, 0], variables):
        panel.plot(x, _shown(name, dataset[name].values), "o-")
        panel.set_ylabel(VARIABLE_LABELS[name])
        if _geometric(x):
            panel.set_xscale("log")
    panels[-1, 0].set_xlabel(LABELS.get(key, key))
    panels[0, 0].set_title(f"dynplate sweep ({task})")
    return figure


def _ordered(dataset, axes: list[str]) -> tuple[str, str]:
    x_key, y_key = axes
    return (y_key, x_key) if y_key == "platelet.aspect_ratio" else (x_key, y_key)


def _map(dataset, axes: list[str], name: str, task: str):
    """A colour map of one variable over two axes (points without a value left blank)."""
    x_key, y_key = _ordered(dataset, axes)
    x, y = dataset[x_key].values, dataset[y_key].values
    values = np.ma.masked_invalid(_shown(name, dataset[name].transpose(x_key, y_key).values))
    figure, ax = new_figure(figsize=(7.5, 5.5), layout="tight")
    mesh = ax.pcolormesh(_edges(x), _edges(y), values.T, shading="flat", cmap="viridis")
    figure.colorbar(mesh, ax=ax, label=VARIABLE_LABELS[name])
    for scale, values_ in ((ax.set_xscale, x), (ax.set_yscale, y)):
        if _geometric(values_):
            scale("log")
    ax.set_xlabel(LABELS.get(x_key, x_key))
    ax.set_ylabel(LABELS.get(y_key, y_key))
    ax.set_title(f"dynplate sweep ({task}): {VARIABLE_LABELS[name]}")
    return figure


def _phase_diagram(dataset, axes: list[str], draw_critical: bool, record: dict):
    x_key, y_key = _ordered(dataset, axes)
    figure, ax = new_figure(figsize=(8.5, 5.5), layout="tight")
    norms = _phase_norms(dataset)
    first, second = _draw_phase(ax, dataset, x_key, y_key, norms)
    figure.colorbar(first, ax=ax, label="aligned: phi_c (degrees)")
    figure.colorbar(second, ax=ax, label="tumbling: period x shear rate")
    if draw_critical and _has_critical_axes(x_key, y_key):
        record["critical_curve"] = _draw_critical(
            ax, json.loads(dataset.attrs["base_scene"]), dataset[x_key].values, y_key
        )
        ax.legend(loc="lower right")
    ax.set_title(f"{dataset.attrs['task']}: aligned (phi_c) or tumbling (period)")
    return figure


def _faceted(dataset, axes: list[str], draw_critical: bool, record: dict):
    """Three axes: one phase diagram per value of the axis that is neither the aspect ratio nor a slip
    (the layers of an atlas), on shared colour scales, each with its own critical curve."""
    facet = next((key for key in reversed(axes) if key not in ("platelet.aspect_ratio", *SLIP_AXES)), axes[-1])
    plane = [key for key in axes if key != facet]
    x_key, y_key = _ordered(dataset, plane)
    values = dataset[facet].values
    columns = min(5, values.size)
    rows = -(-values.size // columns)
    figure, panels = new_figure(
        rows,
        columns,
        figsize=(3.2 * columns + 1.5, 2.8 * rows + 0.6),
        squeeze=False,
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    norms = _phase_norms(dataset)
    curves: dict = {}
    drawn: dict = {}  # the rigid curve of each base: a rigidity facet draws one curve in every panel
    for k, value in enumerate(values):
        ax = panels[k // columns, k % columns]
        plane_data = dataset.sel({facet: value})
        first, second = _draw_phase(ax, plane_data, x_key, y_key, norms)
        ax.set_title(f"{LABELS.get(facet, facet)} = {value:g}", fontsize=9)
        if draw_critical and _has_critical_axes(x_key, y_key):
            base = json.loads(dataset.attrs["base_scene"])
            section, name = facet.split(".", 1)
            base.setdefault(section, {})[name] = value.item() if hasattr(value, "item") else value
            curves[f"{value:g}"] = _draw_critical(ax, base, dataset[x_key].values, y_key, drawn)
        if k // columns != rows - 1:
            ax.set_xlabel("")
        if k % columns:
            ax.set_ylabel("")
    for k in range(values.size, rows * columns):
        panels[k // columns, k % columns].set_visible(False)
    figure.colorbar(first, ax=panels, label="aligned: phi_c (degrees)", shrink=0.8)
    figure.colorbar(second, ax=panels, label="tumbling: period x shear rate", shrink=0.8)
    figure.suptitle(f"{dataset.attrs['task']}: aligned (phi_c) or tumbling (period), by {LABELS.get(facet, facet)}")
    if curves:
        record["critical_curves"] = curves
    return figure


SLIP_AXES = ("platelet.slip_over_b", "platelet.slip_length")


def _has_critical_axes(x_key: str, y_key: str) -> bool:
    return x_key == "platelet.aspect_ratio" and y_key in SLIP_AXES


def _phase_norms(dataset) -> tuple:
    """Colour scales shared by every panel: phi_c in degrees from 0, the period on a log scale."""
    from matplotlib.colors import LogNorm, Normalize

    outcome = dataset["outcome"].values.astype(str)
    phi = np.degrees(dataset["phi_c"].values[outcome == "aligned"])
    period = dataset["period"].values[outcome == "tumbling"]
    phi_norm = Normalize(0.0, float(np.nanmax(phi)) if phi.size and np.any(np.isfinite(phi)) else 1.0)
    finite = period[np.isfinite(period) & (period > 0)]
    period_norm = LogNorm(float(finite.min()), float(finite.max())) if finite.size > 1 else None
    return phi_norm, period_norm


def _draw_phase(ax, dataset, x_key: str, y_key: str, norms: tuple):
    """The aligned cells by phi_c, the tumbling ones by the period and failed ones grey on ``ax``."""
    x, y = dataset[x_key].values, dataset[y_key].values
    order = (x_key, y_key)
    grid = {name: dataset[name].transpose(*order).values for name in ("phi_c", "period")}
    outcome = dataset["outcome"].transpose(*order).values.astype(str)
    aligned = np.ma.masked_where(outcome != "aligned", np.degrees(grid["phi_c"]))
    tumbling = np.ma.masked_where(outcome != "tumbling", grid["period"])
    edges = (_edges(x), _edges(y))
    first = ax.pcolormesh(*edges, aligned.T, shading="flat", cmap="viridis", norm=norms[0])
    second = ax.pcolormesh(*edges, tumbling.T, shading="flat", cmap="magma_r", norm=norms[1])
    failed = np.ma.masked_where(~np.isin(outcome, ("failed", "")), np.ones(outcome.shape))
    if failed.count():
        ax.pcolormesh(*edges, failed.T, shading="flat", cmap="Greys", vmin=0, vmax=2)
    if _geometric(x):
        ax.set_xscale("log")
    if _geometric(y):
        ax.set_yscale("log")
    ax.set_xlabel(LABELS.get(x_key, x_key))
    ax.set_ylabel(LABELS.get(y_key, y_key))
    return first, second


def _draw_critical(ax, base: dict, x: np.ndarray, y_key: str, drawn: dict | None = None) -> dict:
    """The rigid critical curve of ``base`` over the range of ``x`` on ``ax``; its points. ``drawn``:
    the curves already computed, by the base scene without its rigidity (filled here)."""
    aspects = (
        np.geomspace(x.min(), x.max(), CRITICAL_POINTS)
        if _geometric(x)
        else np.linspace(x.min(), x.max(), CRITICAL_POINTS)
    )
    platelet = base.get("platelet", {})
    rigid_base = {**base, "platelet": {k: v for k, v in platelet.items() if k != "rigidity"}}
    key = json.dumps(rigid_base, sort_keys=True, default=str)
    drawn = {} if drawn is None else drawn
    if key not in drawn:
        drawn[key] = critical_curve(rigid_base, aspects, y_key)
    curve = drawn[key]
    flexible = math.isfinite(float(platelet.get("rigidity", math.inf)))  # "inf" in a scene: rigid
    ax.plot(aspects, curve, "w-", lw=2.5)
    ax.plot(
        aspects, curve, "k--", lw=1.2, label=f"{'rigid ' if flexible else ''}critical slip lambda_c (critical-slip)"
    )
    return {"aspect_ratio": aspects.tolist(), y_key: curve.tolist()}
