"""The profile of chi^2 along one fitted parameter (``dynplate infer --profile``), with the best fit,
its standard error and the Delta chi^2 = 1 line (the 68 % interval of one parameter)."""

import numpy as np

from dynplate.plots.figure import new_figure, save_figure


def plot_profile(
    values: np.ndarray, delta_chi2: np.ndarray, key: str, unit: str | None, best: float, error: float, output
) -> str:
    """Draw Delta chi^2 against ``key``'s values to ``output``; returns the file's path."""
    scale, shown = (1e9, "nm") if unit == "m" else (1.0, unit)
    figure, axis = new_figure(figsize=(6.0, 4.0), layout="tight")
    axis.plot(values * scale, delta_chi2, "o-", ms=3, label="profile: chi^2 - chi^2_min")
    quadratic = ((values - best) / error) ** 2  # the Gauss-Newton parabola
    axis.plot(values * scale, quadratic, "--", lw=0.8, label="Gauss-Newton: ((x - x*) / sigma)^2")
    axis.axhline(1.0, color="k", ls=":", lw=0.8, label="Delta chi^2 = 1")
    axis.axvspan((best - error) * scale, (best + error) * scale, color="C1", alpha=0.15, label="x* +- sigma")
    axis.set_xlabel(f"{key}" + (f" [{shown}]" if shown else ""))
    axis.set_ylabel("Delta chi^2")
    axis.set_ylim(0.0, max(4.0, min(float(np.max(delta_chi2)), 16.0)))
    if values.max() > 10.0 * values.min() > 0.0:
        axis.set_xscale("log")
    axis.legend(fontsize=8)
    return str(save_figure(figure, output))
