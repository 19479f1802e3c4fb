"""A flexible platelet that tumbles: the trajectory's period beside the quadrature
of 1/|Omega| over the quasi-static states and the rigid period, and the shape over one turn.

Writes outputs/flexible_tumbling.h5 (the trajectory) and outputs/flexible_tumbling.png. About 10
minutes on 2 cores for the scene's three revolutions. Run:
    .venv/bin/python examples/flexible_tumbling.py [--scene examples/scenes/flexible_tumbling.toml]
"""

import argparse
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dynplate as dp  # noqa: E402
from dynplate.core.scene import load_scene  # noqa: E402
from dynplate.dynamics.period import quasi_static_period  # noqa: E402
from dynplate.runtime.progress import ProgressBar  # noqa: E402
from integrators import simulate  # noqa: E402

OUTPUT = Path("outputs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="examples/scenes/flexible_tumbling.toml")
    options = parser.parse_args()
    dp.enable_float64()
    scene = load_scene(options.scene)
    path = Path(scene.output.file)
    if path.exists():
        path.unlink()
    start = time.perf_counter()
    bar = ProgressBar("flexible tumbling")
    try:
        trajectory = simulate(scene, path, progress=bar)
    finally:
        bar.close()
    run_time = time.perf_counter() - start
    direct = quasi_static_period(scene)
    body = dp.assemble_rigid_body(scene.platelet.platelet(), scene.numerics.discretization())
    rigid_period = body.law(body.factor(scene.platelet.slip_length)).period

    print(f"outcome {trajectory.outcome}: {trajectory.message}")
    print(f"{'':36s}{'period':>14s}{'rel. to trajectory':>20s}{'wall (s)':>10s}")
    print(f"{'trajectory (rtol %g)' % scene.numerics.rtol:36s}{trajectory.period:14.8f}{'':>20s}{run_time:10.1f}")
    print(
        f"{'quadrature of quasi-static 1/|Omega|':36s}{direct['period']:14.8f}"
        f"{(direct['period'] - trajectory.period) / trajectory.period:20.2e}{direct['wall_time_s']:10.1f}"
    )
    print(
        f"{'rigid body, 4 pi / sqrt(1 - B^2)':36s}{rigid_period:14.8f}"
        f"{(rigid_period - trajectory.period) / trajectory.period:20.2e}"
    )
    print(
        f"steps {trajectory.attributes['num_steps']} (rejected {trajectory.attributes['num_rejected_steps']}),"
        f" largest |n0(-1)| {np.abs(direct['deflection']).max():.6f}"
    )

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    left.plot(direct["phi"], direct["deflection"], "k-", lw=1)
    left.set_xlabel(r"$\phi$ (rad)")
    left.set_ylabel(r"deflection $n_0(-1)$")
    left.set_title(f"quasi-static shape, rigidity {scene.platelet.rigidity:g}")
    turn = trajectory.t <= trajectory.half_turn_times[0] if trajectory.half_turn_times.size else slice(None)
    for k in np.linspace(0, np.count_nonzero(turn) - 1, 8).astype(int):
        line = trajectory.centerline[k]
        phi = trajectory.phi[k]
        rotation = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        lab = line @ rotation.T
        right.plot(lab[:, 0], lab[:, 1], "-", lw=1.2, label=rf"$t$ = {trajectory.t[k]:.1f}")
    right.set_aspect("equal")
    right.set_title("centerline over the first half turn (lab frame)")
    right.legend(fontsize=7)
    OUTPUT.mkdir(exist_ok=True)
    figure.savefig(OUTPUT / "flexible_tumbling.png", dpi=120)
    print(f"wrote {path} and {OUTPUT / 'flexible_tumbling.png'}")


if __name__ == "__main__":
    main()
