"""Rigid-limit critical slip length of graphene-like platelets (check e; paper Sec. IV A: ~0.83)."""

import numpy as np
import pytest

from dynplate import Discretization, Platelet, critical_slip_length


@pytest.mark.parametrize("aspect", [10.0, 20.0, 50.0, 100.0])
def test_single_layer_critical_slip_is_near_paper_value_and_resolved(aspect):
    platelet = Platelet("graphene", aspect)
    default = critical_slip_length(platelet)
    coarser = critical_slip_length(platelet, Discretization(resolution=4, joint_levels=2))
    assert default.converged and coarser.converged
    assert abs(default.omega_residual) < 1e-14
    assert 0.75 < default.slip_over_b < 0.92
    # Resolution convergence: even a much coarser discretisation (error ~16x the default's, since it
    # falls like 4^-joint_levels) agrees to 1e-6; the floor is 1e-4 relative.
    assert default.slip_over_b == pytest.approx(coarser.slip_over_b, rel=1e-6)


def test_critical_slip_grows_with_layers():
    # A coarse discretisation suffices: the differences (~0.3) dwarf its error (~1e-7).
    coarse = Discretization(resolution=4, joint_levels=2)
    values = [critical_slip_length(Platelet("graphene", 10.0, layers=n), coarse).slip_over_b
              for n in (1, 2, 3)]
    assert np.all(np.diff(values) > 0)


def test_critical_slip_reports_failure_for_a_body_that_never_aligns():
    """A circle rotates at -1/2 at every slip length: an explicit status and message, not a number."""
    result = critical_slip_length(Platelet("circle", None), Discretization(resolution=2))
    assert not result.converged
    assert "tumbles at every slip length" in result.message
