"""The ``sensitivities`` field of each command's record: the derivative of each headline result with
respect to each continuous scene parameter (keys as a scene or ``--set`` names them), and in physical
units as well where the scene has a ``[physical]`` section (:mod:`dynplate.sensitivity.physical`).

Which parameters each result is differentiated in:

- omega, critical-slip (rigid), a rigid scene's equilibrium, Brownian statistics and rheology:
  ``platelet.aspect_ratio`` and ``platelet.slip_length`` (forward mode through the BIM,
  :mod:`dynplate.sensitivity.rigid`);
- a flexible scene's equilibrium: ``platelet.aspect_ratio``, ``platelet.slip_length`` and
  ``platelet.rigidity`` (the implicit function theorem at the stable state, with the body moved with
  a/b on its panel layout, :mod:`dynplate.sensitivity.equilibrium`); the flexible critical slip:
  ``platelet.rigidity`` and ``platelet.aspect_ratio``;
- Brownian statistics: ``run.peclet`` as well (the Fokker-Planck tangent,
  :mod:`dynplate.sensitivity.brownian`), and a flexible platelet's a/b, slip and rigidity through its
  quasi-static drift; a flexible period: a/b, slip and rigidity (:mod:`dynplate.sensitivity.quasi_static`);
  a flexible suspension's rheology: a/b, slip and rigidity through its tabulated stresslets
  (:mod:`dynplate.sensitivity.flexible_rheology`).

What is not differentiated is listed under ``not_differentiated`` with the reason.
"""

import time
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from dynplate.core.platelet import Discretization, Platelet
from dynplate.core.scene import Scene
from dynplate.sensitivity.physical import (
    ASPECT_RATIO,
    PECLET,
    PHYSICAL_UNITS,
    RIGIDITY,
    SLIP_LENGTH,
    nondimensional_jacobian,
    physical_derivatives,
    physical_parameters,
)
from dynplate.sensitivity.rigid import RigidDerivatives, rigid_derivatives

if TYPE_CHECKING:
    from dynplate.coupled.coupling import CoupledProblem

METHOD = (
    "exact: forward-mode derivatives through the assembly and solves, the implicit function theorem at "
    "roots and fixed points (no finite differences), on the discretisation the results are computed on"
)
_SCENE_KEYS = {"aspect_ratio": ASPECT_RATIO, "slip_length": SLIP_LENGTH, "rigidity": RIGIDITY, "peclet": PECLET}


def _keyed(derivatives: dict) -> dict:
    """Derivatives keyed by the solver's names -> keyed by the scene's."""
    return {_SCENE_KEYS[key]: value for key, value in derivatives.items()}


def discretization_of(record: dict) -> Discretization:
    """The discretisation a record's results were computed on (its accuracy fields)."""
    return Discretization(record["resolution"], record["nodes_per_panel"], record["joint_levels"])


def sensitivity_record(
    parameters: dict,
    derivatives: dict,
    *,
    started: float,
    not_differentiated: dict | None = None,
    physical: dict | None = None,
) -> dict:
    """The ``sensitivities`` field: {result: {parameter: derivative}} at the ``parameters``' values."""
    record = {"parameters": parameters, "derivatives": derivatives, "method": METHOD}
    if not_differentiated:
        record["not_differentiated"] = not_differentiated
    if physical:
        record |= physical
    return record | {"wall_time_s": time.perf_counter() - started}


