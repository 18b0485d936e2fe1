"""Evaluate-stage kernel for neighbour search: all pairs of points closer than a radius, on x-sorted rows."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import BoolArray, FloatArray, IntArray, points3, positive

_K_MAX = 8
"""Most fine x cells per radius with a dense table: runs along a row are cut to whole fine cells."""
_K_SEARCHED = 16
"""Fine x cells per radius when run starts are found by binary search (their cost does not grow with it)."""
_TABLE_BUDGET = 4
"""A dense table of run starts may hold this many entries per point (at least ``2**16``) ..."""
_COARSE_TABLE_BUDGET = 16
"""... or this many with one fine cell per radius: still far cheaper than binary search."""
_ALL_PAIRS_UP_TO = 64
"""Point counts up to which every pair is simply tested."""
_BLOCK = 1 << 14
"""Sorted points handled together: their temporaries stay in cache."""
_FLAT_BELOW = 1024
"""Open runs below which the rest of a block is tested candidate by candidate."""
_CHUNK = 1 << 15
"""Candidates per step of the candidate-by-candidate test."""
_SINGLE_UP_TO = 2.0**14
"""Largest half extent (in radii) for which the distance test runs in single precision first."""
_MARGIN = 2.0**-30
"""Relative slack on window sizes that absorbs the rounding of their own computation."""
_FORWARD_ROWS = ((1, 0), (-1, 1), (0, 1), (1, 1))
"""Neighbour rows ``(dy, dz)`` after the own row; with their mirror images they cover all 8."""


def neighbour_pairs(
    positions: npt.ArrayLike,
    radius: float,
    *,
    max_candidates: int = 500_000_000,
    max_pairs: int = 100_000_000,
) -> IntArray:
    """All pairs of points closer than ``radius``, found on a grid of x-sorted rows.

    Points are binned into rows along x (cells of side slightly over ``radius`` in y and z)
    and sorted by row, then by a fine x cell (1 to 16 per radius, as memory allows), then by
    index.  Each point is compared with the later points of its own row and with four
    "forward" neighbour rows, so every pair is generated exactly once; in each row only the
    contiguous run of points whose fine x cell can hold a point closer than ``radius`` is
    examined, the run being narrowed by the point's distance to that row.  Run starts come
    from a dense table of key counts, or from binary search on sparse grids.  Sorted points
    are processed in blocks, so the temporaries stay in cache; up to 64 points, every pair is
    simply tested.

    A pair is returned exactly when ``(dx*dx + dy*dy) + dz*dz < radius*radius`` in float64,
    as a brute-force comparison finds it: cells are widened and runs lengthened by bounds on
    every rounding error, and a single-precision prefilter (used when the extent is under
    ``2**14`` radii) defers to float64 inside a proven error band around the radius.

    Parameters
    ----------
    positions : ``(N, 3)`` points.
    radius : search radius (``> 0``); pairs with distance ``< radius`` are returned.
    max_candidates : limit on candidate pairs examined (time guard); counted block by block
        before each block is tested.
    max_pairs : limit on the pairs returned (memory guard).

    Returns
    -------
    pairs : ``(P, 2)`` int64 with ``i < j`` in each row, in a deterministic order (the same on
        every machine, but not sorted); the array is column-major so ``pairs[:, 0]`` is
        contiguous.  ``(0, 2)`` when there are fewer than two points or no close pair.

    Raises
    ------
    ValueError
        For bad positions or radius, more than ``max_candidates`` candidate pairs, more than
        ``max_pairs`` pairs, or a grid too fine for 64-bit keys (which takes some 10**8 points
        spread over more than 10**12 radii).
    """

    pts = points3("positions", positions)
    r = positive("neighbour radius", radius)
    n = pts.shape[0]
    r2 = r * r
    if n < 2 or r2 == 0.0:  # a zero squared radius admits no pair
        return np.zeros((0, 2), dtype=np.int64)
    if n <= _ALL_PAIRS_UP_TO:
        return _all_pairs(pts, r, max_candidates, max_pairs)
    grid = _Grid(pts, r)
    scan = _Scan(grid, r, max_pairs)
    examined = 0
    for p0 in range(0, n, _BLOCK):
        p1 = min(p0 + _BLOCK, n)
        start, count = grid.runs(p0, p1)
        examined += int(count.sum())
        _check_candidates(examined, max_candidates, n, r)
        scan.block(p0, p1, start, count)
    return scan.pairs()


def _check_candidates(examined: int, max_candidates: int, n: int, r: float) -> None:
    """Refuse a search that examines more than ``max_candidates`` candidate pairs."""
    if examined > max_candidates:
        raise ValueError(
            f"neighbour search would examine more than max_candidates={max_candidates} candidate pairs "
            f"({n} points, radius {r:g}); use a smaller radius"
        )


def _check_pairs(found: int, max_pairs: int, r: float) -> None:
    """Refuse a search that finds more than ``max_pairs`` pairs."""
    if found > max_pairs:
        raise ValueError(f"more than max_pairs={max_pairs} neighbour pairs within radius {r:g}")


def _all_pairs(pts: FloatArray, r: float, max_candidates: int, max_pairs: int) -> IntArray:
    """Every pair ``i < j`` of a few points tested, in row-major order, ``(P, 2)`` column-major."""
    n = pts.shape[0]
    i, j = np.triu_indices(n, 1)
    _check_candidates(i.size, max_candidates, n, r)
    d = pts[j] - pts[i]
    d *= d
    d2 = d[:, 0] + d[:, 1]
    d2 += d[:, 2]
    hit = np.flatnonzero(d2 < r * r)
    _check_pairs(hit.size, max_pairs, r)
    out = np.empty((2, hit.size), dtype=np.int64)
    i.take(hit, out=out[0])
    j.take(hit, out=out[1])
    return out.T


# --------------------------------------------------------------------------------------------
# the grid
# --------------------------------------------------------------------------------------------


@dataclass
class _Axis:
    """Cell coordinate along one axis, ``s = (v - mid) / cell``, and a bound on its rounding error.

    Coordinates are centred on (a float near) the middle of the span, which halves their
    rounding error.
    """

    mid: float
    reach: float  # bound on |v - mid|
    scale: float  # 2 / cell, applied to half-differences (see :meth:`coord`)
    err: float  # bound on the absolute rounding error of ``s``, in cells
    cells: float  # about the number of cells spanned

    def coord(self, v: FloatArray) -> FloatArray:
        """``s`` for the values ``v``; halving first keeps huge spans finite."""
        s = v * 0.5
        s -= self.mid * 0.5
        s *= self.scale
        return s

    def index(self, v: FloatArray) -> IntArray:
        """Cell indices of the values ``v``, counted from the lowest one."""
        c = np.floor(self.coord(v)).astype(np.int64)
        c -= c.min()
        return c


def _axis(v: FloatArray, side: float, per_side: int) -> _Axis:
    """Cells of ``side / per_side`` along one axis, widened so that rounding never splits a pair.

    ``|v - mid| <= half_span + 2**-53 * |mid|``, and the computed ``s`` (two roundings, each
    within ``2**-53 * |s|``; ``scale`` itself only defines the cell) is within
    ``err = 2**-52 * (bound on |s| + 1)`` of the exact one.  Cells are widened by twice that
    error relative to ``side`` (and at least ``2**-30``), so two points less than ``side``
    apart never land more than ``per_side`` cells apart.
    """
    lo, hi = float(v.min()), float(v.max())
    mid = lo * 0.5 + hi * 0.5
    reach = hi * 0.5 - lo * 0.5 + 2.0**-53 * abs(mid)
    widen = max(_MARGIN, 2.0**-50 * (reach / side))
    scale = 2.0 * per_side / (side * (1.0 + widen))
    half = reach * scale * 0.5
    return _Axis(mid, reach, scale, 2.0**-52 * (half + 1.0), 2.0 * half + 1.0)


def _compress_gaps(cells: IntArray, step: int) -> IntArray:
    """Renumber the occupied cells of one axis: gaps under ``step`` are kept, wider ones become ``step``."""
    values, inverse = np.unique(cells, return_inverse=True)
    gaps = np.minimum(np.diff(values), step)
    return np.concatenate([[0], np.cumsum(gaps)])[inverse]


class _Grid:
    """Points sorted by ``(row, fine x cell, index)`` and the lookup of their runs in neighbour rows.

    ``skey`` holds the sorted keys ``row * xq_span + fine_x``; a row's keys fill
    ``[row * xq_span, (row + 1) * xq_span)`` with ``pad`` empty fine cells at either end, so a
    run never leaks into another row.  ``row`` is the linear ``(y, z)`` cell index, so a
    neighbour row is a fixed key shift away, except for huge extents, where the axes are
    compressed and ``row`` is the rank of the occupied row (``row_shift`` maps it to its
    neighbours).  Run starts come from a dense table of key counts when it fits
    :data:`_TABLE_BUDGET` (or :data:`_COARSE_TABLE_BUDGET` with one fine cell per radius),
    else from binary search.
    """

    def __init__(self, pts: FloatArray, r: float) -> None:
        n = pts.shape[0]
        self.n = n
        ax = [_axis(pts[:, a], r, 1) for a in range(3)]
        cy, cz = (ax[a].index(pts[:, a]) for a in (1, 2))
        nx = ax[0].cells
        ny, nz = int(cy.max()) + 1, int(cz.max()) + 1
        rows = float(ny + 2) * float(nz + 2)
        per_fine_cell = rows * (nx + 2.0)  # table entries per fine cell per radius, roughly
        k = int(min(_K_MAX, (max(_TABLE_BUDGET * n, 1 << 16) - 6.0 * rows) // per_fine_cell))
        if k < 1 and per_fine_cell + 6.0 * rows <= _COARSE_TABLE_BUDGET * n:
            k = 1
        self.k = k if k >= 1 else _K_SEARCHED
        ax[0] = _axis(pts[:, 0], r, self.k)
        self.axes = ax
        # half-width of any run in fine x cells (see ``runs``), and the row padding
        self.widest = self.k * (1.0 + _MARGIN) + 2.0 * ax[0].err + _MARGIN
        self.pad = int(np.ceil(self.widest)) + 2
        xq = ax[0].index(pts[:, 0])
        ranked = rows * (float(xq.max()) + 1.0 + 2 * self.pad) >= 2.0**62
        if ranked:  # squeeze the empty stretches out of every axis, and number the occupied rows
            cy, cz = _compress_gaps(cy, 2), _compress_gaps(cz, 2)
            xq = _compress_gaps(xq, self.pad)
            self.ystride = int(cy.max()) + 3
            row_keys, row = np.unique((cy + 1) + self.ystride * (cz + 1), return_inverse=True)
            n_rows = row_keys.size
        else:
            self.ystride = ny + 2
            row = (cy + 1) + self.ystride * (cz + 1)
            n_rows = self.ystride * (nz + 2)
        self.xq_span = int(xq.max()) + 1 + 2 * self.pad
        if float(n_rows) * self.xq_span >= 2.0**62:
            raise ValueError("neighbour grid too fine for 64-bit cell keys; increase the radius")
        self.order, self.skey = _sort_by_key(row * self.xq_span + (xq + self.pad))
        self.table = _start_table(self.skey, n_rows * self.xq_span) if k >= 1 else None
        self.row_shift: dict[tuple[int, int], tuple[BoolArray, IntArray]] | None = None
        if ranked:
            self.srow = self.skey // self.xq_span
            self.row_shift = {}
            for dy, dz in _FORWARD_ROWS:  # is the neighbour row occupied, and the key shift to it
                target = row_keys + (dy + self.ystride * dz)
                pos = np.searchsorted(row_keys, target).clip(0, n_rows - 1)
                shift = (pos - np.arange(n_rows)) * self.xq_span
                self.row_shift[(dy, dz)] = (row_keys[pos] == target, shift)
        self.cols = np.stack([pts[:, a].take(self.order) for a in range(3)])
        # the distance test runs on ``coarse``: ``(v - mid) / r`` in single precision when the
        # extent is short and squared distances are finite and normal, else ``cols`` itself
        reach = max(a.reach for a in ax)
        self.half = reach / r  # bound on |coarse| in single precision
        self.single = self.half <= _SINGLE_UP_TO and reach <= 2.0**500 and 2.0**-1000 <= r * r < np.inf
        self.coarse = np.empty((3, n), dtype=np.float32) if self.single else self.cols
        self.frac = []
        for a in range(3):
            f = ax[a].coord(self.cols[a])
            if self.single:  # (v - mid) / r
                np.multiply(f, 2.0 / (ax[a].scale * r), out=self.coarse[a], casting="same_kind")
            f -= np.floor(f)
            self.frac.append(f)

    def _first_at_or_after(self, q: IntArray) -> IntArray:
        """Index of the first sorted point with key ``>= q``, for each query key."""
        if self.table is not None:
            return self.table.take(q).astype(np.int64, copy=False)
        # the answers of a block lie in a short stretch of the keys: search only that
        i0 = int(np.searchsorted(self.skey, q.min()))
        i1 = int(np.searchsorted(self.skey, q.max()))
        found = np.searchsorted(self.skey[i0:i1], q)
        found += i0
        return found

    def _gaps2(self, p0: int, p1: int) -> tuple[list[FloatArray], list[FloatArray]]:
        """Squared lower bounds (in radii) of the y and z distances to the next and the previous rows.

        A cell is at least a radius wide, so a distance in cells bounds the one in radii.
        """
        up, down = [], []
        for a in (1, 2):
            f = self.frac[a][p0:p1]
            twice_err = 2.0 * self.axes[a].err
            for g, out in (((1.0 - twice_err) - f, up), (f - twice_err, down)):
                np.maximum(g, 0.0, out=g)
                g *= g
                out.append(g)
        return up, down

    def runs(self, p0: int, p1: int) -> tuple[IntArray, IntArray]:
        """Candidate runs of the sorted points ``p0 : p1`` in their own row and the four forward rows.

        Returns ``start`` and ``count``, both ``(5 * m,)`` for ``m = p1 - p0`` points: entry
        ``t * m + i`` is the run of point ``p0 + i`` in row ``t`` (0: the later points of its
        own row; then :data:`_FORWARD_ROWS`).  A run holds every point of that row whose fine
        x cell can lie within ``radius`` of the point, given the point's distance to the row.
        """
        m = p1 - p0
        fx = self.frac[0][p0:p1]
        skey = self.skey[p0:p1]
        up, down = self._gaps2(p0, p1)
        w = np.empty((4, m))  # squared distance to each row, then half-width of the run
        for t, (dy, dz) in enumerate(_FORWARD_ROWS):
            gy = up[0] if dy > 0 else down[0] if dy < 0 else None
            if gy is None:
                w[t] = up[1]
            elif dz:
                np.add(gy, up[1], out=w[t])
            else:
                w[t] = gy
        near = w < 1.0 + _MARGIN
        np.subtract(1.0 + _MARGIN, w, out=w)
        np.maximum(w, 0.0, out=w)
        np.sqrt(w, out=w)
        w *= self.k * (1.0 + _MARGIN)
        w += 2.0 * self.axes[0].err + _MARGIN
        if self.row_shift is None:
            shift = np.array([(dy + self.ystride * dz) * self.xq_span for dy, dz in _FORWARD_ROWS])
            base = skey + shift[:, None]
        else:
            srow = self.srow[p0:p1]
            base = np.empty((4, m), dtype=np.int64)
            for t, rows in enumerate(_FORWARD_ROWS):
                occupied, row_shift = self.row_shift[rows]
                near[t] &= occupied.take(srow)
                np.add(skey, row_shift.take(srow), out=base[t])
        q = np.empty((9, m), dtype=np.int64)  # first keys at / after each run: 4 starts, 4 ends, own end
        lo = fx - w
        lo += self.pad  # > 0, so truncation is floor
        np.add(base, lo.astype(np.int64), out=q[:4])
        q[:4] -= self.pad
        hi = np.add(fx, w, out=w)
        np.add(base, hi.astype(np.int64), out=q[4:8])
        q[4:8] += 1
        np.add(skey, (fx + self.widest).astype(np.int64), out=q[8])
        q[8] += 1
        found = self._first_at_or_after(q.ravel()).reshape(9, m)
        start = np.empty((5, m), dtype=np.int64)
        count = np.empty((5, m), dtype=np.int64)
        start[0] = np.arange(p0 + 1, p1 + 1)
        np.subtract(found[8], start[0], out=count[0])
        start[1:] = found[:4]
        np.subtract(found[4:8], found[:4], out=count[1:])
        count[1:] *= near
        return start.ravel(), count.ravel()


def _start_table(skey: IntArray, size: int) -> npt.NDArray[np.signedinteger]:
    """``table[q]`` = number of sorted keys ``< q`` for ``0 <= q <= size`` (int32 when it fits)."""
    n = skey.size
    table = np.zeros(size + 1, dtype=np.int32 if n < 2**31 else np.int64)
    first = np.flatnonzero(np.concatenate([[True], skey[1:] != skey[:-1]]))
    table[skey[first] + 1] = np.diff(np.append(first, n))
    np.cumsum(table, out=table)
    return table


def _sort_by_key(keys: IntArray) -> tuple[IntArray, IntArray]:
    """Permutation sorting points by key, ties by index (machine independent), and the sorted keys."""
    n = keys.size
    if int(keys.max()) < (2**62) // n:
        packed = np.sort(keys * n + np.arange(n, dtype=np.int64))
        return packed % n, packed // n
    order = np.argsort(keys, kind="stable")
    return order, keys.take(order)


# --------------------------------------------------------------------------------------------
# testing the runs
# --------------------------------------------------------------------------------------------


class _Scan:
    """Distance tests of candidate runs, collecting the close pairs as original indices.

    The test runs on ``coarse`` coordinates against ``[inside, outside)``: below ``inside`` a
    pair is close, at or above ``outside`` it is not, in between it is decided in float64 on
    the original coordinates.  In single precision ``coarse`` holds ``(v - mid) / r`` and the
    band is a bound on the rounding error; otherwise ``coarse`` is the float64 coordinates and
    the band is empty, which is the brute-force test itself.
    """

    def __init__(self, grid: _Grid, r: float, max_pairs: int) -> None:
        self.cols = grid.cols
        self.order = grid.order
        self.n = grid.n
        self.r = r
        self.r2 = r * r
        self.max_pairs = max_pairs
        self.found = 0
        self.out_i: list[IntArray] = []
        self.out_j: list[IntArray] = []
        self.coarse = grid.coarse
        if grid.single:
            # Each coarse coordinate is within 2**-24 * half (+ float64 noise) of (v - mid) / r,
            # so a single-precision difference is within e of the exact one (for |d| <= 2).
            # Squaring and summing three (each rounding within 2**-24) keeps the squared
            # distance within 7 e + 3 e^2 + 2**-20 of the exact one when it is at most 4, and
            # above the band when it is more.  Doubled for safety.  Outside the band the exact
            # squared distance and float64's ``d2 < r*r`` agree (their error is ~2**-50).
            e = 2.0**-23 * grid.half + 2.0**-22
            band = 2.0 * (7.0 * e + 3.0 * e * e + 2.0**-20)
            self.inside, self.outside = np.float32(1.0 - band), np.float32(1.0 + band)
        else:
            self.inside = self.outside = self.r2

    def _close(self, mine: npt.NDArray[np.floating], a: IntArray, b: IntArray) -> IntArray:
        """Entries ``i`` with sorted points ``a[i]`` (at ``mine[:, i]``) and ``b[i]`` closer than ``r``."""
        d = self.coarse.take(b, axis=1)
        np.subtract(mine, d, out=d)
        d *= d
        d2 = np.add(d[0], d[1], out=d[0])
        d2 += d[2]
        hit = np.flatnonzero(d2 < self.outside)
        if self.inside < self.outside:
            unsure = np.flatnonzero(d2.take(hit) >= self.inside)
            if unsure.size:
                i = hit.take(unsure)
                return np.delete(hit, unsure[~self._exact(a.take(i), b.take(i))])
        return hit

    def _exact(self, a: IntArray, b: IntArray) -> BoolArray:
        """The brute-force float64 test of sorted points ``a`` against ``b``."""
        d2 = None
        for c in self.cols:
            d = c.take(a) - c.take(b)
            d *= d
            d2 = d if d2 is None else np.add(d2, d, out=d2)
        assert d2 is not None
        return d2 < self.r2

    def _keep(self, a: IntArray, b: IntArray) -> None:
        """Record the pairs of sorted points ``(a, b)`` as original indices ``(min, max)``."""
        self.found += a.size
        _check_pairs(self.found, self.max_pairs, self.r)
        i = self.order.take(a)
        j = self.order.take(b)
        self.out_i.append(np.minimum(i, j))
        self.out_j.append(np.maximum(i, j, out=j))

    def block(self, p0: int, p1: int, start: IntArray, count: IntArray) -> None:
        """Sorted points ``p0 : p1`` (once per row) against ``start + k`` for ``k < count``.

        ``start`` and ``count`` are as returned by :meth:`_Grid.runs`.  The entries are put in
        order of decreasing run length (stable), so the runs still open at step ``k`` are a
        prefix; a short tail of long runs goes to :meth:`_flat`.
        """
        m = p1 - p0
        top = int(count.max())
        if top == 0:
            return
        wait = top - count  # sort ascending on this: longest runs first, ties in position order
        perm = np.argsort(wait.astype(np.int16) if top < 2**15 else wait, kind="stable")
        point = perm % m
        owner = point + p0
        first = start.take(perm)
        length = count.take(perm)
        mine = self.coarse[:, p0:p1].take(point, axis=1)
        open_runs = count.size - np.cumsum(np.bincount(count, minlength=top))
        for k in range(top):
            live = int(open_runs[k])
            if live < _FLAT_BELOW:
                self._flat(owner[:live], first[:live] + k, length[:live] - k)
                return
            b = first[:live] + k
            hit = self._close(mine[:, :live], owner, b)
            self._keep(owner.take(hit), b.take(hit))

    def _flat(self, points: IntArray, start: IntArray, count: IntArray) -> None:
        """Test ``points[i]`` against ``start[i] : start[i] + count[i]``, candidates in chunks."""
        end = np.cumsum(count)
        begin = end - count
        shift = begin - start
        total = int(end[-1])
        ramp = np.arange(_CHUNK, dtype=np.int64)
        for lo in range(0, total, _CHUNK):
            hi = min(lo + _CHUNK, total)
            p0 = int(np.searchsorted(end, lo, "right"))
            p1 = int(np.searchsorted(begin, hi, "left"))
            take = np.minimum(end[p0:p1], hi) - np.maximum(begin[p0:p1], lo)
            a = np.repeat(points[p0:p1], take)
            b = ramp[: hi - lo] + (lo - np.repeat(shift[p0:p1], take))
            hit = self._close(self.coarse.take(a, axis=1), a, b)
            self._keep(a.take(hit), b.take(hit))

    def pairs(self) -> IntArray:
        """The collected pairs ``(P, 2)``, ``i < j`` per row, column-major."""
        out = np.empty((2, self.found), dtype=np.int64)
        if self.found:
            np.concatenate(self.out_i, out=out[0])
            np.concatenate(self.out_j, out=out[1])
        return out.T
