"""Benchmark: neighbour pairs of 1 M points (x-sorted row grid) vs scipy.spatial.cKDTree.query_pairs.

Two point sets, each with about 10 neighbours per point:

* uniform: points uniform in the unit cube;
* clustered: the same number of points in Gaussian blobs of 1000 points (sigma 0.01) whose
  centres are uniform in the unit cube, so most of the cube is empty.

For each set prints the best-of-R process CPU time (runs interleaved, so a busy shared machine
does not favour either) of procc's ``neighbour_pairs`` and of building a cKDTree and calling
``query_pairs(r, output_type='ndarray')`` on the same points, their ratio (targets: <= 0.7 on
the uniform set, <= 1 on the clustered one), and checks that both found the same pairs.

    python benchmarks/bench_neighbours.py [--quick] [--n N] [--repeat R]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from procc.compiler.kernels.neighbours import neighbour_pairs  # noqa: E402

BLOB = 1000  # points per blob of the clustered set
SIGMA = 0.01  # blob standard deviation


def best_of(repeat: int, *fns: Callable[[], np.ndarray]) -> tuple[list[float], list[np.ndarray]]:
    """Best process CPU time of each function, runs interleaved, and each one's last result."""
    best: list[float] = [float("inf")] * len(fns)
    outs: list[np.ndarray] = [np.zeros((0, 2), dtype=np.int64)] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t0 = time.process_time()
            outs[k] = fn()
            best[k] = min(best[k], time.process_time() - t0)
    return best, outs


def canonical(pairs: np.ndarray) -> np.ndarray:
    lo, hi = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    return np.sort(lo * (int(hi.max()) + 1 if hi.size else 1) + hi)


def uniform(n: int, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """``n`` points uniform in the unit cube, radius for 10 neighbours on average."""
    return rng.uniform(size=(n, 3)), (10.0 / (n * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)


def clustered(n: int, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """``n`` points in Gaussian blobs of :data:`BLOB` points, radius for about 10 neighbours.

    Inside an isolated blob of ``m`` points a point sees on average
    ``4/3 pi r^3 * m / (8 pi^1.5 sigma^3)`` others within ``r``; that is 10 for the radius below.
    """
    blobs = max(n // BLOB, 1)
    centres = rng.uniform(size=(blobs, 3))
    pts = (centres[:, None, :] + rng.normal(0.0, SIGMA, size=(blobs, BLOB, 3))).reshape(-1, 3)
    radius = SIGMA * (10.0 * 6.0 * math.sqrt(math.pi) / BLOB) ** (1.0 / 3.0)
    return pts, radius


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100k points, 2 repeats")
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    n, repeat = (100_000, 2) if args.quick else (args.n, args.repeat)
    targets = {"uniform": 0.7, "clustered": 1.0}
    for name, make in (("uniform", uniform), ("clustered", clustered)):
        pts, radius = make(n, np.random.default_rng(0))
        (t_grid, t_tree), (ours, theirs) = best_of(
            repeat,
            lambda: neighbour_pairs(pts, radius),
            lambda: cKDTree(pts).query_pairs(radius, output_type="ndarray"),
        )
        same = ours.shape == theirs.shape and np.array_equal(canonical(ours), canonical(theirs))
        print(
            f"{name:9s} points: {len(pts)}, radius {radius:.5f}, pairs {len(ours)} "
            f"({2 * len(ours) / len(pts):.2f} neighbours per point)"
        )
        print(
            f"{name:9s} row grid {t_grid:7.3f} s   cKDTree build + query_pairs {t_tree:7.3f} s   "
            f"ratio {t_grid / t_tree:5.2f} (target <= {targets[name]})   same pairs: {same}"
        )


if __name__ == "__main__":
    main()
