"""What the ``brownian`` and ``rheology`` commands and Brownian runs take from a scene: the platelet's
drift Omega(phi) (rigid: -1/2 + (B/2) cos 2phi with B from the BIM; flexible: Omega*(phi) of the
quasi-static table, :mod:`dynplate.dynamics.tabulation`), its rotational resistance zeta_r (of the flat body:
the thermal couple's bending is neglected), the Peclet number asked for or implied by the scene's
``[physical]`` temperature and depth, and the rigid body's stresslet law."""

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from dynplate.core.scene import Scene
from dynplate.suspension.fokker_planck import Drift, physical_peclet

if TYPE_CHECKING:  # the solvers load when first used: the checks below run before JAX is imported
    from dynplate.stokes.rigid_body import AbstractRigidBody
    from dynplate.suspension.rheology import StressletLaw


@dataclass(frozen=True)
class SceneDrift:
    """A scene's drift, rotational resistance (> 0) and what describes them (JSON fields); for a
    flexible platelet also its coupled problem and quasi-static table."""

    drift: Drift
    resistance: float
    body: "AbstractRigidBody"
    factorization: object
    slip_length: float
    record: dict
    problem: object = None
    table: object = None

    @cached_property
    def flat_law(self) -> "StressletLaw":
        """The stresslets of the flat, rigid body at the scene's slip length."""
        from dynplate.suspension.rheology import stresslet_law

        return stresslet_law(self.body, self.factorization, self.slip_length)

    @cached_property
    def bent_stresslets(self):
        """The stresslets of the table's bent shapes (flexible scenes only)."""
        from dynplate.suspension.flexible_rheology import tabulated_stresslet

        return tabulated_stresslet(self.problem, self.table, self.slip_length)

    def rheology(self, statistics=None):
        """The suspension's rheology: deterministic (``statistics`` None) or averaged over the
        Fokker-Planck density ``statistics`` of this drift."""
        from dynplate.suspension.rheology import brownian_rheology, deterministic_rheology

        if self.table is not None:
            from dynplate.suspension.flexible_rheology import tabulated_rheology

            return tabulated_rheology(self.bent_stresslets, self.drift, self.flat_law, statistics)
        if statistics is None:
            return deterministic_rheology(self.flat_law, self.drift.bretherton)
        return brownian_rheology(self.flat_law, statistics)


def has_peclet(scene: Scene, peclet: float | None) -> bool:
    """A Peclet number is given: ``peclet`` (--peclet), the scene's ``run.peclet``, or its [physical]
    temperature and depth (in that order of precedence, :func:`scene_peclet`)."""
    return (
        peclet is not None
        or scene.run.peclet is not None
        or (scene.physical is not None and {"temperature_K", "depth_m"} <= set(scene.physical.record()))
    )


def scene_peclet(scene: Scene, peclet: float | None, resistance: float) -> float:
    """``peclet`` if given, else the scene's ``run.peclet``, else shear rate zeta_r depth / kT from
    its [physical] section."""
    if peclet is not None:
        return peclet
    if scene.run.peclet is not None:
        return scene.run.peclet
    return physical_peclet(scene.physical.record(), resistance)


