"""The forward model of a fit: the observed quantities and their exact Jacobian in the fitted parameters at
one set of values, from the building blocks of :mod:`dynplate.sensitivity`. A rigid platelet is
evaluated directly (the odd system for Omega(0), B, phi_c, the period and zeta_r; the stresslet law for
[eta]; the Fokker-Planck solution and its tangent for the Brownian moments), its assembled system kept
between evaluations where a/b is not fitted (a fit of the slip assembles once). A flexible one's stable
state is :func:`~dynplate.coupled.stable_state.stable_state` with its sensitivities, its period
:func:`~dynplate.sensitivity.tasks.period_with_sensitivities`, its Brownian moments and [eta] those of
its quasi-static table (:mod:`dynplate.sensitivity.tasks`). Values in physical units, and
derivatives in physical inputs, follow by the chain rule (:mod:`dynplate.sensitivity.physical`). A
quantity the model does not produce at these values (phi_c of a platelet that tumbles, the period of one
that aligns, no stable state) is NaN, with the reason.
"""

import math
from dataclasses import dataclass

import numpy as np

from dynplate.core.scene import Scene
from dynplate.inference.observations import Observation
from dynplate.inference.parameters import FitParameter, scene_at
from dynplate.sensitivity.physical import (
    ASPECT_RATIO,
    PECLET,
    RIGIDITY,
    SLIP_LENGTH,
    chained,
    nondimensional_jacobian,
    physical_output,
)
from dynplate.suspension.scene_drift import has_peclet

_KEYS = {"aspect_ratio": ASPECT_RATIO, "slip_length": SLIP_LENGTH, "rigidity": RIGIDITY}
CORRECTOR_TOLERANCE = 1e-13  # a corrected state's fixed-point change: far below the fit's tolerance
_CHANGES_ASPECT_RATIO = ("platelet.aspect_ratio", "physical.length", "physical.thickness")


@dataclass(frozen=True)
class Prediction:
    """The observed quantities' model values (NaN where not produced), their Jacobian (observations x
    parameters) and, where some value is missing, why (``message``)."""

    values: np.ndarray
    jacobian: np.ndarray
    message: str | None = None


def _keyed(derivatives: dict) -> dict:
    return {_KEYS.get(key, key): value for key, value in derivatives.items()}


