"""Free-space 2D Stokes kernels, pointwise (no geometry, no quadrature).

Viscosity 1 (CONVENTIONS.md). With r = x - x1 (source point x minus target x1), |r| = rho:

    single layer (Stokeslet / 4 pi):   G_ij(r)   = (1/4pi) (-delta_ij ln rho + r_i r_j / rho^2)
    double layer (stresslet / 4 pi):   K_ijk(r)  = -(1/pi) r_i r_j r_k / rho^4

as in paper Eq. (4) (Pozrikidis 1992, Sec. 2.3). For a density u on a closed curve with outward normal n,

    S[f](x1) = int G(x - x1) . f(x) dl(x),    D[u](x1) = int u_i K_ijk(x - x1) n_k(x) dl(x),

and for x1 on the curve the principal value satisfies D[c] = -c/2 for constant c. Functions map
r (..., 2) (and n (..., 2)) to 2 x 2 matrices M (..., 2, 2) with (operator)_i = M_ij (density)_j.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float


def single_layer_kernel(r: Float[Array, "... 2"]) -> Float[Array, "... 2 2"]:
    """G(r) as a 2 x 2 matrix; r must be nonzero."""
    rho2 = jnp.sum(r * r, axis=-1)
    log_term = -0.5 * jnp.log(rho2)[..., None, None] * jnp.eye(2)
    dyad = r[..., :, None] * r[..., None, :] / rho2[..., None, None]
    return (log_term + dyad) / (4.0 * jnp.pi)


def double_layer_kernel(r: Float[Array, "... 2"], normal: Float[Array, "... 2"]) -> Float[Array, "... 2 2"]:
    """M_ij = K_jik(r) n_k = -(1/pi) r_i r_j (r . n) / rho^4, so that D[u]_i = int M_ij u_j dl."""
    rho2 = jnp.sum(r * r, axis=-1)
    r_dot_n = jnp.sum(r * normal, axis=-1)
    scale = -(r_dot_n / (rho2 * rho2)) / jnp.pi
    return scale[..., None, None] * r[..., :, None] * r[..., None, :]
