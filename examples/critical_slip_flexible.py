"""Paper Fig. 9(a): critical slip length against 1/rigidity for single-layer graphene, a/b = 10, 50, 100.

lambda_c(rigidity) is the root in the slip length of Omega(phi = 0) with the quasi-static shape at
phi = 0 (dynplate.coupled.critical_slip.flexible_critical_slip_length, with continuation in rigidity at phi = 0
where a warm start fails); rigidity inf is the rigid root solve. At a/b = 10 the shape at phi = 0 is
lost below rigidity ~0.042 and those points are reported as not converged. About 12 minutes on 2 cores.
Writes outputs/fig9a_critical_slip.png. Run:  .venv/bin/python examples/critical_slip_flexible.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import dynplate as dp  # noqa: E402
from dynplate.coupled.critical_slip import flexible_critical_slip_length  # noqa: E402

ASPECT_RATIOS = (10.0, 50.0, 100.0)
RIGIDITIES = (100.0, 10.0, 3.0, 1.0, 0.3, 0.1, 0.03, 0.01)
DISCRETIZATION = dp.Discretization(resolution=3, joint_levels=1)


def main() -> None:
    dp.enable_float64()
    figure, axis = plt.subplots(figsize=(6, 4), constrained_layout=True)
    print(f"{'a/b':>6} {'rigidity':>9} {'lambda_c/b':>12} {'change':>9}  status")
    for aspect in ASPECT_RATIOS:
        platelet = dp.Platelet("graphene", aspect)
        rigid = dp.critical_slip_length(platelet, DISCRETIZATION)
        print(f"{aspect:>6g} {'inf':>9} {rigid.slip_over_b:>12.6f} {0:>9.3%}  {rigid.message}")
        inverse, values = [0.0], [rigid.slip_length]
        for rigidity in RIGIDITIES:
            result = flexible_critical_slip_length(platelet, rigidity, DISCRETIZATION)
            change = result.slip_length / rigid.slip_length - 1.0
            print(
                f"{aspect:>6g} {rigidity:>9g} {result.slip_over_b:>12.6f} {change:>9.3%}  {result.message}", flush=True
            )
            if result.converged:
                inverse.append(1.0 / rigidity)
                values.append(result.slip_length)
        axis.plot(inverse, values, "o-", label=f"a/b = {aspect:g}")
    axis.set_xlabel(r"$1/\tilde\sigma$")
    axis.set_ylabel(r"$\tilde\lambda_c = \lambda_c/a$")
    axis.set_yscale("log")
    axis.legend()
    Path("outputs").mkdir(exist_ok=True)
    figure.savefig("outputs/fig9a_critical_slip.png", dpi=120)
    plt.close(figure)
    print("wrote outputs/fig9a_critical_slip.png")


if __name__ == "__main__":
    main()
