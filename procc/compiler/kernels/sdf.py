"""Evaluate-stage kernel: signed distances of solids, exact for primitives, gridded for meshes.

Signed distance is negative inside, positive outside, and its gradient (the unit normal) points
to free space.

* :class:`Solid` is a primitive (box, sphere, cylinder, cone, torus, in the language's own
  conventions: a box centred on its origin, a cylinder and a cone standing on it along +y, a
  torus in the x–z plane) moved by a rotation (possibly improper) and a translation; axis
  scales are folded into its sizes by :func:`solid_from_matrix`.  Its distances are exact.
* :class:`MeshSDF` is a closed triangle mesh made into a grid once (pure numpy): every node
  knows its closest triangle (exact within a band around the surface, from the nearest band
  node further out) and its signed distance, the sign from the winding number along vertical
  rays.  Queries near the surface are exact: the closest point on the triangles of the eight
  nodes around the point, signed by the angle-weighted pseudonormal of the feature it lies on
  (Bærentzen & Aanæs 2005); further out they are the grid's trilinear interpolation.
* :func:`first_hit` is the earliest time a path ``x0 + b τ + c τ²`` reaches a surface:
  conservative advancement for exact (1-Lipschitz) distances, sampling for gridded ones, and
  an Illinois regula-falsi refinement of the bracket to ``1e-12`` of the step.

Failures are ``ValueError`` with a message for the source.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import BoolArray, FloatArray, IntArray, LazyModule, points3

ndimage = LazyModule("scipy.ndimage")

_TINY = 1e-300
SOLID_KINDS = ("box", "sphere", "cylinder", "cone", "torus")

# ---- primitives in their own coordinates ------------------------------------------------------


def _norm(v: FloatArray) -> FloatArray:
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def _box(p: FloatArray, half: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Exact distance and outward unit gradient of the box ``|p_i| <= half_i``."""
    q = np.abs(p) - half
    out = np.maximum(q, 0.0)
    outside = _norm(out)
    inside = np.minimum(q.max(axis=1), 0.0)
    sign = np.where(p < 0.0, -1.0, 1.0)
    g_out = sign * out / np.where(outside > 0.0, outside, 1.0)[:, None]
    axis = np.argmax(q, axis=1)
    g_in = np.zeros_like(p)
    rows = np.arange(p.shape[0])
    g_in[rows, axis] = sign[rows, axis]
    return outside + inside, np.where((outside > 0.0)[:, None], g_out, g_in)


