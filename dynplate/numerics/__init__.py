"""Mathematics without physics: Legendre and Chebyshev polynomials, trigonometric interpolation,
GMRES, periodic means and orbit averages."""
