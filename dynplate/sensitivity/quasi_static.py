"""Derivatives of a flexible platelet's quasi-static rotation rate Omega*(phi) and of its tumbling period
in the slip length, the rigidity and the aspect ratio, by the implicit function theorem at each state.
At a fixed orientation phi the quasi-static shape theta* solves G(theta; phi, p) = theta (the coupled
map, :func:`~dynplate.coupled.coupling.coupled_step`), p = (lambda/a, sigma-tilde, a/b), and Omega* =
Omega(theta*; phi, p). Then dtheta*/dp = (I - dG/dtheta)^-1 dG/dp (the Jacobian formed by one batch of
M + 3 forward-mode passes, the shape, a/b, the slip and the rigidity, whose surface tangents cost little
each: :mod:`dynplate.stokes.free_motion`; one LU for the three) and
dOmega*/dp = dOmega/dp + dOmega/dtheta dtheta*/dp, and the bent body's stresslet S*
(:mod:`dynplate.suspension.flexible_rheology`) likewise, from the same passes; along a/b the body moves
on its panel layout (:mod:`dynplate.sensitivity.flexible_geometry`). The period T = 2 pi mean(1 / |Omega*|) over the
quadrature's N uniform angles in [0, pi) (:func:`~dynplate.dynamics.period.quasi_static_period`) gives
dT/dp = -2 pi mean(sign(Omega*) dOmega*/dp / Omega*^2), the derivative of the discrete period on its own
angles and grid; dOmega*/dp is computed on a subset of the angles and interpolated by its Fourier series
to the rest, the subset doubled until dT's estimated error meets the period's tolerance
(:func:`period_derivatives`).
"""

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from scipy.signal import resample

from dynplate.core.validation import ComputationError
from dynplate.coupled.coupling import CoupledProblem, FlexibleBody, coupled_response
from dynplate.geometry.shapes import ProfileLayout, profile_layout
from dynplate.runtime.program_cache import persistent_jit
from dynplate.sensitivity.equilibrium import with_slip
from dynplate.sensitivity.flexible_geometry import body_at_aspect_ratio
from dynplate.stokes.stresslet import body_stresslet

PARAMETERS = ("slip_length", "rigidity", "aspect_ratio")


@persistent_jit(static_argnames="layout")
def _state_tangent(body: FlexibleBody, theta, phi, slip_length, rigidity, aspect_ratio, layout: ProfileLayout):
    """(dOmega*/dp (3,), dS*/dp (3, 2, 2) of the body-frame stresslet, the relative residual of the
    linear solve) at the quasi-static state ``theta`` at ``phi``: one program for every state of a
    layout, whatever their number."""

    def step(x, slip, stiffness, ratio):
        beam, surface, motion, _ = coupled_response(body_at_aspect_ratio(body, layout, ratio), x, phi, slip, stiffness)
        return beam.theta - x, motion.omega, body_stresslet(surface, motion.traction, slip)

    # One batch of M + 3 forward passes: the map's Jacobian in theta and its columns in the slip, the
    # rigidity and a/b. The surface's tangents cost little each (the graded rule is differentiated once
    # per state, :mod:`dynplate.stokes.free_motion`), so the full Jacobian beats Krylov solves.
    count = theta.shape[0]
    parts = jax.jacfwd(lambda y: step(y[:count], *y[count:]))(
        jnp.concatenate([theta, jnp.stack([slip_length, rigidity, aspect_ratio])])
    )
    shape_jacobian, omega_gradient, stresslet_gradient = (part[..., :count] for part in parts)
    shape_forcing, omega_forcing, stresslet_forcing = (part[..., count:] for part in parts)  # (slip, rigidity, a/b)
    change = jnp.linalg.solve(shape_jacobian, -shape_forcing)  # (M, 3): dtheta*/dp
    residual = jnp.linalg.norm(shape_jacobian @ change + shape_forcing) / jnp.linalg.norm(shape_forcing)
    stresslet = stresslet_forcing + jnp.einsum("ijm,mk->ijk", stresslet_gradient, change)
    return omega_forcing + omega_gradient @ change, jnp.moveaxis(stresslet, -1, 0), residual


@dataclass(frozen=True)
class StateTangents:
    """dOmega*/dp (N, 3) and dS*/dp (N, 3, 2, 2) (body frame) at N quasi-static states, p = (slip,
    rigidity, a/b), and the largest relative residual of their linear solves."""

    omega: np.ndarray
    stresslet: np.ndarray
    residual: float