def _segment_2d(px: FloatArray, py: FloatArray, ax: float, ay: float, bx: float, by: float
                ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Squared distance from points to the segment ``a b`` in 2-D, the closest points and
    their parameter along it (0 at ``a``, 1 at ``b``)."""
    ex, ey = bx - ax, by - ay
    ee = ex * ex + ey * ey
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / ee, 0.0, 1.0) if ee > 0.0 else 0.0 * px
    cx, cy = ax + t * ex, ay + t * ey
    return (px - cx) ** 2 + (py - cy) ** 2, cx, cy, t


def _revolved(p: FloatArray, height: float, r1: float, r2: float) -> tuple[FloatArray, FloatArray]:
    """Exact distance and gradient of the frustum (cylinder when ``r1 == r2``) around +y with
    radius ``r1`` at ``y = 0`` and ``r2`` at ``y = height``: the distance in the half-plane
    ``(ρ, y)`` to its trapezoid's bottom, slanted side and top."""
    rho = np.sqrt(p[:, 0] ** 2 + p[:, 2] ** 2)
    y = p[:, 1]
    slant = math.hypot(height, r1 - r2)
    edges = ((0.0, 0.0, r1, 0.0, 0.0, -1.0),                          # bottom, its normal
             (r1, 0.0, r2, height, height / slant, (r1 - r2) / slant),  # slanted side
             (r2, height, 0.0, height, 0.0, 1.0))                       # top
    best = np.full(rho.shape, np.inf)
    cx, cy = np.zeros_like(rho), np.zeros_like(rho)
    nx, ny = np.zeros_like(rho), np.ones_like(rho)
    mid = np.zeros(rho.shape, dtype=bool)
    for ax, ay, bx, by, ex, ey in edges:
        if ax == bx and ay == by:
            continue                                   # a pointed end has no cap
        d2, sx, sy, t = _segment_2d(rho, y, ax, ay, bx, by)
        take = d2 < best
        best = np.where(take, d2, best)
        cx, cy = np.where(take, sx, cx), np.where(take, sy, cy)
        nx, ny = np.where(take, ex, nx), np.where(take, ey, ny)
        mid = np.where(take, (t > 0.0) & (t < 1.0), mid)
    side = (r2 - r1) * y - height * (rho - r1)       # > 0 on the axis side of the slanted side
    inside = (y > 0.0) & (y < height) & (side > 0.0)
    dist = np.sqrt(best)
    gx, gy = rho - cx, y - cy
    # off the middle of an edge the normal is the edge's (exact even on the surface); off a
    # rim it points from the rim to the point
    ok = ~mid & (dist > 1e-12 * max(height, r1, r2))
    flip = np.where(inside, -1.0, 1.0)
    ux = np.where(ok, flip * gx / np.where(ok, dist, 1.0), nx)
    uy = np.where(ok, flip * gy / np.where(ok, dist, 1.0), ny)
    grad = ux[:, None] * _radial(p, rho)
    grad[:, 1] += uy
    return np.where(inside, -dist, dist), grad


def _radial(p: FloatArray, rho: FloatArray) -> FloatArray:
    """Unit vectors from the y axis towards ``p`` (``+x`` on the axis)."""
    out = np.zeros_like(p)
    ok = rho > _TINY
    out[:, 0] = np.where(ok, p[:, 0] / np.where(ok, rho, 1.0), 1.0)
    out[:, 2] = np.where(ok, p[:, 2] / np.where(ok, rho, 1.0), 0.0)
    return out


def _torus(p: FloatArray, major: float, minor: float) -> tuple[FloatArray, FloatArray]:
    rho = np.sqrt(p[:, 0] ** 2 + p[:, 2] ** 2)
    qx, qy = rho - major, p[:, 1]
    r = np.sqrt(qx * qx + qy * qy)
    ok = r > _TINY
    ux = np.where(ok, qx / np.where(ok, r, 1.0), 1.0)
    uy = np.where(ok, qy / np.where(ok, r, 1.0), 0.0)
    grad = ux[:, None] * _radial(p, rho)
    grad[:, 1] += uy
    return r - minor, grad


def _sphere(p: FloatArray, radius: float) -> tuple[FloatArray, FloatArray]:
    r = _norm(p)
    ok = r > _TINY
    grad = np.where(ok[:, None], p / np.where(ok, r, 1.0)[:, None], np.array([0.0, 1.0, 0.0]))
    return r - radius, grad


@dataclass(frozen=True, slots=True, eq=False)
class Solid:
    """A primitive placed by ``x = rotation · p + translation`` (``rotation`` orthogonal).

    Attributes
    ----------
    kind : ``box`` (``params = (sx, sy, sz)``, the full size), ``sphere`` (``(r,)``),
        ``cylinder`` (``(height, radius)``), ``cone`` (``(height, r1, r2)``), ``torus``
        (``(major, minor)``).
    rotation : ``(3, 3)`` orthogonal matrix (a reflection is allowed).
    translation : ``(3,)``.
    """

    kind: str
    params: tuple[float, ...]
    rotation: FloatArray
    translation: FloatArray

    def __post_init__(self) -> None:
        if self.kind not in SOLID_KINDS:
            raise ValueError(f"unknown solid {self.kind!r}; expected one of "
                             f"{', '.join(SOLID_KINDS)}")
        want = {"box": 3, "sphere": 1, "cylinder": 2, "cone": 3, "torus": 2}[self.kind]
        vals = tuple(float(v) for v in self.params)
        if len(vals) != want or not all(math.isfinite(v) for v in vals):
            raise ValueError(f"a {self.kind} takes {want} finite sizes, got {self.params!r}")
        if self.kind == "cone":
            h, r1, r2 = vals
            if h <= 0 or r1 < 0 or r2 < 0 or r1 == r2 == 0:
                raise ValueError("a cone needs a height > 0 and radii >= 0, not both 0")
        elif any(v <= 0 for v in vals):
            raise ValueError(f"the sizes of a {self.kind} must be > 0, got {vals!r}")
        rot = np.asarray(self.rotation, dtype=np.float64)
        if rot.shape != (3, 3) or not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9):
            raise ValueError("a solid's rotation must be an orthogonal 3 x 3 matrix")
        tr = np.asarray(self.translation, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(tr)):
            raise ValueError("a solid's translation must be finite")
        object.__setattr__(self, "params", vals)
        object.__setattr__(self, "rotation", rot)
        object.__setattr__(self, "translation", tr)

    def local(self, x: FloatArray) -> FloatArray:
        """World points ``(N, 3)`` in the solid's own coordinates."""
        return (x - self.translation) @ self.rotation

    def evaluate(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Signed distance ``(N,)`` and unit normal ``(N, 3)`` (towards free space) at world
        points ``(N, 3)``."""
        p = self.local(x)
        k, a = self.kind, self.params
        if k == "box":
            d, g = _box(p, 0.5 * np.asarray(a))
        elif k == "sphere":
            d, g = _sphere(p, a[0])
        elif k == "cylinder":
            d, g = _revolved(p, a[0], a[1], a[1])
        elif k == "cone":
            d, g = _revolved(p, a[0], a[1], a[2])
        else:
            d, g = _torus(p, a[0], a[1])
        return d, g @ self.rotation.T

    def distance(self, x: FloatArray) -> FloatArray:
        return self.evaluate(x)[0]

    def edge_clearance(self, x: FloatArray, length: float) -> FloatArray:
        """How far ``(N,)`` a sheet of edges ``length`` long resting on the solid near world
        points ``x`` is kept off it so that its straight edges do not cut the solid's convex
        edges: ``(length / 2) · min(tan(θ / 2), 1) · (1 - e / length)`` for the nearest edge
        at ``e < length`` (along the surface from the closest point) whose faces' normals
        part by ``θ``; 0 on a torus or a sphere."""
        k, a = self.kind, self.params
        if k in ("torus", "sphere") or length <= 0.0:
            return np.zeros(x.shape[0])
        p = self.local(x)
        if k == "box":
            d, g = _box(p, 0.5 * np.asarray(a))
            q = p - d[:, None] * g
            s = np.sort(np.maximum(0.5 * np.asarray(a) - np.abs(q), 0.0), axis=1)
            return _ramp(s[:, 1], 1.0, length)
        h, r1, r2 = (a[0], a[1], a[1]) if k == "cylinder" else a
        d, g = _revolved(p, h, r1, r2)
        q = p - d[:, None] * g
        rho, y = np.sqrt(q[:, 0] ** 2 + q[:, 2] ** 2), q[:, 1]
        slant = math.hypot(h, r1 - r2)
        cos_side = (r1 - r2) / slant               # the side's normal against +y
        out = np.zeros(x.shape[0])
        for rim, r_end, cos_rim in ((0.0, r1, -cos_side), (h, r2, cos_side)):
            if r_end == 0.0:                       # a point: the side against its mirror
                cos_rim = 2.0 * cos_side**2 - 1.0
            e = np.hypot(rho - r_end, y - rim)
            out = np.maximum(out, _ramp(e, _half_tan(cos_rim), length))
        return out

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """World bounding box ``(lo, hi)``."""
        k, a = self.kind, self.params
        if k == "box":
            lo, hi = -0.5 * np.asarray(a), 0.5 * np.asarray(a)
        elif k == "sphere":
            lo, hi = np.full(3, -a[0]), np.full(3, a[0])
        elif k == "torus":
            r = a[0] + a[1]
            lo, hi = np.array([-r, -a[1], -r]), np.array([r, a[1], r])
        else:
            r = max(a[1:]) if k == "cone" else a[1]
            lo, hi = np.array([-r, 0.0, -r]), np.array([r, a[0], r])
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        w = corners @ self.rotation.T + self.translation
        return w.min(axis=0), w.max(axis=0)


def _half_tan(cos: float | FloatArray) -> FloatArray:
    """``min(tan(θ / 2), 1)`` of the angle θ whose cosine is given."""
    c = np.clip(cos, -1.0, 1.0)
    return np.minimum(np.sqrt((1.0 - c) / np.maximum(1.0 + c, _TINY)), 1.0)


def _ramp(e: FloatArray, t: float | FloatArray, length: float) -> FloatArray:
    """``(length / 2) · t · (1 - e / length)`` where ``e < length``, else 0."""
    return 0.5 * length * t * np.clip(1.0 - e / length, 0.0, 1.0)


def solid_from_matrix(kind: str, params: tuple[float, ...], matrix: npt.ArrayLike) -> Solid | None:
    """The :class:`Solid` of primitive ``kind`` placed by the 4 x 4 ``matrix``, or None when
    the placed shape is no longer such a primitive (a sheared box, a sphere scaled unevenly: use
    a :class:`MeshSDF` of its triangles).

    The matrix's columns must be orthogonal (a rotation after scales along the primitive's own
    axes); those scales are folded into the sizes, which a box always allows, a cylinder and a
    cone when x and z scale alike, a sphere and a torus when all three do.
    """
    m = np.asarray(matrix, dtype=np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise ValueError("a placement must be a finite 4 x 4 matrix")
    a = m[:3, :3]
    s = np.linalg.norm(a, axis=0)
    if np.any(s <= 1e-12 * max(float(s.max()), _TINY)):
        raise ValueError("a collider's transform must not scale an axis to zero")
    gram = a.T @ a
    off = gram - np.diag(np.diag(gram))
    if np.any(np.abs(off) > 1e-9 * np.outer(s, s)):
        return None
    same = lambda i, j: abs(s[i] - s[j]) <= 1e-9 * max(s[i], s[j])  # noqa: E731
    p = tuple(float(v) for v in params)
    if kind == "box":
        scaled = tuple(float(v) for v in np.asarray(p) * s)
    elif kind in ("sphere", "torus"):
        if not (same(0, 1) and same(1, 2)):
            return None
        scaled = tuple(v * float(s[0]) for v in p)
    elif kind == "cylinder":
        if not same(0, 2):
            return None
        scaled = (p[0] * float(s[1]), p[1] * float(s[0]))
    elif kind == "cone":
        if not same(0, 2):
            return None
        scaled = (p[0] * float(s[1]), p[1] * float(s[0]), p[2] * float(s[0]))
    else:
        raise ValueError(f"unknown solid {kind!r}; expected one of {', '.join(SOLID_KINDS)}")
    return Solid(kind, scaled, a / s, m[:3, 3].copy())


# ---- closest points on triangles --------------------------------------------------------------

# Voronoi regions of a triangle abc, as returned by closest_on_triangles
FACE, VERT_A, VERT_B, VERT_C, EDGE_AB, EDGE_AC, EDGE_BC = range(7)


def closest_on_triangles(p: FloatArray, a: FloatArray, b: FloatArray, c: FloatArray
                         ) -> tuple[FloatArray, IntArray]:
    """Closest points ``(N, 3)`` on triangles ``(a, b, c)`` (rows) to points ``p`` (rows), and
    the feature each lies on (``FACE``, ``VERT_*``, ``EDGE_*``), by Ericson's Voronoi-region
    test (Real-Time Collision Detection, 5.1.5), vectorised."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    abab, abac, acac = (np.einsum("ij,ij->i", ab, ab), np.einsum("ij,ij->i", ab, ac),
                        np.einsum("ij,ij->i", ac, ac))
    d3, d4 = d1 - abab, d2 - abac          # ab·(p - b), ac·(p - b)
    d5, d6 = d1 - abac, d2 - acac          # ab·(p - c), ac·(p - c)
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    region = np.select(
        [(d1 <= 0.0) & (d2 <= 0.0), (d3 >= 0.0) & (d4 <= d3),
         (vc <= 0.0) & (d1 >= 0.0) & (d3 <= 0.0), (d6 >= 0.0) & (d5 <= d6),
         (vb <= 0.0) & (d2 >= 0.0) & (d6 <= 0.0),
         (va <= 0.0) & ((d4 - d3) >= 0.0) & ((d5 - d6) >= 0.0)],
        [VERT_A, VERT_B, EDGE_AB, VERT_C, EDGE_AC, EDGE_BC], FACE)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        face_v, face_w = vb / denom, vc / denom
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    # the closest point as a + v ab + w ac
    v = np.select([region == FACE, region == VERT_B, region == EDGE_AB, region == EDGE_BC],
                  [face_v, 1.0, t_ab, 1.0 - t_bc], 0.0)
    w = np.select([region == FACE, region == VERT_C, region == EDGE_AC, region == EDGE_BC],
                  [face_w, 1.0, t_ac, t_bc], 0.0)
    v, w = np.nan_to_num(v), np.nan_to_num(w)
    return a + ab * v[:, None] + ac * w[:, None], region.astype(np.int64)


