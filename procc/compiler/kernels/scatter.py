"""Scattering: exactly N points on a ground, spaced apart, where a mask and a density allow.

``scatter(count, bounds, rng, spacing=…, allowed=…, density=…)`` throws darts in batches over
the rectangle ``bounds = (x0, z0, x1, z1)``: a candidate is kept when ``allowed(x, z)`` (slope
and height limits) holds, a uniform draw falls below ``density(x, z)`` (in [0, 1]), and no
point kept so far lies closer than ``spacing`` (Poisson-disk dart throwing, with a grid of
cells of side spacing / √2 so a check looks at 5 × 5 cells).  It stops at ``count`` points,
or raises ``ValueError`` naming how many fitted when ``max_tries`` candidates were not enough.
Pure numpy; the same rng state gives the same points.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from procc.compiler.kernels.arrays import BoolArray, FloatArray

Mask = Callable[[FloatArray, FloatArray], BoolArray]
Field = Callable[[FloatArray, FloatArray], FloatArray]


def scatter(count: int, bounds: tuple[float, float, float, float], rng: np.random.Generator,
            *, spacing: float = 0.0, allowed: Mask | None = None, density: Field | None = None,
            max_tries: int | None = None) -> tuple[FloatArray, FloatArray]:
    """``count`` points (x, z) in ``bounds``, in the order they were accepted."""
    x0, z0, x1, z1 = (float(b) for b in bounds)
    if not (x1 > x0 and z1 > z0) or not all(math.isfinite(b) for b in (x0, z0, x1, z1)):
        raise ValueError("the area to scatter on is empty")
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    if not spacing >= 0 or not math.isfinite(spacing):
        raise ValueError(f"spacing must be >= 0, got {spacing}")
    tries = max_tries if max_tries is not None else 60 * count + 10_000
    xs: list[float] = []
    zs: list[float] = []
    cell = spacing / math.sqrt(2.0) if spacing > 0 else 0.0
    grid: dict[tuple[int, int], int] = {}
    s2 = spacing * spacing
    thrown = 0
    while len(xs) < count and thrown < tries:
        n = min(max(4 * (count - len(xs)), 256), tries - thrown)
        thrown += n
        cx = rng.uniform(x0, x1, n)
        cz = rng.uniform(z0, z1, n)
        keep = np.ones(n, dtype=bool)
        if allowed is not None:
            keep &= np.asarray(allowed(cx, cz), dtype=bool)
        if density is not None:
            d = np.asarray(density(cx, cz), dtype=float)
            if not np.all(np.isfinite(d)):
                raise ValueError("the density is not a finite number everywhere")
            keep &= rng.random(n) < np.clip(d, 0.0, 1.0)
        for x, z in zip(cx[keep].tolist(), cz[keep].tolist()):
            if cell > 0:
                gi, gj = int((x - x0) // cell), int((z - z0) // cell)
                if any((x - xs[k]) ** 2 + (z - zs[k]) ** 2 < s2
                       for a in range(gi - 2, gi + 3) for b in range(gj - 2, gj + 3)
                       if (k := grid.get((a, b), -1)) >= 0):
                    continue
                grid[(gi, gj)] = len(xs)
            xs.append(x)
            zs.append(z)
            if len(xs) == count:
                break
    if len(xs) < count:
        raise ValueError(f"only {len(xs):,} of {count:,} fit (after {thrown:,} tries)")
    return np.array(xs, dtype=float), np.array(zs, dtype=float)


def frames(x: FloatArray, y: FloatArray, z: FloatArray, yaw: FloatArray,
           normals: FloatArray | None = None, align: float = 0.0) -> FloatArray:
    """(N, 4, 4) transforms: a turn of ``yaw`` degrees about y, the up axis tilted by the
    fraction ``align`` toward ``normals`` (N, 3), then a move to (x, y, z)."""
    n = len(x)
    c, s = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
    rot = np.zeros((n, 3, 3))
    rot[:, 0, 0], rot[:, 0, 2], rot[:, 1, 1], rot[:, 2, 0], rot[:, 2, 2] = c, s, 1.0, -s, c
    if normals is not None and align > 0:
        up = np.array([0.0, 1.0, 0.0])
        target = (1 - align) * up + align * normals
        target /= np.linalg.norm(target, axis=1, keepdims=True)
        axis = np.cross(np.broadcast_to(up, target.shape), target)
        sin_a = np.linalg.norm(axis, axis=1)
        cos_a = target[:, 1]
        k = np.where(sin_a[:, None] > 1e-12, axis / np.maximum(sin_a, 1e-300)[:, None], 0.0)
        kx = np.zeros((n, 3, 3))
        kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 0] = -k[:, 2], k[:, 1], k[:, 2]
        kx[:, 1, 2], kx[:, 2, 0], kx[:, 2, 1] = -k[:, 0], -k[:, 1], k[:, 0]
        tilt = (np.eye(3)[None] + sin_a[:, None, None] * kx
                + (1 - cos_a)[:, None, None] * (kx @ kx))       # Rodrigues
        rot = tilt @ rot
    out = np.zeros((n, 4, 4))
    out[:, :3, :3] = rot
    out[:, 0, 3], out[:, 1, 3], out[:, 2, 3] = x, y, z
    out[:, 3, 3] = 1.0
    return out
