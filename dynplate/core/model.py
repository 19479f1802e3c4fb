"""Which effects the flexible beam includes: the ``[model]`` section of a scene (paper Sec. II B).

Static switches: each variant compiles its own graph, and only the effects a scene calls for are in it.
Kept free of JAX so that scenes validate before any heavy import.
"""

from dataclasses import dataclass, replace

from dynplate.core.validation import ParameterError, check_choice

BOUNDARIES = ("full", "free", "unloaded")
EQUATIONS = ("derived", "printed", "reversed_torque_density")
SHAPE_DYNAMICS = ("quasi_static", "dynamic")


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
    shape_dynamics : "quasi_static" (the shape in equilibrium with the load at every orientation, the
        paper's model) or "dynamic" (the shape a state of its own, :mod:`dynplate.coupled.dynamic_shape`:
        tension, torque density and loaded edge pieces are then part of the one equation set, so the
        three switches above must keep their defaults).
    """

    tension: bool = True
    torque_density: bool = True
    boundary: str = "full"
    equations: str = "derived"
    shape_dynamics: str = "quasi_static"

    def __post_init__(self) -> None:
        for name in ("tension", "torque_density"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} = {getattr(self, name)!r}: give true or false")
        check_choice("boundary", self.boundary, BOUNDARIES)
        check_choice("equations", self.equations, EQUATIONS)
        check_choice("shape_dynamics", self.shape_dynamics, SHAPE_DYNAMICS)
        if self.shape_dynamics == "dynamic" and replace(self, shape_dynamics="quasi_static") != BeamModel():
            raise ParameterError(
                'shape_dynamics = "dynamic" takes the complete model (tension, torque density, loaded '
                "edge pieces): leave tension, torque_density, boundary and equations at their defaults"
            )