# ---- meshes on a grid -------------------------------------------------------------------------

MAX_NODES = 1 << 20
"""Largest grid of a :class:`MeshSDF` (its arrays take about 30 bytes a node)."""
MAX_TRIANGLES = 500_000
_MAX_PAIRS = 60_000_000          # triangle-cell pairs looked at while building
_MAX_LISTED = 20_000_000         # triangle-cell pairs kept for exact queries
_CHUNK = 100_000                 # pairs evaluated together (bounds the temporaries)
_BAND = 1                        # cells around the surface whose queries are exact
_RAY = (1.0, 0.7548776662466927)  # the vertical rays' infinitesimal shift in (x, z)
_SHIFTS = ((0.3819660112501051, 0.2360679774997897, 0.1458980337503155),
           (0.6180339887498949, 0.4142135623730950, 0.7320508075688772),
           (0.2071067811865476, 0.8660254037844386, 0.5857864376269049))


def _orient(ax: FloatArray, az: FloatArray, bx: FloatArray, bz: FloatArray, qx: FloatArray,
            qz: FloatArray) -> FloatArray:
    return (bx - ax) * (qz - az) - (bz - az) * (qx - ax)


class MeshSDF:
    """The signed distance of a closed triangle mesh, made once on a grid.

    Every cell within ``_BAND`` cells of the surface lists the triangles that can be closest
    to a point in it (those within ``_BAND`` cells plus half the cell's diagonal of its
    centre), so a query there is exact: the closest point over the list, signed by the
    angle-weighted pseudonormal of the feature it lies on.  The nodes hold signed distances
    (exact near the surface, to the closest triangle of the nearest near node further out),
    signed by winding numbers along vertical rays; queries away from the surface interpolate
    them trilinearly.

    Parameters
    ----------
    vertices : ``(V, 3)``.
    faces : ``(F, 3)`` vertex indices of a closed surface that does not cut itself (either
        winding).
    resolution : nodes along the longest side of the mesh's box (8 .. 512).
    max_nodes : limit on the grid's nodes; a coarser grid is used to keep within it.

    Attributes
    ----------
    origin, cell, shape : the grid: node ``(i, j, k)`` is at ``origin + cell (i, j, k)``.
    values : ``shape`` signed distances at the nodes.
    """

    def __init__(self, vertices: npt.ArrayLike, faces: npt.ArrayLike, *, resolution: int = 64,
                 max_nodes: int = MAX_NODES) -> None:
        verts = points3("mesh vertices", vertices)
        tri = np.asarray(faces)
        if tri.ndim != 2 or tri.shape[1] != 3 or tri.shape[0] < 4 or tri.dtype.kind not in "iu":
            raise ValueError(f"a mesh collider needs (F, 3) integer faces with F >= 4, got shape "
                             f"{tri.shape}")
        tri = tri.astype(np.int64)
        if tri.min() < 0 or tri.max() >= verts.shape[0]:
            raise ValueError("mesh faces refer to vertices that do not exist")
        if tri.shape[0] > MAX_TRIANGLES:
            raise ValueError(f"the mesh has {tri.shape[0]:,} triangles, more than the "
                             f"{MAX_TRIANGLES:,} a collider takes (simplify it)")
        if int(resolution) != resolution or not 8 <= int(resolution) <= 512:
            raise ValueError(f"collider resolution must be a whole number in 8..512, got "
                             f"{resolution!r}")
        ext = np.ptp(verts[np.unique(tri)], axis=0)
        size = float(ext.max())
        if size <= 0.0:
            raise ValueError("the mesh has no extent")
        cross = np.cross(verts[tri[:, 1]] - verts[tri[:, 0]], verts[tri[:, 2]] - verts[tri[:, 0]])
        area2 = _norm(cross)
        keep = area2 > 1e-14 * size * size
        tri, cross, area2 = tri[keep], cross[keep], area2[keep]
        volume = float(np.einsum("ij,ij->i", verts[tri[:, 0]], cross).sum()) / 6.0
        if tri.shape[0] < 4 or abs(volume) <= 1e-12 * size**3:
            raise ValueError("the mesh encloses no volume (a collider needs a closed solid)")
        if volume < 0.0:                                     # wound inwards: turn it outwards
            tri, cross = tri[:, ::-1].copy(), -cross
        self.vertices, self.faces = verts, tri
        self.corners = verts[tri]                            # (F, 3, 3)
        self.face_normals = cross / area2[:, None]
        self._pseudonormals()
        self._sharp_edges()
        cell = size / int(resolution)
        pad = _BAND + 2
        lo = verts[np.unique(tri)].min(axis=0)
        while True:
            shape = tuple(int(n) for n in np.ceil(ext / cell - 1e-9).astype(np.int64) + 1 + 2 * pad)
            if math.prod(shape) <= max_nodes:
                break
            cell *= 1.05
        self.cell, self.shape = cell, shape
        # The grid is shifted off the mesh's box by irrational fractions of a cell, so that the
        # vertical rays do not run through vertices of boxes, CSG and other aligned meshes
        # (where rounding, not the tie rule, would decide which faces a ray crosses); should a
        # ray still cross unevenly, the grid is shifted again.
        for shift in _SHIFTS:
            self.origin = lo - (pad - np.asarray(shift)) * cell
            self.lo_box = self.origin
            self.hi_box = self.origin + cell * (np.asarray(shape) - 1)
            wind = self._winding()
            if wind is not None:
                break
        else:
            raise ValueError("the mesh is not a closed surface (a vertical line crosses it "
                             "more often one way than the other); a collider needs a closed solid")
        self._list_cells()
        self.values = np.where(wind > 0, -1.0, 1.0) * self._node_distances()

    # -- set-up ---------------------------------------------------------------------------------

    def _pseudonormals(self) -> None:
        """Angle-weighted vertex normals and edge normals: the sign of a closest point on a
        vertex or an edge is that of the offset along them (Bærentzen & Aanæs 2005)."""
        v, t, fn = self.vertices, self.faces, self.face_normals
        nv = v.shape[0]
        vn = np.zeros((nv, 3))
        for k in range(3):
            e1 = v[t[:, (k + 1) % 3]] - v[t[:, k]]
            e2 = v[t[:, (k + 2) % 3]] - v[t[:, k]]
            cosang = np.einsum("ij,ij->i", e1, e2) / np.maximum(_norm(e1) * _norm(e2), _TINY)
            ang = np.arccos(np.clip(cosang, -1.0, 1.0))
            for c in range(3):
                vn[:, c] += np.bincount(t[:, k], weights=ang * fn[:, c], minlength=nv)
        pairs = np.concatenate([t[:, [0, 1]], t[:, [0, 2]], t[:, [1, 2]]])   # ab, ac, bc
        key = np.sort(pairs, axis=1)
        uniq, inv = np.unique(key[:, 0] * nv + key[:, 1], return_inverse=True)
        en = np.zeros((uniq.size, 3))
        rep = np.tile(fn, (3, 1))
        for c in range(3):
            en[:, c] = np.bincount(inv, weights=rep[:, c], minlength=uniq.size)
        f = t.shape[0]
        edge = en[inv].reshape(3, f, 3)
        pn = np.empty((f, 7, 3))
        pn[:, FACE] = fn
        pn[:, VERT_A], pn[:, VERT_B], pn[:, VERT_C] = vn[t[:, 0]], vn[t[:, 1]], vn[t[:, 2]]
        pn[:, EDGE_AB], pn[:, EDGE_AC], pn[:, EDGE_BC] = edge[0], edge[1], edge[2]
        self.pseudo = pn

    def _index_boxes(self, grow: int, top: IntArray) -> tuple[IntArray, IntArray]:
        """Inclusive index ranges, within ``[0, top]``, of the triangles' boxes grown by
        ``grow`` (node index space: cell ``i`` spans nodes ``i`` and ``i + 1``)."""
        lo, hi = self.corners.min(axis=1), self.corners.max(axis=1)
        a = np.clip(np.floor((lo - self.origin) / self.cell).astype(np.int64) - grow, 0, top)
        b = np.clip(np.ceil((hi - self.origin) / self.cell).astype(np.int64) + grow, 0, top)
        return a, b

    @staticmethod
    def _pairs(a: IntArray, b: IntArray, dims: tuple[int, int, int]
               ) -> Iterator[tuple[IntArray, IntArray]]:
        """Chunks of at most ``_CHUNK`` (triangle, flat index) pairs over the inclusive index
        boxes ``[a, b]`` (``(F, 3)``) of a ``dims`` array; an axis of size 1 is not walked."""
        use = np.array([d > 1 for d in dims])
        span = np.where(use, b - a + 1, 1)
        counts = np.prod(span, axis=1)
        total = int(counts.sum())
        if total > _MAX_PAIRS:
            raise ValueError(f"the mesh is too large or too fine for a collider grid ({total:,} "
                             f"triangle-cell pairs, at most {_MAX_PAIRS:,}); simplify it")
        ends = np.cumsum(counts)
        for p0 in range(0, total, _CHUNK):
            r = np.arange(p0, min(p0 + _CHUNK, total))
            t = np.searchsorted(ends, r, side="right")
            local = r - (ends[t] - counts[t])
            sp = span[t]
            i = np.where(use[0], a[t, 0], 0) + local // (sp[:, 1] * sp[:, 2])
            j = np.where(use[1], a[t, 1], 0) + (local // sp[:, 2]) % sp[:, 1]
            k = np.where(use[2], a[t, 2], 0) + local % sp[:, 2]
            yield t, (i * dims[1] + j) * dims[2] + k

    def _list_cells(self) -> None:
        """For every cell, the triangles that can be closest to a point in it when that point
        is within ``_BAND`` cells of the surface (CSR arrays ``cell_start``, ``cell_tris``)."""
        cells = tuple(n - 1 for n in self.shape)
        a, b = self._index_boxes(_BAND, np.asarray(cells) - 1)
        b = np.maximum(b - 1, a)                 # cell i ends at node i + 1
        reach = (_BAND + 0.5 * math.sqrt(3.0)) * self.cell
        tv = self.corners
        keep_t: list[IntArray] = []
        keep_c: list[IntArray] = []
        listed = 0
        for tris, flat in self._pairs(a, b, cells):
            i, rest = np.divmod(flat, cells[1] * cells[2])
            j, k = np.divmod(rest, cells[2])
            p = self.origin + self.cell * (np.stack([i, j, k], axis=1) + 0.5)
            plane = np.abs(np.einsum("ij,ij->i", p - tv[tris, 0], self.face_normals[tris]))
            near = plane <= reach
            tris, flat, p = tris[near], flat[near], p[near]
            q, _ = closest_on_triangles(p, tv[tris, 0], tv[tris, 1], tv[tris, 2])
            near = np.einsum("ij,ij->i", p - q, p - q) <= reach * reach
            keep_t.append(tris[near])
            keep_c.append(flat[near])
            listed += int(near.sum())
            if listed > _MAX_LISTED:
                raise ValueError(f"the mesh is too large or too fine for a collider grid (more "
                                 f"than {_MAX_LISTED:,} triangle-cell pairs near it); simplify it")
        cell_of = np.concatenate(keep_c) if keep_c else np.zeros(0, dtype=np.int64)
        tri_of = np.concatenate(keep_t) if keep_t else np.zeros(0, dtype=np.int64)
        order = np.argsort(cell_of, kind="stable")
        counts = np.bincount(cell_of, minlength=math.prod(cells))
        self.cell_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self.cell_tris = tri_of[order].astype(np.int32)

    def _cell_index(self, x: FloatArray) -> tuple[IntArray, FloatArray]:
        """The cell ``(N, 3)`` holding each point (clamped to the grid) and the fractions
        inside it."""
        u = (x - self.origin) / self.cell
        top = np.asarray(self.shape) - 2
        i = np.clip(np.floor(u).astype(np.int64), 0, top)
        return i, np.clip(u - i, 0.0, 1.0)

    def _flat_cell(self, i: IntArray) -> IntArray:
        return (i[:, 0] * (self.shape[1] - 1) + i[:, 1]) * (self.shape[2] - 1) + i[:, 2]

    def _listed(self, x: FloatArray, cells: IntArray
                ) -> tuple[FloatArray, FloatArray, FloatArray, IntArray]:
        """Over each point's cell list: the squared distance to the closest triangle, the
        closest point, its pseudonormal (the face normal when it lies inside a face) and that
        triangle (``inf`` and -1 for empty lists)."""
        m = x.shape[0]
        start, stop = self.cell_start[cells], self.cell_start[cells + 1]
        length = stop - start
        d2_best = np.full(m, np.inf)
        q_best = np.zeros((m, 3))
        pn_best = np.zeros((m, 3))
        t_best = np.full(m, -1, dtype=np.int64)
        rows = np.flatnonzero(length)
        if rows.size == 0:
            return d2_best, q_best, pn_best, t_best
        ln = length[rows]
        for s in range(0, rows.size, max(1, _CHUNK // max(int(ln.mean()), 1))):
            r = rows[s:s + max(1, _CHUNK // max(int(ln.mean()), 1))]
            lr = length[r]
            owner = np.repeat(np.arange(r.size), lr)
            first = np.cumsum(lr) - lr
            pos = np.repeat(start[r], lr) + np.arange(int(lr.sum())) - np.repeat(first, lr)
            t = self.cell_tris[pos].astype(np.int64)
            p = x[r][owner]
            tv = self.corners[t]
            q, region = closest_on_triangles(p, tv[:, 0], tv[:, 1], tv[:, 2])
            d2 = np.einsum("ij,ij->i", p - q, p - q)
            low = np.minimum.reduceat(d2, first)
            best = np.flatnonzero(d2 == low[owner])
            _, pick = np.unique(owner[best], return_index=True)
            w = best[pick]
            d2_best[r], q_best[r] = d2[w], q[w]
            pn_best[r], t_best[r] = self.pseudo[t[w], region[w]], t[w]
        return d2_best, q_best, pn_best, t_best

    def _node_distances(self) -> FloatArray:
        """Unsigned distances at the nodes: exact near the surface, to the closest triangle of
        the nearest near node further out (an upper bound)."""
        n = math.prod(self.shape)
        dist = np.full(n, np.inf)
        tri = np.full(n, -1, dtype=np.int64)
        idx = np.arange(n)
        for s in range(0, n, _CHUNK):
            r = idx[s:s + _CHUNK]
            p = self._node_points(r)
            i, _ = self._cell_index(p)
            d2, _, _, t = self._listed(p, self._flat_cell(i))
            dist[r], tri[r] = np.sqrt(d2), t
        found = tri >= 0
        if not np.any(found):
            raise ValueError("the collider grid found no triangle near its nodes")
        if not np.all(found):
            grid = found.reshape(self.shape)
            near = ndimage.distance_transform_edt(~grid, return_distances=False,
                                                  return_indices=True)
            src = np.ravel_multi_index(tuple(near.reshape(3, -1)), self.shape)
            far = np.flatnonzero(~found)
            for s in range(0, far.size, _CHUNK):
                r = far[s:s + _CHUNK]
                p = self._node_points(r)
                t = tri[src[r]]
                tv = self.corners[t]
                q, _ = closest_on_triangles(p, tv[:, 0], tv[:, 1], tv[:, 2])
                dist[r] = _norm(p - q)
        return dist.reshape(self.shape)

    def _node_points(self, flat: IntArray) -> FloatArray:
        ny, nz = self.shape[1], self.shape[2]
        i, rest = np.divmod(flat, ny * nz)
        j, k = np.divmod(rest, nz)
        return self.origin + self.cell * np.stack([i, j, k], axis=1).astype(np.float64)

    def _winding(self) -> npt.NDArray[np.int32] | None:
        """Winding numbers of the nodes: the signed count of the faces crossed by a vertical
        ray from below (entering +1, leaving -1), each ray shifted by an infinitesimal
        ``_RAY`` so that a ray through an edge or a vertex crosses exactly one of the faces
        around it (each edge's test is evaluated with its vertices in index order, so both
        faces of an edge agree bit for bit).  None when some ray crosses the surface more
        often one way than the other."""
        v, t, tv = self.vertices, self.faces, self.corners
        nx, ny, nz = self.shape
        steps = np.zeros((nx * nz, ny + 1), dtype=np.int32)
        total = np.zeros(nx * nz, dtype=np.int64)
        area = _orient(tv[:, 0, 0], tv[:, 0, 2], tv[:, 1, 0], tv[:, 1, 2], tv[:, 2, 0], tv[:, 2, 2])
        a, b = self._index_boxes(1, np.asarray(self.shape) - 1)
        live = np.flatnonzero(area != 0.0)      # faces seen edge-on are missed by every ray
        for tris, col in self._pairs(a[live], b[live], (nx, 1, nz)):
            tris = live[tris]
            ci, ck = np.divmod(col, nz)
            qx = self.origin[0] + self.cell * ci
            qz = self.origin[2] + self.cell * ck
            inside = np.ones(tris.size, dtype=bool)
            for e0, e1, e2 in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
                u, w, o = t[tris, e0], t[tris, e1], t[tris, e2]
                lo_v = np.where(u < w, u, w)
                hi_v = np.where(u < w, w, u)
                lx, lz = v[lo_v, 0], v[lo_v, 2]
                hx, hz = v[hi_v, 0], v[hi_v, 2]
                e = _orient(lx, lz, hx, hz, qx, qz)
                side = np.sign(_orient(lx, lz, hx, hz, v[o, 0], v[o, 2]))
                tie = -(hz - lz) * _RAY[0] + (hx - lx) * _RAY[1]
                inside &= (e * side > 0.0) | ((e == 0.0) & (tie * side > 0.0))
            tris, col, qx, qz = tris[inside], col[inside], qx[inside], qz[inside]
            if tris.size == 0:
                continue
            p0, p1, p2 = tv[tris, 0], tv[tris, 1], tv[tris, 2]
            ar = area[tris]
            la = _orient(p1[:, 0], p1[:, 2], p2[:, 0], p2[:, 2], qx, qz) / ar
            lb = _orient(p2[:, 0], p2[:, 2], p0[:, 0], p0[:, 2], qx, qz) / ar
            y = la * p0[:, 1] + lb * p1[:, 1] + (1.0 - la - lb) * p2[:, 1]
            above = np.clip(np.floor((y - self.origin[1]) / self.cell).astype(np.int64) + 1, 0, ny)
            sign = np.where(ar > 0.0, 1, -1).astype(np.int32)   # a face seen from below: +1
            np.add.at(steps, (col, above), sign)
            np.add.at(total, col, sign)
        if np.any(total != 0):
            return None                     # not closed, or a ray grazed a vertex
        wind = np.cumsum(steps, axis=1)[:, :ny]
        return wind.reshape(nx, nz, ny).transpose(0, 2, 1)

    # -- queries --------------------------------------------------------------------------------

    def _trilinear(self, i: IntArray, f: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Interpolated distance and its gradient in the cells."""
        g = self.values
        c = np.empty((i.shape[0], 2, 2, 2))
        for dx in (0, 1):
            for dy in (0, 1):
                for dz in (0, 1):
                    c[:, dx, dy, dz] = g[i[:, 0] + dx, i[:, 1] + dy, i[:, 2] + dz]
        fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
        cx = c[:, 0] * (1 - fx)[:, None, None] + c[:, 1] * fx[:, None, None]
        cxy = cx[:, 0] * (1 - fy)[:, None] + cx[:, 1] * fy[:, None]
        d = cxy[:, 0] * (1 - fz) + cxy[:, 1] * fz
        gz = cxy[:, 1] - cxy[:, 0]
        gy = (cx[:, 1, 0] - cx[:, 0, 0]) * (1 - fz) + (cx[:, 1, 1] - cx[:, 0, 1]) * fz
        dxs = c[:, 1] - c[:, 0]
        dxy = dxs[:, 0] * (1 - fy)[:, None] + dxs[:, 1] * fy[:, None]
        gx = dxy[:, 0] * (1 - fz) + dxy[:, 1] * fz
        return d, np.stack([gx, gy, gz], axis=1) / self.cell

    def evaluate(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Signed distance ``(N,)`` and unit normal ``(N, 3)`` (towards free space) at
        ``(N, 3)`` points: exact within ``_BAND`` cells of the surface, interpolated further
        out (beyond the grid: its border value plus the distance to the grid)."""
        x = np.asarray(x, dtype=np.float64)
        i, f = self._cell_index(x)
        cells = self._flat_cell(i)
        clamped = np.clip(x, self.lo_box, self.hi_box)
        beyond = _norm(x - clamped)
        listed = (self.cell_start[cells + 1] > self.cell_start[cells]) & (beyond == 0.0)
        d = np.empty(x.shape[0])
        n = np.empty((x.shape[0], 3))
        far = np.flatnonzero(~listed)
        if far.size:
            df, g = self._trilinear(i[far], f[far])
            gn = _norm(g)
            d[far] = df + beyond[far]
            n[far] = np.where((gn > _TINY)[:, None], g / np.where(gn > _TINY, gn, 1.0)[:, None],
                              np.array([0.0, 1.0, 0.0]))
        near = np.flatnonzero(listed)
        if near.size:
            d2, q, pn, t = self._listed(x[near], cells[near])
            off = x[near] - q
            dist = np.sqrt(d2)
            sign = np.where(np.einsum("ij,ij->i", off, pn) < 0.0, -1.0, 1.0)
            pl = _norm(pn)
            fallback = pn / np.where(pl > _TINY, pl, 1.0)[:, None]
            # inside a face the normal is the face's (exact on the surface, where the offset's
            # direction is rounding); off an edge or a vertex it points from there to the point
            on_face = np.all(np.abs(pn - self.face_normals[t]) == 0.0, axis=1)
            ok = ~on_face & (dist > 1e-6 * self.cell)
            n[near] = np.where(ok[:, None],
                               sign[:, None] * off / np.where(ok, dist, 1.0)[:, None], fallback)
            d[near] = sign * dist
        return d, n

    def distance(self, x: FloatArray) -> FloatArray:
        return self.evaluate(x)[0]

    def edge_clearance(self, x: FloatArray, length: float) -> FloatArray:
        """:meth:`Solid.edge_clearance` for the mesh: the convex edges (faces whose normals
        part by more than 5°) of the triangles listed in each point's cell, measured from the
        point's closest surface point (0 away from the surface)."""
        x = np.asarray(x, dtype=np.float64)
        out = np.zeros(x.shape[0])
        if length <= 0.0:
            return out
        i, _ = self._cell_index(x)
        cells = self._flat_cell(i)
        clamped = np.clip(x, self.lo_box, self.hi_box)
        rows = np.flatnonzero((self.cell_start[cells + 1] > self.cell_start[cells])
                              & np.all(clamped == x, axis=1))
        if rows.size == 0:
            return out
        d2, q, _, _ = self._listed(x[rows], cells[rows])
        start, stop = self.cell_start[cells[rows]], self.cell_start[cells[rows] + 1]
        ln = stop - start
        owner = np.repeat(np.arange(rows.size), ln)
        first = np.cumsum(ln) - ln
        pos = np.repeat(start, ln) + np.arange(int(ln.sum())) - np.repeat(first, ln)
        t = self.cell_tris[pos].astype(np.int64)
        best = np.zeros(rows.size)
        sharp = self.edge_sharpness
        for k, (u, w) in enumerate(((0, 1), (1, 2), (2, 0))):
            tt = sharp[t, k]
            on = tt > 0.0
            if not np.any(on):
                continue
            o, tri, tk = owner[on], t[on], tt[on]
            a, b = self.corners[tri, u], self.corners[tri, w]
            ab = b - a
            f = np.clip(np.einsum("ij,ij->i", q[o] - a, ab)
                        / np.maximum(np.einsum("ij,ij->i", ab, ab), _TINY), 0.0, 1.0)
            e = _norm(q[o] - (a + f[:, None] * ab))
            np.maximum.at(best, o, _ramp(e, tk, length))
        out[rows] = best
        return out

    def _sharp_edges(self) -> None:
        """``edge_sharpness`` ``(F, 3)``: ``min(tan(θ / 2), 1)`` of each face's edges ab, bc,
        ca where the two faces meet at a convex angle θ of more than 5° (0 elsewhere)."""
        t, fn, v = self.faces, self.face_normals, self.vertices
        nv = v.shape[0]
        halves = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])   # ab, bc, ca
        key = np.sort(halves, axis=1)
        codes = key[:, 0] * nv + key[:, 1]
        order = np.argsort(codes, kind="stable")
        f = t.shape[0]
        face = np.tile(np.arange(f), 3)
        other = np.full(3 * f, -1, dtype=np.int64)
        same = codes[order[1:]] == codes[order[:-1]]
        pair = np.flatnonzero(same)
        other[order[pair]], other[order[pair + 1]] = face[order[pair + 1]], face[order[pair]]
        out = np.zeros(3 * f)
        ok = np.flatnonzero(other >= 0)
        cos = np.einsum("ij,ij->i", fn[face[ok]], fn[other[ok]])
        third = t[other[ok]].sum(axis=1) - halves[ok].sum(axis=1)   # the other face's far corner
        convex = np.einsum("ij,ij->i", v[third] - v[halves[ok, 0]], fn[face[ok]]) < 0.0
        out[ok] = np.where(convex & (cos < math.cos(math.radians(5.0))), _half_tan(cos), 0.0)
        self.edge_sharpness = out.reshape(3, f).T.copy()


# ---- the first contact along a path ------------------------------------------------------------

_CA_ITERS = 24          # conservative-advancement steps before sampling takes over
_TOUCH = 1e-12          # a distance this small (relative to the coordinates) is contact
_SAMPLES = 8            # sub-intervals searched for the first sign change (at least)
_MAX_SAMPLES = 256
_REFINE_ITERS = 200     # bracket refinement budget (converges in ~10; bisection alone <= 60)
_RTOL = 1e-12           # refined brackets are at most _RTOL * rem wide


def first_hit(dist: Callable[[FloatArray], FloatArray], x0: FloatArray, b: FloatArray,
              c: FloatArray, rem: FloatArray, *, lipschitz: bool, cell: float = 0.0
              ) -> tuple[FloatArray, BoolArray]:
    """The first time the path ``x0 + b τ + c τ²`` (rows) reaches ``dist <= 0`` in
    ``[0, rem]``.

    With ``lipschitz`` (an exact distance, which changes no faster than the point moves), the
    path is advanced conservatively: by ``dist / v_max``, ``v_max`` the largest speed left in
    the step, which can never pass a surface, and by at least ``1e-9 rem``, which is where it
    steps inside when it reaches one.  Otherwise (or when the advancement runs out of steps,
    grazing a surface) the rest of the step is sampled (at least ``_SAMPLES`` sub-intervals;
    with a ``cell``, two per cell travelled, at most ``_MAX_SAMPLES``) for the first sample
    inside, so a feature thinner than a sub-interval can be missed there.  The bracket is
    refined by Illinois regula falsi to ``1e-12 rem``.

    A start within ``1e-12`` (relative to the coordinates) of the surface is a contact at 0.

    Returns
    -------
    tau : ``(M,)`` the last free time of the refined bracket (``rem`` where none was found).
    found : ``(M,)`` bool.
    """
    m = x0.shape[0]
    lo = np.zeros(m)
    d_lo = dist(x0)
    # a point on the surface up to rounding (one resting there) touches it now
    found = d_lo <= _TOUCH * (1.0 + np.abs(x0).max(axis=1))
    done = found | (rem <= 0.0)
    tau = np.where(found, 0.0, rem)
    hi, d_hi = rem.copy(), np.zeros(m)
    bracketed = np.zeros(m, dtype=bool)
    if lipschitz:
        v_end = _norm(b + 2.0 * c * rem[:, None])
        least = 1e-9 * rem
        for _ in range(_CA_ITERS):
            act = np.flatnonzero(~done & ~bracketed)
            if act.size == 0:
                break
            v_lo = _norm(b[act] + 2.0 * c[act] * lo[act, None])
            vmax = np.maximum(np.maximum(v_lo, v_end[act]), _TINY)
            t = np.minimum(lo[act] + np.maximum(d_lo[act] / vmax, least[act]), rem[act])
            g = dist(_path(x0[act], b[act], c[act], t))
            into = ~(g > 0.0)
            hit = act[into]
            hi[hit], d_hi[hit], bracketed[hit] = t[into], g[into], True
            free = act[~into]
            lo[free], d_lo[free] = t[~into], g[~into]
            done[free[t[~into] >= rem[free]]] = True      # the whole step is free
    todo = np.flatnonzero(~done & ~bracketed)
    if todo.size:
        lo_t, hi_t, g_lo, g_hi, hit = _bracket(dist, x0[todo], b[todo], c[todo], lo[todo],
                                               d_lo[todo], rem[todo], cell)
        rows = todo[hit]
        lo[rows], hi[rows], d_lo[rows], d_hi[rows] = lo_t[hit], hi_t[hit], g_lo[hit], g_hi[hit]
        bracketed[rows] = True
    rows = np.flatnonzero(bracketed)
    if rows.size:
        tau[rows] = refine_crossing(lambda x0, b, c, t: dist(_path(x0, b, c, t)), x0[rows],
                                    b[rows], c[rows], rem[rows], lo[rows], hi[rows],
                                    d_lo[rows], d_hi[rows])
        found[rows] = True
    return tau, found


def _path(x0: FloatArray, b: FloatArray, c: FloatArray, t: FloatArray) -> FloatArray:
    return x0 + b * t[:, None] + c * (t * t)[:, None]


def _bracket(dist: Callable[[FloatArray], FloatArray], x0: FloatArray, b: FloatArray,
             c: FloatArray, start: FloatArray, d_start: FloatArray, rem: FloatArray, cell: float
             ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, BoolArray]:
    """The first sampled sub-interval of ``[start, rem]`` whose end is inside."""
    m = x0.shape[0]
    span = rem - start
    if cell > 0.0:
        travel = _norm(b) * span + _norm(c) * (rem * rem - start * start)
        k = np.clip(np.ceil(2.0 * travel / cell), _SAMPLES, _MAX_SAMPLES).astype(np.int64)
    else:
        k = np.full(m, _SAMPLES, dtype=np.int64)
    lo, g_lo = start.copy(), d_start.copy()
    hi, g_hi = rem.copy(), np.zeros(m)
    hit = np.zeros(m, dtype=bool)
    active = np.arange(m)
    for s in range(1, int(k.max()) + 1):
        active = active[k[active] >= s]
        if active.size == 0:
            break
        t = start[active] + span[active] * (s / k[active])
        g = dist(_path(x0[active], b[active], c[active], t))
        inside = ~(g > 0.0)
        now = active[inside]
        hi[now], g_hi[now], hit[now] = t[inside], g[inside], True
        out = ~inside
        lo[active[out]], g_lo[active[out]] = t[out], g[out]
        active = active[out]
    return lo, hi, g_lo, g_hi, hit


PathGap = Callable[[FloatArray, FloatArray, FloatArray, FloatArray], FloatArray]
"""``gap(x0, b, c, t)``: a collider's gap at ``x0 + b t + c t²`` for rows and times."""


def refine_crossing(gap: PathGap, x0: FloatArray, b: FloatArray, c: FloatArray,
                    rem: FloatArray, lo: FloatArray, hi: FloatArray, glo: FloatArray,
                    ghi: FloatArray) -> FloatArray:
    """Shrink brackets ``gap(lo) > 0 >= gap(hi)`` of the paths ``x0 + b t + c t²`` to
    ``_RTOL * rem`` by Illinois regula falsi; returns ``lo`` (the last free time), ``(M,)``.

    Each trial time keeps at least half the tolerance from both ends (so a sequence converging
    on one end closes the bracket from the other side), and every third iteration bisects when
    the last three did not halve the bracket, which bounds the iteration count whatever the
    shape of the gap."""
    lo, hi = lo.copy(), hi.copy()
    flo, fhi = glo.copy(), np.where(np.isfinite(ghi), ghi, 0.0)
    side = np.zeros(lo.size, dtype=np.int8)
    tol = np.maximum(_RTOL * rem, 4.0 * np.finfo(np.float64).eps * np.abs(hi))
    checkpoint = hi - lo
    for it in range(_REFINE_ITERS):
        act = np.flatnonzero(hi - lo > tol)
        if act.size == 0:
            break
        la, ha, fl, fh = lo[act], hi[act], flo[act], fhi[act]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (la * fh - ha * fl) / (fh - fl)
        t = np.where(np.isfinite(t), t, 0.5 * (la + ha))
        if it % 3 == 2:
            slow = (ha - la) > 0.5 * checkpoint[act]
            t = np.where(slow, 0.5 * (la + ha), t)
            checkpoint[act] = ha - la
        margin = 0.5 * tol[act]
        t = np.minimum(np.maximum(t, la + margin), ha - margin)
        g = gap(x0[act], b[act], c[act], t)
        free = g > 0.0
        up, dn = act[free], act[~free]
        lo[up], flo[up] = t[free], g[free]
        fhi[up] = np.where(side[up] == 1, 0.5 * fhi[up], fhi[up])
        side[up] = 1
        hi[dn], fhi[dn] = t[~free], np.where(np.isfinite(g[~free]), g[~free], 0.0)
        flo[dn] = np.where(side[dn] == -1, 0.5 * flo[dn], flo[dn])
        side[dn] = -1
    return lo
