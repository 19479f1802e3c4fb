"""How far from a panel the smooth (Gauss) rule may be trusted: the measurement behind
``dynplate.stokes.assembly.FAR_FIELD_MARGIN``.

For each body and each number K of graded panels per target, the margin is the smallest distance (in
panel lengths, from the panel centre) of any target to a panel left to the smooth rule; the error is
that of Omega(phi = 0.3) against K = 12 graded panels. Bodies: graphene a/b = 10, 100, 1000 and an
ellipse r = 5, with slip lambda = b (the double layer is the more demanding kernel) and without.
Prints the table sorted by margin, and the smallest margin above which every error is at rounding.
Run:  .venv/bin/python examples/near_field_margin.py
"""

import jax
import jax.numpy as jnp

import dynplate as dp
from dynplate.geometry import build_shape, rigid_surface
from dynplate.stokes.assembly import assemble_operators, near_field
from dynplate.stokes.solve import factorize, mobility_matrix, shear_gradient_in_body_frame, solve_mobility

BODIES = (
    ("graphene a/b=10", dp.Platelet("graphene", 10.0), dp.Discretization()),
    ("graphene a/b=100", dp.Platelet("graphene", 100.0), dp.Discretization(resolution=4, joint_levels=2)),
    ("graphene a/b=1000", dp.Platelet("graphene", 1000.0), dp.Discretization()),
    ("ellipse r=5", dp.Platelet("ellipse", 5.0), dp.Discretization()),
)
PANEL_COUNTS = (3, 4, 5, 6, 8)
REFERENCE_PANELS = 12
ROUNDING = 1e-13  # relative error of Omega counted as rounding

_assemble = jax.jit(assemble_operators, static_argnames=("near_panels", "with_double_layer"))


def omega(surface, near_panels: int, slip_length: float) -> float:
    slip = slip_length > 0
    operators = _assemble(surface, near_panels=near_panels, with_double_layer=slip)
    matrix = mobility_matrix(surface, operators, jnp.asarray(slip_length), slip=slip)
    return float(solve_mobility(surface, factorize(matrix), shear_gradient_in_body_frame(jnp.asarray(0.3))).omega)


def main() -> None:
    dp.enable_float64()
    rows = []
    for name, platelet, discretization in BODIES:
        surface = rigid_surface(build_shape(platelet, discretization))
        for slip_length in (0.0, platelet.half_thickness):
            reference = omega(surface, REFERENCE_PANELS, slip_length)
            for count in PANEL_COUNTS:
                margin = float(near_field(surface, count).margin)
                error = abs(omega(surface, count, slip_length) / reference - 1.0)
                rows.append((margin, error, name, slip_length > 0, count))
                print(
                    f"{name:>18} slip {slip_length > 0!s:>5} K {count:>2}: margin {margin:6.3f}, "
                    f"relative error {error:9.2e}",
                    flush=True,
                )
    print(f"\n{'margin':>7} {'rel. error':>10}  body")
    for margin, error, name, slip, count in sorted(rows):
        print(f"{margin:>7.3f} {error:>10.2e}  {name}, slip {slip}, K = {count}")
    worst_bad = max((m for m, e, *_ in rows if e > ROUNDING), default=0.0)
    safe = min((m for m, e, *_ in rows if m > worst_bad), default=float("nan"))
    print(
        f"\nlargest margin with an error above {ROUNDING:g}: {worst_bad:.3f}; every margin from {safe:.3f} "
        "up gives rounding"
    )


if __name__ == "__main__":
    main()
