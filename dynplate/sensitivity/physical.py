"""Derivatives in a scene's physical inputs (``[physical]``, :mod:`dynplate.core.physical`) by the chain
rule through the nondimensional numbers the solver sees, exactly (each is a product of powers):

    a/b = a / b,   lambda/a = lambda / a,   sigma-tilde = sigma_B / (gamma-dot eta a^3),
    Pe = gamma-dot zeta_r(a/b, lambda/a) eta a^2 depth / (k T)   (where Pe comes from [physical]),

with a = length / 2 and zeta_r's derivatives from the BIM (:mod:`dynplate.sensitivity.rigid`); the
results in physical units add their own factors (phi_c in degrees, n0(-1) a in nm, period / gamma-dot,
eta [eta], eta gamma-dot N). Derivatives are per SI unit of the input (``PHYSICAL_UNITS``).
"""

import math

from dynplate.core.physical import SI_UNITS, PhysicalScene

ASPECT_RATIO, SLIP_LENGTH, RIGIDITY, PECLET = (
    "platelet.aspect_ratio",
    "platelet.slip_length",
    "platelet.rigidity",
    "run.peclet",
)
PHYSICAL_UNITS = {f"physical.{key}": unit for key, unit in SI_UNITS.items()}


def physical_parameters(physical: PhysicalScene, *, rigid: bool) -> dict:
    """The continuous physical inputs of the scene, with their SI values: the section's numbers (the
    bending rigidity only for a flexible body, temperature and depth where given)."""
    values = {
        "physical.length": 2.0 * physical.half_length_m,
        "physical.slip_length": physical.slip_length_m,
        "physical.viscosity": physical.viscosity_Pa_s,
        "physical.shear_rate": physical.shear_rate_per_s,
    }
    if "thickness" in physical.inputs:
        values["physical.thickness"] = 2.0 * physical.half_thickness_m
    if not rigid:
        values["physical.bending_rigidity"] = physical.bending_rigidity_J
    if physical.temperature_K is not None:
        values["physical.temperature"] = physical.temperature_K
    if physical.depth_m is not None:
        values["physical.depth"] = physical.depth_m
    return values


def nondimensional_jacobian(
    physical: PhysicalScene,
    parameters: dict,
    *,
    peclet: float | None = None,
    resistance: float | None = None,
    resistance_derivative: dict | None = None,
) -> dict:
    """{nondimensional key: {physical key: d(nondimensional)/d(physical)}} for the physical
    ``parameters``; ``peclet`` (where it comes from [physical]) with the rotational resistance zeta_r
    (< 0, the torque per unit rate) and its derivatives in a/b and slip (keys of
    :mod:`dynplate.sensitivity.rigid`)."""
    a, b = physical.half_length_m, physical.half_thickness_m
    length = 2.0 * a
    aspect, slip, rigidity = physical.aspect_ratio, physical.slip_length, physical.rigidity
    jacobian = {
        ASPECT_RATIO: {"physical.length": aspect / length},
        SLIP_LENGTH: {"physical.length": -slip / length, "physical.slip_length": 1.0 / a},
    }
    if "physical.thickness" in parameters:
        jacobian[ASPECT_RATIO]["physical.thickness"] = -aspect / (2.0 * b)
    if "physical.bending_rigidity" in parameters and math.isfinite(rigidity):
        jacobian[RIGIDITY] = {
            "physical.length": -3.0 * rigidity / length,
            "physical.bending_rigidity": rigidity / physical.bending_rigidity_J,
            "physical.shear_rate": -rigidity / physical.shear_rate_per_s,
            "physical.viscosity": -rigidity / physical.viscosity_Pa_s,
        }
    if peclet is not None:
        logarithmic = {  # d ln Pe / d p
            "physical.shear_rate": 1.0 / physical.shear_rate_per_s,
            "physical.viscosity": 1.0 / physical.viscosity_Pa_s,
            "physical.temperature": -1.0 / physical.temperature_K,
            "physical.depth": 1.0 / physical.depth_m,
            "physical.length": 2.0 / length,
        }
        # zeta_r's share: d ln|zeta| = (d zeta / zeta) along a/b and slip
        for key, along in ((ASPECT_RATIO, "aspect_ratio"), (SLIP_LENGTH, "slip_length")):
            if along not in resistance_derivative:
                continue  # not differentiated (a fit that holds a/b fixed)
            share = resistance_derivative[along] / resistance
            for name, value in jacobian[key].items():
                logarithmic[name] = logarithmic.get(name, 0.0) + share * value
        jacobian[PECLET] = {name: peclet * value for name, value in logarithmic.items()}
    return jacobian


def chained(parameters: dict, jacobian: dict, by_parameter: dict) -> dict:
    """{physical key: sum_q dR/dq dq/dp} of one result R from its nondimensional derivatives."""
    return {
        key: sum(by_parameter.get(q, 0.0) * column.get(key, 0.0) for q, column in jacobian.items())
        for key in parameters
    }


# nondimensional result -> (its name in physical units, factor, explicit derivatives of the factor)
def physical_output(name: str, value: float, physical: PhysicalScene) -> tuple[str, float, dict]:
    a, rate, eta = physical.half_length_m, physical.shear_rate_per_s, physical.viscosity_Pa_s
    if name == "phi_c":
        return "phi_c_deg", 180.0 / math.pi, {}
    if name == "deflection":
        return "deflection_nm", a * 1e9, {"physical.length": value * 1e9 / 2.0}
    if name == "period":
        return "period_s", 1.0 / rate, {"physical.shear_rate": -value / rate**2}
    if name == "intrinsic_viscosity":
        return "viscosity_increment_Pa_s", eta, {"physical.viscosity": value}
    if name == "normal_stress_coefficient":
        return (
            "normal_stress_difference_Pa",
            eta * rate,
            {"physical.viscosity": rate * value, "physical.shear_rate": eta * value},
        )
    return name, 1.0, {}


def physical_derivatives(
    physical: PhysicalScene, parameters: dict, jacobian: dict, values: dict, derivatives: dict
) -> dict:
    """{physical result: {physical key: derivative per SI unit}} from the nondimensional ``derivatives``
    ({result: {nondimensional key: value}}) at the nondimensional ``values``."""
    out = {}
    for result, by_parameter in derivatives.items():
        if values.get(result) is None:
            continue
        name, factor, explicit = physical_output(result, values[result], physical)
        out[name] = {
            key: factor * value + explicit.get(key, 0.0)
            for key, value in chained(parameters, jacobian, by_parameter).items()
        }
    return out
