"""dynplate: thin, flexible, slippery platelets in shear flow (2D Stokes BIM with Navier slip).

Public API (see README): describe a body with :class:`Platelet` and :class:`Discretization`, then ask
for :func:`rotation_rate`, :func:`bretherton_parameter` or :func:`critical_slip_length`. Call
:func:`enable_float64` first.
"""

from .analysis import CriticalSlip as CriticalSlip
from .analysis import RotationRate as RotationRate
from .analysis import aligned_angle as aligned_angle
from .analysis import bretherton_parameter as bretherton_parameter
from .analysis import critical_slip_length as critical_slip_length
from .analysis import omega_from_bretherton as omega_from_bretherton
from .analysis import rotation_rate as rotation_rate
from .analysis import tumbling_period as tumbling_period
from .beam import BeamModel as BeamModel
from .equilibrium import stable_state as stable_state
from .hdf5 import read_trajectory as read_trajectory
from .platelet import Discretization as Discretization
from .platelet import Platelet as Platelet
from .platelet import enable_float64 as enable_float64
from .rigid import RigidBody as RigidBody
from .rigid import assemble_rigid_body as assemble_rigid_body
from .scene import Scene as Scene
from .scene import load_scene as load_scene
from .validation import ParameterError as ParameterError

__version__ = "0.1.0"
