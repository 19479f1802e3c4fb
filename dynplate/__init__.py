"""dynplate: thin, flexible, slippery platelets in shear flow (2D Stokes BIM with Navier slip).

Public API: every command of the command line as a function (:mod:`dynplate.api`): :func:`omega`,
:func:`critical_slip`, :func:`simulate`, :func:`analyze`, :func:`plot`, :func:`equilibrium`,
:func:`period`, :func:`brownian`, :func:`rheology`, :func:`infer`, :func:`sweep`, :func:`plot_sweep`, each
returning a
result with the fields the command prints; the scenes they take (:class:`Scene`, :func:`load_scene`)
and the lower-level answers for a rigid body (:class:`Platelet`, :class:`Discretization`,
:func:`rotation_rate`, :func:`bretherton_parameter`, :func:`critical_slip_length`). Call
:func:`enable_float64` first.

The names below are re-exported lazily (PEP 562): ``import dynplate`` loads no JAX, so the command
line answers ``--help`` and rejects bad input at once; the first use of a computing name imports it.
"""

import importlib
import importlib.metadata
from typing import TYPE_CHECKING

__version__ = importlib.metadata.version("dynplate")

_EXPORTS = {
    "omega": "api.rigid",
    "critical_slip": "api.rigid",
    "simulate": "api.runs",
    "analyze": "api.runs",
    "plot": "api.runs",
    "equilibrium": "api.flexible",
    "period": "api.flexible",
    "brownian": "api.suspension",
    "rheology": "api.suspension",
    "infer": "api.inference",
    "sensitivities": "api.inference",
    "sweep": "api.sweeps",
    "plot_sweep": "api.sweeps",
    "Result": "api.result",
    "Trajectory": "io.trajectory",
    "CriticalSlip": "stokes.critical_slip",
    "RotationRate": "stokes.rotation",
    "bretherton_parameter": "stokes.rotation",
    "critical_slip_length": "stokes.critical_slip",
    "rotation_rate": "stokes.rotation",
    "BrethertonLaw": "stokes.bretherton",
    "BeamModel": "core.model",
    "stable_state": "coupled.stable_state",
    "read_trajectory": "io.trajectory",
    "Discretization": "core.platelet",
    "Platelet": "core.platelet",
    "enable_float64": "core.platelet",
    "RigidBody": "stokes.rigid_body",
    "assemble_rigid_body": "stokes.rigid_body",
    "Scene": "core.scene",
    "load_scene": "core.scene",
    "ComputationError": "core.validation",
    "ParameterError": "core.validation",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'dynplate' has no attribute {name!r}")


if TYPE_CHECKING:  # explicit imports for type checkers and IDEs
    from dynplate.api.flexible import equilibrium, period  # noqa: F401
    from dynplate.api.inference import infer, sensitivities  # noqa: F401
    from dynplate.api.result import Result  # noqa: F401
    from dynplate.api.rigid import critical_slip, omega  # noqa: F401
    from dynplate.api.runs import analyze, plot, simulate  # noqa: F401
    from dynplate.api.suspension import brownian, rheology  # noqa: F401
    from dynplate.api.sweeps import plot_sweep, sweep  # noqa: F401
    from dynplate.core.model import BeamModel  # noqa: F401
    from dynplate.core.platelet import Discretization, Platelet, enable_float64  # noqa: F401
    from dynplate.core.scene import Scene, load_scene  # noqa: F401
    from dynplate.core.validation import ComputationError, ParameterError  # noqa: F401
    from dynplate.coupled.stable_state import stable_state  # noqa: F401
    from dynplate.io.trajectory import (
        Trajectory,  # noqa: F401
        read_trajectory,  # noqa: F401
    )
    from dynplate.stokes.bretherton import BrethertonLaw  # noqa: F401
    from dynplate.stokes.critical_slip import (
        CriticalSlip,  # noqa: F401
        critical_slip_length,  # noqa: F401
    )
    from dynplate.stokes.rigid_body import RigidBody, assemble_rigid_body  # noqa: F401
    from dynplate.stokes.rotation import (  # noqa: F401
        RotationRate,
        bretherton_parameter,
        rotation_rate,  # noqa: F401
    )
