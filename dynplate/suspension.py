"""What the ``brownian`` and ``rheology`` commands and Brownian runs take from a scene: the platelet's
drift Omega(phi) (rigid: -1/2 + (B/2) cos 2phi with B from the BIM; flexible: Omega*(phi) of the
quasi-static table, :mod:`dynplate.tabulation`), its rotational resistance zeta_r (of the flat body:
the thermal couple's bending is neglected), the Peclet number asked for or implied by the scene's
``[physical]`` temperature and depth, and the rigid body's stresslet law."""

from dataclasses import dataclass

from .brownian import PECLET_RANGE, Drift, physical_peclet
from .rheology import StressletLaw, stresslet_law
from .rigid import AbstractRigidBody, assemble_rigid_body
from .scene import Scene
from .validation import ParameterError, check_integer, check_real


@dataclass(frozen=True)
class SceneDrift:
    """A scene's drift, rotational resistance (> 0) and what describes them (JSON fields)."""

    drift: Drift
    resistance: float
    body: AbstractRigidBody
    factorization: object
    slip_length: float
    record: dict

    def stresslet_law(self) -> StressletLaw:
        """The stresslets of the (flat, rigid) body at the scene's slip length."""
        return stresslet_law(self.body, self.factorization, self.slip_length)


def check_peclet(scene: Scene, peclet: float | None) -> None:
    """Before any work: ``peclet`` in range, or the scene's [physical] gives temperature and depth."""
    if peclet is not None:
        check_real("--peclet", peclet, minimum=PECLET_RANGE[0], maximum=PECLET_RANGE[1])
    elif scene.physical is None or not {"temperature_K", "depth_m"} <= set(scene.physical.record()):
        raise ParameterError("--peclet is required unless the scene's [physical] section gives temperature "
                             "and depth (the body's extent along the vorticity), from which Pe follows")


def check_sweep(name: str, sweep: list[float] | None, minimum: float, maximum: float, output) -> None:
    """A START STOP COUNT sweep option: START, STOP in range and ascending, COUNT >= 2, a plot file."""
    if sweep is None:
        return
    start, stop, count = sweep
    check_real(f"{name} START", start, minimum=minimum, maximum=maximum)
    check_real(f"{name} STOP", stop, minimum=start, maximum=maximum)
    check_integer(f"{name} COUNT", count, minimum=2, maximum=10000)
    if output is None:
        raise ParameterError(f"{name} needs -o OUT.png for its plot")


def scene_peclet(scene: Scene, peclet: float | None, resistance: float) -> float:
    """``peclet`` if given, else shear rate zeta_r depth / kT from the scene's [physical] section."""
    return peclet if peclet is not None else physical_peclet(scene.physical.record(), resistance)


def scene_drift(scene: Scene, *, rigid_only: str | None = None) -> SceneDrift:
    """The scene's drift: B from the BIM for a rigid platelet, the quasi-static table for a flexible
    one. ``rigid_only`` (a description of the use) refuses flexible scenes with a named error."""
    if rigid_only is not None and not scene.platelet.is_rigid:
        raise ParameterError(f"platelet.rigidity = {scene.platelet.rigidity:g}: {rigid_only} is rigid-only "
                             "so far; set platelet.rigidity = \"inf\"")
    platelet = scene.platelet.platelet()
    discretization = scene.numerics.discretization()
    body = assemble_rigid_body(platelet, discretization)
    factorization = body.factor(platelet.slip_length)
    resistance = -body.rotational_resistance(platelet.slip_length)
    record = {"aspect_ratio": platelet.aspect_ratio, "slip_length": platelet.slip_length,
              "rotational_resistance": resistance}
    if scene.platelet.is_rigid:
        law = body.law(factorization)
        drift = Drift.rigid(law.bretherton)
        record |= {"bretherton": law.bretherton, "phi_c": law.aligned_angle if law.aligns else None}
    else:
        from .coupling import CoupledProblem
        from .tabulation import scene_table

        table = scene_table(scene, CoupledProblem(platelet, discretization, scene.model))
        interpolant = table.omega_interpolant()
        drift = Drift.tabulated(interpolant.cosines, interpolant.sines)
        stable = drift.stable_roots()
        record |= {"bretherton": None, "rigidity": scene.platelet.rigidity,
                   "phi_c": stable[0] if len(stable) == 1 else None, **table.record()}
    return SceneDrift(drift, resistance, body, factorization, platelet.slip_length, record)


def peclet_rheology_sweep(scene_drift: SceneDrift, peclets) -> dict:
    """[eta] (total and the Brownian part) and the normal stress coefficient at each Pe of ``peclets``
    (rigid), beside the deterministic values and the critical Pe, as plain lists."""
    from .brownian import critical_peclet, fourier_solution
    from .rheology import brownian_rheology, deterministic_rheology

    law = scene_drift.stresslet_law()
    rows = [brownian_rheology(law, fourier_solution(scene_drift.drift, float(p))).record() for p in peclets]
    deterministic = deterministic_rheology(law, scene_drift.drift.bretherton)
    return {"peclet": [float(p) for p in peclets], **_columns(rows),
            "deterministic_intrinsic_viscosity": deterministic.intrinsic_viscosity,
            "deterministic_normal_stress_coefficient": deterministic.normal_stress_coefficient,
            "critical_peclet": critical_peclet(scene_drift.drift)}


def slip_rheology_sweep(scene: Scene, slips, peclet: float | None) -> dict:
    """Deterministic [eta] and normal stress coefficient (and the Brownian ones at ``peclet``) at each
    slip length of ``slips`` (lambda / a), with B there (B > 1: aligned), as plain lists. One body,
    assembled with the double layer, factored per slip length."""
    from .brownian import fourier_solution
    from .rheology import brownian_rheology, deterministic_rheology

    platelet = scene.platelet.platelet()
    body = assemble_rigid_body(platelet, scene.numerics.discretization(), with_slip=True)
    out: dict[str, list] = {"slip_length": [], "bretherton": [], "intrinsic_viscosity": [],
                            "normal_stress_coefficient": []}
    brownian_rows = []
    for slip in (float(value) for value in slips):
        factorization = body.factor(slip)
        bretherton = body.law(factorization).bretherton
        law = stresslet_law(body, factorization, slip)
        rheology = deterministic_rheology(law, bretherton)
        for key, value in (("slip_length", slip), ("bretherton", bretherton),
                           ("intrinsic_viscosity", rheology.intrinsic_viscosity),
                           ("normal_stress_coefficient", rheology.normal_stress_coefficient)):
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
