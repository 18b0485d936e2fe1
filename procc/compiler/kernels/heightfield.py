"""Evaluate-stage kernel for particles and cloth: a static heightfield (terrain) collider.

The surface is ``y = center.y + h(x, z)`` with ``h`` the bilinear interpolation of a regular grid
of heights (row = z, column = x) spanning ``center.x ± size_x / 2`` and ``center.z ± size_z / 2``,
continued outside that rectangle at the border height (clamped), exactly like
:class:`procc.compiler.generators.terrain.TerrainSampler`.  Free space is above the surface.  The
collider follows the ``Collider`` protocol of :mod:`procc.compiler.kernels.collide`, so it is
used through :func:`procc.compiler.kernels.collide.resolve_collisions` like a plane or a sphere;
a cloth uses its :meth:`~HeightfieldCollider.surface_distance`, which stays right beside cliffs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import BoolArray, FloatArray, IntArray, finite, positive, vec3
from procc.compiler.kernels.collide import check_response
from procc.compiler.kernels.sdf import closest_on_triangles, refine_crossing

_MAX_SAMPLES_LIMIT = 65_536
"""Upper bound accepted for ``max_samples`` (memory is O(N) regardless; this bounds time)."""
_BLOCK = 8
"""Sub-times evaluated together while searching the first sign change."""


class GridTerrain(Protocol):
    """What :meth:`HeightfieldCollider.from_sampler` reads: a ``TerrainSampler``-like object."""

    @property
    def heights(self) -> np.ndarray: ...

    @property
    def size(self) -> tuple[float, float, float]: ...


@dataclass(frozen=True, slots=True, eq=False)
class GridCell:
    """Where ``(N,)`` points fall on a regular ``(n_z, n_x)`` grid: the cell ``(i, j)`` (row,
    column of its lower corner), the fractions ``fu, fw`` inside it (points outside are clamped
    to the border), and the unclamped grid coordinates."""

    i: IntArray
    j: IntArray
    fu: FloatArray
    fw: FloatArray
    u_raw: FloatArray
    w_raw: FloatArray

    def corners(self, grid: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``grid`` at the cell's corners (i, j), (i, j+1), (i+1, j), (i+1, j+1)."""
        nx = grid.shape[1]
        flat = grid.reshape(-1)
        base = self.i * nx + self.j
        return flat[base], flat[base + 1], flat[base + nx], flat[base + nx + 1]

    def bilinear(self, grid: FloatArray) -> FloatArray:
        """``grid`` interpolated at the points."""
        g00, g01, g10, g11 = self.corners(grid)
        top = g00 * (1 - self.fu) + g01 * self.fu
        bottom = g10 * (1 - self.fu) + g11 * self.fu
        return top * (1 - self.fw) + bottom * self.fw


def grid_cell(px: FloatArray, pz: FloatArray, shape: tuple[int, ...], size_x: float,
              size_z: float, cx: float = 0.0, cz: float = 0.0) -> GridCell:
    """The :class:`GridCell` of points ``(px, pz)`` on a grid of ``shape`` spanning
    ``cx ± size_x / 2`` and ``cz ± size_z / 2``; NaN coordinates give NaN fractions (their cell
    index stays in range)."""
    nz, nx = shape[0], shape[1]
    u_raw = ((px - cx) / size_x + 0.5) * (nx - 1)
    w_raw = ((pz - cz) / size_z + 0.5) * (nz - 1)
    u = np.clip(u_raw, 0.0, nx - 1.0)
    w = np.clip(w_raw, 0.0, nz - 1.0)
    # fmax/fmin drop NaN, so the cell index stays in range; fu, fw keep the NaN
    j = np.minimum(np.floor(np.fmin(np.fmax(u_raw, 0.0), nx - 1.0)).astype(np.int64), nx - 2)
    i = np.minimum(np.floor(np.fmin(np.fmax(w_raw, 0.0), nz - 1.0)).astype(np.int64), nz - 2)
    return GridCell(i, j, u - j, w - i, u_raw, w_raw)


