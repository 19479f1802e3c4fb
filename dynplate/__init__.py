"""dynplate: thin, flexible, slippery platelets in shear flow (2D Stokes BIM with Navier slip).

Public API (see README): describe a body with :class:`Platelet` and :class:`Discretization`, then ask
for :func:`rotation_rate`, :func:`bretherton_parameter` or :func:`critical_slip_length`. Call
:func:`enable_float64` first.

The names below are re-exported lazily (PEP 562): ``import dynplate`` loads no JAX, so the command
line answers ``--help`` and rejects bad input at once; the first use of a computing name imports it.
"""

import importlib
import importlib.metadata
from typing import TYPE_CHECKING

__version__ = importlib.metadata.version("dynplate")

_EXPORTS = {
    "CriticalSlip": "analysis",
    "RotationRate": "analysis",
    "bretherton_parameter": "analysis",
    "critical_slip_length": "analysis",
    "rotation_rate": "analysis",
    "BrethertonLaw": "bretherton",
    "BeamModel": "model",
    "stable_state": "equilibrium",
    "read_trajectory": "hdf5",
    "Discretization": "platelet",
    "Platelet": "platelet",
    "enable_float64": "platelet",
    "RigidBody": "rigid",
    "assemble_rigid_body": "rigid",
    "Scene": "scene",
    "load_scene": "scene",
    "ComputationError": "validation",
    "ParameterError": "validation",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'dynplate' has no attribute {name!r}")


if TYPE_CHECKING:  # explicit imports for type checkers and IDEs
    from .analysis import CriticalSlip, RotationRate, bretherton_parameter  # noqa: F401
    from .analysis import critical_slip_length, rotation_rate  # noqa: F401
    from .bretherton import BrethertonLaw  # noqa: F401
    from .equilibrium import stable_state  # noqa: F401
    from .hdf5 import read_trajectory  # noqa: F401
    from .model import BeamModel  # noqa: F401
    from .platelet import Discretization, Platelet, enable_float64  # noqa: F401
    from .rigid import RigidBody, assemble_rigid_body  # noqa: F401
    from .scene import Scene, load_scene  # noqa: F401
    from .validation import ComputationError, ParameterError  # noqa: F401
