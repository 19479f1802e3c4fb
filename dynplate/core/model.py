"""Which effects the flexible beam includes: the ``[model]`` section of a scene (paper Sec. II B).

Static switches: each variant compiles its own graph, and only the effects a scene calls for are in it.
Kept free of JAX so that scenes validate before any heavy import.
"""

from dataclasses import dataclass

from dynplate.core.validation import ParameterError, check_choice

BOUNDARIES = ("full", "free", "unloaded")
EQUATIONS = ("derived", "printed", "reversed_torque_density")


@dataclass(frozen=True)
class BeamModel:
    """The beam variant (:mod:`dynplate.elastic.beam` gives the equations of each).

    tension : axial tension l in the beam (paper Fig. 5 drops it).
    torque_density : the distributed couple q and q' from the surface traction (paper Fig. 8 drops it).
    boundary : "full" (rigid edge pieces load the beam, Eq. 10), "free" (Eq. 16) or "unloaded" (no
        edge loads, shear-free ends B theta''(-L) = q(-L)).
    equations : "derived" (our signs, which balance the half body), "printed" (the paper's printed signs
        of Eqs. 9-10, for comparison) or "reversed_torque_density" (ours with the sign of q alone
        reversed: the experiment behind the argument of docs/guide/flexible.md about the paper's sign of q; it breaks
        the half-body torque balance by 2 int q ds).
    """

    tension: bool = True
    torque_density: bool = True
    boundary: str = "full"
    equations: str = "derived"

    def __post_init__(self) -> None:
        for name in ("tension", "torque_density"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} = {getattr(self, name)!r}: give true or false")
        check_choice("boundary", self.boundary, BOUNDARIES)
        check_choice("equations", self.equations, EQUATIONS)
