"""Evaluate-stage kernel: terrains, erosion, fault planets, rocks and clouds for the compiler.

Heightfields are float64 ``(n, n)`` arrays over the unit square: row index = z, column = x,
``h[0, 0]`` at ``(x, z) = (0, 0)``.  Heights are in the caller's units; meshes multiply them by
``size_y``.

Roughness convention (all midpoint-displacement generators): ``roughness`` r in (0, 1) is the
factor by which the displacement amplitude shrinks per level (per halving of the spacing).  It is
related to the Hurst exponent H by ``r = 2**-H``; passing ``hurst=H`` instead sets
``r = 2**-H``.  The offsets are symmetric gaussians (a one-sided offset drifts upward).
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from procc.compiler.kernels import noise as _noise
from procc.compiler.kernels.arrays import FloatArray, IntArray
from procc.compiler.kernels.arrays import LazyModule

spatial = LazyModule("scipy.spatial")

__all__ = [
    "HydraulicResult",
    "cloud_density",
    "diamond_square",
    "export_png16",
    "heightfield_grid",
    "heightfield_mesh",
    "hydraulic_erosion",
    "icosphere",
    "midpoint_displacement_1d",
    "midpoint_displacement_2d",
    "normalise",
    "project_cloud",
    "random_fault_planet",
    "rock",
    "slope",
    "thermal_erosion",
    "triangle_subdivision",
]


_MAX_CELLS = 1 << 25  # heightfield / volume cells (a 5793^2 grid of float64 is 256 MiB)
_MAX_LEVELS_1D = 24
_FAULT_CHUNK = 1 << 22  # entries of the (faults, V) sign matrix evaluated at once


# ----------------------------------------------------------------------------- validation ----
def _factor(roughness: float | None, hurst: float | None) -> float:
    """Per-level amplitude factor r from ``roughness`` or ``hurst`` (r = 2**-H)."""
    if hurst is not None:
        if not (np.isfinite(hurst) and hurst > 0.0):
            raise ValueError(f"hurst must be a positive number, got {hurst}")
        return float(2.0 ** (-hurst))
    if roughness is None or not (np.isfinite(roughness) and 0.0 < roughness < 1.0):
        raise ValueError(f"roughness must be a number in (0, 1), got {roughness}")
    return float(roughness)


def _check_levels(n_levels: int, dims: int, max_cells: int) -> int:
    if isinstance(n_levels, bool) or not isinstance(n_levels, (int, np.integer)) or n_levels < 1:
        raise ValueError(f"n_levels must be a positive integer, got {n_levels!r}")
    side = 2 ** int(n_levels) + 1
    if n_levels > _MAX_LEVELS_1D or side**dims > max_cells:
        raise ValueError(
            f"{n_levels} levels make a grid of {side}^{dims} = {side**dims} samples, more than "
            f"the limit of {max_cells}"
        )
    return int(n_levels)


def _check_sigma(sigma: float) -> float:
    if not (np.isfinite(sigma) and sigma >= 0.0):
        raise ValueError(f"sigma must be a non-negative number, got {sigma}")
    return float(sigma)


def _check_height(h: ArrayLike, name: str = "heightfield") -> FloatArray:
    a = np.asarray(h, dtype=np.float64)
    if a.ndim != 2 or min(a.shape) < 2:
        raise ValueError(f"{name} must be a 2D array of at least 2 x 2, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values")
    return a


def _check_size3(size: ArrayLike) -> FloatArray:
    s = np.asarray(size, dtype=np.float64).reshape(-1)
    if s.size == 1:
        s = np.repeat(s, 3)
    if s.size != 3 or not np.all(np.isfinite(s)) or np.any(s <= 0.0):
        raise ValueError(f"size must be a positive number or [x, y, z], got {size!r}")
    return s


def _check_count(value: int, name: str, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


# ------------------------------------------------------------------ midpoint displacement ----
def midpoint_displacement_1d(
    n_levels: int, roughness: float | None, rng: np.random.Generator, *,
    hurst: float | None = None, start: float = 0.0, end: float = 0.0, sigma: float = 1.0,
) -> FloatArray:
    """Random midpoint displacement of a profile between fixed end points.

    Level k (k = 1 for the first midpoint) sets every new midpoint to the mean of its two
    neighbours plus a gaussian of standard deviation ``sigma * r**k``.  For r = 2**-H the
    increments scale as ``Var[h(x + d) - h(x)] ~ d**(2H)``.

    Parameters
    ----------
    n_levels : int
        Subdivision levels (1..24).
    roughness : float or None
        Amplitude factor r per level in (0, 1); ignored when ``hurst`` is given.
    rng : numpy.random.Generator
    hurst : float, optional
        Hurst exponent H > 0 (sets r = 2**-H).
    start, end : float
        Heights of the two end points (never displaced).
    sigma : float
        Amplitude scale.

    Returns
    -------
    ndarray, float64, shape (2**n_levels + 1,)
    """
    r = _factor(roughness, hurst)
    n_levels = _check_levels(n_levels, 1, 1 << 25)
    sigma = _check_sigma(sigma)
    n = 2**n_levels
    h = np.empty(n + 1)
    h[0], h[n] = float(start), float(end)
    for k in range(1, n_levels + 1):
        s = n >> (k - 1)
        mids = 0.5 * (h[0:n:s] + h[s::s])
        h[s // 2::s] = mids + rng.normal(0.0, sigma * r**k, mids.size)
    return h


def _corners(
    corners: ArrayLike | None, rng: np.random.Generator, sigma: float, wrap: bool
) -> FloatArray:
    """Four corner heights (z=0,x=0), (z=0,x=1), (z=1,x=0), (z=1,x=1); equal when wrapping."""
    if corners is None:
        c = rng.normal(0.0, sigma, 1 if wrap else 4)
    else:
        c = np.asarray(corners, dtype=np.float64).reshape(-1)
        if c.size not in (1, 4) or not np.all(np.isfinite(c)):
            raise ValueError(f"corners must be 1 or 4 finite numbers, got {corners!r}")
        if wrap and c.size == 4 and np.ptp(c) != 0.0:
            raise ValueError("a wrapping (tileable) terrain needs four equal corners")
    return np.resize(c, 4)


def _centre_step(h: FloatArray, s: int, amp: float, rng: np.random.Generator) -> None:
    """Square centres = mean of the four corners + noise (the 'diamond' step)."""
    half = s // 2
    c = 0.25 * (h[0:-1:s, 0:-1:s] + h[0:-1:s, s::s] + h[s::s, 0:-1:s] + h[s::s, s::s])
    h[half::s, half::s] = c + rng.normal(0.0, amp, c.shape)


def _square_step(
    h: FloatArray, s: int, amp: float, rng: np.random.Generator, *, four: bool, wrap: bool
) -> None:
    """Edge midpoints = mean of their neighbours + noise.

    With ``four`` the neighbours are the two edge ends and the two adjacent square centres (the
    diamond-square 'square' step; on the border three, or four when wrapping); otherwise only
    the two edge ends (classic square subdivision).
    """
    half = s // 2
    cen = h[half::s, half::s]  # (m, m)
    # Points on rows 0, s, .. (m + 1 rows) between columns: ends left and right.
    tot = h[0::s, 0:-1:s] + h[0::s, s::s]
    cnt = np.full(tot.shape, 2.0)
    if four:
        tot[1:] += cen
        tot[:-1] += cen
        cnt[1:] += 1.0
        cnt[:-1] += 1.0
        if wrap:
            tot[0] += cen[-1]
            tot[-1] += cen[0]
            cnt[0] += 1.0
            cnt[-1] += 1.0
    h[0::s, half::s] = tot / cnt + rng.normal(0.0, amp, tot.shape)
    if wrap:  # the last row is the first one again (copied: the sums differ in rounding)
        h[-1, half::s] = h[0, half::s]
    # Points on columns 0, s, .. between rows: ends up and down.
    tot = h[0:-1:s, 0::s] + h[s::s, 0::s]
    cnt = np.full(tot.shape, 2.0)
    if four:
        tot[:, 1:] += cen
        tot[:, :-1] += cen
        cnt[:, 1:] += 1.0
        cnt[:, :-1] += 1.0
        if wrap:
            tot[:, 0] += cen[:, -1]
            tot[:, -1] += cen[:, 0]
            cnt[:, 0] += 1.0
            cnt[:, -1] += 1.0
    h[half::s, 0::s] = tot / cnt + rng.normal(0.0, amp, tot.shape)
    if wrap:
        h[half::s, -1] = h[half::s, 0]


def _subdivide_2d(
    n_levels: int, r: float, rng: np.random.Generator, corners: ArrayLike | None, sigma: float,
    *, four: bool, wrap: bool, max_cells: int,
) -> FloatArray:
    n_levels = _check_levels(n_levels, 2, max_cells)
    sigma = _check_sigma(sigma)
    n = 2**n_levels
    h = np.zeros((n + 1, n + 1))
    c = _corners(corners, rng, sigma, wrap)
    h[0, 0], h[0, n], h[n, 0], h[n, n] = c
    # The centre step halves the spacing by sqrt(2) and so does the edge step: amplitudes
    # r**k and r**(k + 1/2) (Saupe's 1/sqrt(2) between the two steps for H = 1).
    for k in range(1, n_levels + 1):
        s = n >> (k - 1)
        _centre_step(h, s, sigma * r**k, rng)
        _square_step(h, s, sigma * r ** (k + 0.5), rng, four=four, wrap=wrap)
    return h


def midpoint_displacement_2d(
    n_levels: int, roughness: float | None, rng: np.random.Generator, *,
    hurst: float | None = None, corners: ArrayLike | None = None, sigma: float = 1.0,
    max_cells: int = _MAX_CELLS,
) -> FloatArray:
    """Midpoint displacement by square subdivision.

    Each level sets square centres to the mean of their 4 corners and edge midpoints to the mean
    of the 2 edge ends, plus gaussian offsets of ``sigma * r**k`` (centres) and
    ``sigma * r**(k + 1/2)`` (edges).  The edge rule makes each coarse grid line a 1D process of
    its own, so this variant shows the classic creases; :func:`diamond_square` avoids them.

    Parameters
    ----------
    n_levels : int
        Levels; the grid is ``2**n_levels + 1`` on a side.
    roughness : float or None
        Amplitude factor r per level in (0, 1); ignored when ``hurst`` is given.
    rng : numpy.random.Generator
    hurst : float, optional
        Hurst exponent (r = 2**-H).
    corners : array_like of 4 floats, optional
        Corner heights in the order (z=0,x=0), (z=0,x=1), (z=1,x=0), (z=1,x=1); default gaussian.
    sigma : float
        Amplitude scale.
    max_cells : int
        Refuse larger grids.

    Returns
    -------
    ndarray, float64, shape (2**n_levels + 1, 2**n_levels + 1)
    """
    r = _factor(roughness, hurst)
    return _subdivide_2d(n_levels, r, rng, corners, sigma, four=False, wrap=False,
                         max_cells=max_cells)


def diamond_square(
    n_levels: int, roughness: float | None, rng: np.random.Generator, *, wrap: bool = False,
    hurst: float | None = None, corners: ArrayLike | None = None, sigma: float = 1.0,
    max_cells: int = _MAX_CELLS,
) -> FloatArray:
    """Fournier-Fussell-Carpenter diamond-square terrain, vectorised per level.

    Crease reduction: edge midpoints average their four diamond neighbours (two edge ends and
    two square centres), and the square step's offsets are smaller than the diamond step's by
    ``sqrt(r) = 2**(-H/2)`` because the sample spacing shrinks by sqrt(2) between the two steps
    (Saupe's factor 1/sqrt(2) for H = 1), so no set of points is displaced more than its
    neighbours.

    Parameters
    ----------
    n_levels, roughness, rng, hurst, corners, sigma, max_cells
        As for :func:`midpoint_displacement_2d`.
    wrap : bool
        Tileable terrain: border points average across the opposite border, the last row and
        column equal the first (all corners equal).

    Returns
    -------
    ndarray, float64, shape (2**n_levels + 1, 2**n_levels + 1)
    """
    r = _factor(roughness, hurst)
    return _subdivide_2d(n_levels, r, rng, corners, sigma, four=True, wrap=wrap,
                         max_cells=max_cells)


# ---------------------------------------------------------------------- triangle meshes ----
def _face_normals(vertices: FloatArray, faces: IntArray) -> FloatArray:
    """Unit normals ``(v1 - v0) x (v2 - v0)`` of each face, shape (F, 3)."""
    v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
    n = np.cross(v1 - v0, v2 - v0)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0.0, length, 1.0)


def _split_edges(
    vertices: FloatArray, faces: IntArray
) -> tuple[IntArray, IntArray, IntArray]:
    """Unique edges of a triangle mesh and the new faces that use one vertex per edge.

    Returns ``edges`` (E, 2) sorted pairs, ``edge_of`` (F, 3) the edge index of each face's
    edges (v0v1, v1v2, v2v0), and the (4F, 3) faces of the 1-to-4 split, whose midpoint of
    edge e has index ``V + e``.
    """
    nv = vertices.shape[0]
    pairs = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    lo, hi = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    keys, inverse = np.unique(lo * nv + hi, return_inverse=True)
    edges = np.stack([keys // nv, keys % nv], axis=1)
    edge_of = inverse.reshape(-1, 3)
    m_ab, m_bc, m_ca = (nv + edge_of[:, k] for k in range(3))
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    new_faces = np.stack(
        [np.stack([a, m_ab, m_ca], 1), np.stack([m_ab, b, m_bc], 1),
         np.stack([m_ca, m_bc, c], 1), np.stack([m_ab, m_bc, m_ca], 1)], axis=1
    ).reshape(-1, 3)
    return edges, edge_of, new_faces


def _edge_normals(
    vertices: FloatArray, faces: IntArray, edge_of: IntArray, n_edges: int
) -> FloatArray:
    """Mean unit normal of the faces adjacent to each edge, shape (E, 3)."""
    fn = np.repeat(_face_normals(vertices, faces), 3, axis=0)
    idx = edge_of.reshape(-1)
    acc = np.stack([np.bincount(idx, weights=fn[:, k], minlength=n_edges) for k in range(3)], 1)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    return acc / np.where(length > 0.0, length, 1.0)


def _check_mesh(vertices: ArrayLike, faces: ArrayLike) -> tuple[FloatArray, IntArray]:
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
        raise ValueError(f"vertices must be a finite (V, 3) array, got shape {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer):
        raise ValueError(f"faces must be an integer (F, 3) array, got {f.dtype} {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= v.shape[0]):
        raise ValueError("faces refer to vertices that do not exist")
    return v, f.astype(np.int64)


def triangle_subdivision(
    vertices: ArrayLike, faces: ArrayLike, levels: int, rng: np.random.Generator, *,
    amplitude: float = 0.1, roughness: float = 0.5, direction: ArrayLike | None = None,
    max_faces: int = 1 << 23,
) -> tuple[FloatArray, IntArray]:
    """Midpoint displacement on a triangle mesh, 1-to-4 split per level.

    Every edge gets one new vertex at its midpoint (edges shared by two faces are found by
    ``np.unique`` on sorted vertex pairs, so they are displaced once and the mesh stays closed),
    moved by a gaussian of standard deviation ``amplitude * roughness**k`` (k = 0 at the first
    level) along ``direction`` or, when None, along the mean normal of the edge's faces.

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
    faces : array_like, int, shape (F, 3)
    levels : int
        Rounds of subdivision.
    rng : numpy.random.Generator
    amplitude : float
        Displacement scale of the first level.
    roughness : float
        Amplitude factor per level in (0, 1).
    direction : array_like, shape (3,), optional
        Fixed displacement direction (e.g. [0, 1, 0] for terrain); None for edge normals.
    max_faces : int
        Refuse to produce more faces.

    Returns
    -------
    vertices : ndarray, shape (V', 3)
    faces : ndarray, int64, shape (F * 4**levels, 3)
    """
    v, f = _check_mesh(vertices, faces)
    levels = _check_count(levels, "levels")
    if f.shape[0] * 4**levels > max_faces:
        raise ValueError(f"{levels} levels make {f.shape[0] * 4**levels} faces, over {max_faces}")
    _factor(roughness, None)
    if not (np.isfinite(amplitude) and amplitude >= 0.0):
        raise ValueError(f"amplitude must be a non-negative number, got {amplitude}")
    dvec = None
    if direction is not None:
        dvec = np.asarray(direction, dtype=np.float64).reshape(3)
        if not np.linalg.norm(dvec) > 0.0:
            raise ValueError("direction must be a non-zero 3-vector")
        dvec = dvec / np.linalg.norm(dvec)

    def offset(mid: FloatArray, edges: IntArray, edge_of: IntArray, k: int,
               verts: FloatArray, fcs: IntArray) -> FloatArray:
        dirs = dvec[None] if dvec is not None else _edge_normals(verts, fcs, edge_of, len(edges))
        return mid + rng.normal(0.0, amplitude * roughness**k, (len(edges), 1)) * dirs

    return _subdivide_mesh(v, f, levels, offset)


_Mover = Callable[[FloatArray, IntArray, IntArray, int, FloatArray, IntArray], FloatArray]


def _subdivide_mesh(
    v: FloatArray, f: IntArray, levels: int, move: _Mover
) -> tuple[FloatArray, IntArray]:
    """Split ``levels`` times; ``move(mid, edges, edge_of, level, V, F)`` places the new points."""
    for k in range(levels):
        edges, edge_of, new_faces = _split_edges(v, f)
        mid = 0.5 * (v[edges[:, 0]] + v[edges[:, 1]])
        v = np.concatenate([v, move(mid, edges, edge_of, k, v, f)])
        f = new_faces
    return v, f


def _outward_hull(points: FloatArray) -> IntArray:
    """Triangles of the convex hull of points around the origin, wound outwards."""
    tri = spatial.ConvexHull(points).simplices.astype(np.int64)
    n = np.cross(points[tri[:, 1]] - points[tri[:, 0]], points[tri[:, 2]] - points[tri[:, 0]])
    inward = np.einsum("ij,ij->i", n, points[tri].mean(axis=1)) < 0.0
    tri[inward] = tri[inward][:, [0, 2, 1]]
    return tri


def icosphere(subdivisions: int, *, max_vertices: int = 1 << 22) -> tuple[FloatArray, IntArray]:
    """Unit icosphere: icosahedron split 1-to-4 ``subdivisions`` times, projected to the sphere.

    Parameters
    ----------
    subdivisions : int
    max_vertices : int
        Refuse larger meshes (V = 10 * 4**s + 2).

    Returns
    -------
    vertices : ndarray, shape (10 * 4**s + 2, 3)
    faces : ndarray, int64, shape (20 * 4**s, 3), wound outwards
    """
    s = _check_count(subdivisions, "subdivisions")
    nv = 10 * 4**s + 2
    if nv > max_vertices:
        raise ValueError(
            f"{s} subdivisions make an icosphere of {nv} vertices, over the limit {max_vertices}"
        )
    phi = (1.0 + math.sqrt(5.0)) / 2.0
    base = []
    for a in (-1.0, 1.0):
        for b in (-phi, phi):
            base += [(0.0, a, b), (a, b, 0.0), (b, 0.0, a)]
    v = np.array(base) / math.hypot(1.0, phi)
    f = _outward_hull(v)

    def project(mid: FloatArray, *_: object) -> FloatArray:
        return mid / np.linalg.norm(mid, axis=1, keepdims=True)

    return _subdivide_mesh(v, f, s, project)


def random_fault_planet(
    subdivisions: int, faults: int, amplitude: float, rng: np.random.Generator, *,
    max_vertices: int = 1 << 22,
) -> tuple[FloatArray, IntArray]:
    """Random-fault planet: an icosphere raised on one side and lowered on the other of random
    great circles.

    Each fault has a uniformly random normal n; vertices with ``v . n > 0`` get +1, the others
    -1.  A step across a great circle has its spherical-harmonic power on the odd degrees l,
    falling as 1/l**2, so degree 1 (a linear function ``c . v``) holds 8/pi**2 ~ 0.81 of the
    sum's variance on average: left in, it splits the planet into a land and a sea hemisphere
    along a nearly straight coast.  Its least-squares fit over the vertices is subtracted
    (the sum stays odd, ``d(-v) = -d(v)``, so the mean radius stays 1).  The displacement is
    then scaled so that its largest magnitude is ``amplitude``; the radius is
    ``1 + displacement``.

    Parameters
    ----------
    subdivisions : int
        Icosphere level (V = 10 * 4**s + 2).
    faults : int
        Number of great-circle cuts.
    amplitude : float
        Largest radius change (0 <= amplitude < 1).
    rng : numpy.random.Generator
    max_vertices : int

    Returns
    -------
    vertices : ndarray, shape (V, 3)
    faces : ndarray, int64, shape (20 * 4**s, 3)
    """
    faults = _check_count(faults, "faults")
    if not (np.isfinite(amplitude) and 0.0 <= amplitude < 1.0):
        raise ValueError(f"amplitude must be in [0, 1), got {amplitude}")
    v, f = icosphere(subdivisions, max_vertices=max_vertices)
    normals = rng.normal(size=(faults, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    disp = np.zeros(v.shape[0])
    chunk = max(1, _FAULT_CHUNK // v.shape[0])
    for k0 in range(0, faults, chunk):
        side = v @ normals[k0:k0 + chunk].T  # (V, chunk) bounded by _FAULT_CHUNK entries
        disp += np.count_nonzero(side > 0.0, axis=1) * 2.0 - side.shape[1]
    if faults:
        dipole, *_ = np.linalg.lstsq(v, disp, rcond=None)
        disp -= v @ dipole
    peak = np.abs(disp).max() if faults else 0.0
    if peak > 0.0:
        disp *= amplitude / peak
    return v * (1.0 + disp)[:, None], f


def rock(
    size: ArrayLike, roughness: float, depth: int, rng: np.random.Generator, *,
    amplitude: float = 0.25, spherify: float = 0.6, max_faces: int = 1 << 22,
) -> tuple[FloatArray, IntArray]:
    """A closed rock: midpoint displacement on a subdivided cube pulled toward a sphere.

    Starting from the 12 triangles of a cube, each level splits every triangle 1-to-4; a new edge
    midpoint is moved a fraction ``spherify`` of the way to the sphere through its direction
    (radius = mean radius of the edge ends), then displaced radially by a gaussian of relative
    size ``amplitude * roughness**k``.  Shared edges get one vertex, so the mesh stays closed;
    the result is centred and scaled so its bounding box is ``size``.

    Parameters
    ----------
    size : float or array_like, shape (3,)
        Bounding-box extent.
    roughness : float
        Amplitude factor per level in (0, 1).
    depth : int
        Subdivision levels (faces = 12 * 4**depth).
    rng : numpy.random.Generator
    amplitude : float
        Relative displacement of the first level (0 <= amplitude < 1).
    spherify : float
        0 keeps midpoints on the cube's faces, 1 puts them on the sphere.
    max_faces : int

    Returns
    -------
    vertices : ndarray, shape (V, 3)
    faces : ndarray, int64, shape (12 * 4**depth, 3), wound outwards
    """
    ext = _check_size3(size)
    _factor(roughness, None)
    depth = _check_count(depth, "depth")
    if 12 * 4**depth > max_faces:
        raise ValueError(f"depth {depth} makes {12 * 4**depth} faces, over the limit {max_faces}")
    if not (0.0 <= amplitude < 1.0 and 0.0 <= spherify <= 1.0):
        raise ValueError(f"amplitude must be in [0, 1) and spherify in [0, 1], got "
                         f"{amplitude}, {spherify}")
    cube = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
    cube /= math.sqrt(3.0)

    def move(mid: FloatArray, edges: IntArray, _eo: IntArray, k: int, verts: FloatArray,
             _f: IntArray) -> FloatArray:
        radius = 0.5 * (np.linalg.norm(verts[edges[:, 0]], axis=1)
                        + np.linalg.norm(verts[edges[:, 1]], axis=1))
        length = np.linalg.norm(mid, axis=1)
        unit = mid / length[:, None]
        target = length + spherify * (radius - length)
        scale = np.maximum(1.0 + rng.normal(0.0, amplitude * roughness**k, len(edges)), 0.2)
        return unit * (target * scale)[:, None]

    v, f = _subdivide_mesh(cube, _outward_hull(cube), depth, move)
    lo, hi = v.min(axis=0), v.max(axis=0)
    v = (v - 0.5 * (lo + hi)) * (ext / (hi - lo))
    return v, f


# --------------------------------------------------------------------------- heightfields ----
def heightfield_grid(
    fn: Callable[[FloatArray, FloatArray], ArrayLike], resolution: int
) -> FloatArray:
    """Evaluate a vectorised height function over the unit square.

    Parameters
    ----------
    fn : callable
        ``fn(x, z)`` on (n, n) arrays of x (varying along columns) and z (along rows) in [0, 1].
    resolution : int
        Samples per side n >= 2.

    Returns
    -------
    ndarray, float64, shape (n, n)
    """
    n = _check_count(resolution, "resolution", 2)
    if n * n > _MAX_CELLS:
        raise ValueError(f"resolution {n} makes {n * n} samples, over the limit {_MAX_CELLS}")
    t = np.linspace(0.0, 1.0, n)
    x, z = np.meshgrid(t, t)
    h = np.broadcast_to(np.asarray(fn(x, z), dtype=np.float64), (n, n)).copy()
    if not np.all(np.isfinite(h)):
        raise ValueError("the height function produced non-finite values")
    return h


def heightfield_mesh(
    h: ArrayLike, size: ArrayLike
) -> tuple[FloatArray, FloatArray, NDArray[np.int32]]:
    """Triangle mesh of a heightfield, y up.

    Vertex (i, j) is at ``x = -sx/2 + sx j/(nx-1)``, ``y = sy h[i, j]``,
    ``z = -sz/2 + sz i/(nz-1)``, index ``i * nx + j``.  Normals come from central differences
    (one-sided on the border).  Winding: each cell gives (v00, v10, v01) and (v01, v10, v11), so
    the face normal ``(v1 - v0) x (v2 - v0)`` (component formula) has positive y.  That order is
    counter-clockwise seen from above in right-handed coordinates; in POV-Ray's left-handed
    system the same index order appears clockwise from above -- POV-Ray does not cull by winding
    and mesh2 carries explicit normals, so the order only matters to right-handed consumers.

    Parameters
    ----------
    h : array_like, shape (nz, nx)
        Heights (multiplied by ``size_y``).
    size : array_like, shape (3,)
        ``[size_x, size_y, size_z]``.

    Returns
    -------
    vertices : ndarray, float64, shape (nz * nx, 3)
    normals : ndarray, float64, shape (nz * nx, 3), unit length
    faces : ndarray, int32, shape (2 (nz-1)(nx-1), 3)
    """
    hh = _check_height(h)
    sx, sy, sz = _check_size3(size)
    nz, nx = hh.shape
    if nz * nx >= 2**31:
        raise ValueError(f"a {nz} x {nx} heightfield has too many vertices for int32 faces")
    x = -sx / 2 + sx * np.arange(nx) / (nx - 1)
    z = -sz / 2 + sz * np.arange(nz) / (nz - 1)
    y = hh * sy
    xx, zz = np.meshgrid(x, z)
    vertices = np.stack([xx, y, zz], axis=-1).reshape(-1, 3)
    dydz, dydx = np.gradient(y, z, x)
    normals = np.stack([-dydx, np.ones_like(y), -dydz], axis=-1).reshape(-1, 3)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    idx = np.arange(nz * nx, dtype=np.int32).reshape(nz, nx)
    v00, v01 = idx[:-1, :-1], idx[:-1, 1:]
    v10, v11 = idx[1:, :-1], idx[1:, 1:]
    faces = np.stack([np.stack([v00, v10, v01], -1), np.stack([v01, v10, v11], -1)], axis=2)
    return vertices, normals, faces.reshape(-1, 3)


def normalise(h: ArrayLike) -> FloatArray:
    """Rescale to [0, 1] (a constant field becomes all zeros).

    Parameters
    ----------
    h : array_like, any shape

    Returns
    -------
    ndarray, float64, same shape
    """
    a = np.asarray(h, dtype=np.float64)
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError("normalise needs a non-empty array of finite values")
    lo, hi = a.min(), a.max()
    return (a - lo) / (hi - lo) if hi > lo else np.zeros_like(a)


def slope(h: ArrayLike, size: ArrayLike) -> FloatArray:
    """Gradient magnitude (rise over run) of a heightfield in world units.

    Parameters
    ----------
    h : array_like, shape (nz, nx)
    size : array_like, shape (3,)
        ``[size_x, size_y, size_z]`` as for :func:`heightfield_mesh`.

    Returns
    -------
    ndarray, float64, shape (nz, nx)
    """
    hh = _check_height(h)
    sx, sy, sz = _check_size3(size)
    dz, dx = sz / (hh.shape[0] - 1), sx / (hh.shape[1] - 1)
    gz, gx = np.gradient(hh * sy, dz, dx)
    return np.hypot(gx, gz)


# -------------------------------------------------------------------------------- erosion ----
# The four neighbours (d_row, d_col) of the von Neumann neighbourhood.
_NEIGHBOURS = ((0, 1), (0, -1), (1, 0), (-1, 0))


def _slices(dr: int, dc: int) -> tuple[tuple[slice, slice], tuple[slice, slice]]:
    """(source, neighbour) slices pairing each cell with its (dr, dc) neighbour inside the grid."""
    def pair(d: int) -> tuple[slice, slice]:
        return (slice(0, -d), slice(d, None)) if d > 0 else (
            (slice(-d, None), slice(0, d)) if d < 0 else (slice(None), slice(None)))

    (rs, rn), (cs, cn) = pair(dr), pair(dc)
    return (rs, cs), (rn, cn)


def _drops(a: FloatArray) -> FloatArray:
    """``a - a[neighbour]`` for the four neighbours, -inf where the neighbour is outside."""
    d = np.full((4,) + a.shape, -np.inf)
    for k, (dr, dc) in enumerate(_NEIGHBOURS):
        src, nb = _slices(dr, dc)
        d[k][src] = a[src] - a[nb]
    return d


def _move(q: FloatArray, flows: FloatArray) -> None:
    """Move ``flows[k]`` of quantity ``q`` from every cell to its k-th neighbour (in place)."""
    q -= flows.sum(axis=0)
    for k, (dr, dc) in enumerate(_NEIGHBOURS):
        src, nb = _slices(dr, dc)
        q[nb] += flows[k][src]


def thermal_erosion(
    h: ArrayLike, iterations: int, talus: float, rate: float = 0.5
) -> FloatArray:
    """Thermal weathering (Musgrave, Kolb & Mace 1989), vectorised per iteration.

    Where the largest drop ``d_max`` to a 4-neighbour exceeds the talus threshold T, material
    ``rate * (d_max - T)`` moves to the neighbours lower by more than T, in proportion to their
    drops.  Material is conserved (nothing leaves the grid).

    Parameters
    ----------
    h : array_like, shape (nz, nx)
    iterations : int
    talus : float
        Largest stable height difference between neighbouring cells (height units, >= 0).
    rate : float
        Fraction c in (0, 0.5] of the excess moved per iteration.

    Returns
    -------
    ndarray, float64, shape (nz, nx)
    """
    out = _check_height(h).copy()
    iterations = _check_count(iterations, "iterations")
    if not (np.isfinite(talus) and talus >= 0.0):
        raise ValueError(f"talus must be a non-negative number, got {talus}")
    if not (0.0 < rate <= 0.5):
        raise ValueError(f"rate must be in (0, 0.5], got {rate}")
    for _ in range(iterations):
        d = _drops(out)
        steep = d > talus
        dsum = np.where(steep, d, 0.0).sum(axis=0)
        excess = np.maximum(d.max(axis=0) - talus, 0.0)
        share = np.divide(rate * excess, dsum, out=np.zeros_like(dsum), where=dsum > 0.0)
        _move(out, np.where(steep, d, 0.0) * share)
    return out


class HydraulicResult(NamedTuple):
    """Terrain after hydraulic erosion with the water and suspended sediment left on it."""

    height: FloatArray
    water: FloatArray
    sediment: FloatArray


def hydraulic_erosion(
    h: ArrayLike, iterations: int, rain: float, solubility: float, evaporation: float,
    rng: np.random.Generator, *, capacity: float = 0.01,
) -> HydraulicResult:
    """Grid hydraulic erosion (Musgrave, Kolb & Mace 1989; Olsen 2004), vectorised per iteration.

    Each iteration: rain falls (``rain`` times a uniform factor in [0.5, 1.5) per cell); water
    dissolves ``solubility * water`` of terrain into sediment; water flows to lower
    4-neighbours (``min(w, a - mean a of the cell and its lower neighbours)`` with ``a = h + w``,
    shared in proportion to the drops), carrying sediment in proportion; water evaporates by the
    factor ``1 - evaporation`` and sediment above ``capacity * water`` is deposited.  Terrain +
    sediment is conserved.

    Parameters
    ----------
    h : array_like, shape (nz, nx)
    iterations : int
    rain : float
        Mean water added per cell per iteration (>= 0).
    solubility : float
        Terrain dissolved per unit of water, in [0, 1].
    evaporation : float
        Fraction of the water evaporating per iteration, in [0, 1].
    rng : numpy.random.Generator
        Source of the rainfall jitter.
    capacity : float
        Sediment carried per unit of water (>= 0).

    Returns
    -------
    HydraulicResult
        ``height``, ``water`` and ``sediment``, each float64 (nz, nx).
    """
    height = _check_height(h).copy()
    iterations = _check_count(iterations, "iterations")
    for name, value, top in (("rain", rain, np.inf), ("solubility", solubility, 1.0),
                             ("evaporation", evaporation, 1.0), ("capacity", capacity, np.inf)):
        if not (np.isfinite(value) and 0.0 <= value <= top):
            raise ValueError(f"{name} must be between 0 and {top}, got {value}")
    water = np.zeros_like(height)
    sediment = np.zeros_like(height)
    for _ in range(iterations):
        water += rain * rng.uniform(0.5, 1.5, height.shape)
        dissolved = solubility * water
        height -= dissolved
        sediment += dissolved
        _flow(height, water, sediment)
        water *= 1.0 - evaporation
        excess = np.maximum(sediment - capacity * water, 0.0)
        sediment -= excess
        height += excess
    return HydraulicResult(height, water, sediment)


def _flow(height: FloatArray, water: FloatArray, sediment: FloatArray) -> None:
    """One synchronous step of water (and sediment) flowing to lower neighbours, in place."""
    level = height + water
    d = _drops(level)
    lower = d > 0.0
    dpos = np.where(lower, d, 0.0)
    dsum = dpos.sum(axis=0)
    nlow = lower.sum(axis=0)
    # a - mean(a, lower neighbours) = sum of the positive drops / (1 + their number).
    moved = np.minimum(water, dsum / (1.0 + nlow))
    frac = np.divide(moved, dsum, out=np.zeros_like(dsum), where=dsum > 0.0)
    wflow = dpos * frac
    carry = np.divide(sediment, water, out=np.zeros_like(water), where=water > 0.0)
    sflow = wflow * carry
    _move(water, wflow)
    np.maximum(water, 0.0, out=water)  # rounding can leave -1e-18 where a cell drained fully
    _move(sediment, sflow)


# --------------------------------------------------------------------------------- clouds ----
def cloud_density(
    shape: tuple[int, int, int], fn: _noise.NoiseFn | None = None, *, octaves: int = 5,
    gain: float = 0.5, lacunarity: float = 2.0, frequency: float = 4.0, threshold: float = 0.0,
    seed: int = 0, max_cells: int = _MAX_CELLS,
) -> FloatArray:
    """3D density of a cloud: fBm shaped by an ellipsoidal falloff.

    At cell centres ``p`` of the unit cube, ``density = max(n(p) * e(p) - threshold, 0)`` with
    ``n = (fbm + 1) / 2`` in [0, 1] and ``e = clip(1 - |2p - 1|**2, 0, 1)`` (1 at the centre,
    0 on the ellipsoid touching the faces).

    Parameters
    ----------
    shape : (nx, ny, nz)
        Cells per axis; axis 0 is x, 1 is y, 2 is z.
    fn : callable, optional
        Noise ``f(x, y, z)``; default Perlin noise with ``seed``.
    octaves, gain, lacunarity
        fBm parameters.
    frequency : float
        Base frequency over the unit cube.
    threshold : float
        Density subtracted before clipping at 0 (coverage control).
    seed : int
        Permutation seed of the default noise.
    max_cells : int

    Returns
    -------
    ndarray, float64, shape (nx, ny, nz), values in [0, 1]
    """
    dims = tuple(_check_count(int(s), "cloud shape", 1) for s in shape)
    if len(dims) != 3 or math.prod(dims) > max_cells:
        raise ValueError(f"cloud shape must be 3 positive sizes with at most {max_cells} cells, "
                         f"got {shape!r}")
    if not (np.isfinite(frequency) and frequency > 0.0 and np.isfinite(threshold)):
        raise ValueError(f"frequency must be positive and threshold finite, got "
                         f"{frequency}, {threshold}")

    def default(x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray:
        return _noise.perlin(x, y, z, seed=seed)

    f = fn if fn is not None else default
    axes = [(np.arange(n) + 0.5) / n for n in dims]
    px, py, pz = np.meshgrid(*axes, indexing="ij")
    n = 0.5 * (_noise.fbm(f, px * frequency, py * frequency, pz * frequency, octaves=octaves,
                          gain=gain, lacunarity=lacunarity) + 1.0)
    r2 = (2 * px - 1) ** 2 + (2 * py - 1) ** 2 + (2 * pz - 1) ** 2
    envelope = np.clip(1.0 - r2, 0.0, 1.0)
    return np.clip(n * envelope - threshold, 0.0, 1.0)


def project_cloud(density: ArrayLike, axis: int) -> FloatArray:
    """Optical-depth image of a density grid: sum along ``axis``, scaled to a maximum of 1.

    Parameters
    ----------
    density : array_like, shape (nx, ny, nz)
    axis : int
        0, 1 or 2.

    Returns
    -------
    ndarray, float64, the 2D shape left after removing ``axis``
    """
    d = np.asarray(density, dtype=np.float64)
    if d.ndim != 3 or not np.all(np.isfinite(d)) or np.any(d < 0.0):
        raise ValueError(f"density must be a finite non-negative 3D array, got shape {d.shape}")
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
    img = d.sum(axis=axis)
    peak = img.max()
    return img / peak if peak > 0.0 else img


# ------------------------------------------------------------------------------------ PNG ----
def export_png16(h: ArrayLike) -> bytes:
    """Encode a heightfield in [0, 1] as a 16-bit greyscale PNG (values clipped to [0, 1]).

    ``h[0]`` (z = 0) becomes the top row of the image; 0 maps to 0 and 1 to 65535.

    Parameters
    ----------
    h : array_like, shape (nz, nx)

    Returns
    -------
    bytes
        The PNG file contents.
    """
    from PIL import Image

    a = _check_height(h)
    grey = np.rint(np.clip(a, 0.0, 1.0) * 65535.0).astype(np.uint16)
    image = Image.fromarray(grey)
    if image.mode != "I;16":
        raise ValueError(f"Pillow produced mode {image.mode!r} instead of 16-bit greyscale")
    buf = io.BytesIO()
    image.save(buf, format="PNG")
    return buf.getvalue()
