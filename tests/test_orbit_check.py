"""A direct-mode flexible run whose quasi-static shape is lost on its way says so before its first step:
the phase line is marched first (:func:`integrators.preparation.check_orbit`), so a run that could
never pass that angle does not spend its hours reaching it (graphene a/b 10, slip 0, rigidity 0.1:
the shape is lost at phi ~ -0.02, just inside the compressional quadrant)."""

import re

from dynplate.cli import main

SCENE = """
[platelet]
shape = "graphene"
aspect_ratio = 10.0
slip_length = 0.0
rigidity = 0.1

[run]
phi0 = 0.0
t_end = 100.0

[numerics]
resolution = 2
joint_levels = 0
nodes_per_panel = 8
rtol = 1e-4
atol = 1e-6
"""


def test_a_run_that_cannot_pass_the_lost_shape_fails_before_its_first_step(tmp_path, capsys):
    scene = tmp_path / "buckles.toml"
    scene.write_text(SCENE)
    output = tmp_path / "buckles.h5"
    assert main(["simulate", str(scene), "-o", str(output)]) == 1
    message = capsys.readouterr().err
    assert "the quasi-static orbit ends before the run could pass it" in message
    assert "rigidity 0.1" in message and "stiffer platelet, more slip" in message
    # the angle where no shape was found, as the trajectory would have met it (phi decreasing)
    lost = float(re.search(r"no quasi-static shape found at phi = (\S+)", message).group(1))
    assert -0.03 < lost < -0.01
    assert not output.exists() and not list(tmp_path.glob("*.writing"))  # no empty run file left
