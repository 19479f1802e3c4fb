"""Derivatives of a flexible platelet suspension's intrinsic viscosity [eta] and first normal stress
coefficient (the tabulated stresslets of :mod:`dynplate.suspension.flexible_rheology`) in the slip
length, the rigidity, a/b and (Brownian) Pe.

At each angle of the periodic quasi-static table the implicit function theorem gives dOmega*/dp and
dS*/dp (:func:`~dynplate.sensitivity.quasi_static.state_tangents`); both interpolants are linear in
their samples, so their tangents are the interpolants of the samples' tangents. Then, exactly for the
discretised model:

- aligned (the drift has a stable root phi_c): S = S*(phi_c), dphi_c = -dOmega*(phi_c) / Omega*'(phi_c),
  dS = dS*(phi_c) + S*'(phi_c) dphi_c;
- tumbling: <S> = int S* / |Omega*| / int 1 / |Omega*|, so d<S> = <dS*> - <(S* - <S>) dOmega*/Omega*>,
  by the same doubled trapezoidal rule as <S> (:func:`~dynplate.numerics.orbit_average.orbit_average`);
- Brownian: the psi-average as for the rigid body (:func:`~dynplate.sensitivity.rheology.averaged_derivative`)
  with the table's series and the drift's change.

The flat body's law (the particle area, the thermal couple's stresslet) moves with a/b and the slip
(:func:`~dynplate.sensitivity.rheology.law_derivatives`), not with the rigidity.
"""

import numpy as np

from dynplate.core.validation import ComputationError
from dynplate.numerics.orbit_average import orbit_average
from dynplate.numerics.trigonometric import trig_interpolant
from dynplate.sensitivity.brownian import complex_change
from dynplate.sensitivity.quasi_static import PARAMETERS, StateTangents
from dynplate.sensitivity.rheology import LawDerivatives, averaged_derivative, coefficient_derivatives, zero_tangent
from dynplate.suspension.fokker_planck import OrientationStatistics
from dynplate.suspension.rheology import to_lab


def _series(interpolant) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(interpolant.cosines), np.asarray(interpolant.sines)


def flexible_rheology_derivatives(
    drift, tangents: StateTangents, flat: LawDerivatives, statistics: OrientationStatistics | None
) -> dict:
    """{parameter: (d[eta], dN)} of the flexible suspension of ``drift`` (a
    :class:`~dynplate.suspension.scene_drift.SceneDrift` with its periodic table), from the ``tangents``
    at the table's states and the flat law's derivatives ``flat``: deterministic where ``statistics``
    is None, else Brownian (then Pe as well)."""
    table, stresslet = drift.table, drift.bent_stresslets
    omega_changes = [trig_interpolant(tangents.omega[:, k]) for k in range(len(PARAMETERS))]
    stresslet_changes = [
        trig_interpolant(to_lab(table.angles, tangents.stresslet[:, k])) for k in range(len(PARAMETERS))
    ]
    flat_tangents = {
        name: flat.tangents[name][0] if name in flat.tangents else zero_tangent(flat.law) for name in PARAMETERS
    }
    if statistics is not None:
        along = {
            name: averaged_derivative(
                flat.law,
                flat_tangents[name],
                _series(stresslet.interpolant),
                _series(stresslet_changes[k]),
                drift.drift,
                statistics,
                complex_change(*_series(omega_changes[k])),
                0.0,
            )
            for k, name in enumerate(PARAMETERS)
        }
        no_change = np.zeros_like(np.asarray(stresslet.interpolant.cosines))
        along["peclet"] = averaged_derivative(
            flat.law,
            zero_tangent(flat.law),
            _series(stresslet.interpolant),
            (no_change, no_change),
            drift.drift,
            statistics,
            np.zeros(drift.drift.harmonics + 1, dtype=complex),
            1.0,
        )
        return along
    stable = drift.drift.stable_roots()
    if stable:
        phi_c = np.array([stable[0]])
        omega = table.omega_interpolant()
        slope = float(omega.derivative(phi_c[0]))
        mean = stresslet.at(phi_c)[0]
        turning = np.asarray(stresslet.interpolant.derivative(phi_c[0]))
        changes = [
            change.at(phi_c)[0] - turning * float(omega_change.at(phi_c)[0]) / slope
            for change, omega_change in zip(stresslet_changes, omega_changes)
        ]
    else:
        mean, changes = _orbit_changes(drift, stresslet, stresslet_changes, omega_changes)
    return {
        name: coefficient_derivatives(mean, change, flat.law.area, flat_tangents[name].area)
        for name, change in zip(PARAMETERS, changes)
    }


def _orbit_changes(drift, stresslet, stresslet_changes, omega_changes) -> tuple[np.ndarray, list[np.ndarray]]:
    """<S> and d<S>/dp over the tumbling orbit (module docstring), all averages by one doubled rule."""
    count = len(omega_changes)

    def integrands(phis: np.ndarray) -> np.ndarray:
        values = stresslet.at(phis)  # (n, 2, 2)
        ratios = (
            np.stack([change.at(phis) for change in omega_changes], axis=1) / np.asarray(drift.drift(phis))[:, None]
        )
        changes = np.stack([change.at(phis) for change in stresslet_changes], axis=1)
        return np.concatenate(
            [
                values[:, None],
                changes,
                values[:, None] * ratios[..., None, None],
                np.broadcast_to(ratios[..., None, None], ratios.shape + (2, 2)),
            ],
            axis=1,
        )

    average = orbit_average(integrands, drift.drift)
    if not average.converged:
        raise ComputationError(
            f"the orbit averages of the stresslet's derivatives are known only to {average.error_estimate:.2g} "
            f"(relative) with {average.points} angles: the orbit's bottleneck is too narrow"
        )
    value = np.asarray(average.value)
    mean, d_mean, weighted, ratios = (
        value[0],
        value[1 : 1 + count],
        value[1 + count : 1 + 2 * count],
        value[1 + 2 * count :],
    )
    return mean, [d_mean[k] - weighted[k] + mean * ratios[k] for k in range(count)]
