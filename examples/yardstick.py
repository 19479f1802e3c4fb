"""A fixed NumPy workload timed beside the benchmarks: dense LU solves and a vectorised kernel
evaluation of the sizes a boundary-integral solve has. Its seconds say how fast the machine is in
this hour; a benchmark divided by it is comparable across slow and quiet hours."""

import time

import numpy as np

SIZE = 1000  # unknowns of the dense solve (a rigid body at default resolution has ~600-1400)
REPEATS = 5


def _workload(matrix: np.ndarray, right: np.ndarray, points: np.ndarray) -> float:
    solution = np.linalg.solve(matrix, right)
    separation = points[:, None, :] - points[None, :, :]
    distance = np.hypot(separation[..., 0], separation[..., 1]) + np.eye(points.shape[0])
    stokeslet = -np.log(distance) + separation[..., 0] ** 2 / distance**2
    return float(solution.sum() + stokeslet.sum())


def yardstick_seconds() -> float:
    """Median seconds of the fixed workload (the same matrices every call: a seeded generator)."""
    generator = np.random.default_rng(2026)
    matrix = generator.standard_normal((SIZE, SIZE)) + SIZE * np.eye(SIZE)
    right = generator.standard_normal((SIZE, 3))
    points = generator.standard_normal((SIZE, 2))
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        _workload(matrix, right, points)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


if __name__ == "__main__":
    print(f"{yardstick_seconds():.4f} s")
