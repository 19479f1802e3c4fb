"""Allowed ranges and defaults of the platelet and discretisation parameters, written once.

Imported by the light validation layer (:mod:`dynplate.core.platelet`, :mod:`dynplate.core.scene`, the CLI),
so that bad input is rejected before JAX is even imported, and by the geometry builders.
"""

SHAPES = ("graphene", "ellipse", "circle")
INTERLAYER_DISTANCE_ANGSTROM = 3.35  # d_gg (paper Sec. II A)
DEFAULT_CORNER_RADIUS_ANGSTROM = 2.5  # xi (paper: 1.8-2.5 Angstrom for graphene in water)
CORNER_RADIUS_RANGE_ANGSTROM = (0.5, 10.0)
MAXIMUM_ASPECT_RATIO = 1.0e4
MAXIMUM_LAYERS = 100

DEFAULT_RESOLUTION = 6
DEFAULT_JOINT_LEVELS = 4
DEFAULT_NODES_PER_PANEL = 16
RESOLUTION_RANGE = (2, 200)
NODES_PER_PANEL_RANGE = (4, 40)
JOINT_LEVELS_RANGE = (0, 20)

PERIOD_POINTS_RANGE = (8, 4096)  # initial quasi-static angles of `dynplate period`
TOLERANCE_RANGE = (1e-14, 1e-1)  # a requested accuracy (--tolerance, numerics.tolerance)
DEFAULT_PERIOD_TOLERANCE = 1e-8  # of the period quadrature on a fixed grid
QUASI_STATIC_MODES = ("direct", "tabulated")  # how a flexible trajectory meets its quasi-static shape
CRITICAL_SLIP_METHODS = ("omega", "trajectory")  # critical-slip: Omega(phi = 0) root, or trajectory outcomes
