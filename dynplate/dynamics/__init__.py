"""The orientation's motion: the right-hand side dphi/dt = Omega, the quasi-static manifold tabulated
once, the phase line of the quasi-static flow, and the discretisation a scene's tolerance calls for."""