def _physical_part(
    scene: Scene, values: dict, derivatives: dict, *, peclet: float | None = None, rigid: RigidDerivatives | None = None
) -> dict | None:
    """The physical-units part of a record, where the scene has a [physical] section: ``peclet`` where
    the Peclet number comes from it (then ``rigid``'s resistance derivatives enter)."""
    if scene.physical is None:
        return None
    parameters = physical_parameters(scene.physical, rigid=scene.platelet.is_rigid)
    jacobian = nondimensional_jacobian(
        scene.physical,
        parameters,
        peclet=peclet,
        resistance=None if rigid is None else rigid.resistance,
        resistance_derivative=None if rigid is None else rigid.resistance_derivative,
    )
    # an input that moves a number the results are not differentiated in (a flexible body's a/b) has no
    # derivative: it is listed, not reported without that share
    differentiated = set().union(*(row.keys() for row in derivatives.values()))
    missing = {
        key: f"moves {', '.join(sorted(q for q in jacobian if key in jacobian[q] and q not in differentiated))}, "
        "which is not differentiated"
        for key in parameters
        if any(key in jacobian[q] and q not in differentiated for q in jacobian)
    }
    kept = {key: value for key, value in parameters.items() if key not in missing}
    part = {
        "physical_parameters": kept,
        "physical_units": {key: PHYSICAL_UNITS[key] for key in kept},
        "physical_derivatives": physical_derivatives(scene.physical, kept, jacobian, values, derivatives),
    }
    return part | ({"physical_not_differentiated": missing} if missing else {})


def omega_sensitivities(platelet: Platelet, discretization: Discretization, phi: float) -> dict:
    """dOmega(phi) and dB of a rigid platelet."""
    started = time.perf_counter()
    parameters = {SLIP_LENGTH: platelet.slip_length}
    if platelet.shape == "circle":  # Omega = -1/2 at every slip length: the circle has no slip to feel
        zero = {SLIP_LENGTH: 0.0}
        return sensitivity_record(
            parameters,
            {"omega": zero, "bretherton": zero},
            started=started,
            not_differentiated={ASPECT_RATIO: "a circle has none"},
        )
    rigid = rigid_derivatives(platelet, discretization)
    return sensitivity_record(
        {ASPECT_RATIO: platelet.aspect_ratio, **parameters},
        {"omega": _keyed(rigid.omega_derivative(phi)), "bretherton": _keyed(rigid.bretherton_derivative())},
        started=started,
    )


def critical_slip_sensitivities(platelet: Platelet, discretization: Discretization, found, rigidity: float) -> dict:
    """dlambda_c (and d(lambda_c / b)) of the critical slip ``found``: in a/b for a rigid body, in the
    rigidity for a flexible one (at the shape ``found.root_shape``)."""
    started = time.perf_counter()
    slip = found.slip_length
    if found.root_shape is None:
        rigid = rigid_derivatives(replace(platelet, slip_length=slip), discretization)
        d_slip = rigid.critical_slip_derivative()["aspect_ratio"]
        ratio = platelet.aspect_ratio
        return sensitivity_record(
            {ASPECT_RATIO: platelet.aspect_ratio},
            {"slip_length": {ASPECT_RATIO: d_slip}, "slip_over_b": {ASPECT_RATIO: ratio * d_slip + slip}},
            started=started,
        )
    from dynplate.core.model import BeamModel
    from dynplate.coupled.coupling import CoupledProblem
    from dynplate.sensitivity.equilibrium import critical_slip_derivative

    problem = CoupledProblem(replace(platelet, slip_length=slip), discretization, BeamModel())
    d_slip, residual = critical_slip_derivative(problem, np.asarray(found.root_shape), slip, rigidity)
    ratio = platelet.aspect_ratio
    return sensitivity_record(
        {RIGIDITY: rigidity, ASPECT_RATIO: ratio},
        {
            "slip_length": _keyed(d_slip),
            "slip_over_b": {RIGIDITY: ratio * d_slip["rigidity"], ASPECT_RATIO: ratio * d_slip["aspect_ratio"] + slip},
        },
        started=started,
    ) | {"krylov_residual": residual}


