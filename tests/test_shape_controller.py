"""The dynamic-shape run's step controller (integrators/shape_controller.py): PID control of the whole
state, and the time shifts of phi's step errors summed, an estimate of the run's time error."""

import diffrax
import jax.numpy as jnp
import numpy as np
import pytest

from integrators.shape_controller import ShapeStepController

BRETHERTON = 0.9  # Jeffery's orbit: Omega = -(1 - B cos 2 phi) / 2, a half turn in 2 pi / sqrt(1 - B^2)


def _turn(rtol: float, time_error: float = 0.0):
    """One Jeffery half turn of a state (phi, a decaying coordinate), under the controller with phi =
    the first coordinate: the final phi, its time shift's sum, and the steps."""
    period = 2 * np.pi / np.sqrt(1 - BRETHERTON**2)

    def rates(t, y, args):
        return jnp.stack([-(1 - BRETHERTON * jnp.cos(2 * y[0])) / 2, -3.0 * y[1]])

    controller = ShapeStepController(
        diffrax.PIDController(rtol=rtol, atol=rtol), jnp.array([1.0, 0.0]), jnp.asarray(time_error)
    )
    solution = diffrax.diffeqsolve(
        diffrax.ODETerm(rates),
        diffrax.Kvaerno5(),
        0.0,
        period,
        1e-2,
        jnp.array([0.0, 1.0]),
        saveat=diffrax.SaveAt(t1=True, controller_state=True),
        stepsize_controller=controller,
    )
    return float(solution.ys[-1, 0]), float(solution.controller_state.time_error), int(solution.stats["num_steps"])


@pytest.mark.parametrize("rtol", [1e-4, 1e-6, 1e-8])
def test_the_summed_time_shifts_estimate_the_orbits_time_error(rtol):
    """After one exact half turn phi should be -pi; its error over |Omega| there is the run's time
    error. The summed shifts estimate it: the embedded error estimate is the lower-order solution's,
    so they tend to exceed it as the steps shrink, but they are an estimate, not a bound (measured
    0.93x the error at rtol 1e-4, 4.4x at 1e-6, 4.9x at 1e-8)."""
    phi, estimate, steps = _turn(rtol)
    actual = abs(phi + np.pi) / ((1 - BRETHERTON) / 2)
    print(f"rtol {rtol:g}: {steps} steps, time error {actual:.2e}, estimate {estimate:.2e}")
    assert 0.5 * actual <= estimate < 1e3 * max(actual, 1e-13)
    if rtol < 1e-4:
        assert estimate >= actual


def test_the_sum_carries_across_chunks():
    """The sum starts from the value the chunk before left."""
    _, fresh, _ = _turn(1e-4)
    _, carried, _ = _turn(1e-4, time_error=0.25)
    assert carried == pytest.approx(fresh + 0.25, rel=1e-12)