class ForwardModel:
    """The observations' model values as a function of the fitted parameters' values (module
    docstring). ``peclet``: the Peclet number of Brownian observables when neither the scene's
    ``run.peclet`` nor its [physical] temperature and depth give it."""

    def __init__(self, scene: Scene, parameters: list[FitParameter], observations: list[Observation], peclet=None):
        self.scene, self.parameters, self.observations, self.peclet = scene, parameters, observations, peclet
        self.tasks = {o.task for o in observations}
        self.with_aspect_ratio = any(p.key in _CHANGES_ASPECT_RATIO for p in parameters)
        self.evaluations = 0
        self.solvers: dict = {}  # compiled least-squares solves by free parameters (dynplate.inference.fit)
        self._warm = None  # a flexible platelet's (problem, last stable state, |dOmega/dphi| of the rigid body)

    def __call__(self, values) -> Prediction:
        self.evaluations += 1
        scene = scene_at(self.scene, {p.key: float(v) for p, v in zip(self.parameters, values)})
        results, derivatives, context, message = (
            self._rigid(scene) if scene.platelet.is_rigid else self._flexible(scene)
        )
        jacobian_nd = None
        if scene.physical is not None:
            keys = {p.key: None for p in self.parameters}
            jacobian_nd = nondimensional_jacobian(scene.physical, keys, **context)
        rows, columns = [], []
        for o in self.observations:
            value = results.get(o.result)
            by_parameter = derivatives.get(o.result, {})
            factor, explicit = 1.0, {}
            if o.name in ("phi_c_deg", "deflection_nm", "period_s") and value is not None:
                if o.name == "phi_c_deg":
                    factor = 180.0 / math.pi
                else:
                    _, factor, explicit = physical_output(o.result, value, scene.physical)
            if jacobian_nd is not None:
                total = chained({p.key: None for p in self.parameters}, jacobian_nd, by_parameter)
                row = [factor * total[p.key] + explicit.get(p.key, 0.0) for p in self.parameters]
            else:
                row = [factor * by_parameter.get(p.key, 0.0) for p in self.parameters]
            rows.append(math.nan if value is None else factor * value)
            columns.append(row if value is not None else [math.nan] * len(self.parameters))
        return Prediction(np.array(rows), np.array(columns), message)

    def _peclet(self, scene: Scene, resistance: float) -> tuple[float, bool]:
        """(Pe, whether it comes from the [physical] section)."""
        if self.peclet is not None:
            return self.peclet, False
        if scene.run.peclet is not None:
            return scene.run.peclet, False
        from dynplate.suspension.fokker_planck import physical_peclet

        return physical_peclet(scene.physical.record(), -resistance), True

    def _rigid(self, scene: Scene):
        from dynplate.sensitivity.rigid import rigid_derivatives

        platelet, grid = scene.platelet.platelet(), scene.numerics.discretization()
        rigid = rigid_derivatives(platelet, grid, aspect_ratio=self.with_aspect_ratio)
        results: dict = {"deflection": 0.0, "phi_c": rigid.aligned_angle(), "period": rigid.period()}
        derivatives: dict = {"deflection": {}}
        if results["phi_c"] is not None:
            derivatives["phi_c"] = _keyed(rigid.aligned_angle_derivative())
        if results["period"] is not None:
            derivatives["period"] = _keyed(rigid.period_derivative())
        context: dict = {"resistance": rigid.resistance, "resistance_derivative": rigid.resistance_derivative}
        statistics = None
        if "brownian" in self.tasks or ("rheology" in self.tasks and has_peclet(scene, self.peclet)):
            statistics = self._brownian(scene, rigid, results, derivatives, context)
        if "rheology" in self.tasks:
            self._rheology(scene, platelet, grid, statistics, results, derivatives)
        message = None
        if results["phi_c"] is None:
            message = f"the platelet tumbles (B = {rigid.bretherton:.8g} <= 1): no phi_c"
        elif results["period"] is None:
            message = f"the platelet aligns (B = {rigid.bretherton:.8g} > 1): no period"
        return results, derivatives, context, message

    def _brownian(self, scene, rigid, results, derivatives, context):
        from dynplate.sensitivity.brownian import statistics_derivative
        from dynplate.suspension.fokker_planck import Drift, fourier_solution, order_parameter

        peclet, from_physical = self._peclet(scene, rigid.resistance)
        drift = Drift.rigid(rigid.bretherton)
        statistics = fourier_solution(drift, peclet)
        along = {PECLET: statistics_derivative(drift, statistics, d_peclet=1.0)}
        for key, value in _keyed(rigid.bretherton_derivative()).items():
            along[key] = statistics_derivative(drift, statistics, d_cosines=np.array([0.0, 0.5 * value]))
        results |= {"mean_cos_2phi": statistics.mean_cos_2phi, "order_parameter": order_parameter(statistics)}
        for name in ("mean_cos_2phi", "order_parameter"):
            derivatives[name] = {key: moments[name] for key, moments in along.items()}
        if from_physical:
            context["peclet"] = peclet
        return statistics

    def _rheology(self, scene, platelet, grid, statistics, results, derivatives):
        from dynplate.sensitivity.rheology import (
            brownian_derivative,
            deterministic_derivative,
            law_derivatives,
            zero_tangent,
        )
        from dynplate.suspension.fokker_planck import Drift
        from dynplate.suspension.rheology import brownian_rheology, deterministic_rheology

        laws = law_derivatives(platelet, grid, aspect_ratio=self.with_aspect_ratio)
        bretherton = 1.0 + 2.0 * laws.omega_zero
        found = (
            deterministic_rheology(laws.law, bretherton)
            if statistics is None
            else brownian_rheology(laws.law, statistics)
        )
        row = {}
        for key, (tangent, d_omega) in laws.tangents.items():
            if statistics is None:
                pair = deterministic_derivative(laws.law, tangent, bretherton, 2.0 * d_omega)
            else:
                pair = brownian_derivative(laws.law, tangent, Drift.rigid(bretherton), statistics, 2.0 * d_omega, 0.0)
            row[_KEYS[key]] = pair[0]
        if statistics is not None:
            row[PECLET] = brownian_derivative(
                laws.law, zero_tangent(laws.law), Drift.rigid(bretherton), statistics, 0.0, 1.0
            )[0]
        results["intrinsic_viscosity"] = found.intrinsic_viscosity
        derivatives["intrinsic_viscosity"] = row

    def _flexible(self, scene: Scene):
        """The stable state and its derivatives (:meth:`_stable_state`) where phi_c or n0(-1) is
        observed, the quasi-static period and its derivatives where the period is, the Brownian moments
        and [eta] where they are (:meth:`_suspension`)."""
        results, derivatives, context, message = {}, {}, {}, None
        if self.tasks & {"equilibrium"}:
            results, derivatives, _, message = self._stable_state(scene)
        if self.tasks & {"brownian", "rheology"}:
            message = self._suspension(scene, results, derivatives, context) or message
        if "period" in self.tasks:
            from dynplate.sensitivity.tasks import period_with_sensitivities

            record = period_with_sensitivities(scene)
            if record["period"] is None:
                message = f"no period: {record['status']}"
            else:
                results["period"] = record["period"]
                derivatives["period"] = record["sensitivities"]["derivatives"]["period"]
        return results, derivatives, context, message

    def _suspension(self, scene: Scene, results: dict, derivatives: dict, context: dict) -> str | None:
        """A flexible platelet's Brownian moments and [eta] with their derivatives, through its
        quasi-static table (the commands' own, :mod:`dynplate.sensitivity.tasks`); the reason where the
        table cannot be made."""
        from dynplate.core.validation import ComputationError
        from dynplate.sensitivity.tasks import brownian_sensitivities, rheology_sensitivities, table_tangents
        from dynplate.suspension.fokker_planck import fourier_solution, order_parameter
        from dynplate.suspension.scene_drift import scene_drift

        try:
            drift = scene_drift(scene)
        except ComputationError as error:
            return f"no quasi-static table: {error}"
        tangents = table_tangents(scene, drift)  # one set for the moments and [eta]
        statistics, from_physical = None, False
        if "brownian" in self.tasks or has_peclet(scene, self.peclet):
            peclet, from_physical = self._peclet(scene, -drift.resistance)
            statistics = fourier_solution(drift.drift, peclet)
            if from_physical:
                from dynplate.sensitivity.rigid import rigid_derivatives

                rigid = rigid_derivatives(scene.platelet.platelet(), scene.numerics.discretization())
                context |= {
                    "peclet": peclet,
                    "resistance": rigid.resistance,
                    "resistance_derivative": rigid.resistance_derivative,
                }
        if "brownian" in self.tasks:
            record = brownian_sensitivities(
                scene, drift, statistics, peclet_from_physical=from_physical, tangents=tangents
            )
            results |= {"mean_cos_2phi": statistics.mean_cos_2phi, "order_parameter": order_parameter(statistics)}
            for name in ("mean_cos_2phi", "order_parameter"):
                derivatives[name] = record["derivatives"][name]
        if "rheology" in self.tasks:
            rheology = drift.rheology(statistics)
            record = rheology_sensitivities(
                scene, drift, statistics, rheology, peclet_from_physical=from_physical, tangents=tangents
            )
            results["intrinsic_viscosity"] = rheology.intrinsic_viscosity
            derivatives["intrinsic_viscosity"] = record["derivatives"]["intrinsic_viscosity"]
        return None

    def _stable_state(self, scene: Scene):
        """The stable state and its derivatives: from the previous evaluation's state by the corrector
        (:func:`~dynplate.coupled.branch.solve_state`, the slip and the rigidity moved), else by
        continuation from rigidity 10 (:func:`~dynplate.coupled.stable_state.stable_state_on_grid`)."""
        from dynplate.sensitivity.equilibrium import state_derivatives

        slip, rigidity = scene.platelet.slip_length, scene.platelet.rigidity
        found = self._corrected(scene, slip, rigidity)
        if found is None:
            from dataclasses import replace

            from dynplate.coupled.stable_state import stable_state_on_grid

            plain = replace(scene, numerics=replace(scene.numerics, sensitivities=False))
            record, problem, final = stable_state_on_grid(plain)
            if not record["converged"] or final is None:
                return {}, {}, {}, f"no stable state: {record['status']}"
            self._warm = (problem, final, record["rigid_bretherton"] * math.sin(2.0 * record["rigid_phi_c"]))
            found = final
        problem = self._warm[0]
        state = state_derivatives(problem, found.theta, found.phi, rigidity, slip)
        results = {"phi_c": found.phi, "deflection": problem.deflection(found.theta)}
        derivatives = {"phi_c": _keyed(state.phi_c), "deflection": _keyed(state.deflection)}
        return results, derivatives, {}, None

    def _corrected(self, scene: Scene, slip: float, rigidity: float):
        """The state at (slip, rigidity) corrected from the last one found (to CORRECTOR_TOLERANCE), on
        the last problem or, where a/b moved, on the scene's own (the last shape carried over where the
        beam grids match), or None (no last state, a body assembled without the double layer asked for
        slip, grids that differ, or the corrector failed)."""
        if self._warm is None:
            return None
        from dynplate.coupled.branch import solve_state

        problem, last, slope = self._warm
        if problem.platelet.aspect_ratio != scene.platelet.aspect_ratio:
            from dynplate.coupled.stable_state import scene_problem

            problem = scene_problem(scene)
            if problem.grid.size != last.theta.size:
                return None
            self._warm = (problem, last, slope)
        if slip > 0.0 and not problem.body.slip:
            return None
        point = solve_state(
            problem, rigidity, last.theta, last.phi, -slope, slip_length=slip, tolerance=CORRECTOR_TOLERANCE
        )
        if point is not None:
            self._warm = (problem, point, slope)
        return point
