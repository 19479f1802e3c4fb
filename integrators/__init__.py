"""Time integration of a platelet's orientation (and, for flexible bodies, its quasi-static shape).

Note: a PyPI distribution named ``integrators`` exists and shares this import name; dynplate's layout
(fixed by its users) keeps this top-level package. Install dynplate in its own virtual environment.
"""

from .driver import simulate as simulate
