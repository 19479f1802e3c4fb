"""A reference solver in NumPy and SciPy alone for the rigid critical slip length lambda_c (paper Sec. IV A).

Written apart from dynplate's solver, to check its lambda_c and to time it against a plain, vectorised
NumPy program that computes the same number to the same accuracy. It shares only the panelled surface
(the node positions of :func:`dynplate.geometry.rigid_surface`); everything after them is its own:

- geometry on each panel by barycentric Lagrange interpolation through its Gauss nodes (first form,
  backward stable), with its derivatives from differentiation matrices;
- the whole (2N + 3)^2 system of paper Eq. (13) with Navier slip, force- and torque-free, for the
  traction, U and Omega (no mirror folding), gauge fixed by the rank-one term n (w n)^T;
- far target-panel pairs by the panel's Gauss rule; a pair closer than ``NEAR_DISTANCE`` panel lengths
  (target to panel centre) by a composite Gauss rule on sub-intervals graded by quarters toward the
  closest point, ``NEAR_LEVELS`` deep, with distances taken in the panel's own coordinates;
- a target's own panel by the same graded rule toward its node, ``OWN_LEVELS`` deep, with the distance
  written r = (t - t_j) q(t), q the divided difference of the interpolant (formed without
  cancellation), so that log |r| = log |t - t_j| + log |q| and the double layer's r.n / |r|^2 are
  evaluated to rounding;
- lambda_c by Newton's method in the slip length, dOmega/d(slip) = -(A^-1 A_slip z)_Omega from the same
  LU (scipy.linalg.lu_factor), on the rungs the caller names, each after the first started at the root
  of the one before; the last two rungs' difference is the error estimate.

Run: ``python examples/numpy_reference.py --aspect-ratio 30`` (the rungs dynplate's critical-slip
chooses at tolerance 1e-9 for a/b 30) prints lambda_c/b, the estimate and the time by stage as JSON.
"""

import argparse
import json
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

NEAR_DISTANCE = 1.0  # pairs closer than this many panel lengths (target to centre) take the graded rule
NEAR_LEVELS = 12  # quarterings toward the closest point of a near panel (4^-12 of the panel)
OWN_LEVELS = 20  # quarterings toward the target node on its own panel (log singularity)
GRADED_POINTS = 16  # Gauss points per graded sub-interval
TARGET_CHUNK = 64  # near pairs are formed for this many targets at a time (bounds the memory)
NEWTON_STEPS = 12


