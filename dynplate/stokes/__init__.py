"""2D Stokes boundary integral method with Navier slip: kernels -> quadrature -> assembly -> solve."""
