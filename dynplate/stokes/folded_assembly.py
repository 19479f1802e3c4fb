"""The region's rows of S and D folded as they are assembled (:mod:`dynplate.stokes.symmetry`).

:func:`~dynplate.stokes.symmetry.fold` folds assembled rows: sum_g A[i, g(j)] c_g over the (2T, 2N)
matrices of :func:`~dynplate.stokes.assembly.assemble_operators`. Here the same (2T, 2T) matrices
are built without the (2T, 2N) ones: the smooth rule's blocks are evaluated at the images g(x_j) of the
region's sources directly (each image's blocks times the column signs of its diagonal c_g), with every
target's near columns left out, and the graded near-field weights are added at the region node and
sign each near column is the image of. The same kernels and weights as assembling and folding, summed
in another order (equal to rounding; tested). Only groups whose c_g are diagonal (the mirrors and the
half turn) are folded this way.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float

from dynplate.geometry.panels import Surface
from dynplate.stokes.assembly import NearField, blocks_to_matrix, near_blocks, near_columns, near_field, smooth_blocks
from dynplate.stokes.symmetry import NodeSymmetry, diagonal_signs


def assemble_folded_operators(
    surface: Surface,
    symmetry: NodeSymmetry,
    characters: tuple,
    *,
    near_panels: int,
    levels: int,
    batch_size: int = 16,
    with_double_layer: bool = True,
    compact: bool = False,
) -> tuple[Float[Array, "2T 2T"], Float[Array, "2T 2T"], NearField]:
    """fold(S rows, characters) and fold(D rows, characters) for the region ``symmetry.region``
    (module docstring), and the targets' near field. ``with_double_layer`` and ``compact`` as in
    :func:`~dynplate.stokes.assembly.assemble_operators` (without the double layer its matrix is
    zeros)."""
    targets = symmetry.region
    count, node_count = targets.shape[0], surface.nodes.shape[0]
    signs = diagonal_signs(symmetry, characters)
    if signs is None:
        raise ValueError("folding while assembling needs diagonal c_g (mirrors, half turn)")
    near = near_field(surface, near_panels, targets)
    columns = near_columns(near, surface.points.shape[1])  # (T, K, p) node indices
    rows = jnp.broadcast_to(jnp.arange(count)[:, None, None], columns.shape)
    excluded = jnp.zeros((count, node_count), dtype=bool).at[rows, columns].set(True)
    single = jnp.zeros((count, count, 2, 2))
    double = jnp.zeros((count, count, 2, 2))
    for g, sign in enumerate(signs):
        sources = symmetry.images[g]
        image_single, image_double = smooth_blocks(surface, targets, sources, excluded[:, sources])
        single = single + image_single * jnp.asarray(sign)
        double = double + image_double * jnp.asarray(sign)
    # each node of the surface is the image of one region node under one operation
    region_of = (
        jnp.zeros(node_count, dtype=jnp.int_)
        .at[symmetry.images]
        .set(jnp.broadcast_to(jnp.arange(count), symmetry.images.shape))
    )
    operation_of = (
        jnp.zeros(node_count, dtype=jnp.int_)
        .at[symmetry.images]
        .set(jnp.broadcast_to(jnp.arange(signs.shape[0])[:, None], symmetry.images.shape))
    )
    near_sign = jnp.asarray(signs)[operation_of[columns]][..., None, :]  # (T, K, p, 1, 2): per column b
    near_single, near_double = near_blocks(surface, near, levels, batch_size, with_double_layer, targets, compact)
    single = single.at[rows, region_of[columns]].add(near_single * near_sign)
    if not with_double_layer:
        return blocks_to_matrix(single), jnp.zeros((2 * count, 2 * count)), near
    double = double.at[rows, region_of[columns]].add(near_double * near_sign)
    return blocks_to_matrix(single), blocks_to_matrix(double), near