@dataclass(frozen=True, slots=True, eq=False)
class HeightfieldCollider:
    """The region above a bilinear heightfield ``y = center.y + h(x, z)``.

    Attributes
    ----------
    heights : ``(n_z, n_x)`` heights (``n_z, n_x >= 2``), row ``i`` at
        ``z = center.z - size_z / 2 + i size_z / (n_z - 1)``, column ``j`` at
        ``x = center.x - size_x / 2 + j size_x / (n_x - 1)``.  Stored as a read-only float64 copy.
    size_x, size_z : extent of the grid in x and z (> 0).
    center : centre of the grid in x and z; its y is added to every height.
    restitution : normal velocity factor in ``[0, 1]`` (1 elastic).
    friction : Coulomb coefficient (>= 0) of the impact response.
    kill : particles that hit the surface die.
    samples : minimum number of sub-intervals of a step's path searched for the first crossing.
    max_samples : maximum number of sub-intervals (the count grows with the grid cells the path
        spans horizontally: two sub-intervals per cell).

    Notes
    -----
    :meth:`time_of_impact` finds the *first* crossing of the surface by sampling the vertical gap
    along the path at ``k`` evenly spaced sub-times and refining the first sign change to a
    bracket ``<= 1e-12 rem`` wide (Illinois regula falsi with bisection steps).  A crossing in and
    back out of the surface between two sub-times — a ridge or peak thinner than the sampling,
    touched by a grazing path — is missed and the later crossing is reported; with the default
    two samples per grid cell this needs a path that dips under the surface for less than half a
    cell.  A path that ends the step inside the surface always has a detected crossing.

    Instances compare by identity (``eq=False``): the heights are an array.
    """

    heights: np.ndarray
    size_x: float
    size_z: float
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    restitution: float = 1.0
    friction: float = 0.0
    kill: bool = False
    samples: int = 8
    max_samples: int = 256

    def __post_init__(self) -> None:
        h = np.asarray(self.heights, dtype=np.float64)
        if h.ndim != 2 or h.shape[0] < 2 or h.shape[1] < 2:
            raise ValueError(
                f"heightfield heights must be a (n_z, n_x) grid with n_z, n_x >= 2, got shape {h.shape}"
            )
        if not np.all(np.isfinite(h)):
            raise ValueError("heightfield heights contain NaN or infinite values")
        h = np.array(h, dtype=np.float64, order="C", copy=True)
        h.setflags(write=False)
        object.__setattr__(self, "heights", h)
        object.__setattr__(self, "size_x", positive("heightfield size x", self.size_x))
        object.__setattr__(self, "size_z", positive("heightfield size z", self.size_z))
        object.__setattr__(self, "center", tuple(float(c) for c in vec3("heightfield center", self.center)))
        check_response(self.restitution, self.friction)
        object.__setattr__(self, "restitution", float(self.restitution))
        object.__setattr__(self, "friction", float(self.friction))
        if not isinstance(self.kill, (bool, np.bool_)):
            raise ValueError(f"heightfield kill must be true or false, got {self.kill!r}")
        object.__setattr__(self, "kill", bool(self.kill))
        for name in ("samples", "max_samples"):
            value = getattr(self, name)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"heightfield {name} must be an integer, got {value!r}")
            if not 1 <= int(value) <= _MAX_SAMPLES_LIMIT:
                raise ValueError(f"heightfield {name} must be in [1, {_MAX_SAMPLES_LIMIT}], got {value!r}")
            object.__setattr__(self, name, int(value))
        if self.samples > self.max_samples:
            raise ValueError(
                f"heightfield samples ({self.samples}) must not exceed max_samples ({self.max_samples})"
            )

    @classmethod
    def from_sampler(
        cls,
        terrain: GridTerrain,
        *,
        center: tuple[float, float, float] = (0.0, 0.0, 0.0),
        restitution: float = 1.0,
        friction: float = 0.0,
        kill: bool = False,
    ) -> HeightfieldCollider:
        """The collider of a built terrain (``heights`` ``(n, n)``, ``size`` ``(sx, sy, sz)``).

        ``center`` is where the terrain's own origin sits in the scene (its heights are
        already in scene units, spanning ``[-sx/2, sx/2] × [-sz/2, sz/2]`` around it).
        """
        sx, _, sz = (finite("terrain size", s) for s in terrain.size)
        return cls(terrain.heights, sx, sz, center, restitution, friction, kill)

    # ---- surface --------------------------------------------------------------------------

    def _surface(self, px: FloatArray, pz: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """World height ``H`` and its slopes ``dH/dx``, ``dH/dz`` at ``(N,)`` coordinates.

        Outside the grid the clamped coordinate has zero slope.  Non-finite coordinates give NaN.
        """
        nz, nx = self.heights.shape
        cx, cy, cz = self.center
        su, sw = (nx - 1) / self.size_x, (nz - 1) / self.size_z
        cell = grid_cell(px, pz, self.heights.shape, self.size_x, self.size_z, cx, cz)
        u_raw, w_raw, fu, fw = cell.u_raw, cell.w_raw, cell.fu, cell.fw
        h00, h01, h10, h11 = cell.corners(self.heights)
        top = h00 * (1 - fu) + h01 * fu
        bottom = h10 * (1 - fu) + h11 * fu
        height = cy + (top * (1 - fw) + bottom * fw)
        dh_du = (h01 - h00) * (1 - fw) + (h11 - h10) * fw
        dh_dw = bottom - top
        slope_x = np.where((u_raw >= 0.0) & (u_raw <= nx - 1.0), dh_du * su, 0.0)
        slope_z = np.where((w_raw >= 0.0) & (w_raw <= nz - 1.0), dh_dw * sw, 0.0)
        return height, slope_x, slope_z

    def height(self, x: npt.ArrayLike, z: npt.ArrayLike) -> FloatArray:
        """World height ``y`` of the surface at ``(x, z)``; arrays broadcast, result has their shape."""
        xa, za = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(z, dtype=np.float64))
        shape = xa.shape
        hgt, _, _ = self._surface(xa.reshape(-1), za.reshape(-1))
        return hgt.reshape(shape)

    def gap(self, x: FloatArray) -> FloatArray:
        """Vertical gap ``y - H(x, z)`` of ``(N, 3)`` points (``>= 0`` is free)."""
        hgt, _, _ = self._surface(x[:, 0], x[:, 2])
        return x[:, 1] - hgt

    # ---- Collider protocol -----------------------------------------------------------------

    def distance(self, x: FloatArray) -> FloatArray:
        """First-order signed distance ``(y - H) / sqrt(1 + |∇H|²)`` of ``(N, 3)`` points, ``(N,)``.

        Exact for a plane; its sign is always that of the vertical gap.
        """
        hgt, gx, gz = self._surface(x[:, 0], x[:, 2])
        return (x[:, 1] - hgt) / np.sqrt(1.0 + gx * gx + gz * gz)

    def evaluate(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`distance` and :meth:`normal_at` of ``(N, 3)`` points at once."""
        hgt, gx, gz = self._surface(x[:, 0], x[:, 2])
        inv = 1.0 / np.sqrt(1.0 + gx * gx + gz * gz)
        return (x[:, 1] - hgt) * inv, np.stack([-gx * inv, inv, -gz * inv], axis=1)

    @property
    def feature(self) -> float:
        """The smallest detail a path search looks for (a grid cell)."""
        nz, nx = self.heights.shape
        return min(self.size_x / (nx - 1), self.size_z / (nz - 1))

    def surface_distance(self, x: FloatArray, keep: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Distance ``(N,)`` from ``(N, 3)`` points to the surface and the unit normal ``(N, 3)``
        there, good enough to tell which points are within ``keep`` ``(N,)`` of it and to push
        them out.

        It is :meth:`evaluate`'s first-order distance, except where that says ``< keep`` and
        the vertical gap says more: on steep ground a cell's tangent plane reaches past the
        cell (beside a cliff it would hold a point off thin air), so there the distance is to
        the triangles of the cells around the point (each cell cut into four around its
        centre), and the normal points from the closest of them to the point.
        """
        d, n = self.evaluate(x)
        gap = self.gap(x)
        todo = np.flatnonzero((d < keep) & (gap > keep))
        if todo.size == 0:
            return d, n
        nz, nx = self.heights.shape
        dx, dz = self.size_x / (nx - 1), self.size_z / (nz - 1)
        k = int(min(4, np.ceil(float(keep[todo].max()) / min(dx, dz))))
        cell = grid_cell(x[todo, 0], x[todo, 2], self.heights.shape, self.size_x, self.size_z,
                         self.center[0], self.center[2])
        off = np.arange(-k, k + 1)
        di, dj = (a.reshape(-1) for a in np.meshgrid(off, off, indexing="ij"))
        ci = np.clip(cell.i[:, None] + di[None, :], 0, nz - 2).reshape(-1)
        cj = np.clip(cell.j[:, None] + dj[None, :], 0, nx - 2).reshape(-1)
        x0 = self.center[0] - 0.5 * self.size_x
        z0 = self.center[2] - 0.5 * self.size_z
        h = self.heights + self.center[1]
        corners = [np.stack([x0 + (cj + b) * dx, h[ci + a, cj + b], z0 + (ci + a) * dz], axis=1)
                   for a, b in ((0, 0), (0, 1), (1, 1), (1, 0))]
        mid = sum(corners) / 4.0
        p = np.repeat(x[todo], di.size, axis=0)
        best = np.full(p.shape[0], np.inf)
        q_best = np.zeros_like(p)
        for r in range(4):
            q, _ = closest_on_triangles(p, corners[r], corners[(r + 1) % 4], mid)
            d2 = np.einsum("ij,ij->i", p - q, p - q)
            take = d2 < best
            best, q_best = np.where(take, d2, best), np.where(take[:, None], q, q_best)
        best = best.reshape(todo.size, -1)
        pick = np.argmin(best, axis=1)
        rows = np.arange(todo.size) * di.size + pick
        q = q_best[rows]
        off_v = x[todo] - q
        dist = np.sqrt(best[np.arange(todo.size), pick])
        ok = dist > 0.0
        d[todo] = dist
        n[todo] = np.where(ok[:, None], off_v / np.where(ok, dist, 1.0)[:, None], n[todo])
        return d, n

    def normal_at(self, x: FloatArray) -> FloatArray:
        """Unit upward normal ``(-H_x, 1, -H_z) / sqrt(1 + |∇H|²)`` below ``(N, 3)`` points, ``(N, 3)``.

        From the analytic gradient of the bilinear cell holding the point's ``(x, z)``
        (continuous across cell edges only in the slope along the edge).
        """
        _, gx, gz = self._surface(x[:, 0], x[:, 2])
        inv = 1.0 / np.sqrt(1.0 + gx * gx + gz * gz)
        return np.stack([-gx * inv, inv, -gz * inv], axis=1)

    def project(self, x: FloatArray) -> FloatArray:
        """``(N, 3)`` points below the surface moved vertically onto it (gap exactly 0); others unchanged."""
        hgt, _, _ = self._surface(x[:, 0], x[:, 2])
        out = np.array(x, dtype=np.float64, copy=True)
        below = x[:, 1] < hgt
        out[below, 1] = hgt[below]
        return out

    def time_of_impact(
        self, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray, x_end: FloatArray
    ) -> FloatArray:
        """Time after ``xs`` at which the sub-step's path first reaches the surface.

        The path is the parabola ``xs + vs τ + acc τ²/2`` on ``[0, rem]``; when it stays free
        (the integrator's end point ``x_end`` differs from the parabola's) the straight segment
        ``xs -> x_end`` is searched instead, as :class:`PlaneCollider` does.

        Parameters
        ----------
        xs, vs, acc : ``(N, 3)`` start, velocity and constant acceleration of the sub-step.
        rem : ``(N,)`` time left in the step (>= 0).
        x_end : ``(N, 3)`` end of the sub-step.

        Returns
        -------
        tau : ``(N,)`` in ``[0, rem]``: 0 where ``xs`` is on or below the surface, ``rem``
            where neither path crosses it, otherwise the last free time of a bracket of the
            first crossing at most ``1e-12 rem`` wide.
        """
        rem = np.asarray(rem, dtype=np.float64)
        free = self.gap(xs) > 0.0
        tau = np.where(free & (rem > 0.0), rem, 0.0)
        todo = np.flatnonzero(free & (rem > 0.0))
        if todo.size == 0:
            return tau
        r = rem[todo]
        b, c = vs[todo], 0.5 * acc[todo]
        lo, hi, glo, ghi, found = self._first_crossing(xs[todo], b, c, r)
        miss = np.flatnonzero(~found)
        if miss.size:  # the parabola stays free: search the straight segment to x_end
            sel = todo[miss]
            b_lin = (x_end[sel] - xs[sel]) / r[miss][:, None]
            b[miss], c[miss] = b_lin, 0.0
            lo2, hi2, glo2, ghi2, found2 = self._first_crossing(xs[sel], b_lin, np.zeros_like(b_lin), r[miss])
            lo[miss], hi[miss], glo[miss], ghi[miss], found[miss] = lo2, hi2, glo2, ghi2, found2
        hit = np.flatnonzero(found)
        tau[todo[hit]] = refine_crossing(
            self._path_gap, xs[todo[hit]], b[hit], c[hit], r[hit], lo[hit], hi[hit], glo[hit],
            ghi[hit]
        )
        return tau

    # ---- time of impact helpers ------------------------------------------------------------

    def _path_gap(self, x0: FloatArray, b: FloatArray, c: FloatArray, t: FloatArray) -> FloatArray:
        """Gap at ``x0 + b t + c t²`` for rows ``(M, 3)`` and times ``(M,)``."""
        t2 = (t * t)[:, None]
        return self.gap(x0 + b * t[:, None] + c * t2)

    def _sample_counts(self, b: FloatArray, c: FloatArray, rem: FloatArray) -> IntArray:
        """Sub-intervals per path: two per grid cell spanned horizontally, within the limits."""
        nz, nx = self.heights.shape
        span_x = (np.abs(b[:, 0]) * rem + np.abs(c[:, 0]) * rem * rem) * ((nx - 1) / self.size_x)
        span_z = (np.abs(b[:, 2]) * rem + np.abs(c[:, 2]) * rem * rem) * ((nz - 1) / self.size_z)
        cells = np.nan_to_num(span_x + span_z, nan=0.0, posinf=float(self.max_samples))
        want = np.ceil(2.0 * np.minimum(cells, float(self.max_samples)))
        return np.clip(want, self.samples, self.max_samples).astype(np.int64)

    def _first_crossing(
        self, x0: FloatArray, b: FloatArray, c: FloatArray, rem: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, BoolArray]:
        """Bracket ``[lo, hi]`` of the first sampled sign change of the gap on ``x0 + b t + c t²``.

        Returns ``lo, hi, gap(lo) > 0, gap(hi) <= 0`` and ``found``, all ``(M,)``; rows with
        no sign change have ``found`` False (their brackets are meaningless).
        """
        m = x0.shape[0]
        k = self._sample_counts(b, c, rem)
        lo, hi = np.zeros(m), rem.copy()
        glo, ghi = self.gap(x0), np.zeros(m)
        found = np.zeros(m, dtype=bool)
        active = np.arange(m)
        offsets = np.arange(1, _BLOCK + 1)
        for start in range(0, int(k.max()), _BLOCK):
            a = active[k[active] > start]
            if a.size == 0:
                break
            steps = start + offsets  # (B,) sub-interval ends
            valid = steps[None, :] <= k[a][:, None]
            t = rem[a][:, None] * (np.minimum(steps[None, :], k[a][:, None]) / k[a][:, None])
            rows = np.repeat(np.arange(a.size), _BLOCK)
            g = self._path_gap(x0[a][rows], b[a][rows], c[a][rows], t.reshape(-1)).reshape(a.size, _BLOCK)
            inside = valid & ~(g > 0.0)  # NaN counts as inside: stop there rather than run on
            first = np.argmax(inside, axis=1)
            hit = inside[np.arange(a.size), first]
            ah, fh = a[hit], first[hit]
            rh = np.flatnonzero(hit)
            hi[ah], ghi[ah] = t[rh, fh], g[rh, fh]
            prev = fh - 1
            from_block = prev >= 0
            lo[ah] = np.where(from_block, t[rh, np.maximum(prev, 0)], lo[ah])
            glo[ah] = np.where(from_block, g[rh, np.maximum(prev, 0)], glo[ah])
            found[ah] = True
            miss = a[~hit]
            last = t[~hit, -1], g[~hit, -1]
            lo[miss], glo[miss] = last
            active = miss
        return lo, hi, glo, ghi, found
