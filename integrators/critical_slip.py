"""The outcome of a time-integrated trajectory from the flat shape at phi0 = 0 as a function of the slip
length: what the paper bisects on to find lambda_c (Sec. IV A). ``dynplate.dynamics.phase_line`` decides the same
outcome from the phase line of the quasi-static dynamics without time stepping (the method behind
``critical-slip --method trajectory``); this module is the time-integrated reference it is tested
against, and with :func:`dynplate.dynamics.phase_line.bisect_outcomes` gives lambda_c from real runs.

Each trajectory is a :func:`~integrators.simulate` run. It uses the tabulated quasi-static mode
(Omega*(phi) and theta*(phi) tabulated once, :mod:`dynplate.dynamics.tabulation`; a run then costs what a rigid
one does), and the direct mode where the table cannot be made (the quasi-static shape is lost at some
orientation the platelet may never reach). On the quasi-static manifold the dynamics is the 1D flow
phi' = Omega*(phi): one revolution without alignment proves tumbling, so each run stops after one.
A run whose platelet loses its quasi-static shape counts as "does not align", labelled ``failed``
with its message. Every outcome is kept in the result.
"""

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from dynplate.core.model import BeamModel
from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.scene import Scene, scene_from_dict
from dynplate.core.validation import ComputationError

from .driver import simulate

T_END = 1.0e5  # time units of 1/shear rate: near lambda_c alignment and the period both grow large
STEADY_TOLERANCE = 1e-9


@dataclass(frozen=True)
class TrajectoryOutcome:
    """One trajectory from phi0 = 0 at ``slip_length``: ``outcome`` aligned / tumbling / failed /
    incomplete, with phi_c or the period, the quasi-static mode used and the run's message."""

    slip_length: float
    outcome: str
    phi_c: float | None
    period: float | None
    quasi_static: str
    message: str
    wall_time_s: float

    @property
    def aligns(self) -> bool:
        return self.outcome == "aligned"

    def record(self) -> dict:
        return {
            "slip_length": self.slip_length,
            "outcome": self.outcome,
            "phi_c": self.phi_c,
            "period": self.period,
            "quasi_static": self.quasi_static,
            "message": self.message,
            "wall_time_s": self.wall_time_s,
        }


def _scene(
    platelet: Platelet,
    rigidity: float,
    slip_length: float,
    discretization: Discretization,
    model: BeamModel,
    quasi_static: str,
) -> Scene:
    flexible = not math.isinf(rigidity)
    return scene_from_dict(
        {
            "platelet": {
                "shape": "graphene",
                "aspect_ratio": platelet.aspect_ratio,
                "layers": platelet.layers,
                "slip_length": slip_length,
                "rigidity": rigidity if flexible else "inf",
                "corner_radius_angstrom": platelet.corner_radius_angstrom,
            },
            "run": {"phi0": 0.0, "t_end": T_END, "max_revolutions": 1, "steady_tolerance": STEADY_TOLERANCE},
            "numerics": {
                "resolution": discretization.resolution,
                "joint_levels": discretization.joint_levels,
                "nodes_per_panel": discretization.nodes_per_panel,
                **({"quasi_static": quasi_static} if flexible else {}),
            },
            **(
                {
                    "model": {
                        "tension": model.tension,
                        "torque_density": model.torque_density,
                        "boundary": model.boundary,
                        "equations": model.equations,
                    }
                }
                if flexible
                else {}
            ),
        }
    )


def trajectory_outcome(
    platelet: Platelet,
    rigidity: float,
    slip_length: float,
    discretization: Discretization = Discretization(),
    *,
    model: BeamModel | None = None,
) -> TrajectoryOutcome:
    """Run one trajectory from phi0 = 0 (tabulated quasi-static mode, direct where the table fails)."""
    start = time.perf_counter()
    model = model or BeamModel()
    flexible = not math.isinf(rigidity)
    refusal = ""
    with tempfile.TemporaryDirectory(prefix="dynplate-critical-") as folder:

        def run(mode: str):
            return simulate(
                _scene(platelet, rigidity, slip_length, discretization, model, mode), Path(folder) / f"{mode}.h5"
            )

        mode = "tabulated" if flexible else "rigid"
        try:
            try:
                trajectory = run(mode)
            except ComputationError as error:
                if not flexible:
                    raise
                refusal, mode = f"tabulated mode refused ({error}); ", "direct"
                trajectory = run(mode)
        except ComputationError as error:
            return TrajectoryOutcome(
                slip_length, "failed", None, None, mode, refusal + str(error), time.perf_counter() - start
            )
    message = refusal + str(trajectory.attributes.get("message", ""))
    return TrajectoryOutcome(
        slip_length, trajectory.outcome, trajectory.phi_c, trajectory.period, mode, message, time.perf_counter() - start
    )