def gauss(points: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(points)


def barycentric_weights(nodes: np.ndarray) -> np.ndarray:
    """w_k = 1 / prod_{m != k} (t_k - t_m)."""
    difference = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(difference, 1.0)
    return 1.0 / difference.prod(axis=1)


def lagrange_basis(t: np.ndarray, nodes: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """l_k(t) (..., p) at points t (...) (:func:`basis_from_offsets`)."""
    return basis_from_offsets(t[..., None] - nodes, weights)


def basis_from_offsets(offset: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """l_k(t) (..., p) from the offsets t - t_m (..., p): l(t) w_k / (t - t_k), l(t) = prod (t - t_m);
    at a node, 1 there."""
    exact = offset == 0.0
    basis = offset.prod(axis=-1)[..., None] * weights / np.where(exact, 1.0, offset)
    return np.where(exact.any(axis=-1, keepdims=True), exact.astype(float), basis)


def differentiation_matrix(nodes: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """D_jk = l_k'(t_j): node values of the derivative of the interpolant."""
    difference = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(difference, 1.0)
    matrix = (weights[None, :] / weights[:, None]) / difference
    np.fill_diagonal(matrix, 0.0)
    np.fill_diagonal(matrix, -matrix.sum(axis=1))
    return matrix


def graded_rule(levels: int) -> tuple[np.ndarray, np.ndarray]:
    """Points and weights on (0, 1], as fractions of a side measured from the singular point: Gauss rules
    on [4^-(l+1), 4^-l] for l < levels and on [0, 4^-levels]."""
    edges = np.concatenate([0.25 ** np.arange(levels + 1), [0.0]])
    x, w = gauss(GRADED_POINTS)
    left, right = edges[1:, None], edges[:-1, None]
    return (0.5 * (left + right) + 0.5 * (right - left) * x).ravel(), (0.5 * (right - left) * w).ravel()


def stokeslet(r: np.ndarray) -> np.ndarray:
    """G(r) (..., 2, 2) = (-ln|r| I + r r / |r|^2) / 4 pi."""
    square = (r * r).sum(axis=-1)
    return (
        -0.5 * np.log(square)[..., None, None] * np.eye(2) + r[..., :, None] * r[..., None, :] / square[..., None, None]
    ) / (4.0 * math.pi)


def stresslet(r: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """M_ij = -(1/pi) r_i r_j (r . n) / |r|^4, so that D[u]_i = int M_ij u_j dl."""
    square = (r * r).sum(axis=-1)
    scale = -((r * normal).sum(axis=-1) / (square * square)) / math.pi
    return scale[..., None, None] * r[..., :, None] * r[..., None, :]


def moments(measure: np.ndarray, kernel: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """sum_m measure_m kernel_m,ab l_k(t_m): (..., 2, 2, p) from (..., M), (..., M, 2, 2) and (..., M, p)
    or (M, p), as one matrix product per leading index."""
    weighted = measure[..., None, None] * kernel
    stacked = np.moveaxis(weighted, -3, -1).reshape(*weighted.shape[:-3], 4, weighted.shape[-3])
    return (stacked @ basis).reshape(*weighted.shape[:-3], 2, 2, basis.shape[-1])


@dataclass(frozen=True)
class Panels:
    """Node positions (P, p, 2) and what the quadratures need of them."""

    points: np.ndarray
    nodes: np.ndarray  # Gauss nodes t_k on [-1, 1]
    gauss_weights: np.ndarray
    bary: np.ndarray  # barycentric weights
    velocity: np.ndarray  # dx/dt at the nodes (P, p, 2)
    acceleration: np.ndarray  # d2x/dt2 at the nodes

    @classmethod
    def from_points(cls, points: np.ndarray) -> "Panels":
        order = points.shape[1]
        nodes, gauss_weights = gauss(order)
        bary = barycentric_weights(nodes)
        derivative = differentiation_matrix(nodes, bary)
        velocity = np.einsum("jk,Pkc->Pjc", derivative, points)
        return cls(points, nodes, gauss_weights, bary, velocity, np.einsum("jk,Pkc->Pjc", derivative, velocity))

    @property
    def speed(self) -> np.ndarray:
        return np.linalg.norm(self.velocity, axis=-1)

    @property
    def tangent(self) -> np.ndarray:
        return self.velocity / self.speed[..., None]

    @property
    def normal(self) -> np.ndarray:
        tangent = self.tangent
        return np.stack([tangent[..., 1], -tangent[..., 0]], axis=-1)

    @property
    def weights(self) -> np.ndarray:
        return self.gauss_weights * self.speed

    @property
    def lengths(self) -> np.ndarray:
        return self.weights.sum(axis=1)


def closest_parameters(panels: Panels, panel: np.ndarray, target: np.ndarray) -> np.ndarray:
    """t* in [-1, 1] of the point of panel ``panel[k]`` closest to ``target[k]``, positions relative to the
    panel's first node: the nearest of 33 samples, then Newton on (x(t) - y) . x'(t) = 0, clipped."""
    local = panels.points[panel] - panels.points[panel, :1]  # (K, p, 2)
    goal = target - panels.points[panel, 0]
    samples = np.linspace(-1.0, 1.0, 33)
    basis = lagrange_basis(samples, panels.nodes, panels.bary)  # (S, p)
    positions = np.einsum("sk,Kkc->Ksc", basis, local)
    t = samples[np.argmin(((positions - goal[:, None]) ** 2).sum(axis=-1), axis=1)]
    for _ in range(NEWTON_STEPS):
        basis = lagrange_basis(t, panels.nodes, panels.bary)
        offset = np.einsum("Kk,Kkc->Kc", basis, local) - goal
        first = np.einsum("Kk,Kkc->Kc", basis, panels.velocity[panel])
        second = np.einsum("Kk,Kkc->Kc", basis, panels.acceleration[panel])
        gradient = (offset * first).sum(axis=-1)
        curvature = (first * first).sum(axis=-1) + (offset * second).sum(axis=-1)
        t = np.clip(t - gradient / np.maximum(curvature, 1e-3 * (first * first).sum(axis=-1)), -1.0, 1.0)
    return t


def near_blocks(panels: Panels, target_node: np.ndarray, panel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S and D weights (K, 2, 2, p) of panel ``panel[k]`` for the off-panel target node ``target_node[k]``."""
    targets = panels.points.reshape(-1, 2)[target_node]
    t_star = closest_parameters(panels, panel, targets)
    fractions, fraction_weights = graded_rule(NEAR_LEVELS)
    right, left = 1.0 - t_star, 1.0 + t_star
    t = np.concatenate(
        [t_star[:, None] + right[:, None] * fractions, t_star[:, None] - left[:, None] * fractions], axis=1
    )
    dt = np.concatenate([right[:, None] * fraction_weights, left[:, None] * fraction_weights], axis=1)
    basis = lagrange_basis(t, panels.nodes, panels.bary)  # (K, M, p)
    local = panels.points[panel] - panels.points[panel, :1]
    r = basis @ local - (targets - panels.points[panel, 0])[:, None]
    velocity = basis @ panels.velocity[panel]
    speed = np.linalg.norm(velocity, axis=-1)
    normal = np.stack([velocity[..., 1], -velocity[..., 0]], axis=-1) / speed[..., None]
    degenerate = dt == 0.0  # a side of zero length (t* at an end)
    r = np.where(degenerate[..., None], 1.0, r)
    measure = dt * speed
    return moments(measure, stokeslet(r), basis), moments(measure, stresslet(r, normal), basis)


def own_blocks(panels: Panels) -> tuple[np.ndarray, np.ndarray]:
    """S and D weights (P, p, 2, 2, p) of every panel for each of its own nodes j, graded toward t_j."""
    nodes, bary = panels.nodes, panels.bary
    order = nodes.size
    fractions, fraction_weights = graded_rule(OWN_LEVELS)
    single = np.empty((panels.points.shape[0], order, 2, 2, order))
    double = np.empty_like(single)
    for j in range(order):  # p reference nodes; every panel at once
        # points by their offset u = t - t_j, exact down to the deepest level (t itself would round)
        right, left = 1.0 - nodes[j], 1.0 + nodes[j]
        u = np.concatenate([right * fractions, -left * fractions])
        dt = np.concatenate([right * fraction_weights, left * fraction_weights])
        offset = u[:, None] + (nodes[j] - nodes)[None, :]  # t - t_m, (M, p); column j is u exactly
        basis = basis_from_offsets(offset, bary)  # (M, p)
        others = np.delete(np.arange(order), j)
        # q(t) = r / (t - t_j) = prod_{m != j}(t - t_m) sum_{k != j} (x_k - x_j) w_k / (t - t_k)
        product = offset[:, others].prod(axis=1)
        coefficients = product[:, None] * bary[others] / offset[:, others]  # (M, p - 1)
        chords = panels.points[:, others] - panels.points[:, j : j + 1]  # (P, p - 1, 2)
        q = coefficients @ chords
        velocity = basis @ panels.velocity
        speed = np.linalg.norm(velocity, axis=-1)
        normal = np.stack([velocity[..., 1], -velocity[..., 0]], axis=-1) / speed[..., None]
        square = (q * q).sum(axis=-1)
        log_distance = np.log(np.abs(u))[None, :] + 0.5 * np.log(square)
        kernel = (
            -log_distance[..., None, None] * np.eye(2) + q[..., :, None] * q[..., None, :] / square[..., None, None]
        ) / (4.0 * math.pi)
        measure = dt * speed
        single[:, j] = moments(measure, kernel, basis)
        # r r (r . n) / |r|^4 = q q (q . n) / (|q|^4 (t - t_j)), smooth: the rounding of q . n (~eps |q|) over
        # t - t_j adds ~eps per graded level
        scale = -((q * normal).sum(axis=-1) / (square * square * u[None, :])) / math.pi
        double[:, j] = moments(measure * scale, q[..., :, None] * q[..., None, :], basis)
    return single, double


def layer_matrices(panels: Panels) -> tuple[np.ndarray, np.ndarray]:
    """S and D as (N, 2, N, 2) arrays: (S f)(x_i)_a = sum_j S[i, a, j, b] f_j,b."""
    count_panels, order, _ = panels.points.shape
    count = count_panels * order
    nodes = panels.points.reshape(-1, 2)
    weights = panels.weights.reshape(-1)
    normals = panels.normal.reshape(-1, 2)
    r = nodes[None, :, :] - nodes[:, None, :]
    np.einsum("iic->ic", r)[:] = 1.0  # the diagonal is replaced below with the own panel
    single = stokeslet(r) * weights[None, :, None, None]
    double = stresslet(r, normals[None, :, :]) * weights[None, :, None, None]
    owner = np.repeat(np.arange(count_panels), order)
    # own panels
    own_single, own_double = own_blocks(panels)
    columns = owner[:, None] * order + np.arange(order)  # (N, p)
    rows = np.arange(count)[:, None]
    single[rows, columns] = np.moveaxis(own_single.reshape(count, 2, 2, order), -1, 1)
    double[rows, columns] = np.moveaxis(own_double.reshape(count, 2, 2, order), -1, 1)
    # near panels, a chunk of targets at a time
    centres = np.einsum("Pk,Pkc->Pc", panels.weights, panels.points) / panels.lengths[:, None]
    for start in range(0, count, TARGET_CHUNK):
        chunk = np.arange(start, min(start + TARGET_CHUNK, count))
        distance = np.linalg.norm(nodes[chunk, None, :] - centres[None], axis=-1) / panels.lengths[None]
        near = (distance < NEAR_DISTANCE) & (np.arange(count_panels)[None] != owner[chunk, None])
        target, panel = np.nonzero(near)
        if target.size == 0:
            continue
        target = chunk[target]
        near_single, near_double = near_blocks(panels, target, panel)
        cols = panel[:, None] * order + np.arange(order)
        single[target[:, None], cols] = np.moveaxis(near_single, -1, 1)
        double[target[:, None], cols] = np.moveaxis(near_double, -1, 1)
    return np.transpose(single, (0, 2, 1, 3)), np.transpose(double, (0, 2, 1, 3))


@dataclass(frozen=True)
class System:
    """The free-body system A(slip) = base + slip * slip_part for [f (2N), U (2), Omega], and its rhs."""

    base: np.ndarray
    slip_part: np.ndarray
    rhs: np.ndarray


def free_body_system(panels: Panels) -> System:
    single, double = layer_matrices(panels)
    count = single.shape[0]
    nodes = panels.points.reshape(-1, 2)
    weights = panels.weights.reshape(-1)
    normals = panels.normal.reshape(-1, 2)
    tangents = panels.tangent.reshape(-1, 2)
    size = 2 * count + 3
    base = np.zeros((size, size))
    base[: 2 * count, : 2 * count] = -single.reshape(2 * count, 2 * count) + np.outer(
        normals.ravel(), (normals * weights[:, None]).ravel()
    )
    x, y = nodes[:, 0], nodes[:, 1]
    one, zero = np.ones(count), np.zeros(count)
    base[: 2 * count, 2 * count] = -np.stack([one, zero], axis=-1).ravel()
    base[: 2 * count, 2 * count + 1] = -np.stack([zero, one], axis=-1).ravel()
    base[: 2 * count, 2 * count + 2] = -np.stack([-y, x], axis=-1).ravel()
    base[2 * count] = np.concatenate([np.stack([weights, zero], axis=-1).ravel(), np.zeros(3)])
    base[2 * count + 1] = np.concatenate([np.stack([zero, weights], axis=-1).ravel(), np.zeros(3)])
    base[2 * count + 2] = np.concatenate([np.stack([-weights * y, weights * x], axis=-1).ravel(), np.zeros(3)])
    # (D - I/2) diag(t t^T): the slip velocity per unit slip length
    shifted = double.reshape(2 * count, 2 * count).copy()
    shifted[np.diag_indices(2 * count)] -= 0.5
    shifted = shifted.reshape(2 * count, count, 2)
    projector = tangents[:, :, None] * tangents[:, None, :]  # (N, 2, 2), per source node
    slip_part = np.zeros((size, size))
    slip_part[: 2 * count, : 2 * count] = (
        shifted[..., 0, None] * projector[:, 0] + shifted[..., 1, None] * projector[:, 1]
    ).reshape(2 * count, 2 * count)
    # u_inf = y e_x (the shear at phi = 0): the right-hand side is -u_inf at the nodes
    rhs = np.concatenate([-np.stack([y, zero], axis=-1).ravel(), np.zeros(3)])
    return System(base, slip_part, rhs)


def omega_and_slope(system: System, slip: float) -> tuple[float, float]:
    """Omega(0) and dOmega(0)/d(slip) at ``slip`` (lambda/a) from one LU."""
    factors = sla.lu_factor(system.base + slip * system.slip_part, check_finite=False)
    solution = sla.lu_solve(factors, system.rhs, check_finite=False)
    derivative = -sla.lu_solve(factors, system.slip_part @ solution, check_finite=False)
    return float(solution[-1]), float(derivative[-1])


def newton_root(system: System, guess: float, relative_tolerance: float = 1e-12) -> tuple[float, int]:
    """The slip at which Omega(0) = 0, Newton from ``guess``; the root and the LUs it took."""
    slip = guess
    for evaluation in range(1, NEWTON_STEPS + 1):
        omega, slope = omega_and_slope(system, slip)
        step = -omega / slope
        slip += step
        if abs(step) <= relative_tolerance * abs(slip):
            return slip, evaluation
    raise RuntimeError(f"Newton did not converge in {NEWTON_STEPS} steps from slip = {guess:g}")


def reference_critical_slip(aspect_ratio: float, rungs: list[tuple[int, int, int]]) -> dict:
    """lambda_c/b of single-layer graphene at a/b = ``aspect_ratio`` on each rung (resolution,
    nodes_per_panel, joint_levels), with wall seconds by stage. Only the surface comes from dynplate."""
    import jax

    jax.config.update("jax_enable_x64", True)
    from dynplate.core.platelet import Discretization, Platelet
    from dynplate.geometry import build_shape, rigid_surface
    from dynplate.stokes.critical_slip import typical_critical_slip_over_b

    platelet = Platelet(aspect_ratio=aspect_ratio)
    b = platelet.half_thickness
    guess = typical_critical_slip_over_b(aspect_ratio) * b
    stages = {"surface": 0.0, "assembly": 0.0, "root": 0.0}
    values, records = [], []
    for resolution, nodes_per_panel, joint_levels in rungs:
        start = time.perf_counter()
        points = np.asarray(
            rigid_surface(build_shape(platelet, Discretization(resolution, nodes_per_panel, joint_levels))).points
        )
        assembled = time.perf_counter()
        system = free_body_system(Panels.from_points(points))
        rooted = time.perf_counter()
        root, evaluations = newton_root(system, guess)
        done = time.perf_counter()
        stages["surface"] += assembled - start
        stages["assembly"] += rooted - assembled
        stages["root"] += done - rooted
        guess = root
        values.append(root / b)
        records.append(
            {
                "resolution": resolution,
                "nodes": int(points.shape[0] * points.shape[1]),
                "evaluations": evaluations,
                "slip_over_b": root / b,
            }
        )
    return {
        "slip_over_b": values[-1],
        "error_estimate": abs(values[-1] - values[-2]) / abs(values[-1]) if len(values) > 1 else None,
        "rungs": records,
        "stages_s": stages,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--aspect-ratio", type=float, default=30.0)
    parser.add_argument(
        "--rung",
        action="append",
        type=lambda text: tuple(int(v) for v in text.split(",")),
        help="resolution,nodes_per_panel,joint_levels (repeat; default: 8,16,5 then 10,16,6)",
    )
    arguments = parser.parse_args()
    start = time.perf_counter()
    found = reference_critical_slip(arguments.aspect_ratio, arguments.rung or [(8, 16, 5), (10, 16, 6)])
    found["wall_time_s"] = time.perf_counter() - start
    print(json.dumps(found))


if __name__ == "__main__":
    main()
