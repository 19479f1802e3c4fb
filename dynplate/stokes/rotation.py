"""The rotation of a free rigid platelet without time integration: Omega at an orientation with the
surface traction, and the Bretherton parameter.

For a rigid body with two mirror symmetries Omega(phi) = -1/2 + (B/2) cos 2 phi exactly (the project's
conventions, :mod:`dynplate.stokes.bretherton`), so B = 1 + 2 Omega(0); a flat rigid platelet aligns
(a stable root of Omega exists) iff B > 1 (the critical slip length where B = 1 is
:mod:`dynplate.stokes.critical_slip`). :func:`rotation_rate_to_tolerance` chooses the discretisation
for a requested accuracy (:mod:`dynplate.core.accuracy`).
"""

from dataclasses import dataclass

import numpy as np

from dynplate.core.accuracy import RIGID_LADDER, Refinement, refine
from dynplate.core.platelet import Discretization, Platelet
from dynplate.stokes.bretherton import BrethertonLaw
from dynplate.stokes.health import SolveHealth
from dynplate.stokes.rigid_body import AbstractRigidBody, assemble_rigid_body


@dataclass(frozen=True)
class RotationRate:
    """Omega of a free rigid platelet at angle phi, with its surface traction.

    omega : dphi/dt (negative: rotation with the vorticity).
    bretherton : B = 1 + 2 Omega(0).
    traction : (N, 2) fluid traction on the body, body frame, at the nodes ``nodes`` (N, 2) with
        outward normals ``normals`` and arclength weights ``weights``.
    quadrature_resolved : every far pair passed the near-field check.
    health : residual, condition estimate and rounding error of Omega (:mod:`dynplate.stokes.health`).
    """

    omega: float
    bretherton: float
    phi: float
    traction: np.ndarray
    nodes: np.ndarray
    normals: np.ndarray
    weights: np.ndarray
    quadrature_resolved: bool
    health: SolveHealth


def rotation_rate(
    platelet: Platelet,
    phi: float,
    discretization: Discretization = Discretization(),
    *,
    body: AbstractRigidBody | None = None,
) -> RotationRate:
    """Rotation rate and traction of ``platelet`` at orientation ``phi`` (radians) in u_inf = y e_x;
    ``body``: the platelet already assembled (on its own discretisation), else it is assembled here."""
    body = assemble_rigid_body(platelet, discretization) if body is None else body
    factorization = body.factor(platelet.slip_length)
    at_phi = body.free_motion(factorization, phi)
    at_zero = body.free_motion(factorization, 0.0)
    surface = body.surface
    return RotationRate(
        omega=float(at_phi.omega),
        bretherton=BrethertonLaw(float(at_zero.omega)).bretherton,
        phi=float(phi),
        traction=np.asarray(at_phi.traction),
        nodes=np.asarray(surface.nodes),
        normals=np.asarray(surface.node_normals),
        weights=np.asarray(surface.node_weights),
        quadrature_resolved=body.quadrature_resolved,
        health=body.health(factorization, platelet.slip_length),
    )


def bretherton_parameter(platelet: Platelet, discretization: Discretization = Discretization()) -> float:
    """Effective Bretherton parameter B = 1 + 2 Omega(0) of a rigid symmetric platelet."""
    body = assemble_rigid_body(platelet, discretization)
    return body.law(body.factor(platelet.slip_length)).bretherton


def rotation_rate_to_tolerance(platelet: Platelet, phi: float, tolerance: float) -> Refinement[RotationRate]:
    """:func:`rotation_rate` on the cheapest rung of the rigid ladder whose Omega is estimated to be
    within ``tolerance`` (absolute, in units of the shear rate) of the converged value."""
    return refine(
        lambda body: rotation_rate(platelet, phi, body=body),
        lambda r: (r.omega,),
        RIGID_LADDER,
        "omega",
        tolerance,
        platelet.aspect_ratio,
        relative=False,
        prepare=lambda d: assemble_rigid_body(platelet, d),
    )
