"""Evaluate-stage kernel: iterated function systems (deterministic words, chaos game, dimensions).

An IFS is an array of ``M`` affine maps in homogeneous form, shape ``(M, D+1, D+1)`` with
``D = 2`` or ``3`` and last row ``[0, ..., 0, 1]``; a point ``p`` maps to ``A p + t`` where
``A = maps[k, :D, :D]`` and ``t = maps[k, :D, D]``.  Probabilities for the chaos game are a
separate ``(M,)`` array.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from procc.compiler.kernels.arrays import FloatArray, IntArray

__all__ = [
    "box_cells",
    "box_counting_dimension",
    "cell_box_counting_dimension",
    "cell_box_counts",
    "chaos_game",
    "check_contractive",
    "default_probabilities",
    "deterministic",
    "exposed_area",
    "fixed_point",
    "from_coefficients_2d",
    "from_linear",
    "from_matrices_3d",
    "is_axis_aligned",
    "koch_snowflake_polygon",
    "similarity_dimension",
    "transform_points",
]


_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0  # irrational grid offsets for box counting
_SIMILARITY_TOL = 1e-9


def _check_maps(maps: ArrayLike) -> FloatArray:
    """Validate an ``(M, D+1, D+1)`` homogeneous map array and return it as float64."""
    m = np.asarray(maps, dtype=np.float64)
    if m.ndim != 3 or m.shape[1] != m.shape[2] or m.shape[1] not in (3, 4) or m.shape[0] < 1:
        raise ValueError(f"maps must have shape (M, 3, 3) or (M, 4, 4) with M >= 1, got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("maps must contain finite numbers only")
    d = m.shape[1] - 1
    bottom = np.zeros(d + 1)
    bottom[d] = 1.0
    bad = np.flatnonzero(np.any(m[:, d, :] != bottom, axis=1))
    if bad.size:
        raise ValueError(f"map {bad[0]} is not affine: its last row must be {bottom.tolist()}")
    return m


def from_linear(linear: ArrayLike, translation: ArrayLike) -> FloatArray:
    """Homogeneous maps from linear parts and translations.

    Parameters
    ----------
    linear : array_like, shape (M, D, D)
    translation : array_like, shape (M, D)

    Returns
    -------
    ndarray, shape (M, D+1, D+1)
    """
    a = np.asarray(linear, dtype=np.float64)
    t = np.asarray(translation, dtype=np.float64)
    if a.ndim != 3 or a.shape[1] != a.shape[2] or a.shape[1] not in (2, 3):
        raise ValueError(f"linear parts must have shape (M, 2, 2) or (M, 3, 3), got {a.shape}")
    if t.shape != a.shape[:2]:
        raise ValueError(f"translations must have shape {a.shape[:2]}, got {t.shape}")
    m, d = a.shape[0], a.shape[1]
    out = np.zeros((m, d + 1, d + 1))
    out[:, :d, :d] = a
    out[:, :d, d] = t
    out[:, d, d] = 1.0
    return _check_maps(out)


def from_coefficients_2d(rows: ArrayLike) -> FloatArray:
    """2D maps from Barnsley rows ``[a, b, c, d, e, f]``: x' = a x + b y + e, y' = c x + d y + f.

    Parameters
    ----------
    rows : array_like, shape (M, 6)

    Returns
    -------
    ndarray, shape (M, 3, 3)
    """
    r = np.asarray(rows, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 6:
        raise ValueError(f"2D coefficient rows must have shape (M, 6), got {r.shape}")
    return from_linear(r[:, :4].reshape(-1, 2, 2), r[:, 4:])


def from_matrices_3d(rows: ArrayLike) -> FloatArray:
    """3D maps from 3x4 matrices ``[A | t]``.

    Parameters
    ----------
    rows : array_like, shape (M, 3, 4)

    Returns
    -------
    ndarray, shape (M, 4, 4)
    """
    r = np.asarray(rows, dtype=np.float64)
    if r.ndim != 3 or r.shape[1:] != (3, 4):
        raise ValueError(f"3D map matrices must have shape (M, 3, 4), got {r.shape}")
    return from_linear(r[:, :, :3], r[:, :, 3])


def check_contractive(maps: ArrayLike) -> None:
    """Raise ``ValueError`` unless every map's linear part has operator 2-norm < 1.

    (The sum of the ratios may well exceed 1: the Sierpinski triangle has 3 x 1/2.)

    Parameters
    ----------
    maps : array_like, shape (M, D+1, D+1)
    """
    m = _check_maps(maps)
    d = m.shape[1] - 1
    norms = np.linalg.norm(m[:, :d, :d], ord=2, axis=(1, 2))
    bad = np.flatnonzero(norms >= 1.0)
    if bad.size:
        k = int(bad[0])
        raise ValueError(
            f"map {k} is not a contraction: the largest singular value of its linear part is "
            f"{norms[k]:.6g} (every map must have norm < 1)"
        )


def _similarity_ratios(maps: FloatArray) -> FloatArray | None:
    """Ratio of each map on the attractor's affine hull, or None if some map is no similarity.

    A map is a similarity of ratio r on a subspace S when ``A^T A = r^2 P`` with P the
    orthogonal projector onto S and ``A S`` inside S.  With one S for all maps (maps of ratio 0
    excepted) and all fixed points in ``s_0 + S``, that affine subspace is invariant and holds
    the attractor, so the maps are similarities on it -- e.g. the Cantor maps ``x/3``,
    ``x/3 + 2/3`` embedded in 2D with ``y' = 0``.
    """
    d = maps.shape[1] - 1
    a = maps[:, :d, :d]
    gram = np.einsum("mki,mkj->mij", a, a)
    r2 = np.linalg.eigvalsh(gram)[:, -1]
    tol = _SIMILARITY_TOL
    live = r2 > tol
    if not live.any():
        return np.zeros(maps.shape[0])
    proj = gram[live] / r2[live, None, None]
    p = proj[0]
    if np.abs(proj - p).max() > tol or np.abs(p @ p - p).max() > tol:
        return None
    if np.abs(np.einsum("ij,mjk,kl->mil", p, a, p) - a @ p).max() > tol:
        return None
    fixed = _fixed_points(maps)
    offsets = fixed - fixed[0]
    if np.abs(offsets @ p.T - offsets).max() > tol * max(1.0, np.abs(offsets).max()):
        return None
    return np.where(live, np.sqrt(np.maximum(r2, 0.0)), 0.0)


def similarity_dimension(maps: ArrayLike) -> float | None:
    """Similarity dimension of an IFS of similarities; None if some map is not a similarity.

    With one common ratio r: ``log M / log(1/r)``.  With ratios ``r_i``: the root D of Moran's
    equation ``sum r_i**D = 1``, found by bisection (maps of ratio 0 contribute nothing).  It is
    the Hausdorff dimension when the open set condition holds.  Raises ``ValueError`` (from
    :func:`check_contractive`) when a map is not a contraction.

    Parameters
    ----------
    maps : array_like, shape (M, D+1, D+1)

    Returns
    -------
    float or None
    """
    m = _check_maps(maps)
    check_contractive(m)
    ratios = _similarity_ratios(m)
    if ratios is None:
        return None
    ratios = ratios[ratios > 0.0]
    if ratios.size == 0:
        return 0.0
    if np.ptp(ratios) <= _SIMILARITY_TOL:
        return float(math.log(ratios.size) / math.log(1.0 / ratios.mean()))
    lo, hi = 0.0, 1.0
    while np.sum(ratios**hi) > 1.0:  # f(D) = sum r^D - 1 decreases from M - 1 >= 0
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.sum(ratios**mid) > 1.0 else (lo, mid)
    return float(0.5 * (lo + hi))


def default_probabilities(maps: ArrayLike) -> FloatArray:
    """Chaos-game probabilities proportional to ``|det A|`` (Barnsley's rule), with a floor.

    Maps with a zero determinant (such as the fern's stem) get 1 % of the mean weight.

    Parameters
    ----------
    maps : array_like, shape (M, D+1, D+1)

    Returns
    -------
    ndarray, shape (M,), summing to 1
    """
    m = _check_maps(maps)
    d = m.shape[1] - 1
    det = np.abs(np.linalg.det(m[:, :d, :d]))
    floor = 0.01 * det.mean() if det.mean() > 0 else 1.0
    w = np.maximum(det, floor)
    return w / w.sum()


def deterministic(maps: ArrayLike, depth: int, *, max_items: int = 1_000_000) -> FloatArray:
    """Composed transforms of all words of length ``depth``.

    Word ``(w_1, ..., w_depth)`` (index ``sum w_k M**(depth-k)``, lexicographic) gives
    ``maps[w_1] @ maps[w_2] @ ... @ maps[w_depth]``: applied to the base shape it is one copy at
    level ``depth``.

    Parameters
    ----------
    maps : array_like, shape (M, D+1, D+1)
    depth : int
        Recursion depth >= 0 (depth 0 is the identity).
    max_items : int
        Refuse to build more than this many transforms.

    Returns
    -------
    ndarray, shape (M**depth, D+1, D+1)
    """
    m = _check_maps(maps)
    if isinstance(depth, bool) or not isinstance(depth, (int, np.integer)) or depth < 0:
        raise ValueError(f"depth must be a non-negative integer, got {depth!r}")
    count = m.shape[0] ** int(depth)
    if count > max_items:
        raise ValueError(
            f"an IFS of {m.shape[0]} maps at depth {depth} has {count} copies, more than the "
            f"limit of {max_items}; lower the depth"
        )
    out = np.eye(m.shape[1])[None]
    for _ in range(depth):
        out = np.einsum("aij,bjk->abik", out, m).reshape(-1, m.shape[1], m.shape[1])
    return out


def transform_points(transforms: ArrayLike, points: ArrayLike) -> FloatArray:
    """Apply each homogeneous transform to each point.

    Parameters
    ----------
    transforms : array_like, shape (T, D+1, D+1)
    points : array_like, shape (P, D)

    Returns
    -------
    ndarray, shape (T, P, D)
    """
    t = _check_maps(transforms)
    p = np.asarray(points, dtype=np.float64)
    d = t.shape[1] - 1
    if p.ndim != 2 or p.shape[1] != d:
        raise ValueError(f"points must have shape (P, {d}), got {p.shape}")
    return np.einsum("tij,pj->tpi", t[:, :d, :d], p) + t[:, None, :d, d]


def _fixed_points(maps: FloatArray) -> FloatArray:
    """Fixed points of all (contractive) maps, solving ``(I - A) p = t`` in one batch, (M, D)."""
    d = maps.shape[1] - 1
    return np.linalg.solve(np.eye(d) - maps[:, :d, :d], maps[:, :d, d:])[..., 0]


def fixed_point(maps: ArrayLike, index: int = 0) -> FloatArray:
    """Fixed point of map ``index`` (a point of the attractor), shape (D,)."""
    m = _check_maps(maps)
    check_contractive(m)
    return _fixed_points(m[index:index + 1])[0]


def chaos_game(
    maps: ArrayLike, probs: ArrayLike | None, n_points: int, rng: np.random.Generator, *,
    walkers: int = 4096, burn_in: int = 20, max_points: int = 50_000_000,
) -> FloatArray:
    """Sample the attractor by the chaos game with many walkers in parallel.

    Every walker starts at the fixed point of the most probable map (already on the attractor),
    takes ``burn_in`` unrecorded steps, then each step records one point per walker.

    Parameters
    ----------
    maps : array_like, shape (M, D+1, D+1)
        Contractive maps.
    probs : array_like, shape (M,), or None
        Map probabilities (normalised here); None for :func:`default_probabilities`.
    n_points : int
        Number of points returned.
    rng : numpy.random.Generator
        Source of the map choices.
    walkers : int
        Parallel orbits.
    burn_in : int
        Steps discarded at the start.
    max_points : int
        Refuse larger requests.

    Returns
    -------
    ndarray, shape (n_points, D)
    """
    m = _check_maps(maps)
    check_contractive(m)
    p = default_probabilities(m) if probs is None else _check_probs(probs, m.shape[0])
    if not 1 <= n_points <= max_points:
        raise ValueError(f"n_points must be between 1 and {max_points}, got {n_points}")
    if walkers < 1 or burn_in < 0:
        raise ValueError(f"walkers must be >= 1 and burn_in >= 0, got {walkers}, {burn_in}")
    d = m.shape[1] - 1
    lin, shift = m[:, :d, :d], m[:, :d, d]
    walkers = min(walkers, n_points)
    steps = -(-n_points // walkers)
    pos = np.repeat(fixed_point(m, int(np.argmax(p)))[None], walkers, axis=0)
    out = np.empty((steps * walkers, d))
    cum = np.cumsum(p)
    cum[-1] = 1.0
    batch = 64
    for b0 in range(-burn_in, steps, batch):
        nb = min(batch, steps - b0)
        choices = np.searchsorted(cum, rng.random((nb, walkers)), side="right")
        for k in range(nb):
            idx = choices[k]
            pos = np.einsum("wij,wj->wi", lin[idx], pos) + shift[idx]
            step = b0 + k
            if step >= 0:
                out[step * walkers:(step + 1) * walkers] = pos
    return out[:n_points]


def _check_probs(probs: ArrayLike, m: int) -> FloatArray:
    p = np.asarray(probs, dtype=np.float64).reshape(-1)
    if p.shape != (m,):
        raise ValueError(f"expected {m} probabilities, got {p.size}")
    if not np.all(np.isfinite(p)) or np.any(p < 0.0) or p.sum() <= 0.0:
        raise ValueError(
            f"probabilities must be non-negative with a positive sum, got {p.tolist()}"
        )
    return p / p.sum()


_OCCUPANCY_LIMIT = 1 << 22  # grid cells always counted with a dense occupancy array


def _count_boxes(rel: FloatArray, span: FloatArray, frac: FloatArray, size: float) -> int:
    """Occupied boxes of side ``size`` in a grid whose origin is ``frac * size`` below ``lo``.

    ``rel`` holds the points relative to their minimum corner ``lo``, transposed to (D, N) so
    every pass is contiguous; ``span`` is the extent per axis.  Cell indices are >= 0 and their
    maxima follow from ``span``, so no reductions over the points are needed.
    """
    inv = 1.0 / size
    extent = np.floor(span * inv + frac) + 1.0
    total = float(np.prod(extent))
    if total >= 2.0**52:
        raise ValueError(f"box size {size} is too small for the point cloud's extent")
    key = np.zeros(rel.shape[1])
    cell = np.empty(rel.shape[1])
    for k in range(rel.shape[0]):
        np.multiply(rel[k], inv, out=cell)
        cell += frac[k]
        np.floor(cell, out=cell)
        np.minimum(cell, extent[k] - 1.0, out=cell)  # rounding at the far edge
        key *= extent[k]
        key += cell
    ikey = key.astype(np.int64)
    if total <= max(_OCCUPANCY_LIMIT, 4 * rel.shape[1]) and total <= 1 << 27:
        occupied = np.zeros(int(total), dtype=np.bool_)
        occupied[ikey] = True
        return int(np.count_nonzero(occupied))
    return int(_distinct(ikey).size)


def box_counting_dimension(
    points: ArrayLike, *, sizes: ArrayLike | None = None, offsets: int = 4,
    saturation: float = 50.0,
) -> tuple[float, FloatArray, IntArray]:
    """Minkowski-Bouligand (box-counting) dimension of a point set.

    ``N(eps)`` is the number of grid boxes of side ``eps`` holding a point, minimised over
    ``offsets`` grid placements (the box-counting number is the *smallest* cover; FracLac's
    grid-position optimisation).  The grids are shifted by irrational fractions of ``eps``
    (multiples of the golden ratio on every axis), so none is aligned with a construction on a
    dyadic or triadic grid.  The dimension is the slope of a least-squares line through
    ``(log 1/eps, log N(eps))``.  By default the sizes run from 1/8 of the extent down by factors
    of 2**(1/4) (at most 25 sizes, a range of 64) while there are at least ``saturation`` points
    per occupied box (finer boxes count the sample, not the set).

    Parameters
    ----------
    points : array_like, shape (N, D)
    sizes : array_like, shape (K,), optional
        Box sizes (at least two).
    offsets : int
        Grid placements per size (>= 1).
    saturation : float
        Minimum mean number of points per occupied box for the automatic sizes.

    Returns
    -------
    dim : float
    sizes : ndarray, shape (K,)
    counts : ndarray, int64, shape (K,)
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
        raise ValueError(f"points must be a finite (N, D) array with N >= 2, got {pts.shape}")
    if offsets < 1 or not saturation > 0.0:
        raise ValueError(f"offsets must be >= 1 and saturation > 0, got {offsets}, {saturation}")
    lo = pts.min(axis=0)
    extent = float((pts.max(axis=0) - lo).max())
    if extent <= 0.0:
        raise ValueError("all points coincide: the box-counting dimension is undefined")
    dims = pts.shape[1]
    fracs = [(_GOLDEN * (o * dims + np.arange(1, dims + 1))) % 1.0 for o in range(offsets)]
    rel = np.ascontiguousarray((pts - lo).T)
    span = rel.max(axis=1)

    def count(eps: float) -> int:
        return min(_count_boxes(rel, span, f, eps) for f in fracs)

    if sizes is None:
        eps_list, counts_list = [], []
        eps = extent / 8.0
        while len(eps_list) < 25:
            c = count(eps)
            if c * saturation > pts.shape[0] and len(eps_list) >= 3:
                break
            eps_list.append(eps)
            counts_list.append(c)
            eps /= 2.0**0.25
        eps_arr = np.array(eps_list)
        counts = np.array(counts_list, dtype=np.int64)
    else:
        eps_arr = np.asarray(sizes, dtype=np.float64).reshape(-1)
        if eps_arr.size < 2 or np.any(~(eps_arr > 0.0)):
            raise ValueError("sizes must hold at least two positive box sizes")
        counts = np.array([count(float(e)) for e in eps_arr], dtype=np.int64)
    slope = np.polyfit(np.log(1.0 / eps_arr), np.log(counts.astype(np.float64)), 1)[0]
    return float(slope), eps_arr, counts


# ---- box counting on the cells of a deterministic construction ---------------------------------

_CELL_TOL = 1e-9               # relative tolerance for "one cell size" and "on a lattice"
_LATTICE_LIMIT = 1 << 27       # lattice sites counted with a dense boolean array (128 MB)
_BITMAP_LIMIT = 1 << 27        # grid boxes counted with a dense boolean array (128 MB)
_CHUNK = 1 << 16               # cells per pass of the general counter


def is_axis_aligned(maps: ArrayLike) -> bool:
    """Whether every map sends axis-aligned boxes to axis-aligned boxes.

    True when each linear part has at most one non-zero entry in every row and every column (a
    permutation of the axes with scales and reflections), so the image of a box is the box with
    centre ``A c + t`` and half-sides ``|A| h``.

    Parameters
    ----------
    maps : array_like, shape (M, D+1, D+1)

    Returns
    -------
    bool
    """
    m = _check_maps(maps)
    d = m.shape[1] - 1
    a = np.abs(m[:, :d, :d])
    nz = a > _CELL_TOL * max(float(a.max()), 1e-300)
    return bool(np.all(nz.sum(axis=1) <= 1) and np.all(nz.sum(axis=2) <= 1))


def box_cells(
    maps: ArrayLike, depth: int, base_lo: ArrayLike, base_hi: ArrayLike, *,
    max_cells: int = 4_000_000,
) -> tuple[FloatArray, FloatArray]:
    """Corners of the level-``depth`` cells: the base box under every word of ``depth`` maps.

    Cell ``sum w_k M**(depth-k)`` is ``maps[w_1](maps[w_2](... maps[w_depth](base)))``, the
    order of :func:`deterministic`, computed as boxes (centre and half-sides per level) without
    forming the composed matrices.

    Parameters
    ----------
    maps : array_like, shape (M, D+1, D+1)
        Axis-aligned maps (:func:`is_axis_aligned`).
    depth : int
        Level >= 0 (level 0 is the base box).
    base_lo, base_hi : array_like, shape (D,)
        Lower and upper corners of the base box.
    max_cells : int
        Refuse to build more than this many cells.

    Returns
    -------
    lo, hi : ndarray, shape (M**depth, D)
        Lower and upper corners of every cell.
    """
    m = _check_maps(maps)
    d = m.shape[1] - 1
    if isinstance(depth, bool) or not isinstance(depth, (int, np.integer)) or depth < 0:
        raise ValueError(f"depth must be a non-negative integer, got {depth!r}")
    lo0 = np.asarray(base_lo, dtype=np.float64).reshape(-1)
    hi0 = np.asarray(base_hi, dtype=np.float64).reshape(-1)
    if lo0.shape != (d,) or hi0.shape != (d,) or not np.all(np.isfinite(lo0) & np.isfinite(hi0)):
        raise ValueError(f"the base box needs two finite corners of {d} coordinates")
    if np.any(hi0 < lo0):
        raise ValueError(f"the base box's upper corner {hi0.tolist()} is below its lower corner "
                         f"{lo0.tolist()}")
    if not is_axis_aligned(m):
        raise ValueError("the maps rotate or shear the axes, so the cells are not axis-aligned "
                         "boxes")
    count = m.shape[0] ** int(depth)
    if count > max_cells:
        raise ValueError(f"an IFS of {m.shape[0]} maps at depth {depth} has {count} cells, more "
                         f"than the limit of {max_cells}; lower the depth")
    lin, shift = m[:, :d, :d], m[:, :d, d]
    # axis-aligned: row i of map k reads axis perm[k, i] with factor coef[k, i] (0 if none)
    perm = np.argmax(np.abs(lin), axis=2)
    coef = np.take_along_axis(lin, perm[:, :, None], axis=2)[:, :, 0]
    centre = ((lo0 + hi0) / 2.0)[:, None]          # (D, N): contiguous per axis
    half = ((hi0 - lo0) / 2.0)[:, None]
    # with one linear part up to signs (a self-similar grid), all cells share one size
    same = bool(np.all(perm == perm[0]) and np.all(np.abs(coef) == np.abs(coef[0])))
    for _ in range(depth):
        centre = (centre[perm] * coef[:, :, None] + shift[:, :, None]).transpose(1, 0, 2)
        centre = centre.reshape(d, -1)
        if same:
            half = half[perm[0]] * np.abs(coef[0])[:, None]
        else:
            half = (half[perm] * np.abs(coef)[:, :, None]).transpose(1, 0, 2).reshape(d, -1)
    return (centre - half).T, (centre + half).T


def _grid_fracs(dims: int, offsets: int) -> list[FloatArray]:
    """Grid origins as fractions of the box size: multiples of the golden ratio, mod 1."""
    return [(_GOLDEN * (o * dims + np.arange(1, dims + 1))) % 1.0 for o in range(offsets)]


def _lattice(lo: FloatArray, hi: FloatArray) -> tuple[NDArray[np.bool_], FloatArray,
                                                      FloatArray] | None:
    """The cells as a dense boolean lattice when they all have one size and sit on its grid
    (and the lattice is not much larger than the number of cells).

    ``lo``, ``hi`` are (D, N).  Returns (occupancy of shape (n_1, ..., n_D), origin (D,),
    pitch (D,)) or None.
    """
    dims, count = lo.shape
    origin = lo.min(axis=1)
    side = hi[:, 0] - lo[:, 0]
    flat = np.zeros(count, dtype=np.int64)
    n = np.ones(dims, dtype=np.int64)
    for k in range(dims):
        width = hi[k] - lo[k]
        if side[k] <= 0.0 or width.max() - width.min() > _CELL_TOL * side[k]:
            return None
        rel = lo[k] - origin[k]
        rel /= side[k]
        idx = np.rint(rel)
        rel -= idx
        if np.abs(rel).max() > 1e-6:
            return None
        n[k] = int(idx.max()) + 1
        sites = float(np.prod(n.astype(np.float64)))
        if sites > _LATTICE_LIMIT or (sites > 16.0 * count and sites > 1 << 16):
            return None                # too large, or so sparse that the cells count faster
        flat *= n[k]
        flat += idx.astype(np.int64)
    occ = np.zeros(int(np.prod(n)), dtype=np.bool_)
    occ[flat] = True
    return occ.reshape(tuple(int(x) for x in n)), origin, side


def _pool(occ: NDArray[np.bool_], axis: int, first: IntArray, last: IntArray
          ) -> NDArray[np.bool_]:
    """OR of lattice slices into boxes along ``axis``: site i meets boxes first[i]..last[i].

    Both index arrays are non-decreasing with steps of 0 or 1, start at 0, and ``last - first``
    is 0 or 1 (boxes at least as large as the sites), so box I gathers the contiguous run of
    sites from the first with ``last >= I`` to the last with ``first <= I``: a few shifted
    gathers, as many as the most sites one box meets.
    """
    boxes = np.arange(int(last[-1]) + 1)
    start = np.searchsorted(last, boxes, side="left")
    stop = np.searchsorted(first, boxes, side="right") - 1
    out = np.take(occ, start, axis=axis)
    for j in range(1, int((stop - start).max()) + 1):
        out |= np.take(occ, np.minimum(start + j, stop), axis=axis)
    return out


def _count_lattice(occ: NDArray[np.bool_], origin: FloatArray, pitch: FloatArray,
                   frac: FloatArray, size: float) -> int:
    """Boxes of side ``size`` (grid origin ``frac * size`` below ``origin``) meeting a site."""
    for k in range(occ.ndim):
        i = np.arange(occ.shape[k], dtype=np.float64)
        first = np.floor(i * (pitch[k] / size) + frac[k]).astype(np.int64)
        last = np.floor((i + 1.0) * (pitch[k] / size) + frac[k]).astype(np.int64)
        occ = _pool(occ, k, first, last)
    return int(np.count_nonzero(occ))


def _count_cells(lo: FloatArray, hi: FloatArray, frac: FloatArray, size: float,
                 max_keys: int) -> int:
    """Boxes of side ``size`` meeting at least one cell, from the cells' corner indices.

    ``lo``, ``hi`` are (D, N).  A cell covers boxes floor((lo - o)/size) .. floor((hi - o)/size)
    on every axis, at most two since ``size`` is at least the cell's side: the 2**D corner
    combinations enumerate them (duplicates where both ends fall in one box).  Keys go into a
    dense occupancy array when the grid is small enough, else are sorted chunk by chunk.
    """
    dims, n = lo.shape
    base = lo.min(axis=1) - frac * size
    inv = 1.0 / size
    extent = np.floor((hi.max(axis=1) - base) * inv).astype(np.int64) + 1
    total = float(np.prod(extent.astype(np.float64)))
    if total >= 2.0**62:
        raise ValueError(f"box size {size} is too small for the cells' extent")
    stride = np.ones(dims, dtype=np.int64)
    for k in range(dims - 2, -1, -1):
        stride[k] = stride[k + 1] * extent[k + 1]
    dense = total <= _BITMAP_LIMIT
    if not dense and n * 2**dims > max_keys:
        raise ValueError(f"counting {n} cells in {dims}D takes up to {n * 2**dims} box keys, "
                         f"more than the limit of {max_keys}")
    ktype = np.int32 if total < 2.0**31 else np.int64
    occupied = np.zeros(int(total), dtype=np.bool_) if dense else None
    parts: list[IntArray] = []
    buf = np.empty(min(_CHUNK, n))
    for s0 in range(0, n, _CHUNK):
        m = min(_CHUNK, n - s0)
        u = buf[:m]
        key: Any = None
        for k in range(dims):
            ends = []
            for corner in (lo, hi):
                np.subtract(corner[k, s0:s0 + m], base[k], out=u)
                u *= inv
                np.floor(u, out=u)
                ends.append(u.astype(ktype))
            pair = np.stack(ends, axis=1) * ktype(stride[k])
            shape = [m] + [1] * dims
            shape[k + 1] = 2
            key = pair.reshape(shape) if key is None else key + pair.reshape(shape)
        flat = key.reshape(-1)
        if occupied is not None:
            occupied[flat] = True
        else:
            parts.append(_distinct(flat.astype(np.int64)))
    if occupied is not None:
        return int(np.count_nonzero(occupied))
    return int(_distinct(np.concatenate(parts)).size)


def _distinct(keys: IntArray) -> IntArray:
    """The distinct values of an int64 array, sorted (by sorting: numpy 2's hash-based
    np.unique is many times slower on these keys)."""
    k = np.sort(keys)
    return k[np.concatenate([[True], k[1:] != k[:-1]])] if k.size else k


def cell_box_counts(
    lo: ArrayLike, hi: ArrayLike, sizes: ArrayLike, *, frac: ArrayLike | None = None,
    lattice: bool | None = None, max_keys: int = 1 << 26,
) -> IntArray:
    """Exact numbers of grid boxes that meet at least one of a set of axis-aligned cells.

    The grid of box size ``eps`` has its origin ``frac * eps`` below the cells' minimum corner
    (by default golden-ratio fractions, so it is aligned with no dyadic or triadic
    construction); a closed cell ``[lo, hi]`` meets the boxes ``floor((lo - o)/eps) ..
    floor((hi - o)/eps)`` on every axis.  Cells of one size on a common lattice (a Menger
    sponge, a Sierpinski carpet) are counted by pooling a dense lattice axis by axis; others by
    enumerating the at most ``2**D`` boxes of each cell, with a dense occupancy array or by
    sorting packed int64 keys in chunks (the distinct keys of each chunk, then of them all).

    Parameters
    ----------
    lo, hi : array_like, shape (N, D)
        Lower and upper corners of the cells.
    sizes : array_like, shape (K,)
        Box sizes, each at least the largest cell side.
    frac : array_like, shape (D,), optional
        Grid origin per axis as a fraction of the box size, in [0, 1).
    lattice : bool or None
        Force (True) or forbid (False) the lattice counter; None picks it when it applies.
    max_keys : int
        Refuse the sorting counter when it would hold more keys than this.

    Returns
    -------
    ndarray, int64, shape (K,)
    """
    lo_t, hi_t = _check_cells(lo, hi)
    dims = lo_t.shape[0]
    f = _grid_fracs(dims, 1)[0] if frac is None else np.asarray(frac, dtype=np.float64)
    if f.shape != (dims,) or np.any(~((f >= 0.0) & (f < 1.0))):
        raise ValueError(f"frac must hold {dims} fractions in [0, 1), got {np.asarray(frac)}")
    return _cell_counts(lo_t, hi_t, _check_sizes(lo_t, hi_t, sizes, 1), [f], lattice,
                        max_keys)[0]


def _check_sizes(lo: FloatArray, hi: FloatArray, sizes: ArrayLike, least: int) -> FloatArray:
    eps = np.asarray(sizes, dtype=np.float64).reshape(-1)
    side = float((hi - lo).max())
    if eps.size < least or not np.all(np.isfinite(eps)) or np.any(eps <= 0.0) \
            or np.any(eps < side * (1.0 - _CELL_TOL)):
        raise ValueError(f"give at least {least} box sizes, finite and at least the largest cell "
                         f"side {side:.6g}; got {eps.tolist()}")
    return eps


def _cell_counts(lo: FloatArray, hi: FloatArray, eps: FloatArray, fracs: list[FloatArray],
                 lattice: bool | None, max_keys: int) -> IntArray:
    """Counts (len(fracs), K) for (D, N) cells, building the lattice (if any) once."""
    grid = _lattice(lo, hi) if lattice is not False else None
    if lattice and grid is None:
        raise ValueError("the cells do not all have one size on a common lattice (of at most "
                         f"{_LATTICE_LIMIT} sites, and at most 16 sites per cell)")
    if grid is not None:
        occ, origin, pitch = grid
        return np.array([[_count_lattice(occ, origin, pitch, f, float(e)) for e in eps]
                         for f in fracs], dtype=np.int64)
    return np.array([[_count_cells(lo, hi, f, float(e), max_keys) for e in eps]
                     for f in fracs], dtype=np.int64)


def _check_cells(lo: ArrayLike, hi: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validate (N, D) cell corners and return them transposed to contiguous (D, N)."""
    a = np.asarray(lo, dtype=np.float64)
    b = np.asarray(hi, dtype=np.float64)
    if a.ndim != 2 or a.shape != b.shape or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"cell corners must be two (N, D) arrays of one shape, got {a.shape} "
                         f"and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("cell corners must be finite")
    if np.any(b < a):
        raise ValueError("every cell's upper corner must be at or above its lower corner")
    return np.ascontiguousarray(a.T), np.ascontiguousarray(b.T)


def cell_box_counting_dimension(
    lo: ArrayLike, hi: ArrayLike, *, sizes: ArrayLike | None = None, span: float = 3.0,
    steps: int = 4, offsets: int = 1,
) -> tuple[float, FloatArray, IntArray]:
    """Box-counting dimension of a deterministic construction, counted on its cells exactly.

    The cells are the level-k copies of a base box (:func:`box_cells`).  Range rule: the sizes
    run from the largest cell side ``s`` up to ``span * s`` in ``steps`` geometric steps; with
    ``span = 1/r`` for the maps' ratio r that is the smallest-scale level of the construction
    the cells resolve (``N(eps)`` for ``eps >= s`` barely depends on finer levels; for the Menger
    sponge and the carpet, whose cells' corners all lie on the attractor, not at all), where the
    slope has converged furthest.  This rule gives 2.590, 2.673, 2.704 for the Menger sponge on
    the cells of levels 3, 4, 5 (exact: 2.7268) and 1.852, 1.878, 1.886, 1.890 for the
    Sierpinski carpet at levels 4 to 7 (exact: 1.8928).  ``N(eps)`` is minimised over
    ``offsets`` grid placements (golden-ratio fractions, never aligned with the construction)
    and the dimension is the least-squares slope of ``log N`` against ``log 1/eps``.  Boxes are
    counted in the axes along which the cell centres spread (a carpet of thin boxes in the
    plane z = 0 is counted in x and y).

    Parameters
    ----------
    lo, hi : array_like, shape (N, D)
        Lower and upper corners of the cells.
    sizes : array_like, shape (K,), optional
        Box sizes (at least two, each at least the largest cell side) instead of the rule.
    span : float
        Ratio of the largest to the smallest automatic size (> 1).
    steps : int
        Number of geometric steps between them (>= 1).
    offsets : int
        Grid placements per size (>= 1).

    Returns
    -------
    dim : float
    sizes : ndarray, shape (K,)
    counts : ndarray, int64, shape (K,)
    """
    lo_t, hi_t = _check_cells(lo, hi)
    spread = np.array([np.ptp(a + b) / 2.0 for a, b in zip(lo_t, hi_t)])
    if spread.max() <= 0.0:
        raise ValueError("all cells share one centre: the box-counting dimension is undefined")
    flat = spread <= 1e-9 * spread.max()
    if flat.any():                 # count in the axes the cells spread along (a planar set)
        lo_t, hi_t = lo_t[~flat], hi_t[~flat]
    if not (math.isfinite(span) and span > 1.0):
        raise ValueError(f"span must be a number > 1, got {span}")
    if isinstance(steps, bool) or not 1 <= steps <= 64 or not 1 <= offsets <= 64:
        raise ValueError(f"steps and offsets must be between 1 and 64, got {steps}, {offsets}")
    if sizes is None:
        side = float((hi_t - lo_t).max())
        if side <= 0.0:
            raise ValueError("the cells have no extent: give the box sizes")
        eps = side * span ** (np.arange(steps + 1) / steps)
    else:
        eps = _check_sizes(lo_t, hi_t, sizes, 2)
    counts = _cell_counts(lo_t, hi_t, eps, _grid_fracs(lo_t.shape[0], offsets), None,
                          1 << 26).min(axis=0)
    slope = np.polyfit(np.log(1.0 / eps), np.log(counts.astype(np.float64)), 1)[0]
    return float(slope), eps, counts


def exposed_area(cells_int: ArrayLike, cell_size: float) -> float:
    """Surface area of a union of grid cubes: faces not shared with a neighbouring cube.

    Parameters
    ----------
    cells_int : array_like, int, shape (K, 3)
        Integer coordinates of the cubes (duplicates are counted once).
    cell_size : float
        Side of one cube.

    Returns
    -------
    float
        Number of exposed faces times ``cell_size**2``.
    """
    cells = np.asarray(cells_int)
    if cells.ndim != 2 or cells.shape[1] != 3 or not np.issubdtype(cells.dtype, np.integer):
        raise ValueError(f"cells must be an integer (K, 3) array, got {cells.dtype} {cells.shape}")
    if not (np.isfinite(cell_size) and cell_size > 0.0):
        raise ValueError(f"cell_size must be positive, got {cell_size}")
    if cells.shape[0] == 0:
        return 0.0
    c = cells.astype(np.int64) - cells.min(axis=0) + 1  # a margin of one for the neighbours
    ext = c.max(axis=0) + 2
    if float(np.prod(ext.astype(np.float64))) >= 2.0**62:
        raise ValueError("cell coordinates span too large a range")
    stride = np.array([ext[1] * ext[2], ext[2], 1], dtype=np.int64)
    keys = np.unique(c @ stride)
    shared = 0
    for axis in range(3):
        for sign in (-1, 1):
            nb = keys + sign * stride[axis]
            pos = np.minimum(np.searchsorted(keys, nb), keys.size - 1)
            shared += int(np.count_nonzero(keys[pos] == nb))
    return float(6 * keys.size - shared) * cell_size * cell_size


def koch_snowflake_polygon(level: int, *, max_vertices: int = 1 << 23) -> FloatArray:
    """Vertices of the Koch snowflake of side 1 at ``level``, counter-clockwise.

    Level 0 is the triangle (0, 0), (1, 0), (1/2, sqrt(3)/2); each level replaces every edge by
    four edges of a third of its length with the bump outwards.

    Parameters
    ----------
    level : int
        Subdivision level >= 0.
    max_vertices : int
        Refuse levels with more vertices than this.

    Returns
    -------
    ndarray, shape (3 * 4**level, 2)
    """
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) or level < 0:
        raise ValueError(f"level must be a non-negative integer, got {level!r}")
    count = 3 * 4 ** int(level)
    if count > max_vertices:
        raise ValueError(
            f"a level-{level} snowflake has {count} vertices, over the limit {max_vertices}"
        )
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3.0) / 2.0]])
    cos60, sin60 = 0.5, math.sqrt(3.0) / 2.0
    for _ in range(level):
        d = (np.roll(pts, -1, axis=0) - pts) / 3.0
        a = pts + d
        # Rotating the middle third by -60 degrees puts the bump on the right: outside (CCW).
        peak = a + np.stack([cos60 * d[:, 0] + sin60 * d[:, 1],
                             -sin60 * d[:, 0] + cos60 * d[:, 1]], axis=1)
        pts = np.stack([pts, a, peak, pts + 2.0 * d], axis=1).reshape(-1, 2)
    return pts
