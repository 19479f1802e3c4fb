"""What a run integrates and how its states are read: the right-hand side with its arguments, the
orientation of a state, the observation of a state (Omega and, for a flexible body, the shape
re-equilibrated at its phi) and the stability slope dOmega/dphi at a steady state.
"""

from collections.abc import Callable

import equinox as eqx
import jax
import numpy as np

from dynplate.dynamics.vector_field import (
    FlexibleField,
    observe_flexible,
)
from dynplate.numerics.chebyshev import ChebyshevInterpolant
from dynplate.numerics.trigonometric import TrigInterpolant

Progress = Callable[[float, str], None]  # (fraction done, what is happening)
# Most steps (accepted and rejected) of one segment: the static size of its step buffers (a direct
# flexible run's, whose steps each cost several equilibria, is the second).
SEGMENT_STEPS = 4096
DIRECT_SEGMENT_STEPS = 1


def _rigid_phi(y):
    return y


def _flexible_phi(y):
    return y.phi


class System(eqx.Module):
    """What is integrated (final class): the right-hand side, its arguments and how to read phi.

    rhs : (t, y, args) -> dy/dt; y is phi (rigid) or a FlexibleState (flexible).
    observe : (t, y, args) -> (y, Omega, diagnostics): for a flexible body y with the shape
        re-equilibrated at its phi and the coupling diagnostics of that equilibrium, without the shape
        sensitivity that only the time step needs, so saved output, events and the stability check
        cost one equilibrium each (rigid: diagnostics None).
    flexible : y is a FlexibleState (the direct quasi-static mode).
    shapes, shape_error : the tabulated quasi-static mode's theta*(phi) interpolant (y is then phi,
        integrated with the table's Omega*(phi) as args; trigonometric over every orientation, or
        Chebyshev on an aligning run's swept interval, :mod:`dynplate.dynamics.trajectory_table`) and its error
        estimate; None otherwise.
    The rigid functions are module-level and the flexible ones a pytree holding the body
    (:class:`~dynplate.dynamics.vector_field.FlexibleField`), so compilations are keyed on the problem's sizes
    and switches: a second run of the same scene compiles nothing.
    """

    rhs: Callable
    observe: Callable
    args: object
    flexible: bool = eqx.field(static=True)
    shapes: TrigInterpolant | ChebyshevInterpolant | None = None
    shape_error: jax.Array | None = None

    def phi(self, y):
        return self.phi_of(y)

    @property
    def phi_of(self) -> Callable:
        """y -> phi as a module-level function (hashable: a static argument of the controller)."""
        return _flexible_phi if self.flexible else _rigid_phi

    def omega(self, t, y):
        return self.observe(t, y, self.args)[1]

    @property
    def segment_steps(self) -> int:
        """The static size of a segment's step buffers: a direct flexible step costs several
        equilibria (up to tens of seconds on a fine grid), so its segments are one step each and the
        file and the progress bar follow the run step by step."""
        return DIRECT_SEGMENT_STEPS if self.flexible else SEGMENT_STEPS

    def with_phi(self, y, phi):
        return eqx.tree_at(lambda s: s.phi, y, phi) if self.flexible else phi


def scalar(value: float) -> np.ndarray:
    """A strongly typed float64 scalar (a 0-d NumPy array: no device dispatch to make it): a Python
    float would give a weakly typed one, whose different type makes every jitted function compile a
    second time once the values come from arrays."""
    return np.asarray(value, dtype=np.float64)


@eqx.filter_jit
def diagnose(field: FlexibleField, y, args):
    return field.diagnose(y, args)


@eqx.filter_jit
def _observe_rigid(system: System, y):
    return system.observe(0.0, y, system.args)


def observe(system: System, y):
    """(y, Omega, diagnostics) at one state, compiled once per problem (for a flexible body shared
    with :func:`dynplate.dynamics.period.quasi_static_period`)."""
    if system.flexible:
        return observe_flexible(system.rhs, y, system.args)
    return _observe_rigid(system, y)


def omega_slope(system: System, y) -> float:
    """dOmega/dphi along the quasi-static states, by a central difference of the observed Omega (for
    a flexible body each side re-equilibrates the shape); uses the run's one compiled observation."""
    step = 1e-5
    phi = float(system.phi(y))
    above = float(observe(system, system.with_phi(y, scalar(phi + step)))[1])
    below = float(observe(system, system.with_phi(y, scalar(phi - step)))[1])
    return (above - below) / (2 * step)