def rigid_equilibrium_sensitivities(scene: Scene, discretization: Discretization) -> dict:
    """dphi_c (and dn0(-1) = 0) of a rigid scene that aligns."""
    started = time.perf_counter()
    platelet = scene.platelet.platelet()
    rigid = rigid_derivatives(platelet, discretization)
    derivatives = {
        "phi_c": _keyed(rigid.aligned_angle_derivative()),
        "deflection": {ASPECT_RATIO: 0.0, SLIP_LENGTH: 0.0},
    }
    values = {"phi_c": rigid.aligned_angle(), "deflection": 0.0}
    return sensitivity_record(
        {ASPECT_RATIO: platelet.aspect_ratio, SLIP_LENGTH: platelet.slip_length},
        derivatives,
        started=started,
        physical=_physical_part(scene, values, derivatives),
    )


def flexible_equilibrium_sensitivities(
    scene: Scene, problem: "CoupledProblem", theta: np.ndarray, phi: float, rigidity: float
) -> dict:
    """dphi_c and dn0(-1) of a flexible scene's stable state (``theta``, ``phi``) on ``problem``."""
    from dynplate.elastic.deformation import deflection_of
    from dynplate.sensitivity.equilibrium import state_derivatives

    started = time.perf_counter()
    state = state_derivatives(problem, theta, phi, rigidity)
    derivatives = {"phi_c": _keyed(state.phi_c), "deflection": _keyed(state.deflection)}
    values = {"phi_c": phi, "deflection": deflection_of(problem.grid, theta)}
    return sensitivity_record(
        {ASPECT_RATIO: problem.platelet.aspect_ratio, SLIP_LENGTH: problem.platelet.slip_length, RIGIDITY: rigidity},
        derivatives,
        started=started,
        physical=_physical_part(scene, values, derivatives),
    ) | {"krylov_residual": state.krylov_residual}


def equilibrium_with_sensitivities(scene: Scene, **options) -> dict:
    """:func:`~dynplate.coupled.stable_state.stable_state` (``options`` its keywords) with its
    ``sensitivities`` (None where no stable state converged), from the state it reports."""
    from dynplate.coupled.stable_state import stable_state

    kept: dict = {}
    record = stable_state(scene, kept=kept, **options)
    if not kept["converged"]:
        return record | {"sensitivities": None}
    final = kept["final"]
    if final is None:
        return record | {"sensitivities": rigid_equilibrium_sensitivities(scene, kept["discretization"])}
    found = flexible_equilibrium_sensitivities(scene, kept["problem"], final.theta, final.phi, final.rigidity)
    return record | {"sensitivities": found}


def period_with_sensitivities(scene: Scene, **options) -> dict:
    """:func:`~dynplate.dynamics.period.quasi_static_period` (``options`` its keywords) with its
    ``sensitivities`` (None where no period was found), from the states of the grid it reports."""
    from dynplate.dynamics.period import quasi_static_period

    kept: dict = {}
    record = quasi_static_period(scene, kept=kept, **options)
    states = kept.get(discretization_of(record))
    if record["period"] is None or states is None:
        return record | {"sensitivities": None}
    problem, sampler, angles = states
    thetas = np.stack([sampler.found[float(phi)][0] for phi in angles])
    derivatives = period_sensitivities(
        scene, problem, thetas, angles, sampler.sample(angles), record["period"], record["quadrature_tolerance"]
    )
    return record | {"sensitivities": derivatives}


def period_sensitivities(
    scene: Scene, problem: "CoupledProblem", thetas, phis, omegas, period: float, tolerance: float
) -> dict:
    """dT of a flexible platelet's quasi-static period in the slip, the rigidity and a/b, from the
    quadrature's states (``thetas`` at ``phis``, rotation rates ``omegas``) on ``problem``, to the
    period's quadrature ``tolerance`` (:func:`~dynplate.sensitivity.quasi_static.period_derivatives`)."""
    from dynplate.sensitivity.quasi_static import period_derivatives

    started = time.perf_counter()
    platelet = problem.platelet
    rigidity = scene.platelet.rigidity
    found = period_derivatives(
        problem, np.asarray(thetas), np.asarray(phis), np.asarray(omegas), platelet.slip_length, rigidity, tolerance
    )
    derivatives = {"period": _keyed(found.period)}
    return sensitivity_record(
        {ASPECT_RATIO: platelet.aspect_ratio, SLIP_LENGTH: platelet.slip_length, RIGIDITY: rigidity},
        derivatives,
        started=started,
        physical=_physical_part(scene, {"period": period}, derivatives),
    ) | {"solve_residual": found.residual, "angles_differentiated": found.nodes, "error_estimate": found.error_estimate}


