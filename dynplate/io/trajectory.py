"""Trajectory files read back: what a run produced (:class:`Trajectory`), complete, cut off, still being
written or killed, and the revolutions, period and error estimate its half turns give.
"""

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dynplate.io.json_records import json_safe
from dynplate.io.run_file import WriterStatus, open_for_reading, writer_status
from dynplate.io.trajectory_file import SHAPE_FIELDS, TRAJECTORY_FIELDS, plain_value

# Attributes echoed in a trajectory's summary where the run has them (accuracy, quasi-static mode,
# health of the flat body's solve).
SUMMARY_EXTRAS = (
    "flow",
    "discretization_choice",
    "tolerance",
    "error_estimate",
    "quasi_static",
    "table_kind",
    "table_lower",
    "table_upper",
    "table_points",
    "table_tolerance",
    "table_error_estimate",
    "table_shape_error_estimate",
    "table_wall_time_s",
    "solve_residual",
    "condition_estimate",
    "rounding_error_estimate",
)


def revolutions_summary(half_turn_times: np.ndarray, half_turn_time_error: np.ndarray | None) -> dict:
    """Revolutions completed and, after at least one, the mean full-revolution period, its spread
    over the revolutions and its error estimate: the time errors accumulated to the last full turn
    shared by the revolutions, plus the rounding of that time (the run's time starts at 0)."""
    times = np.asarray(half_turn_times, dtype=float)
    full_turns = times[1::2]
    if full_turns.size == 0:
        return {"revolutions": 0}
    periods = np.diff(np.concatenate([[0.0], full_turns]))
    summary = {
        "period": float(full_turns[-1] / full_turns.size),
        "period_spread": float(np.ptp(periods)),
        "revolutions": int(full_turns.size),
    }
    if half_turn_time_error is not None and len(half_turn_time_error) == times.size:
        accumulated = float(np.asarray(half_turn_time_error)[1::2][-1])
        summary["period_error_estimate"] = (accumulated + 2.0 * float(np.spacing(full_turns[-1]))) / full_turns.size
    return summary


