"""Fluid and beam together at a fixed orientation (paper Sec. III): the coupled map, its Newton-Krylov
system, continuation in rigidity, two-grid tracking, stability and health of the equilibria."""