BROWNIAN_RESULTS = ("mean_cos_2phi", "mean_sin_2phi", "order_parameter", "mean_rotation_rate")


def table_tangents(scene: Scene, drift):
    """dOmega*/dp and dS*/dp at every state of a flexible scene's periodic quasi-static table
    (:func:`~dynplate.sensitivity.quasi_static.state_tangents`)."""
    from dynplate.sensitivity.quasi_static import state_tangents

    table = drift.table
    return state_tangents(
        drift.problem, table.theta, table.angles, scene.platelet.platelet().slip_length, scene.platelet.rigidity
    )


def brownian_sensitivities(scene: Scene, drift, statistics, *, peclet_from_physical: bool, tangents=None) -> dict:
    """The Brownian moments' derivatives: in Pe always, in a/b and slip through B for a rigid
    platelet, in a/b, slip and rigidity through the quasi-static drift Omega*(phi) for a flexible one
    (dOmega*/dp at the table's angles, :mod:`dynplate.sensitivity.quasi_static`, carried to the drift's
    Fourier coefficients) (``drift`` a :class:`~dynplate.suspension.scene_drift.SceneDrift`,
    ``statistics`` its steady distribution; ``tangents``: the table's, where already made,
    :func:`table_tangents`)."""
    from dynplate.sensitivity.brownian import statistics_derivative

    started = time.perf_counter()
    platelet = scene.platelet.platelet()
    peclet = statistics.peclet
    solve_residual = None
    along = {PECLET: statistics_derivative(drift.drift, statistics, d_peclet=1.0)}
    parameters = {PECLET: peclet}
    not_differentiated = {}
    rigid = None
    if platelet.shape != "circle" and (
        scene.platelet.is_rigid or (scene.physical is not None and peclet_from_physical)
    ):
        rigid = rigid_derivatives(platelet, discretization_of(drift.record))
    if scene.platelet.is_rigid and rigid is not None:
        for key, value in _keyed(rigid.bretherton_derivative()).items():
            along[key] = statistics_derivative(drift.drift, statistics, d_cosines=np.array([0.0, 0.5 * value]))
        parameters |= {ASPECT_RATIO: platelet.aspect_ratio, SLIP_LENGTH: platelet.slip_length}
    elif not scene.platelet.is_rigid and drift.table is not None and drift.table.periodic:
        from dynplate.sensitivity.quasi_static import PARAMETERS

        table = drift.table
        tangents = tangents if tangents is not None else table_tangents(scene, drift)
        for k, name in enumerate(PARAMETERS):  # the drift's Fourier coefficients are linear in its samples
            change = table.layout.interpolant(tangents.omega[:, k])
            along[_SCENE_KEYS[name]] = statistics_derivative(
                drift.drift, statistics, d_cosines=np.asarray(change.cosines), d_sines=np.asarray(change.sines)
            )
        parameters |= {
            ASPECT_RATIO: platelet.aspect_ratio,
            SLIP_LENGTH: platelet.slip_length,
            RIGIDITY: scene.platelet.rigidity,
        }
        solve_residual = tangents.residual
    elif not scene.platelet.is_rigid:
        reason = "the quasi-static table covers part of a turn only (an aligning trajectory's)"
        not_differentiated = {ASPECT_RATIO: reason, SLIP_LENGTH: reason, RIGIDITY: reason}
    derivatives = {name: {key: moments[name] for key, moments in along.items()} for name in BROWNIAN_RESULTS}
    values = {name: getattr(statistics, name, None) for name in BROWNIAN_RESULTS}
    values["order_parameter"] = float(np.hypot(statistics.mean_cos_2phi, statistics.mean_sin_2phi))
    physical = _physical_part(scene, values, derivatives, peclet=peclet if peclet_from_physical else None, rigid=rigid)
    record = sensitivity_record(
        parameters, derivatives, started=started, not_differentiated=not_differentiated, physical=physical
    ) | {"peclet_from": "physical" if peclet_from_physical else "given"}
    return record if solve_residual is None else record | {"solve_residual": solve_residual}


