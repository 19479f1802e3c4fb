"""Pictures of a sweep (``dynplate plot-sweep``): for two axes the aligned/tumbling phase diagram, the
aligned cells coloured by phi_c (degrees) and the tumbling ones by the period, with the rigid critical
slip curve lambda_c(a/b) on top where the axes are the aspect ratio and a slip length; for one axis the
curves of phi_c and the period."""

import json
from pathlib import Path

import numpy as np

from .validation import ParameterError

CRITICAL_POINTS = 24  # aspect ratios on the critical curve (geometric over the axis' range)
LABELS = {"platelet.aspect_ratio": "aspect ratio a/b", "platelet.slip_over_b": "slip length lambda/b",
          "platelet.slip_length": "slip length lambda/a", "platelet.rigidity": "rigidity sigma-tilde",
          "platelet.layers": "layers n"}


def _geometric(values: np.ndarray) -> bool:
    return values.size > 2 and bool(np.all(values > 0)) and np.allclose(
        np.diff(np.log(values)), np.log(values[1] / values[0]), rtol=1e-6)


def critical_curve(base: dict, aspects: np.ndarray, slip_axis: str) -> np.ndarray:
    """lambda_c of the rigid base platelet at each aspect ratio, as lambda/b (``slip_axis`` =
    platelet.slip_over_b) or lambda/a (platelet.slip_length), on the base scene's discretisation."""
    from .analysis import critical_slip_length
    from .scene import scene_from_dict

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
    """Write the sweep's figure to ``output``; returns {"figure", "critical_curve"} (the curve's
    aspect ratios and slips, where drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as dataset:
        dataset = dataset.load()
    axes = json.loads(dataset.attrs["axes"])
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    record = {"figure": str(output)}
    outcome = dataset["outcome"].values.astype(str)
    if len(axes) == 1:
        (key,) = axes
        x = dataset[key].values
        figure, (top, bottom) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
        top.plot(x, np.degrees(dataset["phi_c"].values), "o-")
        top.set_ylabel("phi_c (degrees)")
        bottom.plot(x, dataset["period"].values, "s-", color="C3")
        bottom.set_ylabel("period x shear rate")
        bottom.set_xlabel(LABELS.get(key, key))
        if _geometric(x):
            bottom.set_xscale("log")
        top.set_title(f"dynplate sweep ({dataset.attrs['task']})")
    elif len(axes) == 2:
        x_key, y_key = axes
        if y_key == "platelet.aspect_ratio":
            x_key, y_key = y_key, x_key
        x, y = dataset[x_key].values, dataset[y_key].values
        order = (x_key, y_key)
        grid = {name: dataset[name].transpose(*order).values for name in ("phi_c", "period")}
        outcome = dataset["outcome"].transpose(*order).values.astype(str)
        figure, ax = plt.subplots(figsize=(8.5, 5.5))
        aligned = np.ma.masked_where(outcome != "aligned", np.degrees(grid["phi_c"]))
        tumbling = np.ma.masked_where(outcome != "tumbling", grid["period"])
        first = ax.pcolormesh(x, y, aligned.T, shading="nearest", cmap="viridis")
        second = ax.pcolormesh(x, y, tumbling.T, shading="nearest", cmap="magma_r",
                               norm=matplotlib.colors.LogNorm() if np.nanmax(tumbling.filled(np.nan), initial=0) > 0
                               and tumbling.count() else None)
        failed = np.ma.masked_where(~np.isin(outcome, ("failed", "")), np.ones(outcome.shape))
        if failed.count():
            ax.pcolormesh(x, y, failed.T, shading="nearest", cmap="Greys", vmin=0, vmax=2)
        figure.colorbar(first, ax=ax, label="aligned: phi_c (degrees)")
        figure.colorbar(second, ax=ax, label="tumbling: period x shear rate")
        if _geometric(x):
            ax.set_xscale("log")
        if _geometric(y):
            ax.set_yscale("log")
        ax.set_xlabel(LABELS.get(x_key, x_key))
        ax.set_ylabel(LABELS.get(y_key, y_key))
        if (draw_critical and x_key == "platelet.aspect_ratio"
                and y_key in ("platelet.slip_over_b", "platelet.slip_length")):
            aspects = (np.geomspace(x.min(), x.max(), CRITICAL_POINTS) if _geometric(x)
                       else np.linspace(x.min(), x.max(), CRITICAL_POINTS))
            curve = critical_curve(json.loads(dataset.attrs["base_scene"]), aspects, y_key)
            ax.plot(aspects, curve, "w-", lw=2.5)
            ax.plot(aspects, curve, "k--", lw=1.2, label="critical slip lambda_c (critical-slip)")
            ax.legend(loc="lower right")
            record["critical_curve"] = {"aspect_ratio": aspects.tolist(), y_key: curve.tolist()}
        ax.set_title(f"{dataset.attrs['task']}: aligned (phi_c) or tumbling (period)")
    else:
        raise ParameterError(f"plot-sweep draws one or two axes; this sweep has {len(axes)}: {', '.join(axes)}")
    figure.tight_layout()
    figure.savefig(output, dpi=130)
    plt.close(figure)
    return record