def state_tangents(
    problem: CoupledProblem, thetas: np.ndarray, phis: np.ndarray, slip_length: float, rigidity: float
) -> StateTangents:
    """The tangents (:class:`StateTangents`) at the quasi-static states ``thetas`` (N, M) at ``phis``
    of ``problem``."""
    body = with_slip(problem)
    layout = profile_layout(problem.platelet, problem.discretization)
    scalars = [jnp.asarray(v, dtype=float) for v in (slip_length, rigidity, problem.platelet.aspect_ratio)]
    omegas, stresslets, residuals = zip(
        *(
            _state_tangent(
                body, jnp.asarray(theta, dtype=float), jnp.asarray(phi, dtype=float), *scalars, layout=layout
            )
            for theta, phi in zip(thetas, phis)
        )
    )
    found = StateTangents(
        np.stack([np.asarray(t) for t in omegas]),
        np.stack([np.asarray(t) for t in stresslets]),
        float(max(float(r) for r in residuals)),
    )
    finite = np.isfinite(found.omega).all(axis=1) & np.isfinite(found.stresslet).all(axis=(1, 2, 3))
    if not finite.all():
        raise ComputationError(
            f"the quasi-static shape's sensitivity solve gave no finite derivative at phi = "
            f"{float(np.asarray(phis)[~finite][0]):.6g} (a singular I - dG/dtheta: the state sits at a fold "
            "of the quasi-static manifold)"
        )
    return found


FIRST_NODES = 8  # the quadrature angles dOmega*/dp starts on (every N/8th), doubled until dT settles
# A doubling that cuts dT's change at least this much shows the Fourier interpolation converging
# geometrically: the error of the finer dT is then estimated at the observed rate (below).
GEOMETRIC_RATE = 0.1


@dataclass(frozen=True)
class PeriodDerivatives:
    """dT/dp by parameter name, and how they were made: dOmega*/dp computed at ``nodes`` of the
    quadrature's angles and interpolated to the rest, with the estimated relative error of dT from the
    last doublings (:func:`period_derivatives`; 0 when every angle was computed at once) and the linear
    solves' largest relative residual."""

    period: dict
    nodes: int
    error_estimate: float
    residual: float


def period_derivatives(
    problem: CoupledProblem,
    thetas: np.ndarray,
    phis: np.ndarray,
    omegas: np.ndarray,
    slip_length: float,
    rigidity: float,
    tolerance: float,
) -> PeriodDerivatives:
    """dT/d(slip, rigidity, a/b) of the period T = 2 pi mean(1/|Omega*|) on the quadrature's N uniform
    angles ``phis`` in [0, pi) (states ``thetas``, rates ``omegas``): dT/dp = -2 pi mean(sign(Omega*)
    dOmega*/dp / Omega*^2). dOmega*/dp, smooth and pi-periodic in phi, is computed on every (N/K)th angle
    and interpolated to the others by its Fourier series (spectrally accurate), K = 8, 16, ... doubled
    until dT's estimated relative error is at most ``tolerance`` (the period's own) or K = N. The
    estimate is the change from the last doubling, or, where each component's change fell at least
    1/GEOMETRIC_RATE-fold from the doubling before (geometric convergence at the rate r, the ratio of
    the two changes), the tail r/(1 - r) of that change: the finer dT's own error at the observed rate
    (the tumbling example at K = 32: estimated 2e-11, and it differs from K = 64 by 1.5e-11; the change
    alone, 2.5e-7, would have asked for K = 64, twice the states)."""
    count = len(phis)
    weights = -np.sign(omegas) / omegas**2
    computed: dict[int, np.ndarray] = {}
    residuals = [0.0]

    def tangents_on(indices) -> np.ndarray:
        missing = [i for i in indices if i not in computed]
        if missing:
            found = state_tangents(problem, thetas[missing], phis[missing], slip_length, rigidity)
            computed.update(zip(missing, found.omega))
            residuals.append(found.residual)
        return np.stack([computed[i] for i in indices])

    nodes, previous, last_change, estimate = min(FIRST_NODES, count), None, None, 0.0
    while True:
        coarse = tangents_on(list(range(0, count, count // nodes)))
        on_all = coarse if nodes == count else resample(coarse, count, axis=0)
        change = 2.0 * math.pi * np.mean(weights[:, None] * on_all, axis=0)
        if previous is not None:
            relative = np.abs(change - previous) / np.abs(change)
            estimate = float(np.max(relative))
            if last_change is not None and np.all(relative <= GEOMETRIC_RATE * last_change):
                # converging geometrically at the rate r: the finer dT's own error, the tail r/(1 - r)
                # of the change (a component that stopped changing has none)
                rate = np.divide(relative, last_change, out=np.zeros_like(relative), where=last_change > 0)
                estimate = float(np.max(relative * rate / (1.0 - rate)))
            last_change = relative
        if nodes == count or (previous is not None and estimate <= tolerance):
            break
        previous, nodes = change, min(2 * nodes, count)
    return PeriodDerivatives(
        {name: float(value) for name, value in zip(PARAMETERS, change)}, nodes, estimate, max(residuals)
    )