RHEOLOGY_RESULTS = ("intrinsic_viscosity", "normal_stress_coefficient")


def rheology_sensitivities(
    scene: Scene, drift, statistics, rheology, *, peclet_from_physical: bool, tangents=None
) -> dict:
    """d[eta] and d(normal stress coefficient) of a platelet suspension (Brownian where ``statistics``,
    the steady distribution, is given; then in Pe as well): a rigid platelet's in a/b and the slip
    (:mod:`dynplate.sensitivity.rheology`), a flexible one's in a/b, the slip and the rigidity through
    its tabulated stresslets (:mod:`dynplate.sensitivity.flexible_rheology`; ``tangents``: the table's,
    where already made, :func:`table_tangents`)."""
    from dynplate.sensitivity.rheology import (
        brownian_derivative,
        deterministic_derivative,
        law_derivatives,
        zero_tangent,
    )

    started = time.perf_counter()
    platelet = scene.platelet.platelet()
    if platelet.shape == "circle":
        reason = "a circle has no aspect ratio"
        return sensitivity_record(
            {}, {}, started=started, not_differentiated={ASPECT_RATIO: reason, SLIP_LENGTH: reason}
        )
    laws = law_derivatives(platelet, discretization_of(drift.record))
    parameters = {ASPECT_RATIO: platelet.aspect_ratio, SLIP_LENGTH: platelet.slip_length}
    solve_residual = None
    if scene.platelet.is_rigid:
        bretherton = 1.0 + 2.0 * laws.omega_zero
        along: dict = {}
        for key, (tangent, d_omega) in laws.tangents.items():
            if statistics is None:
                along[key] = deterministic_derivative(laws.law, tangent, bretherton, 2.0 * d_omega)
            else:
                along[key] = brownian_derivative(laws.law, tangent, drift.drift, statistics, 2.0 * d_omega, 0.0)
        if statistics is not None:
            along["peclet"] = brownian_derivative(laws.law, zero_tangent(laws.law), drift.drift, statistics, 0.0, 1.0)
    else:
        from dynplate.sensitivity.flexible_rheology import flexible_rheology_derivatives

        tangents = tangents if tangents is not None else table_tangents(scene, drift)
        along = flexible_rheology_derivatives(drift, tangents, laws, statistics)
        parameters[RIGIDITY] = scene.platelet.rigidity
        solve_residual = tangents.residual
    if statistics is not None:
        parameters[PECLET] = statistics.peclet
    derivatives = {
        name: {_SCENE_KEYS[key]: pair[index] for key, pair in along.items()}
        for index, name in enumerate(RHEOLOGY_RESULTS)
    }
    values = {
        "intrinsic_viscosity": rheology.intrinsic_viscosity,
        "normal_stress_coefficient": rheology.normal_stress_coefficient,
    }
    rigid = None
    if statistics is not None and peclet_from_physical:
        rigid = rigid_derivatives(platelet, discretization_of(drift.record))
    physical = _physical_part(
        scene,
        values,
        derivatives,
        peclet=statistics.peclet if statistics is not None and peclet_from_physical else None,
        rigid=rigid,
    )
    record = sensitivity_record(parameters, derivatives, started=started, physical=physical)
    return record if solve_residual is None else record | {"solve_residual": solve_residual}