@dataclass
class Trajectory:
    """What a run produced, from memory or from a file (the reader rebuilds what the writer wrote).
    ``writer``: who writes the file now (:func:`dynplate.io.run_file.writer_status`)."""

    t: np.ndarray
    phi: np.ndarray
    omega: np.ndarray
    half_turn_times: np.ndarray
    attributes: dict = field(default_factory=dict)
    theta: np.ndarray | None = None
    centerline: np.ndarray | None = None
    coupling_iterations: np.ndarray | None = None
    coupling_residual: np.ndarray | None = None
    coupling_newton: np.ndarray | None = None
    half_turn_time_error: np.ndarray | None = None
    writer: WriterStatus = field(default_factory=lambda: WriterStatus("none"))

    @property
    def outcome(self) -> str:
        """The run's outcome; "running" while its writer is alive, "killed" when the file says
        running but its writer is gone."""
        outcome = str(self.attributes.get("outcome", "running"))
        return "killed" if outcome == "running" and self.writer.state != "alive" else outcome

    @property
    def phi_c(self) -> float | None:
        return self.attributes.get("phi_c")

    @property
    def ended(self) -> bool:
        """The run wrote its outcome (it is neither running nor killed)."""
        return self.outcome not in ("running", "killed")

    def _revolutions(self) -> dict:
        return revolutions_summary(self.half_turn_times, self.half_turn_time_error)

    @property
    def period(self) -> float | None:
        """The full-revolution period: as recorded, or for a run still going or killed the period
        so far (from the half turns in the file)."""
        return self.attributes.get("period") if self.ended else self._revolutions().get("period")

    @property
    def period_error_estimate(self) -> float | None:
        if self.ended:
            return self.attributes.get("period_error_estimate")
        return self._revolutions().get("period_error_estimate")

    @property
    def revolutions(self) -> int:
        if self.ended and "revolutions" in self.attributes:
            return int(self.attributes["revolutions"])
        return self._revolutions()["revolutions"]

    @property
    def message(self) -> str:
        if self.outcome == "killed":
            return (
                f"the run stopped without finishing ({self.writer.describe()}): the file holds "
                f"{self.t.size} rows to t = {self.t[-1] if self.t.size else 0.0:.6g} and "
                f"{self.revolutions} full revolution(s); continue it with "
                "`dynplate simulate SCENE --resume FILE`"
            )
        if self.outcome == "running":
            return (
                f"run in progress ({self.writer.describe()}): {self.t.size} rows so far, to t = "
                f"{self.t[-1] if self.t.size else 0.0:.6g}, {self.revolutions} full revolution(s)"
            )
        return str(self.attributes.get("message", ""))

    @property
    def branch_jumps(self) -> list[dict]:
        """Where a flexible run's quasi-static shape jumped to another branch (t, phi, shape_jump,
        step_change; empty when it stayed on one)."""
        return json.loads(self.attributes.get("branch_jumps", "[]"))

    @property
    def warnings(self) -> list[str]:
        return json.loads(self.attributes.get("warnings", "[]"))

    def to_dict(self) -> dict:
        """What ``dynplate simulate`` and ``dynplate analyze`` print (JSON-ready)."""
        from dynplate.core.physical import physical_results

        attributes = self.attributes
        physical = (
            {"physical": physical_results(json.loads(attributes["physical"]), phi_c=self.phi_c, period=self.period)}
            if "physical" in attributes
            else {}
        )
        return json_safe(
            {
                "outcome": self.outcome,
                "message": self.message,
                "phi_c": self.phi_c,
                "period": self.period,
                "period_error_estimate": self.period_error_estimate,
                "revolutions": self.revolutions,
                "bretherton": attributes.get("bretherton"),
                "steps": int(self.t.size),
                "t_final": float(self.t[-1]) if self.t.size else None,
                "phi_final": float(self.phi[-1]) if self.t.size else None,
                **{key: attributes[key] for key in SUMMARY_EXTRAS if key in attributes},
                **physical,
                "branch_jumps": self.branch_jumps,
                "warnings": self.warnings,
                "wall_time_s": attributes.get("wall_time_s"),
            }
        )

    def to_dataset(self):
        """The per-step rows as an xarray Dataset indexed by t (with the shapes where the body bends)."""
        import xarray as xr

        data = {"phi": ("t", self.phi), "omega": ("t", self.omega)}
        if self.theta is not None:
            data["theta"] = (("t", "s"), self.theta)
            data["centerline"] = (("t", "centerline_s", "component"), self.centerline)
        return xr.Dataset(
            data,
            coords={"t": self.t},
            attrs={key: value for key, value in self.attributes.items() if isinstance(value, (str, int, float))},
        )


def read_attributes(path: str | Path) -> tuple[dict, int]:
    """The root attributes of a trajectory file and the number of steps it holds (cheap: no arrays)."""
    with open_for_reading(path) as file:
        rows = file["trajectory/t"].shape[0] if "trajectory/t" in file else 0
        return {key: plain_value(value) for key, value in file.attrs.items()}, rows


def read_last_time(path: str | Path) -> float:
    """The time of the last row that every per-step dataset holds."""
    with open_for_reading(path) as file:
        group = file["trajectory"]
        rows = min(group[name].shape[0] for name in (*TRAJECTORY_FIELDS, *SHAPE_FIELDS) if name in group)
        return float(group["t"][rows - 1]) if rows else 0.0


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory file written by :class:`TrajectoryWriter` (complete, cut off, or still being
    written): every per-step dataset cut to the rows all of them hold, the half turns to those up to
    the last kept time (a kill of an older version could leave one appended and not the others)."""
    with open_for_reading(path) as file:
        group = file["trajectory"]
        names = [name for name in (*TRAJECTORY_FIELDS, *SHAPE_FIELDS) if name in group]
        rows = min(group[name].shape[0] for name in names)
        arrays = {name: group[name][:rows] for name in names}
        events = file["events"]
        half_turns = events["half_turn_times"][...]
        errors = events["half_turn_time_error"][...] if "half_turn_time_error" in events else None
        attributes = {key: plain_value(value) for key, value in file.attrs.items()}
    kept = int(np.sum(half_turns <= arrays["t"][-1])) if rows else 0
    return Trajectory(
        arrays["t"],
        arrays["phi"],
        arrays["omega"],
        half_turns[:kept],
        attributes,
        **{name: arrays.get(name) for name in SHAPE_FIELDS},
        half_turn_time_error=None if errors is None else errors[:kept],
        writer=writer_status(path),
    )
