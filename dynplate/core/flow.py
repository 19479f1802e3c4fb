"""The undisturbed flow a platelet is suspended in: the ``[flow]`` section of a scene.

Every flow is linear, u_inf = G x, with a traceless velocity gradient G written on the three unit flows
of the body-frame solver (:data:`dynplate.stokes.rigid_body.UNIT_FLOWS`, lab frame here)::

    G = w W + e1 E1 + e2 E2,   W = [[0, 1/2], [-1/2, 0]],  E1 = [[0, 1/2], [1/2, 0]],  E2 = [[1/2, 0], [0, -1/2]]

- ``shear``: u = rate (y, 0), (w, e1, e2) = rate (1, 1, 0) (the paper's flow; rate 1 is the reference
  shear rate that time and the rigidity are measured in);
- ``planar_extension``: u = rate (-x, y), compression along e_x and extension along e_y,
  (w, e1, e2) = rate (0, 0, -2);
- ``quiescent``: u = 0 (the rate is not used).

Seen from a body at angle phi, W stays and the strain turns by -2 phi
(:func:`dynplate.stokes.solve.flow_weights_in_body_frame`), so a rigid body with two mirror symmetries
turns at Omega = -w/2 + (B/2)(e1 cos 2phi - e2 sin 2phi): -1/2 + (B/2) cos 2phi in shear and
rate B sin 2phi in planar extension (it aligns with the extension axis, phi = pi/2, for B > 0).
Kept free of JAX so that scenes validate before any heavy import.
"""

from dataclasses import dataclass

import numpy as np

from dynplate.core.validation import ParameterError, check_choice, check_real

FLOW_TYPES = ("shear", "planar_extension", "quiescent")
# Rates in units of the reference shear rate: far enough either side of 1 for any processing flow
# measured against any reference, short of what makes the rigidity's time scale meaningless.
MINIMUM_RATE, MAXIMUM_RATE = 1e-6, 1e6
_UNIT_WEIGHTS = {"shear": (1.0, 1.0, 0.0), "planar_extension": (0.0, 0.0, -2.0), "quiescent": (0.0, 0.0, 0.0)}


@dataclass(frozen=True)
class Flow:
    """The undisturbed flow (module docstring). type : shear | planar_extension | quiescent.
    rate : its rate in units of the reference shear rate (shear rate, or extension rate edot)."""

    type: str = "shear"
    rate: float = 1.0

    def __post_init__(self) -> None:
        check_choice("type", self.type, FLOW_TYPES)
        object.__setattr__(self, "rate", check_real("rate", self.rate, minimum=MINIMUM_RATE, maximum=MAXIMUM_RATE))

    @property
    def is_shear(self) -> bool:
        """The paper's flow at its reference rate: what the shear-only results (B, lambda_c, periods,
        Brownian statistics, rheology) are defined in."""
        return self.type == "shear" and self.rate == 1.0

    def weights(self) -> np.ndarray:
        """(w, e1, e2): the lab-frame velocity gradient on W, E1, E2."""
        return self.rate * np.array(_UNIT_WEIGHTS[self.type])

    def gradient(self) -> np.ndarray:
        """The lab-frame velocity gradient G (du_i/dx_j)."""
        w, e1, e2 = self.weights()
        return np.array([[0.5 * e2, 0.5 * (w + e1)], [0.5 * (e1 - w), -0.5 * e2]])

    def describe(self) -> str:
        return "quiescent fluid" if self.type == "quiescent" else f"{self.type.replace('_', ' ')} at rate {self.rate:g}"


SHEAR = Flow()


def require_shear(flow: Flow, what: str) -> None:
    """Raise ParameterError unless ``flow`` is the paper's shear at rate 1, where ``what`` is defined."""
    if not flow.is_shear:
        raise ParameterError(
            f"flow.type = {flow.type!r}, flow.rate = {flow.rate:g}: {what} is defined in the shear at "
            'rate 1 (flow.type = "shear", flow.rate = 1); simulate takes any flow'
        )
