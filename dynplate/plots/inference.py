"""The profile of chi^2 along one fitted parameter (``dynplate infer --profile``): Delta chi^2 beside the
Gauss-Newton parabola, the best fit, and the interval where Delta chi^2 <= 1 (68 % for one parameter),
open on a side where the profile never reaches 1."""

import numpy as np

from dynplate.plots.figure import new_figure, save_figure


def plot_profile(
    values: np.ndarray,
    delta_chi2: np.ndarray,
    key: str,
    unit: str | None,
    best: float,
    error: float,
    interval: list,
    output,
) -> str:
    """Draw Delta chi^2 against ``key``'s values to ``output``; returns the file's path."""
    scale, shown = (1e9, "nm") if unit == "m" else (1.0, unit)
    figure, axis = new_figure(figsize=(6.0, 4.0), layout="tight")
    axis.plot(values * scale, delta_chi2, "o-", ms=3, label="profile: chi^2 - chi^2_min")
    axis.plot(values * scale, ((values - best) / error) ** 2, "--", lw=0.8, label="Gauss-Newton parabola")
    axis.axhline(1.0, color="k", ls=":", lw=0.8)
    axis.axvline(best * scale, color="C3", lw=0.8, label=f"best fit {best * scale:.4g} {shown or ''}".rstrip())
    low = values[0] if interval[0] is None else interval[0]
    high = values[-1] if interval[1] is None else interval[1]
    described = " to ".join("unbounded" if end is None else f"{end * scale:.4g}" for end in interval)
    axis.axvspan(low * scale, high * scale, color="C1", alpha=0.15, label=f"Delta chi^2 <= 1: {described}")
    axis.set_xlabel(f"{key}" + (f" [{shown}]" if shown else ""))
    axis.set_ylabel("Delta chi^2")
    axis.set_ylim(0.0, max(4.0, min(float(np.max(delta_chi2)), 16.0)))
    if values.max() > 10.0 * values.min() > 0.0:
        axis.set_xscale("log")
    axis.legend(fontsize=8)
    return str(save_figure(figure, output))
