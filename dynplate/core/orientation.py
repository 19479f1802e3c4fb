"""The orientation of a platelet: phi modulo pi (the body is symmetric under phi -> phi + pi), the one
definition every module that reports an angle uses."""

import numpy as np


def wrap_orientation(phi):
    """phi (radians, a number or an array) modulo pi into [-pi/2, pi/2)."""
    wrapped = (np.asarray(phi, dtype=float) + np.pi / 2) % np.pi - np.pi / 2
    return float(wrapped) if wrapped.ndim == 0 else wrapped
