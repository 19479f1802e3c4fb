"""Plots of a dilute platelet suspension's orientation statistics, intrinsic viscosity and first normal
stress coefficient against the Peclet number and against the slip length (the sweeps of
:mod:`dynplate.suspension.fokker_planck` and :mod:`dynplate.suspension.scene_drift`), the aligned region
shaded where it lies in the swept range."""

import numpy as np

from dynplate.plots.figure import new_figure, save_figure


def _figure():
    figure, (top, bottom) = new_figure(2, 1, figsize=(6.4, 6.4), sharex=True, layout="tight")
    return figure, top, bottom


def _finish(figure, top, bottom, xlabel: str, title: str):
    """Labels, legends and title."""
    top.set_ylabel("intrinsic viscosity [eta]")
    bottom.set_ylabel("first normal stress coefficient")
    bottom.set_xlabel(xlabel)
    top.legend(fontsize=8)
    bottom.legend(fontsize=8)
    top.set_title(f"dilute suspension, {title}")
    return figure


def mark_critical_peclet(axes, peclet: list[float], critical: float | None) -> None:
    """Shade Pe above the critical Pe as aligned where the critical Pe lies within the sweep, draw its
    line, and say in the legend where it lies outside (above the sweep: nothing swept is aligned;
    below: everything is)."""
    if critical is None:
        return
    low, high = min(peclet), max(peclet)
    for axis in axes:
        if low < critical < high:
            axis.axvspan(critical, high, color="C1", alpha=0.12, label="aligned (Pe > critical Pe)")
            axis.axvline(critical, color="k", ls=":", lw=0.8, label=f"critical Pe = {critical:.3g}")
        else:
            where = "above the sweep" if critical >= high else "below the sweep (all aligned)"
            axis.plot([], [], " ", label=f"critical Pe = {critical:.3g}, {where}")


def plot_peclet_rheology(sweep: dict, title: str, output) -> str:
    """Write :func:`peclet_rheology_figure` to ``output``."""
    return str(save_figure(peclet_rheology_figure(sweep, title), output))


def peclet_rheology_figure(sweep: dict, title: str):
    """[eta] (total, and the Brownian stress's part) and the normal stress coefficient against Pe, the
    deterministic values dashed; Pe above the critical Pe (B > 1) shaded as aligned where it lies in
    the sweep (:func:`mark_critical_peclet`)."""
    figure, top, bottom = _figure()
    peclet = sweep["peclet"]
    top.semilogx(peclet, sweep["intrinsic_viscosity"], "o-", label="[eta]")
    top.semilogx(peclet, sweep["brownian_intrinsic_viscosity"], "s--", ms=3, label="Brownian stress part")
    top.axhline(sweep["deterministic_intrinsic_viscosity"], color="0.4", ls=":", label="deterministic")
    bottom.semilogx(peclet, sweep["normal_stress_coefficient"], "o-", color="C2", label="N1 / (phi_a shear)")
    bottom.axhline(sweep["deterministic_normal_stress_coefficient"], color="0.4", ls=":", label="deterministic")
    mark_critical_peclet((top, bottom), peclet, sweep["critical_peclet"])
    return _finish(figure, top, bottom, "rotary Peclet number Pe", title)


def plot_slip_rheology(sweep: dict, title: str, output) -> str:
    """Write :func:`slip_rheology_figure` to ``output``."""
    return str(save_figure(slip_rheology_figure(sweep, title), output))


def slip_rheology_figure(sweep: dict, title: str):
    """Deterministic (and, with a Pe, Brownian) [eta] and normal stress coefficient against the slip
    length; where B > 1 (the platelet aligns) shaded."""
    figure, top, bottom = _figure()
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
    return _finish(figure, top, bottom, "slip length lambda / a", title)


def plot_peclet_sweep(sweep: dict, title: str, output) -> str:
    """Write :func:`peclet_sweep_figure` to ``output``."""
    return str(save_figure(peclet_sweep_figure(sweep, title), output))


def peclet_sweep_figure(sweep: dict, title: str):
    """Order parameter and mean rotation rate against Pe, the critical Pe marked (B > 1)."""
    figure, (top, bottom) = new_figure(2, 1, figsize=(6, 6), sharex=True, layout="tight")
    top.semilogx(sweep["peclet"], sweep["order_parameter"], "o-", label="order parameter S")
    top.semilogx(sweep["peclet"], sweep["mean_cos_2phi"], "--", label="<cos 2 phi>")
    top.set_ylabel("order")
    bottom.semilogx(sweep["peclet"], sweep["mean_rotation_rate"], "s-", color="C3")
    bottom.axhline(sweep["deterministic_rate"], color="0.5", lw=0.8, label="deterministic mean rate")
    bottom.set_ylabel("mean rotation rate / shear rate")
    bottom.set_xlabel("rotary Peclet number Pe")
    mark_critical_peclet((top, bottom), sweep["peclet"], sweep["critical_peclet"])
    top.legend(fontsize=8)
    bottom.legend(fontsize=8)
    top.set_title(f"Brownian platelet, {title}")
    return figure
