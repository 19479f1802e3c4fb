"""Loads on the rigid, undeformed platelet (paper Figs. 7 and 10, Eq. 15): the beam loads of Eqs. (6-8)
from the BIM traction of the flat body, at its stable angle phi_c where it aligns, else at phi = 0 (the
paper's choice for Fig. 7).

Near the centre q is even and g_n, q' are odd in s, so the centre values come from the beam grid's
polynomial end rows (exact for the last panel's polynomial): q(0), and the slopes g_n'(0) = lim g_n/s and
q''(0) = lim q'/s whose ratio is q'/g_n as s -> 0.
"""

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from dynplate.core.platelet import Discretization, Platelet
from dynplate.elastic.beam_grid import beam_grid
from dynplate.elastic.loads import beam_loads
from dynplate.stokes.rigid_body import assemble_rigid_body


@dataclass(frozen=True)
class FlatLoads:
    """Beam loads of the flat platelet at orientation ``phi`` (nondimensional: a, eta gamma-dot).

    s, normal, torque_density, torque_density_slope : g_n, q, q' at the beam nodes on (-L, 0).
    centre_torque_density : q(0).  centre_normal_slope : g_n'(0).  centre_torque_curvature : q''(0).
    edge_* : at s = -L: q(-L), g_n(-L), q'(-L), F_E,n, F_E,s, T_E.  aligned : phi is phi_c.
    """

    platelet: Platelet
    phi: float
    aligned: bool
    s: np.ndarray
    normal: np.ndarray
    torque_density: np.ndarray
    torque_density_slope: np.ndarray
    centre_torque_density: float
    centre_normal_slope: float
    centre_torque_curvature: float
    edge_torque_density: float
    edge_normal: float
    edge_torque_density_slope: float
    edge_force_n: float
    edge_force_s: float
    edge_torque: float

    @property
    def centre_ratio(self) -> float:
        """q'/g_n as s -> 0 (= q''(0)/g_n'(0))."""
        return self.centre_torque_curvature / self.centre_normal_slope

    @property
    def edge_ratio(self) -> float:
        """q'/g_n at s = -L."""
        return self.edge_torque_density_slope / self.edge_normal


def flat_loads(
    platelet: Platelet, discretization: Discretization = Discretization(), phi: float | None = None
) -> FlatLoads:
    """Loads on the undeformed ``platelet`` at ``phi``; by default at phi_c where the body aligns, else
    at phi = 0."""
    body = assemble_rigid_body(platelet, discretization)
    factorization = body.factor(platelet.slip_length)
    law = body.law(factorization)
    aligned = phi is None and law.aligns
    angle = (law.aligned_angle if law.aligns else 0.0) if phi is None else float(phi)
    motion = body.free_motion(factorization, angle)
    grid = beam_grid(body.shape)
    loads = beam_loads(grid, body.surface, motion.traction, jnp.zeros(grid.size))
    derivative, right, left = (np.asarray(m) for m in (grid.derivative, grid.right_end, grid.left_end))
    normal, q, q_slope = (np.asarray(v) for v in (loads.normal, loads.torque_density, loads.torque_density_slope))
    return FlatLoads(
        platelet=platelet,
        phi=angle,
        aligned=aligned,
        s=np.asarray(grid.s),
        normal=normal,
        torque_density=q,
        torque_density_slope=q_slope,
        centre_torque_density=float(right @ q),
        centre_normal_slope=float(right @ (derivative @ normal)),
        centre_torque_curvature=float(right @ (derivative @ q_slope)),
        edge_torque_density=float(loads.torque_density_at_edge),
        edge_normal=float(left @ normal),
        edge_torque_density_slope=float(left @ q_slope),
        edge_force_n=float(loads.edge_force_n),
        edge_force_s=float(loads.edge_force_s),
        edge_torque=float(loads.edge_torque),
    )