def scene_drift(scene: Scene) -> SceneDrift:
    """The scene's drift: B from the BIM for a rigid platelet, the quasi-static table for a flexible
    one, on the discretisation its ``numerics.tolerance`` calls for (the record carries the accuracy
    fields, :mod:`dynplate.dynamics.scene_discretization`)."""
    from dynplate.dynamics.scene_discretization import resolve_discretization
    from dynplate.stokes.rigid_body import assemble_rigid_body

    scene, accuracy = resolve_discretization(scene, tabulated=True)
    platelet = scene.platelet.platelet()
    discretization = scene.numerics.discretization()
    body = assemble_rigid_body(platelet, discretization)
    factorization = body.factor(platelet.slip_length)
    resistance = -body.rotational_resistance(platelet.slip_length)
    record = {
        "aspect_ratio": platelet.aspect_ratio,
        "slip_length": platelet.slip_length,
        "rotational_resistance": resistance,
        **accuracy,
    }
    if scene.platelet.is_rigid:
        law = body.law(factorization)
        drift = Drift.rigid(law.bretherton)
        record |= {"bretherton": law.bretherton, "phi_c": law.aligned_angle if law.aligns else None}
    else:
        from dynplate.coupled.coupling import CoupledProblem
        from dynplate.dynamics.tabulation import scene_table

        problem = CoupledProblem(platelet, discretization, scene.model)
        table = scene_table(scene, problem)
        interpolant = table.omega_interpolant()
        drift = Drift.tabulated(interpolant.cosines, interpolant.sines)
        stable = drift.stable_roots()
        record |= {
            "bretherton": None,
            "rigidity": scene.platelet.rigidity,
            "phi_c": stable[0] if len(stable) == 1 else None,
            **table.record(),
        }
        return SceneDrift(drift, resistance, body, factorization, platelet.slip_length, record, problem, table)
    return SceneDrift(drift, resistance, body, factorization, platelet.slip_length, record)


def peclet_rheology_sweep(scene_drift: SceneDrift, peclets) -> dict:
    """[eta] (total and the Brownian part) and the normal stress coefficient at each Pe of ``peclets``,
    beside the deterministic values and the critical Pe, as plain lists."""
    from dynplate.suspension.fokker_planck import critical_peclet, fourier_solution

    rows = [scene_drift.rheology(fourier_solution(scene_drift.drift, float(p))).record() for p in peclets]
    deterministic = scene_drift.rheology()
    return {
        "peclet": [float(p) for p in peclets],
        **_columns(rows),
        "deterministic_intrinsic_viscosity": deterministic.intrinsic_viscosity,
        "deterministic_normal_stress_coefficient": deterministic.normal_stress_coefficient,
        "critical_peclet": critical_peclet(scene_drift.drift),
    }


def slip_rheology_sweep(scene: Scene, slips, peclet: float | None) -> dict:
    """Deterministic [eta] and normal stress coefficient (and the Brownian ones at ``peclet``) at each
    slip length of ``slips`` (lambda / a), with B there (B > 1: aligned), as plain lists. One body,
    assembled with the double layer, factored per slip length."""
    from dynplate.stokes.rigid_body import assemble_rigid_body
    from dynplate.suspension.fokker_planck import fourier_solution
    from dynplate.suspension.rheology import brownian_rheology, deterministic_rheology, stresslet_law

    platelet = scene.platelet.platelet()
    body = assemble_rigid_body(platelet, scene.numerics.discretization(), with_slip=True)
    out: dict[str, list] = {
        "slip_length": [],
        "bretherton": [],
        "intrinsic_viscosity": [],
        "normal_stress_coefficient": [],
    }
    brownian_rows = []
    for slip in (float(value) for value in slips):
        factorization = body.factor(slip)
        bretherton = body.law(factorization).bretherton
        law = stresslet_law(body, factorization, slip)
        rheology = deterministic_rheology(law, bretherton)
        for key, value in (
            ("slip_length", slip),
            ("bretherton", bretherton),
            ("intrinsic_viscosity", rheology.intrinsic_viscosity),
            ("normal_stress_coefficient", rheology.normal_stress_coefficient),
        ):
            out[key].append(value)
        if peclet is not None:
            brownian_rows.append(brownian_rheology(law, fourier_solution(bretherton, peclet)).record())
    out["peclet"] = peclet
    if brownian_rows:
        out["brownian"] = _columns(brownian_rows)
    return out


def _columns(rows: list[dict]) -> dict:
    keys = ("intrinsic_viscosity", "brownian_intrinsic_viscosity", "normal_stress_coefficient")
    return {key: [row[key] for row in rows] for key in keys}
