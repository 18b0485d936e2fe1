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

import itertools
import math
from typing import Callable

import numpy as np
import numpy.typing as npt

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
    disk = _Disk(spacing, (x0, z0))
    thrown = 0
    while len(disk.kept) < count and thrown < tries:
        n = min(max(4 * (count - len(disk.kept)), 256), tries - thrown)
        thrown += n
        cx = rng.uniform(x0, x1, n)
        cz = rng.uniform(z0, z1, n)
        keep = np.ones(n, dtype=bool)
        if allowed is not None:
            keep &= np.asarray(allowed(cx, cz), dtype=bool)
        if density is not None:
            keep &= rng.random(n) < _chance(density(cx, cz))
        disk.take(np.stack([cx[keep], cz[keep]], axis=1), count)
    if len(disk.kept) < count:
        raise ValueError(f"only {len(disk.kept):,} of {count:,} fit (after {thrown:,} tries)")
    pts = np.array(disk.kept, dtype=float).reshape(-1, 2)
    return pts[:, 0].copy(), pts[:, 1].copy()


def _chance(d: FloatArray) -> FloatArray:
    d = np.asarray(d, dtype=float)
    if not np.all(np.isfinite(d)):
        raise ValueError("the density is not a finite number everywhere")
    return np.clip(d, 0.0, 1.0)


class _Disk:
    """Points kept so far, none closer than ``spacing`` to another (in 2 or 3 dimensions), on
    a grid of cells of side spacing / √d, so a check looks at the 5^d cells around."""

    def __init__(self, spacing: float, origin: tuple[float, ...]) -> None:
        self.kept: list[tuple[float, ...]] = []
        self.origin = origin
        self.cell = spacing / math.sqrt(len(origin)) if spacing > 0 else 0.0
        self.s2 = spacing * spacing
        self.grid: dict[tuple[int, ...], int] = {}
        self.around = list(itertools.product(range(-2, 3), repeat=len(origin)))

    def take(self, candidates: FloatArray, count: int) -> list[int]:
        """Keep the candidates (rows) that keep the spacing, in order, up to ``count`` kept;
        their row numbers."""
        rows = []
        kept, grid, cell, s2, o = self.kept, self.grid, self.cell, self.s2, self.origin
        for i, p in enumerate(map(tuple, candidates.tolist())):
            if len(kept) == count:
                break
            if cell > 0:
                g = tuple(int((c - c0) // cell) for c, c0 in zip(p, o))
                if any(sum((a - b) ** 2 for a, b in zip(p, kept[k])) < s2
                       for d in self.around
                       if (k := grid.get(tuple(a + b for a, b in zip(g, d)), -1)) >= 0):
                    continue
                grid[g] = len(kept)
            kept.append(p)
            rows.append(i)
        return rows


SurfaceMask = Callable[[FloatArray, FloatArray], BoolArray]      # (points, normals) -> ok
SurfaceField = Callable[[FloatArray], FloatArray]                # points -> 0..1


def on_surface(count: int, vertices: FloatArray, faces: npt.NDArray[np.int64],
               rng: np.random.Generator, *, spacing: float = 0.0,
               allowed: SurfaceMask | None = None, density: SurfaceField | None = None,
               max_tries: int | None = None) -> tuple[FloatArray, FloatArray]:
    """``count`` points on a triangle mesh, uniform by area (a triangle chosen by its area, a
    point uniform in it), no two closer than ``spacing`` (in space), where ``allowed(points,
    normals)`` holds and a uniform draw falls below ``density(points)``; the points (N, 3) and
    their triangles' unit normals (N, 3), in the order they were accepted."""
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    if not spacing >= 0 or not math.isfinite(spacing):
        raise ValueError(f"spacing must be >= 0, got {spacing}")
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    total = float(area.sum()) if len(f) else 0.0
    if not total > 0 or not math.isfinite(total):
        raise ValueError("the surface to scatter on has no area")
    cum = np.cumsum(area) / total
    unit = cross / np.maximum(2.0 * area, 1e-300)[:, None]
    tries = max_tries if max_tries is not None else 60 * count + 10_000
    disk = _Disk(spacing, tuple(float(x) for x in v.min(axis=0)))
    normals: list[FloatArray] = []
    thrown = 0
    while len(disk.kept) < count and thrown < tries:
        n = min(max(4 * (count - len(disk.kept)), 256), tries - thrown)
        thrown += n
        tri = np.minimum(np.searchsorted(cum, rng.random(n), side="right"), len(f) - 1)
        r1, r2 = np.sqrt(rng.random(n)), rng.random(n)
        pts = ((1 - r1)[:, None] * a[tri] + (r1 * (1 - r2))[:, None] * b[tri]
               + (r1 * r2)[:, None] * c[tri])
        nrm = unit[tri]
        keep = np.ones(n, dtype=bool)
        if allowed is not None:
            keep &= np.asarray(allowed(pts, nrm), dtype=bool)
        if density is not None:
            keep &= rng.random(n) < _chance(density(pts))
        rows = disk.take(pts[keep], count)
        normals.append(nrm[keep][rows])
    if len(disk.kept) < count:
        raise ValueError(f"only {len(disk.kept):,} of {count:,} fit (after {thrown:,} tries)")
    return (np.array(disk.kept, dtype=float).reshape(-1, 3),
            np.concatenate(normals).reshape(-1, 3) if normals else np.zeros((0, 3)))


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
        # upside down (the underside of an object): half a turn about x
        flip = np.where(cos_a[:, None] < 0, np.array([1.0, 0.0, 0.0]), 0.0)
        k = np.where(sin_a[:, None] > 1e-12, axis / np.maximum(sin_a, 1e-300)[:, None], flip)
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
