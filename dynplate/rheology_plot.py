"""Plots of a dilute platelet suspension's intrinsic viscosity and first normal stress coefficient
against the Peclet number and against the slip length (:mod:`dynplate.suspension`'s sweeps), the
aligned region shaded."""

from pathlib import Path

import numpy as np


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    return plt, figure, top, bottom


def _finish(plt, figure, top, bottom, xlabel: str, title: str, output) -> str:
    """Labels, legends and title; the figure written to ``output``."""
    top.set_ylabel("intrinsic viscosity [eta]")
    bottom.set_ylabel("first normal stress coefficient")
    bottom.set_xlabel(xlabel)
    top.legend(fontsize=8)
    bottom.legend(fontsize=8)
    top.set_title(f"dilute suspension, {title}")
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(output, dpi=130)
    plt.close(figure)
    return str(output)


def plot_peclet_rheology(sweep: dict, title: str, output) -> str:
    """[eta] (total, and the Brownian stress's part) and the normal stress coefficient against Pe, the
    deterministic values dashed; Pe above the critical Pe (B > 1) shaded as aligned."""
    plt, figure, top, bottom = _figure()
    peclet = sweep["peclet"]
    top.semilogx(peclet, sweep["intrinsic_viscosity"], "o-", label="[eta]")
    top.semilogx(peclet, sweep["brownian_intrinsic_viscosity"], "s--", ms=3, label="Brownian stress part")
    top.axhline(sweep["deterministic_intrinsic_viscosity"], color="0.4", ls=":", label="deterministic")
    bottom.semilogx(peclet, sweep["normal_stress_coefficient"], "o-", color="C2", label="N1 / (phi_a shear)")
    bottom.axhline(sweep["deterministic_normal_stress_coefficient"], color="0.4", ls=":", label="deterministic")
    if sweep["critical_peclet"] is not None:
        for axis in (top, bottom):
            axis.axvspan(sweep["critical_peclet"], max(peclet), color="C1", alpha=0.12,
                         label="aligned (Pe > critical Pe)")
    return _finish(plt, figure, top, bottom, "rotary Peclet number Pe", title, output)


def plot_slip_rheology(sweep: dict, title: str, output) -> str:
    """Deterministic (and, with a Pe, Brownian) [eta] and normal stress coefficient against the slip
    length; where B > 1 (the platelet aligns) shaded."""
    plt, figure, top, bottom = _figure()
    slip = np.asarray(sweep["slip_length"])
    top.semilogx(slip, sweep["intrinsic_viscosity"], "o-", label="deterministic")
    bottom.semilogx(slip, sweep["normal_stress_coefficient"], "o-", color="C2", label="deterministic")
    if "brownian" in sweep:
        label = f"Brownian, Pe = {sweep['peclet']:.3g}"
        top.semilogx(slip, sweep["brownian"]["intrinsic_viscosity"], "s--", label=label)
        bottom.semilogx(slip, sweep["brownian"]["normal_stress_coefficient"], "s--", color="C3", label=label)
    aligned = np.asarray(sweep["bretherton"]) > 1.0
    if aligned.any():
        first = int(np.argmax(aligned))
        edge = slip[first] if first == 0 else float(np.sqrt(slip[first - 1] * slip[first]))
        for axis in (top, bottom):
            axis.axvspan(edge, slip.max(), color="C1", alpha=0.12, label="aligned (B > 1)")
    top.axhline(0.0, color="k", lw=0.6)
    return _finish(plt, figure, top, bottom, "slip length lambda / a", title, output)
