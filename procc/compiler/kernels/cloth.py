"""Evaluate-stage kernel for cloth: a mass–spring grid, implicit (Baraff–Witkin), explicit or XPBD.

Grid convention (matches ``cloth name { grid NX x NY ... }`` in the language): vertex ``(i, j)``
is column ``i`` (``0 .. nx-1``) of row ``j`` (``0 .. ny-1``), at
``origin + spacing · (i · u_axis + j · v_axis)``.  By default ``u_axis = +x`` and
``v_axis = -y``: row 0 is the top edge, rows go down, columns go right, and the cloth hangs in
the x–y plane with its triangle normals (``u × v``) pointing to ``-z``, towards the default
camera.  Arrays over vertices are ``(ny, nx, ...)``; flattened, vertex ``(i, j)`` is
``j · nx + i``.  Pins are ``(i, j)`` pairs, as ``pin [[0, 0], [39, 0]]`` in a ``.proc`` file.

Mesh convention: a cloth may instead have any triangle mesh as its rest shape
(``ClothSpec.mesh_vertices`` ``(V, 3)`` and ``mesh_faces`` ``(F, 3)``, springs from
:func:`mesh_springs`).  It starts at its vertices as given and is treated as a grid of one row
(``nx = V``, ``ny = 1``), so arrays over vertices are ``(1, V, ...)`` and flattened vertex ``k`` is
mesh vertex ``k``; it is pinned by vertex index (``pin_vertices``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import Enum
from typing import Union

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import FloatArray, IntArray, LazyModule, nonneg, positive, unit3, vec3
from procc.compiler.kernels.collide import MeshCollider, SolidCollider, matching, surface_contact
from procc.compiler.kernels.forces import spring_blocks
from procc.compiler.kernels.heightfield import HeightfieldCollider
from procc.compiler.kernels.integrate import solve_spd
from procc.compiler.kernels.neighbours import neighbour_pairs

sp = LazyModule("scipy.sparse")
spla = LazyModule("scipy.sparse.linalg")
csgraph = LazyModule("scipy.sparse.csgraph")
spatial = LazyModule("scipy.spatial")
ndimage = LazyModule("scipy.ndimage")

_TINY = 1e-300
_DIRECT_LIMIT = 20_000  # constraint count up to which the stretch projection uses a direct solve
# A structural strain past this has torn the cloth, not stretched it: with a stretch limit the
# limiter holds springs near it and only a failed collision or solve can get this far (a cloth
# draped over a sphere or a post peaks at 0.2-0.8); without one a strain of 10 is 11 x the rest
# length, past any cloth.
_BLOWN_STRAIN = 2.0
_BLOWN_STRAIN_UNLIMITED = 10.0




# --------------------------------------------------------------------------------------------
# pins
# --------------------------------------------------------------------------------------------

_SIDES = ("top", "bottom", "left", "right")
_CORNER_NAMES = ("top-left", "top-right", "bottom-left", "bottom-right")


def _corner(name: str, nx: int, ny: int) -> tuple[int, int]:
    vert, horiz = name.split("-")
    return (0 if horiz == "left" else nx - 1, 0 if vert == "top" else ny - 1)


def _edge(side: str, nx: int, ny: int) -> list[tuple[int, int]]:
    if side == "top":
        return [(i, 0) for i in range(nx)]
    if side == "bottom":
        return [(i, ny - 1) for i in range(nx)]
    if side == "left":
        return [(0, j) for j in range(ny)]
    return [(nx - 1, j) for j in range(ny)]


def pins_from_names(names: str | Iterable[str], nx: int, ny: int) -> list[tuple[int, int]]:
    """Grid indices ``(i, j)`` named by words such as ``pin corners top``.

    Words: ``top``, ``bottom``, ``left``, ``right`` (whole edges), ``corners`` (the four corners;
    combined with side words, only the corners on those sides: ``corners top`` = the two top
    corners), ``top-left`` ... ``bottom-right`` (one corner), ``center``/``centre``, ``all``.
    Several edge words give the union of the edges.

    Parameters
    ----------
    names : one string of words or a sequence of words.
    nx, ny : grid size in columns and rows.

    Returns
    -------
    pins : sorted list of unique ``(i, j)``.
    """
    _grid_size(nx, ny)
    words = names.split() if isinstance(names, str) else [w for name in names for w in str(name).split()]
    words = [w.lower().replace("_", "-") for w in words]
    valid = set(_SIDES) | set(_CORNER_NAMES) | {"corners", "corner", "center", "centre", "all"}
    bad = [w for w in words if w not in valid]
    if bad or not words:
        raise ValueError(
            f"unknown pin name {bad[0] if bad else ''!r}; expected words from {', '.join(sorted(valid))}"
        )
    sides = [w for w in words if w in _SIDES]
    chosen: set[tuple[int, int]] = set()
    if "corners" in words or "corner" in words:
        for cname in _CORNER_NAMES:
            if not sides or any(s in cname.split("-") for s in sides):
                chosen.add(_corner(cname, nx, ny))
    else:
        for side in sides:
            chosen.update(_edge(side, nx, ny))
    chosen.update(_corner(w, nx, ny) for w in words if w in _CORNER_NAMES)
    if "center" in words or "centre" in words:
        chosen.add((nx // 2, ny // 2))
    if "all" in words:
        chosen.update((i, j) for j in range(ny) for i in range(nx))
    return sorted(chosen, key=lambda p: (p[1], p[0]))


def _grid_size(nx: int, ny: int) -> None:
    if int(nx) != nx or int(ny) != ny or nx < 1 or ny < 1 or nx * ny < 2:
        raise ValueError(f"cloth grid must be at least 2 vertices (nx, ny >= 1), got {nx} x {ny}")


# --------------------------------------------------------------------------------------------
# specification
# --------------------------------------------------------------------------------------------


class ClothIntegrator(str, Enum):
    """Cloth integrators."""

    IMPLICIT = "implicit"
    EXPLICIT = "explicit"
    VERLET = "verlet"
    XPBD = "xpbd"


@dataclass(frozen=True, slots=True)
class SphereObstacle:
    """A sphere the cloth cannot enter (``radius`` plus the spec's collision margin)."""

    center: tuple[float, float, float]
    radius: float
    friction: float = 0.0


@dataclass(frozen=True, slots=True)
class PlaneObstacle:
    """The half-space ``normal · x >= offset`` the cloth stays in."""

    normal: tuple[float, float, float] = (0.0, 1.0, 0.0)
    offset: float = 0.0
    friction: float = 0.0


# Terrains (HeightfieldCollider), placed solids (SolidCollider) and closed meshes
# (MeshCollider) are the particles' colliders: their friction is used; restitution and kill
# are ignored (cloth contact is inelastic).
DistanceObstacle = Union[HeightfieldCollider, SolidCollider, MeshCollider]
Obstacle = Union[SphereObstacle, PlaneObstacle, DistanceObstacle]
_CLEARANCE_CAP = 0.25      # the most a terrain's bumps add to the margin, in structural edges
_SLIDE_ROUNDS = 4          # Gauss–Newton steps of the stretch limit redone after contacts


@dataclass(frozen=True, slots=True, eq=False)
class ClothSpec:
    """A cloth, with resolved numbers.

    Attributes
    ----------
    nx, ny : vertices per row (columns) and per column (rows).
    spacing : rest distance between neighbouring vertices.
    origin : position of vertex ``(0, 0)``, the top-left corner.
    u_axis, v_axis : directions of increasing column and row index (orthogonalised).
    mass : mass of each vertex, scalar or ``(ny, nx)``.
    structural, shear, bend : spring stiffnesses (force per unit length change); springs
        join grid neighbours, diagonal neighbours and vertices two apart.
    damping : damping coefficient along each spring.
    air_drag : linear drag ``-c v`` on every vertex.
    pins : ``(i, j)`` vertices held fixed (see :func:`pins_from_names`).
    gravity : acceleration.
    wind, wind_drag : wind velocity and aerodynamic coefficient: a triangle of area ``A`` and
        unit normal ``n`` gets ``wind_drag · A · ((w - v) · n) n``, a third to each vertex.
    pressure : gas pressure inside a closed mesh at its rest volume ``V0``; at volume ``V``
        it is ``pressure · V0 / V`` (isothermal ideal gas) and pushes each triangle along its
        outward normal with ``p · A``, a third to each vertex (a balloon).  0: none.
    obstacles : spheres, planes, terrains (heightfields), placed solids and closed meshes
        (the signed-distance colliders of :mod:`~procc.compiler.kernels.collide`).
    collision_margin : thickness kept between cloth and obstacles.
    self_collision : thickness kept between vertices of the cloth that no spring joins
        (vertex–vertex proximity, found on the neighbour grid every sub-step), or ``None``
        for no self-collision.  It should be below the rest distance of such vertices (about
        twice the spacing on a grid); ~0.6 of the edge length keeps a vertex from slipping
        through a triangle.
    stretch_limit : largest structural strain allowed (Provot 1995), ``None`` for no limit.
    stretch_iterations : Gauss–Newton iteration cap of the stretch limiter.
    integrator : ``implicit`` | ``explicit`` (symplectic Euler) | ``verlet`` | ``xpbd``.
    dt, duration : frame step and simulated time.
    substeps : sub-steps per ``dt`` (all integrators).
    xpbd_iterations : constraint iterations per sub-step for ``xpbd``.
    cg_rtol, cg_maxiter : tolerance and iteration cap of the conjugate-gradient solve.
    initial_positions : ``(ny, nx, 3)`` starting positions instead of the flat grid (rest
        lengths still come from ``spacing``); for a mesh ``(1, V, 3)`` or ``(V, 3)`` starting
        positions instead of the mesh vertices (rest lengths still come from the mesh).
    max_vertices : limit on ``nx · ny`` (on ``V`` for a mesh).
    mesh_vertices, mesh_faces : ``(V, 3)`` float and ``(F, 3)`` int: a triangle mesh as the rest
        shape instead of the grid (both or neither).  The cloth starts at the vertices as given
        (``origin``, ``u_axis``, ``v_axis`` and ``spacing`` are ignored, ``nx`` and ``ny`` must be
        left at 0 or be ``V`` and 1), keeps the faces and their winding, and gets its springs
        from :func:`mesh_springs`; ``mass`` is then a scalar or ``(V,)``, and every array over
        vertices is ``(1, V, ...)``.  Weld duplicated seam vertices first
        (:func:`dedupe_vertices`), or the cloth comes apart along its seams.
    pin_vertices : flattened vertex indices held fixed (mesh vertex indices for a mesh; ``j · nx
        + i`` on a grid), in addition to ``pins``.  A mesh takes only these: ``pins`` must be
        empty.
    """

    nx: int = 0
    ny: int = 0
    spacing: float = 0.05
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    u_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    v_axis: tuple[float, float, float] = (0.0, -1.0, 0.0)
    mass: float | FloatArray = 0.01
    structural: float = 800.0
    shear: float = 300.0
    bend: float = 50.0
    damping: float = 2.0
    air_drag: float = 0.0
    pins: tuple[tuple[int, int], ...] = ()
    gravity: tuple[float, float, float] = (0.0, -9.81, 0.0)
    wind: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wind_drag: float = 0.0
    pressure: float = 0.0
    obstacles: tuple[Obstacle, ...] = ()
    collision_margin: float = 1e-3
    self_collision: float | None = None
    stretch_limit: float | None = 0.1
    stretch_iterations: int = 20
    integrator: ClothIntegrator | str = ClothIntegrator.IMPLICIT
    dt: float = 1.0 / 60.0
    duration: float = 2.0
    substeps: int = 1
    xpbd_iterations: int = 10
    cg_rtol: float = 1e-6
    cg_maxiter: int | None = None
    initial_positions: FloatArray | None = None
    max_vertices: int = 1_000_000
    mesh_vertices: FloatArray | None = None
    mesh_faces: IntArray | None = None
    pin_vertices: tuple[int, ...] = ()


@dataclass(frozen=True, slots=True, eq=False)
class ClothResult:
    """Final state of a cloth simulation.

    Attributes
    ----------
    positions, velocities, normals : ``(ny, nx, 3)``, ``(1, V, 3)`` for a mesh (normals are
        unit, area-weighted).
    faces : ``(2 (nx-1)(ny-1), 3)`` int32 triangles over flattened vertices, wound so that
        their normals follow ``u × v``; for a mesh, its ``(F, 3)`` faces as given.
    max_stretch : ``(steps,)`` largest structural strain after each step.
    cg_iterations : ``(steps,)`` CG iterations per step (0 for other integrators).
    time : simulated time.
    """

    positions: FloatArray
    velocities: FloatArray
    normals: FloatArray
    faces: npt.NDArray[np.int32]
    max_stretch: FloatArray
    cg_iterations: IntArray
    time: float


# --------------------------------------------------------------------------------------------
# topology
# --------------------------------------------------------------------------------------------


def grid_faces(nx: int, ny: int) -> npt.NDArray[np.int32]:
    """Triangles of the grid: ``(2 (nx-1)(ny-1), 3)`` int32, two per quad, consistent winding."""
    j, i = np.meshgrid(np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
    v00 = (j * nx + i).reshape(-1)
    v01, v10 = v00 + 1, v00 + nx
    first = np.stack([v00, v01, v10], axis=1)
    second = np.stack([v01, v10 + 1, v10], axis=1)
    return np.stack([first, second], axis=1).reshape(-1, 3).astype(np.int32)


@dataclass(frozen=True, slots=True, eq=False)
class SpringSet:
    """The springs of a grid or mesh, grouped into matchings (no two springs of a group share a vertex).

    Attributes
    ----------
    pairs : ``(S, 2)`` int64 flattened vertex indices.
    rest, stiffness : ``(S,)``.
    structural : ``(S,)`` bool, structural springs (for stretch diagnostics and limiting).
    groups : index arrays into the springs, each a matching.
    """

    pairs: IntArray
    rest: FloatArray
    stiffness: FloatArray
    structural: npt.NDArray[np.bool_]
    groups: tuple[IntArray, ...]


def _links(
    nx: int, ny: int, di: int, dj: int, colour: Callable[[IntArray, IntArray], IntArray]
) -> tuple[IntArray, IntArray]:
    """Springs from ``(i, j)`` to ``(i + di, j + dj)`` and a 2-colouring of them."""
    i0, i1 = max(0, -di), nx - max(0, di)
    j0, j1 = 0, ny - dj
    if i1 <= i0 or j1 <= j0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
    j, i = np.meshgrid(np.arange(j0, j1), np.arange(i0, i1), indexing="ij")
    a = (j * nx + i).reshape(-1)
    b = ((j + dj) * nx + (i + di)).reshape(-1)
    return np.stack([a, b], axis=1).astype(np.int64), colour(i.reshape(-1), j.reshape(-1))


def grid_springs(nx: int, ny: int, spacing: float, structural: float, shear: float, bend: float) -> SpringSet:
    """Structural, shear and bend springs of an ``nx × ny`` grid (springs of zero stiffness are omitted)."""
    kinds = [
        (1, 0, structural, 1.0, lambda i, j: i % 2, True),
        (0, 1, structural, 1.0, lambda i, j: j % 2, True),
        (1, 1, shear, math.sqrt(2.0), lambda i, j: j % 2, False),
        (-1, 1, shear, math.sqrt(2.0), lambda i, j: j % 2, False),
        (2, 0, bend, 2.0, lambda i, j: (i // 2) % 2, False),
        (0, 2, bend, 2.0, lambda i, j: (j // 2) % 2, False),
    ]
    pairs: list[IntArray] = []
    rest: list[FloatArray] = []
    stiff: list[FloatArray] = []
    struct: list[npt.NDArray[np.bool_]] = []
    groups: list[IntArray] = []
    offset = 0
    for di, dj, k, length, colour, is_struct in kinds:
        if k <= 0.0:
            continue
        p, c = _links(nx, ny, di, dj, colour)
        pairs.append(p)
        rest.append(np.full(len(p), spacing * length))
        stiff.append(np.full(len(p), float(k)))
        struct.append(np.full(len(p), is_struct))
        groups.extend(offset + np.flatnonzero(c == g) for g in (0, 1))
        offset += len(p)
    if not pairs:
        empty = np.zeros(0)
        return SpringSet(np.zeros((0, 2), dtype=np.int64), empty, empty, np.zeros(0, bool), ())
    return SpringSet(
        np.concatenate(pairs),
        np.concatenate(rest),
        np.concatenate(stiff),
        np.concatenate(struct),
        tuple(g for g in groups if g.size),
    )


# --------------------------------------------------------------------------------------------
# mesh topology
# --------------------------------------------------------------------------------------------


def _mesh_arrays(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, max_vertices: int | None = None
) -> tuple[FloatArray, IntArray]:
    """Validated ``(V, 3)`` float64 vertices and ``(F, 3)`` int64 faces of a triangle mesh."""
    verts = np.asarray(vertices, dtype=np.float64)
    if verts.ndim != 2 or verts.shape[1] != 3:
        raise ValueError(f"cloth mesh vertices must be a (V, 3) array, got shape {verts.shape}")
    nv = verts.shape[0]
    if nv < 3:
        raise ValueError(f"a cloth mesh needs at least 3 vertices, got {nv}")
    if max_vertices is not None and nv > max_vertices:
        raise ValueError(f"cloth mesh has {nv} vertices, more than max_vertices={max_vertices}")
    if not np.all(np.isfinite(verts)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(verts), axis=1))[0])
        raise ValueError(f"cloth mesh vertex {bad} is not finite: {verts[bad].tolist()}")
    raw = np.asarray(faces)
    if raw.ndim != 2 or raw.shape[1] != 3 or raw.shape[0] < 1:
        raise ValueError(
            f"cloth mesh faces must be a non-empty (F, 3) array of vertex indices, got shape {raw.shape}"
        )
    if raw.dtype.kind not in "iu":
        as_float = np.asarray(raw, dtype=np.float64) if raw.dtype.kind == "f" else None
        if as_float is None or not np.all(np.isfinite(as_float)) or np.any(as_float != np.round(as_float)):
            raise ValueError("cloth mesh faces must hold integer vertex indices")
        raw = as_float
    tri = raw.astype(np.int64)
    out = np.flatnonzero(np.any((tri < 0) | (tri >= nv), axis=1))
    if out.size:
        f = int(out[0])
        raise ValueError(f"cloth mesh face {f} {tri[f].tolist()} refers to a vertex outside 0..{nv - 1}")
    degenerate = np.flatnonzero((tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2]) | (tri[:, 2] == tri[:, 0]))
    if degenerate.size:
        f = int(degenerate[0])
        raise ValueError(f"cloth mesh face {f} {tri[f].tolist()} repeats a vertex (a degenerate triangle)")
    return verts, tri


def _matchings(pairs: IntArray, n: int) -> list[IntArray]:
    """Split springs ``(S, 2)`` over ``n`` vertices into matchings (sorted index arrays).

    Each matching is grown to a maximal one in parallel rounds: a spring joins when it has the
    lowest rank among the candidate springs at both of its ends (the lowest-ranked candidate
    always does, so every round makes progress), then springs touching a taken vertex drop out.
    Ranks follow a Weyl sequence of the spring index, so neighbouring springs get unrelated ranks
    and a round takes many.  Every spring left over is next to a spring of each earlier
    matching, so there are at most ``2 Δ - 1`` matchings (``Δ``: the largest vertex degree).
    """
    s = pairs.shape[0]
    if s == 0:
        return []
    weyl = np.arange(s, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15)  # wraps mod 2⁶⁴
    rank = np.empty(s, dtype=np.int64)
    rank[np.argsort(weyl, kind="stable")] = np.arange(s)
    remaining = np.arange(s)
    groups: list[IntArray] = []
    while remaining.size:
        taken = np.zeros(n, dtype=bool)
        chosen: list[IntArray] = []
        cand = remaining
        cand = cand[np.argsort(rank[cand])]
        while cand.size:
            win = matching(pairs[cand], n)     # lowest rank at both of its ends
            chosen.append(cand[win])
            taken[pairs[cand[win], 0]] = True
            taken[pairs[cand[win], 1]] = True
            cand = cand[~win]
            cand = cand[~(taken[pairs[cand, 0]] | taken[pairs[cand, 1]])]
        group = np.sort(np.concatenate(chosen))
        groups.append(group)
        left = np.ones(s, dtype=bool)
        left[group] = False
        remaining = remaining[left[remaining]]
    return groups


def mesh_edges(faces: npt.ArrayLike) -> tuple[IntArray, IntArray, IntArray]:
    """The unique edges of a triangle mesh.

    Returns
    -------
    edges : ``(E, 2)`` int64 vertex pairs ``(lo, hi)``, in increasing order.
    uses : ``(E,)`` how many triangles have each edge (1: boundary, 2: interior).
    half : ``(3F,)`` the edge of each half-edge ``[f0→f1, f1→f2, f2→f0]`` of every face,
        all faces' first half-edges first.
    """
    tri = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    halves = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    halves.sort(axis=1)
    nv = int(tri.max()) + 1 if tri.size else 1
    codes, half, uses = np.unique(halves[:, 0] * nv + halves[:, 1], return_inverse=True,
                                  return_counts=True)
    return np.stack([codes // nv, codes % nv], axis=1), uses, half.reshape(-1)


def mesh_springs(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, structural: float, shear: float, bend: float
) -> SpringSet:
    """Structural and bend springs of a triangle mesh (springs of zero stiffness are omitted).

    * Structural: one spring on every unique edge, rest length its length in the given mesh,
      stiffness ``structural`` (flagged ``structural``, so the stretch limiter holds them).  The
      edges of a triangle fix its shape, so they resist in-plane shear as well as stretch.
    * Bend: Provot's flexion springs: for every edge shared by exactly two triangles, a spring
      between the two vertices opposite it, rest length their distance in the given mesh,
      stiffness ``bend``.  Boundary edges (one triangle) and non-manifold edges (three or
      more) get none; a pair that is already an edge, or already has a bend spring from another
      edge, gets no second spring.
    * ``shear`` is unused for a mesh: shear springs are the diagonals of quads (as on the
      grid, or Blender's cloth, whose shear springs exist only on quad faces), and a triangle
      mesh has no quads; its structural edges already resist shear.

    Parameters
    ----------
    vertices : ``(V, 3)`` rest positions.
    faces : ``(F, 3)`` vertex indices of the triangles.
    structural, shear, bend : stiffnesses (force per unit length change), ``>= 0``.

    Returns
    -------
    springs : structural springs first (edges in increasing ``(min, max)`` vertex order), then
        bend springs, grouped into matchings (structural and bend springs in separate groups).
    """
    for name, value in (("structural", structural), ("shear", shear), ("bend", bend)):
        nonneg(name, value)
    verts, tri = _mesh_arrays(vertices, faces)
    nv = verts.shape[0]
    opposite = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    edges, counts, inverse = mesh_edges(tri)
    codes = edges[:, 0] * nv + edges[:, 1]
    edge_len = np.linalg.norm(verts[edges[:, 1]] - verts[edges[:, 0]], axis=1)
    if np.any(edge_len <= 0.0):
        a, b = edges[int(np.flatnonzero(edge_len <= 0.0)[0])].tolist()
        raise ValueError(
            f"cloth mesh edge between vertices {a} and {b} has zero length (coincident vertices); "
            "weld them first (dedupe_vertices)"
        )
    by_edge = opposite[np.argsort(inverse.reshape(-1), kind="stable")]
    starts = np.cumsum(counts) - counts
    inner = starts[counts == 2]
    c, d = by_edge[inner], by_edge[inner + 1]
    flex_codes = np.unique(np.minimum(c, d) * nv + np.maximum(c, d))
    flex_codes = flex_codes[(flex_codes // nv != flex_codes % nv) & ~np.isin(flex_codes, codes)]
    flex = np.stack([flex_codes // nv, flex_codes % nv], axis=1)
    flex_len = np.linalg.norm(verts[flex[:, 1]] - verts[flex[:, 0]], axis=1)
    kinds = [(edges, edge_len, float(structural), True), (flex, flex_len, float(bend), False)]
    pairs: list[IntArray] = []
    rest: list[FloatArray] = []
    stiff: list[FloatArray] = []
    struct: list[npt.NDArray[np.bool_]] = []
    groups: list[IntArray] = []
    offset = 0
    for p, length, k, is_struct in kinds:
        if k <= 0.0 or p.shape[0] == 0:
            continue
        pairs.append(p.astype(np.int64))
        rest.append(length)
        stiff.append(np.full(p.shape[0], k))
        struct.append(np.full(p.shape[0], is_struct))
        groups.extend(offset + g for g in _matchings(p, nv))
        offset += p.shape[0]
    if not pairs:
        empty = np.zeros(0)
        return SpringSet(np.zeros((0, 2), dtype=np.int64), empty, empty, np.zeros(0, bool), ())
    return SpringSet(
        np.concatenate(pairs), np.concatenate(rest), np.concatenate(stiff), np.concatenate(struct), tuple(groups)
    )


def dedupe_vertices(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, tol: float = 1e-9, *, max_pairs: int = 10_000_000
) -> tuple[FloatArray, IntArray]:
    """Weld coincident vertices of a triangle mesh (split seams of primitives or CSG output).

    Vertices closer than ``tol`` are merged, transitively (a chain of vertices each within
    ``tol`` of the next becomes one vertex, so ``tol`` should be far below the edge lengths).
    Each merged vertex keeps the position of its lowest-indexed member; vertices keep their
    relative order; faces that collapse (two corners welded) are dropped, the others keep
    their winding.  Unreferenced vertices are kept.

    Parameters
    ----------
    vertices : ``(V, 3)`` positions.
    faces : ``(F, 3)`` vertex indices.
    tol : largest distance (absolute) between vertices that are merged, ``>= 0``.
    max_pairs : limit on the number of vertex pairs within ``tol`` (counted before they are
        listed).

    Returns
    -------
    vertices : ``(V', 3)`` welded positions.
    faces : ``(F', 3)`` int64 faces over them.
    """
    verts = np.asarray(vertices, dtype=np.float64)
    if verts.ndim != 2 or verts.shape[1] != 3 or not np.all(np.isfinite(verts)):
        raise ValueError(f"mesh vertices must be a finite (V, 3) array, got shape {verts.shape}")
    nv = verts.shape[0]
    tri = np.asarray(faces)
    if tri.size == 0:
        tri = tri.reshape(0, 3)
    if tri.ndim != 2 or tri.shape[1] != 3 or (tri.size and tri.dtype.kind not in "iu"):
        raise ValueError(f"mesh faces must be an (F, 3) integer array, got shape {tri.shape}")
    tri = tri.astype(np.int64)
    if tri.size and (tri.min() < 0 or tri.max() >= nv):
        raise ValueError(f"mesh faces refer to vertices outside 0..{nv - 1}")
    nonneg("weld tolerance", tol)
    if nv == 0:
        return verts.copy(), tri
    tree = spatial.cKDTree(verts)
    n_pairs = (int(tree.count_neighbors(tree, float(tol))) - nv) // 2
    if n_pairs > max_pairs:
        raise ValueError(
            f"welding with tolerance {tol:g} would pair {n_pairs} vertices, more than "
            f"max_pairs={max_pairs}; use a smaller tolerance"
        )
    close = tree.query_pairs(float(tol), output_type="ndarray").astype(np.int64).reshape(-1, 2)
    graph = sp.coo_matrix((np.ones(close.shape[0]), (close[:, 0], close[:, 1])), shape=(nv, nv))
    n_comp, label = csgraph.connected_components(graph, directed=False)
    first = np.full(n_comp, nv, dtype=np.int64)
    np.minimum.at(first, label, np.arange(nv))
    order = np.argsort(first)
    new_index = np.empty(n_comp, dtype=np.int64)
    new_index[order] = np.arange(n_comp)
    welded = new_index[label][tri]
    keep = (welded[:, 0] != welded[:, 1]) & (welded[:, 1] != welded[:, 2]) & (welded[:, 2] != welded[:, 0])
    return verts[first[order]].copy(), welded[keep]


def disc_mesh(radius: float, rings: int) -> tuple[FloatArray, IntArray]:
    """A round sheet of nearly equilateral triangles in the x–z plane, normals along +y.

    Ring ``k`` (``k = 1 .. rings``) has ``6 k`` vertices at radius ``radius · k / rings``
    around a centre vertex, so there are ``1 + 3 rings (rings + 1)`` vertices and
    ``6 rings²`` triangles (a loop over rings, each vectorised).

    Returns
    -------
    vertices : ``(V, 3)``, vertex 0 at the centre.
    faces : ``(6 rings², 3)`` int64.
    """
    positive("disc radius", radius)
    if int(rings) != rings or not 1 <= rings <= 1000:
        raise ValueError(f"disc rings must be a whole number in 1..1000, got {rings!r}")
    n = int(rings)
    verts = [np.zeros((1, 3))]
    faces = []
    start = 1                                   # index of the first vertex of ring k
    for k in range(1, n + 1):
        theta = 2.0 * np.pi * np.arange(6 * k) / (6 * k)
        r = radius * k / n
        verts.append(np.stack([r * np.cos(theta), np.zeros(6 * k), r * np.sin(theta)], axis=1))
        inner0 = start - 6 * (k - 1) if k > 1 else 0
        outer = np.arange(6 * k)
        sector, j = outer // k, outer % k
        inner = sector * (k - 1) + j            # the inner vertex below outer j of each sector
        ring = max(6 * (k - 1), 1)              # the inner ring (the centre alone for k = 1)

        def inner_of(q: IntArray) -> IntArray:
            return inner0 + q % ring
        a = inner_of(inner)
        faces.append(np.stack([a, start + outer, start + (outer + 1) % (6 * k)], axis=1))
        if k > 1:
            inward = outer[j < k - 1]
            q = sector[j < k - 1] * (k - 1) + j[j < k - 1]
            faces.append(np.stack([inner_of(q), start + (inward + 1) % (6 * k), inner_of(q + 1)],
                                  axis=1))
        start += 6 * k
    v = np.concatenate(verts)
    f = np.concatenate(faces).astype(np.int64)
    d1, d2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    flip = np.cross(d1, d2)[:, 1] < 0
    f[flip] = f[flip][:, ::-1]
    return v, f


def vertex_areas(vertices: npt.ArrayLike, faces: npt.ArrayLike) -> FloatArray:
    """Lumped area of each vertex, ``(V,)``: a third of the area of every triangle it is a corner of.

    ``density · vertex_areas(v, f)`` is the per-vertex ``mass`` of a cloth of uniform areal
    density.  The areas sum to the mesh's area.
    """
    verts, tri = _mesh_arrays(vertices, faces)
    cross = np.cross(verts[tri[:, 1]] - verts[tri[:, 0]], verts[tri[:, 2]] - verts[tri[:, 0]])
    third = np.linalg.norm(cross, axis=1) / 6.0
    return np.bincount(tri.reshape(-1), weights=np.repeat(third, 3), minlength=verts.shape[0])


# --------------------------------------------------------------------------------------------
# the cloth model: precomputed topology, sparsity pattern, forces
# --------------------------------------------------------------------------------------------


class ClothModel:
    """Everything about a cloth that does not change during a simulation.

    Holds the springs, the inverse masses with pinned vertices at zero, and the block
    sparsity pattern (BSR, 3×3 blocks over free vertices only: pinned degrees of freedom are
    eliminated) of the implicit system, so each step only fills block values.

    Parameters
    ----------
    spec : the cloth.
    """

    def __init__(self, spec: ClothSpec) -> None:
        self.spec = spec
        mesh = _validate(spec)
        self.mesh_vertices: FloatArray | None = None
        if mesh is None:
            nx, ny = int(spec.nx), int(spec.ny)
            self.springs = grid_springs(nx, ny, spec.spacing, spec.structural, spec.shear, spec.bend)
            self.faces = grid_faces(nx, ny)
        else:
            verts, tri = mesh
            nx, ny = verts.shape[0], 1
            self.mesh_vertices = verts
            self.springs = mesh_springs(verts, tri, spec.structural, spec.shear, spec.bend)
            self.faces = tri.astype(np.int32)
        self.nx, self.ny, self.n = nx, ny, nx * ny
        self.damping = np.full(self.springs.rest.size, float(spec.damping))
        self.mass = np.broadcast_to(np.asarray(spec.mass, dtype=np.float64), (ny, nx)).reshape(-1).copy()
        pinned = np.zeros(self.n, dtype=bool)
        for i, j in spec.pins:
            pinned[int(j) * nx + int(i)] = True
        if spec.pin_vertices:
            pinned[np.asarray(spec.pin_vertices, dtype=np.int64)] = True
        self.pinned = pinned
        self.free = np.flatnonzero(~pinned)
        self.inv_mass = np.where(pinned, 0.0, 1.0 / self.mass)
        self._bump_maps: dict[int, tuple[FloatArray, float, float]] = {}
        rest = self.springs.rest[self.springs.structural]
        self.edge_length = float(rest.max()) if rest.size else 0.0
        pr = np.sort(self.springs.pairs, axis=1)
        self._spring_keys = np.unique(pr[:, 0] * self.n + pr[:, 1])
        self.rest_volume = 0.0
        if spec.pressure != 0.0:
            if mesh is None or np.any(mesh_edges(self.faces)[1] != 2):
                raise ValueError("pressure needs a closed shape (every edge shared by two "
                                 "triangles), such as a sphere")
            self.rest_volume = self.volume(self.rest_positions())
            if abs(self.rest_volume) <= _TINY:
                raise ValueError("pressure needs a shape that encloses a volume")
        self._build_pattern()

    def volume(self, x: FloatArray) -> float:
        """Signed volume enclosed by the faces (positive for outward winding)."""
        t = self.faces
        return float(np.einsum("ij,ij->i", x[t[:, 0]], np.cross(x[t[:, 1]], x[t[:, 2]])).sum()) / 6.0

    def _pressure(self, x: FloatArray) -> FloatArray:
        """Gas pressure forces ``(N, 3)`` (see :class:`ClothSpec`)."""
        t = self.faces
        vol = self.volume(x)
        if vol * self.rest_volume <= 0.0:
            raise ValueError("a pressurised shape turned inside out; lower the pressure or dt")
        p = self.spec.pressure * self.rest_volume / vol
        area_normal = 0.5 * np.cross(x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]])
        if self.rest_volume < 0.0:
            area_normal = -area_normal
        per_vertex = np.repeat((p / 3.0) * area_normal, 3, axis=0)
        return self._scatter(t.reshape(-1).astype(np.int64), per_vertex)

    # -- geometry ----------------------------------------------------------------------------

    def rest_positions(self) -> FloatArray:
        """``(N, 3)`` starting positions: the flat grid, the mesh or the spec's initial positions."""
        spec = self.spec
        if spec.initial_positions is not None:
            return np.asarray(spec.initial_positions, dtype=np.float64).reshape(self.n, 3).copy()
        if self.mesh_vertices is not None:
            return self.mesh_vertices.copy()
        u = unit3("u_axis", spec.u_axis)
        v = vec3("v_axis", spec.v_axis)
        v = v - (v @ u) * u
        v = v / max(float(np.linalg.norm(v)), _TINY)
        j, i = np.meshgrid(np.arange(self.ny), np.arange(self.nx), indexing="ij")
        grid = spec.spacing * (i.reshape(-1, 1) * u + j.reshape(-1, 1) * v)
        return np.asarray(spec.origin, dtype=np.float64) + grid

    def spring_geometry(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Unit directions ``(S, 3)`` and lengths ``(S,)`` of the springs."""
        d = x[self.springs.pairs[:, 1]] - x[self.springs.pairs[:, 0]]
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        return d / np.where(length > _TINY, length, 1.0)[:, None], length

    def max_strain(self, x: FloatArray) -> float:
        """Largest structural strain ``l / L - 1`` (0 if there are no structural springs)."""
        s = self.springs
        if not np.any(s.structural):
            return 0.0
        pairs = s.pairs[s.structural]
        length = np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1)
        return float(np.max(length / s.rest[s.structural] - 1.0))

    # -- forces ------------------------------------------------------------------------------

    def _scatter(self, rows: IntArray, values: FloatArray) -> FloatArray:
        out = np.empty((self.n, 3))
        for c in range(3):
            out[:, c] = np.bincount(rows, weights=values[:, c], minlength=self.n)
        return out

    def forces(self, x: FloatArray, v: FloatArray) -> FloatArray:
        """Total forces ``(N, 3)``: springs, gravity, air drag and wind."""
        spec = self.spec
        f = self.mass[:, None] * np.asarray(spec.gravity, dtype=np.float64) - spec.air_drag * v
        s = self.springs
        if s.pairs.shape[0]:
            unit, length = self.spring_geometry(x)
            rel = v[s.pairs[:, 1]] - v[s.pairs[:, 0]]
            mag = s.stiffness * (length - s.rest) + self.damping * np.einsum("ij,ij->i", rel, unit)
            fs = mag[:, None] * unit
            f += self._scatter(np.concatenate([s.pairs[:, 0], s.pairs[:, 1]]), np.concatenate([fs, -fs]))
        if spec.wind_drag > 0.0 and self.faces.shape[0]:
            f += self._wind(x, v)
        if spec.pressure != 0.0:
            f += self._pressure(x)
        return f

    def _wind(self, x: FloatArray, v: FloatArray) -> FloatArray:
        tri = self.faces
        cross = np.cross(x[tri[:, 1]] - x[tri[:, 0]], x[tri[:, 2]] - x[tri[:, 0]])
        area2 = np.linalg.norm(cross, axis=1)
        normal = cross / np.where(area2 > _TINY, area2, 1.0)[:, None]
        rel = np.asarray(self.spec.wind, dtype=np.float64) - v[tri].mean(axis=1)
        push = self.spec.wind_drag * 0.5 * area2 * np.einsum("ij,ij->i", rel, normal)
        per_vertex = np.repeat((push / 3.0)[:, None] * normal, 3, axis=0)
        return self._scatter(tri.reshape(-1).astype(np.int64), per_vertex)

    def accelerations(self, x: FloatArray, v: FloatArray) -> FloatArray:
        """``(N, 3)`` accelerations (zero at pinned vertices)."""
        return self.forces(x, v) * self.inv_mass[:, None]

    # -- implicit system ---------------------------------------------------------------------

    def _build_pattern(self) -> None:
        """Block sparsity of ``M - h dF/dv - h² dF/dx`` over the free vertices."""
        index = np.full(self.n, -1, dtype=np.int64)
        index[self.free] = np.arange(self.free.size)
        self.index = index
        a, b = index[self.springs.pairs[:, 0]], index[self.springs.pairs[:, 1]]
        both = np.flatnonzero((a >= 0) & (b >= 0))
        nf = self.free.size
        rows = np.concatenate([np.arange(nf), a[both], b[both]])
        cols = np.concatenate([np.arange(nf), b[both], a[both]])
        order = np.lexsort((cols, rows))
        slot = np.empty_like(order)
        slot[order] = np.arange(order.size)
        self._indices = cols[order].astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=nf))]).astype(np.int32)
        self._diag_slot = slot[:nf]
        self._ab_slot, self._ba_slot = slot[nf : nf + both.size], slot[nf + both.size :]
        self._coupled = both
        # incidence of springs on the diagonal blocks of their free end points
        ends = np.concatenate([a, b])
        spring_of = np.concatenate([np.arange(a.size), np.arange(a.size)])
        keep = ends >= 0
        self._incidence = sp.csr_matrix(
            (np.ones(int(keep.sum())), (ends[keep], spring_of[keep])), shape=(nf, a.size)
        )

    def implicit_system(
        self, x: FloatArray, v: FloatArray, h: float
    ) -> tuple[sp.bsr_matrix, FloatArray, FloatArray]:
        """Baraff–Witkin system over the free vertices.

        Returns
        -------
        a : ``(3 Nf, 3 Nf)`` BSR matrix ``M - h dF/dv - h² dF/dx``.
        b : ``(3 Nf,)`` right-hand side ``h (F + h dF/dx v)``.
        diag : ``(Nf, 3, 3)`` diagonal blocks of ``a`` (for a block-Jacobi preconditioner).
        """
        s = self.springs
        nf = self.free.size
        force = self.forces(x, v)
        diag_scalar = self.mass[self.free] + h * self.spec.air_drag
        diag = diag_scalar[:, None, None] * np.eye(3)[None]
        kx_v = np.zeros((self.n, 3))
        data = np.empty((self._indices.size, 3, 3))
        if s.pairs.shape[0]:
            kx, kv = spring_blocks(*self.spring_geometry(x), s.stiffness, s.rest, self.damping)
            block = h * kv + (h * h) * kx
            diag += (self._incidence @ block.reshape(-1, 9)).reshape(nf, 3, 3)
            data[self._ab_slot] = -block[self._coupled]
            data[self._ba_slot] = -block[self._coupled]
            i, j = s.pairs[:, 0], s.pairs[:, 1]
            # (dF/dx v)_i = K (v_j - v_i), (dF/dx v)_j = -K (v_j - v_i)
            kdv = np.einsum("sab,sb->sa", kx, v[j] - v[i])
            kx_v = self._scatter(np.concatenate([i, j]), np.concatenate([kdv, -kdv]))
        data[self._diag_slot] = diag
        a = sp.bsr_matrix((data, self._indices, self._indptr), shape=(3 * nf, 3 * nf))
        rhs = h * (force[self.free] + h * kx_v[self.free])
        return a, rhs.reshape(-1), diag

    def solve(
        self, a: sp.bsr_matrix, b: FloatArray, diag: FloatArray, x0: FloatArray | None
    ) -> tuple[FloatArray, int]:
        """Block-Jacobi-preconditioned CG (direct fallback); returns the solution and iterations."""
        nf = diag.shape[0]
        inv = np.linalg.inv(diag)
        precond = sp.bsr_matrix(
            (inv, np.arange(nf, dtype=np.int32), np.arange(nf + 1, dtype=np.int32)), shape=(3 * nf, 3 * nf)
        )
        sol, info = solve_spd(
            a, b, x0=x0, rtol=self.spec.cg_rtol, maxiter=self.spec.cg_maxiter, preconditioner=precond
        )
        return sol, info.iterations

    # -- constraints -------------------------------------------------------------------------

    def limit_stretch(self, x: FloatArray, slide: tuple[IntArray, FloatArray] | None = None,
                      iterations: int | None = None) -> FloatArray:
        """Stretch limiting: no structural spring may end longer than ``(1 + limit) L`` (Provot 1995).

        Provot's iterative correction is done as a fast projection (Goldenthal et al. 2007):
        the mass-weighted closest positions with every spring at most ``(1 + limit) L``, by
        Gauss–Newton steps ``(J W Jᵀ) λ = C``, ``Δx = -W Jᵀ λ`` over an active set of springs
        (W = inverse masses, zero at pins, so pins never move).  The active set holds the
        springs over the limit and those within half the limit of it (which the correction
        would otherwise push over next), minus those of the latter whose multiplier comes out
        negative (a spring that would be held longer than it is); it makes the projection
        converge in a few steps even when the whole cloth is over-stretched.  ``slide`` =
        ``(ids, normals)``: vertices resting on an obstacle, which the correction moves only
        along its surface (their weight ``W`` is ``(I - n nᵀ) / m``: a move into the obstacle
        would be undone by it).  ``iterations`` caps the Gauss–Newton steps (default the
        spec's ``stretch_iterations``).  Returns ``(N, 3)`` positions (``x`` itself when no
        spring is over the limit).
        """
        limit = self.spec.stretch_limit
        s = self.springs
        if limit is None or not np.any(s.structural):
            return x
        w = self.inv_mass
        struct = np.flatnonzero(s.structural & (w[s.pairs[:, 0]] + w[s.pairs[:, 1]] > 0.0))
        weights = self._weights(slide)
        target = (1.0 + float(limit)) * s.rest[struct]
        near = (1.0 + 0.5 * float(limit)) * s.rest[struct]
        i, j = s.pairs[struct, 0], s.pairs[struct, 1]
        active = np.zeros(struct.size, dtype=bool)
        given = x
        rounds = int(self.spec.stretch_iterations if iterations is None else iterations)
        for it in range(rounds):
            d = x[j] - x[i]
            length = np.sqrt(np.einsum("ij,ij->i", d, d))
            if not np.any(length > target * (1.0 + 1e-10)):
                break
            if x is given:
                x = x.copy()                  # the caller's positions are not changed
            # a few rounds with a widened, releasable set; then a fixed set converges quadratically
            widen = it < 3
            sel = np.flatnonzero(active | (length > (near if widen else target)))
            unit = d[sel] / length[sel, None]
            if slide is not None:       # a spring its ends can hardly shorten by sliding is
                ok = self._slidable(i[sel], j[sel], unit, slide)     # left to the next step
                sel, unit = sel[ok], unit[ok]
                if sel.size == 0:
                    break
            step, kept = self._project_step(i[sel], j[sel], unit, length[sel] - target[sel],
                                            weights, release=widen)
            x += step
            active[:] = False
            active[sel[kept]] = True
        return x

    def _slidable(self, i: IntArray, j: IntArray, unit: FloatArray,
                  slide: tuple[IntArray, FloatArray]) -> npt.NDArray[np.bool_]:
        """Springs whose weight along their direction, with their resting ends sliding, is at
        least a fifth of the free one (a spring along both its ends' normals has none, and
        would ask for an unbounded slide)."""
        normal = np.zeros((self.n, 3))
        normal[slide[0]] = slide[1]
        w = self.inv_mass
        ci = np.einsum("ij,ij->i", normal[i], unit)
        cj = np.einsum("ij,ij->i", normal[j], unit)
        eff = w[i] * (1.0 - ci * ci) + w[j] * (1.0 - cj * cj)
        return eff >= 0.2 * (w[i] + w[j])

    def _weights(self, slide: tuple[IntArray, FloatArray] | None) -> sp.spmatrix | None:
        """The ``3N x 3N`` weights of the stretch projection when vertices slide on obstacles
        (None: the inverse masses, a diagonal)."""
        if slide is None:
            return None
        ids, nrm = slide
        k = np.arange(3)
        rows = np.broadcast_to((3 * ids)[:, None, None] + k[None, :, None], (ids.size, 3, 3))
        cols = np.broadcast_to((3 * ids)[:, None, None] + k[None, None, :], (ids.size, 3, 3))
        vals = -self.inv_mass[ids][:, None, None] * nrm[:, :, None] * nrm[:, None, :]
        along = sp.csr_matrix((vals.reshape(-1), (rows.reshape(-1), cols.reshape(-1))),
                              shape=(3 * self.n, 3 * self.n))
        return (sp.diags(np.repeat(self.inv_mass, 3)) + along).tocsr()

    def _project_step(
        self, i: IntArray, j: IntArray, unit: FloatArray, violation: FloatArray,
        weights: sp.spmatrix | None, *, release: bool
    ) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
        """Gauss–Newton correction ``Δx`` ``(N, 3)`` for constraints ``|x_j - x_i| - target <= 0``.

        Constraints that are not violated yet and get a negative multiplier (they would hold a
        spring longer than it is) are released and the rest re-solved (at most a few rounds).
        Returns the correction and the mask of constraints kept.
        """
        a = i.size
        rows = np.repeat(np.arange(a), 6)
        cols = np.concatenate([3 * i[:, None] + np.arange(3), 3 * j[:, None] + np.arange(3)], axis=1)
        vals = np.concatenate([-unit, unit], axis=1).reshape(-1)
        jac = sp.csr_matrix((vals, (rows, cols.reshape(-1))), shape=(a, 3 * self.n))
        if weights is None:
            jw = jac.multiply(np.repeat(self.inv_mass, 3)[None, :]).tocsr()
            full = sp.csr_matrix(jw @ jac.T)
        else:
            # sliding vertices may leave some springs (together) almost no way to shorten:
            # a damping of the diagonal keeps those corrections the size of the violation
            # (the outer iterations make up for the softer steps)
            jw = sp.csr_matrix(jac @ weights)
            full = sp.csr_matrix(jw @ jac.T)
            diag = full.diagonal()
            floor = 0.05 * np.maximum(diag, 1e-3 * float(diag.max()) if a else 0.0)
            full = sp.csr_matrix(full + sp.diags(floor))
        kept = np.ones(a, dtype=bool)
        for rounds_left in range(3 if release else 0, -1, -1):
            idx = np.flatnonzero(kept)
            lam = np.zeros(a)
            lam[idx] = _solve_constraints(full[idx][:, idx], violation[idx])
            drop = kept & (lam < 0.0) & (violation <= 0.0)
            if rounds_left == 0 or not np.any(drop):
                break  # lam belongs to the constraints in kept
            kept &= ~drop
        return -(jw.T @ lam).reshape(self.n, 3), kept

    def _clearance(self, ob: HeightfieldCollider, x: FloatArray) -> FloatArray:
        """Extra distance ``(N,)`` kept from a terrain at each vertex so that flat triangles
        between vertices resting on it do not cut into its bumps: twice the sag ``κ L² / 8``
        of the longest structural edge ``L`` over the sharpest downward curvature ``κ`` (in
        any direction) of the terrain within ``L`` of the vertex, at most ``L / 4`` (a map
        made once per terrain)."""
        key = id(ob)
        if key not in self._bump_maps:
            h = ob.heights
            dx, dz = ob.size_x / (h.shape[1] - 1), ob.size_z / (h.shape[0] - 1)
            # the largest downward curvature in any direction: the top eigenvalue of -Hessian
            hz, hx = np.gradient(h, dz, dx)
            hzz, hzx = np.gradient(hz, dz, dx)
            _, hxx = np.gradient(hx, dz, dx)
            bump = np.maximum(0.0, 0.5 * (-(hxx + hzz) + np.sqrt((hxx - hzz) ** 2 + 4 * hzx**2)))
            s = self.springs
            edge = float(s.rest[s.structural].max()) if np.any(s.structural) else 0.0
            reach = (2 * math.ceil(edge / dz) + 1, 2 * math.ceil(edge / dx) + 1)
            # at most a quarter edge, whatever the bump: over a cliff or a sharp ridge more
            # would hold the cloth off the edge by more than its springs can wrap around
            self._bump_maps[key] = (np.minimum(ndimage.maximum_filter(bump, size=reach,
                                                                      mode="nearest")
                                               * edge**2 / 4.0, _CLEARANCE_CAP * edge), dx, dz)
        grid, dx, dz = self._bump_maps[key]
        nz, nx = grid.shape
        i = np.clip(np.rint((x[:, 2] - ob.center[2]) / dz + (nz - 1) / 2), 0, nz - 1).astype(np.int64)
        j = np.clip(np.rint((x[:, 0] - ob.center[0]) / dx + (nx - 1) / 2), 0, nx - 1).astype(np.int64)
        return grid[i, j]

    def collide_self(self, x: FloatArray, v: FloatArray, iterations: int = 3) -> None:
        """Push apart vertices that no spring joins until they are ``self_collision`` apart
        along their surfaces' normal (pairs within 1.5 times that distance are looked at),
        and remove their approaching relative velocity (inelastic contact), in place;
        mass-weighted, so pinned vertices do not move and momentum is kept."""
        thick = self.spec.self_collision
        if thick is None or self.n < 2:
            return
        w = self.inv_mass
        for _ in range(iterations):
            pairs = neighbour_pairs(x, 1.5 * thick)    # thickness is measured along the normal
            if pairs.size == 0:
                return
            pairs = pairs[~np.isin(pairs[:, 0] * self.n + pairs[:, 1], self._spring_keys)]
            i, j = pairs[:, 0], pairs[:, 1]
            wsum = w[i] + w[j]
            pairs_ok = wsum > 0.0
            i, j, wsum = i[pairs_ok], j[pairs_ok], wsum[pairs_ok]
            if i.size == 0:
                return
            d = x[j] - x[i]
            dist = np.sqrt(np.einsum("ij,ij->i", d, d))
            # contact normal: the two vertices' surface normals (aligned, averaged), so that
            # stacked layers push each other apart across the layers, not sideways; along the
            # line between them where the surfaces cross at a steep angle
            vn_ = vertex_normals(x, self.faces, np.array([0.0, 1.0, 0.0]))
            ni, nj = vn_[i], vn_[j]
            nj = nj * np.where(np.einsum("ij,ij->i", ni, nj) < 0.0, -1.0, 1.0)[:, None]
            n = ni + nj
            norm = np.sqrt(np.einsum("ij,ij->i", n, n))
            line = d / np.where(dist > _TINY, dist, 1.0)[:, None]
            line[dist <= _TINY] = (0.0, 1.0, 0.0)
            n = np.where((norm > 1.0)[:, None], n / np.where(norm > _TINY, norm, 1.0)[:, None], line)
            along = np.einsum("ij,ij->i", d, n)
            n = n * np.where(along < 0.0, -1.0, 1.0)[:, None]      # from i towards j
            touch = np.abs(along) < thick
            if not np.any(touch):
                return
            i, j, wsum, n, gap = i[touch], j[touch], wsum[touch], n[touch], np.abs(along[touch])
            push = ((thick - gap) / wsum)[:, None] * n
            vn = np.einsum("ij,ij->i", v[j] - v[i], n)
            dv = (np.minimum(vn, 0.0) / wsum)[:, None] * n
            count = np.bincount(np.concatenate([i, j]), minlength=self.n).astype(np.float64)
            scale = 1.0 / np.maximum(count, 1.0)
            dx = self._scatter(np.concatenate([i, j]), np.concatenate([-w[i, None] * push,
                                                                       w[j, None] * push]))
            dvel = self._scatter(np.concatenate([i, j]), np.concatenate([w[i, None] * dv,
                                                                         -w[j, None] * dv]))
            x += dx * scale[:, None]
            v += dvel * scale[:, None]

    def collide(self, x: FloatArray, v: FloatArray, x_prev: FloatArray | None = None
                ) -> tuple[IntArray, FloatArray, bool]:
        """Move vertices out of the obstacles and remove their inward velocity (in place).

        Spheres and planes project exactly.  Other obstacles (terrains, solids, meshes) are
        signed distances: a vertex that entered during the step (``x_prev`` outside) is put
        where its straight path first came within the margin and slides on from there along
        the surface by what is left of its motion (less Coulomb friction); any vertex still
        too close is then pushed out along the normal at its closest point, never straight
        up, so a vertex touching a steep side or a sharp edge moves by its depth only.
        Returns the vertices in contact, their contact normals ``(K, 3)`` and whether any
        of them touches a signed-distance obstacle."""
        margin = self.spec.collision_margin
        touching = np.zeros((self.n, 3))
        touched = np.zeros(self.n, dtype=bool)
        sharp = False
        for ob in self.spec.obstacles:
            if isinstance(ob, SphereObstacle):
                c = np.asarray(ob.center, dtype=np.float64)
                rel = x - c
                r = np.sqrt(np.einsum("ij,ij->i", rel, rel))
                inside = np.flatnonzero((r < ob.radius + margin) & ~self.pinned)
                if inside.size == 0:
                    continue
                n = rel[inside] / np.where(r[inside] > _TINY, r[inside], 1.0)[:, None]
                n[r[inside] <= _TINY] = (0.0, 1.0, 0.0)
                x[inside] = c + (ob.radius + margin) * n
            elif isinstance(ob, PlaneObstacle):
                nrm = unit3("plane normal", ob.normal)
                dist = x @ nrm - ob.offset
                inside = np.flatnonzero((dist < margin) & ~self.pinned)
                if inside.size == 0:
                    continue
                x[inside] += (margin - dist[inside])[:, None] * nrm
                n = np.broadcast_to(nrm, (inside.size, 3))
            else:
                keep = margin + (self._clearance(ob, x) if isinstance(ob, HeightfieldCollider)
                                 else np.zeros(self.n))
                got = self._contact(ob, x, x_prev, keep)
                if got is None:
                    continue
                inside, n = got
                sharp = True
            v[inside] = _contact_velocity(v[inside], n, ob.friction)
            touching[inside] = n
            touched[inside] = True
        ids = np.flatnonzero(touched)
        return ids, touching[ids], sharp

    def _contact(self, ob: DistanceObstacle, x: FloatArray, x_prev: FloatArray | None,
                 keep: FloatArray) -> tuple[IntArray, FloatArray] | None:
        """Contact with a signed-distance obstacle (:func:`~procc.compiler.kernels.collide.
        surface_contact`), kept further off its convex edges by the obstacle's clearance for
        this cloth's longest edge (a terrain has its bump map instead)."""
        if not isinstance(ob, HeightfieldCollider):
            d = ob.evaluate(x)[0]
            near = np.flatnonzero(d < self.edge_length)
            if near.size:
                keep = keep.copy()
                keep[near] += ob.clearance(x[near], self.edge_length)
        return surface_contact(ob, x, x_prev, keep, ~self.pinned, self.edge_length)


def _solve_constraints(system: sp.spmatrix, rhs: FloatArray) -> FloatArray:
    """Multipliers of the stretch constraints: direct solve when small, CG otherwise."""
    if rhs.size == 0:
        return rhs
    if rhs.size <= _DIRECT_LIMIT:
        return np.atleast_1d(spla.spsolve(sp.csc_matrix(system), rhs))
    lam, _ = solve_spd(system, rhs, rtol=1e-10)
    return lam


def _contact_velocity(v: FloatArray, n: FloatArray, friction: float) -> FloatArray:
    """Velocity with its inward normal part removed and Coulomb friction on the tangential part."""
    vn = np.einsum("ij,ij->i", v, n)
    inward = np.minimum(vn, 0.0)
    vt = v - vn[:, None] * n
    speed = np.sqrt(np.einsum("ij,ij->i", vt, vt))
    keep = np.clip(1.0 - friction * (-inward) / np.where(speed > _TINY, speed, 1.0), 0.0, 1.0)
    return keep[:, None] * vt + np.maximum(vn, 0.0)[:, None] * n


def _validate(spec: ClothSpec) -> tuple[FloatArray, IntArray] | None:
    """Check a spec; returns the validated mesh ``(vertices, faces)`` of a mesh cloth, else ``None``."""
    mesh: tuple[FloatArray, IntArray] | None = None
    if spec.mesh_vertices is None and spec.mesh_faces is None:
        _grid_size(spec.nx, spec.ny)
        nx, ny = int(spec.nx), int(spec.ny)
        n = nx * ny
        if n > spec.max_vertices:
            raise ValueError(
                f"cloth grid {spec.nx} x {spec.ny} has {n} vertices, more than max_vertices={spec.max_vertices}"
            )
        positive("cloth spacing", spec.spacing)
        vec3("cloth origin", spec.origin)
        mass_shapes: tuple[tuple[int, ...], ...] = ((), (ny, nx))
        init_shapes: tuple[tuple[int, ...], ...] = ((ny, nx, 3),)
        where = f"the {spec.nx} x {spec.ny} grid"
    else:
        if spec.mesh_vertices is None or spec.mesh_faces is None:
            raise ValueError("a mesh cloth needs both mesh_vertices and mesh_faces")
        mesh = _mesh_arrays(spec.mesh_vertices, spec.mesh_faces, spec.max_vertices)
        n = mesh[0].shape[0]
        if (spec.nx, spec.ny) not in ((0, 0), (n, 1)):
            raise ValueError(
                f"nx and ny ({spec.nx} x {spec.ny}) describe a grid; leave them out for a mesh cloth "
                f"(it is treated as {n} x 1)"
            )
        if spec.pins:
            raise ValueError("pins are (i, j) grid indices; pin the vertices of a mesh cloth with pin_vertices")
        nx, ny = n, 1
        mass_shapes = ((), (n,), (1, n))
        init_shapes = ((n, 3), (1, n, 3))
        where = f"the {n} mesh vertices"
    for name in ("structural", "shear", "bend", "damping", "air_drag", "wind_drag", "collision_margin",
                 "pressure"):
        nonneg(name.replace("_", " "), getattr(spec, name))
    vec3("gravity", spec.gravity)
    vec3("wind", spec.wind)
    mass = np.asarray(spec.mass, dtype=np.float64)
    if mass.shape not in mass_shapes or not np.all(np.isfinite(mass)) or np.any(mass <= 0):
        shapes = " or ".join(str(sh) for sh in mass_shapes[1:])
        raise ValueError(f"cloth mass must be > 0, a scalar or a {shapes} array")
    for pin in spec.pins:
        i, j = pin
        if not (0 <= int(i) < spec.nx and 0 <= int(j) < spec.ny):
            raise ValueError(f"pin {tuple(pin)} is outside the {spec.nx} x {spec.ny} grid")
    pv = np.asarray(spec.pin_vertices, dtype=float).reshape(-1)
    bad = (pv != np.round(pv)) | (pv < 0) | (pv >= n)
    if np.any(bad):
        k = spec.pin_vertices[int(np.flatnonzero(bad)[0])]
        raise ValueError(f"pinned vertex {k!r} is not one of {where} (indices 0..{n - 1})")
    if spec.stretch_limit is not None:
        positive("stretch limit", spec.stretch_limit)
    positive("dt", spec.dt)
    positive("duration", spec.duration)
    for name in ("substeps", "xpbd_iterations", "stretch_iterations"):
        value = getattr(spec, name)
        if int(value) != value or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    positive("cg rtol", spec.cg_rtol)
    if spec.initial_positions is not None:
        init = np.asarray(spec.initial_positions, dtype=np.float64)
        if init.shape not in init_shapes or not np.all(np.isfinite(init)):
            shapes = " or ".join(str(sh) for sh in init_shapes)
            raise ValueError(f"initial positions must be a finite {shapes} array")
    if spec.self_collision is not None:
        positive("self-collision thickness", spec.self_collision)
    for ob in spec.obstacles:
        nonneg("obstacle friction", ob.friction)
        if isinstance(ob, SphereObstacle):
            vec3("sphere center", ob.center)
            positive("sphere radius", ob.radius)
        elif isinstance(ob, (HeightfieldCollider, SolidCollider, MeshCollider)):
            continue                      # validated when it was made
        else:
            unit3("plane normal", ob.normal)
    return mesh


# --------------------------------------------------------------------------------------------
# integrators
# --------------------------------------------------------------------------------------------


@dataclass(slots=True)
class _State:
    x: FloatArray
    v: FloatArray
    dv: FloatArray | None = None  # warm start of the implicit solve (free DOFs)


def _step_implicit(model: ClothModel, st: _State, h: float) -> int:
    a, b, diag = model.implicit_system(st.x, st.v, h)
    dv, iterations = model.solve(a, b, diag, st.dv)
    st.dv = dv
    st.v[model.free] += dv.reshape(-1, 3)
    st.x[model.free] += h * st.v[model.free]
    return iterations


def _step_explicit(model: ClothModel, st: _State, h: float) -> int:
    st.v += h * model.accelerations(st.x, st.v)
    st.x += h * st.v
    return 0


def _step_verlet(model: ClothModel, st: _State, h: float) -> int:
    half = st.v + 0.5 * h * model.accelerations(st.x, st.v)
    st.x += h * half
    st.v = half + 0.5 * h * model.accelerations(st.x, half)
    return 0


def _step_xpbd(model: ClothModel, st: _State, h: float) -> int:
    """XPBD (Macklin et al. 2016) with spring compliance ``1/k`` and damping, Gauss–Seidel over matchings."""
    s = model.springs
    external = model.mass[:, None] * np.asarray(model.spec.gravity) - model.spec.air_drag * st.v
    if model.spec.wind_drag > 0.0 and model.faces.shape[0]:
        external = external + model._wind(st.x, st.v)
    if model.spec.pressure != 0.0:
        external = external + model._pressure(st.x)
    v = st.v + h * external * model.inv_mass[:, None]
    p = st.x + h * v
    if s.pairs.shape[0]:
        alpha = 1.0 / (s.stiffness * h * h)
        gamma = model.damping / (s.stiffness * h)
        lam = np.zeros(s.rest.size)
        for _ in range(int(model.spec.xpbd_iterations)):
            for g in s.groups:
                _xpbd_group(model, p, st.x, lam, g, alpha[g], gamma[g])
    st.v = (p - st.x) / h
    st.x = p
    return 0


def _xpbd_group(
    model: ClothModel,
    p: FloatArray,
    x_prev: FloatArray,
    lam: FloatArray,
    g: IntArray,
    alpha: FloatArray,
    gamma: FloatArray,
) -> None:
    i, j = model.springs.pairs[g, 0], model.springs.pairs[g, 1]
    d = p[j] - p[i]
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    unit = d / np.where(length > _TINY, length, 1.0)[:, None]
    wi, wj = model.inv_mass[i], model.inv_mass[j]
    c = length - model.springs.rest[g]
    rate = np.einsum("ij,ij->i", unit, (p[j] - x_prev[j]) - (p[i] - x_prev[i]))
    denom = (1.0 + gamma) * (wi + wj) + alpha
    dlam = np.where(
        denom > 0.0, (-c - alpha * lam[g] - gamma * rate) / np.where(denom > 0.0, denom, 1.0), 0.0
    )
    lam[g] += dlam
    p[i] -= (wi * dlam)[:, None] * unit
    p[j] += (wj * dlam)[:, None] * unit


_STEPS = {
    ClothIntegrator.IMPLICIT: _step_implicit,
    ClothIntegrator.EXPLICIT: _step_explicit,
    ClothIntegrator.VERLET: _step_verlet,
    ClothIntegrator.XPBD: _step_xpbd,
}


def vertex_normals(x: FloatArray, faces: npt.NDArray[np.int32], fallback: FloatArray) -> FloatArray:
    """Area-weighted unit vertex normals ``(N, 3)``; vertices without faces get ``fallback``."""
    n = x.shape[0]
    if faces.shape[0] == 0:
        return np.broadcast_to(fallback, (n, 3)).copy()
    tri = faces.astype(np.int64)
    cross = np.cross(x[tri[:, 1]] - x[tri[:, 0]], x[tri[:, 2]] - x[tri[:, 0]])
    acc = np.zeros((n, 3))
    for c in range(3):
        acc[:, c] = np.bincount(tri.reshape(-1), weights=np.repeat(cross[:, c], 3), minlength=n)
    norm = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.where(norm > _TINY, acc / np.where(norm > _TINY, norm, 1.0), fallback)


def simulate_cloth(
    spec: ClothSpec,
    rng: np.random.Generator,
    *,
    on_step: Callable[[float, FloatArray], None] | None = None,
    max_steps: int = 1_000_000,
) -> ClothResult:
    """Simulate a cloth from rest to ``spec.duration``.

    Each sub-step: integrate (pinned vertices never move), limit stretch, collide.  Collision
    projection comes last, so a cloth pushed out of an obstacle (for instance one that starts
    inside it) can end that step over the stretch limit; ``max_stretch`` records it.  A state
    that stops being finite or stretches a spring beyond 1000 × its rest length raises
    ``ValueError`` (the simulation diverged: use ``implicit`` or more sub-steps).

    Parameters
    ----------
    spec : the cloth.
    rng : random source of the kernel contract; the cloth model itself draws nothing from it.
    on_step : ``on_step(t, positions)`` after every frame step, positions ``(ny, nx, 3)``
        (``(1, V, 3)`` for a mesh).
    max_steps : limit on the number of sub-steps.

    Returns
    -------
    result : final positions, normals, faces and per-step diagnostics.
    """
    run = ClothRun(spec, max_steps=max_steps)
    run.advance(None, on_step)
    return run.result()


class ClothRun:
    """A cloth simulation that can stop and go on: ``advance(k)`` runs on to frame step ``k``
    (of ``frames``, each ``spec.duration / frames`` long) from where it stands and
    ``result()`` is the state there, so an animation runs a cloth once for all its frames."""

    def __init__(self, spec: ClothSpec, *, max_steps: int = 1_000_000) -> None:
        try:
            self.kind = ClothIntegrator(spec.integrator)
        except ValueError:
            valid = ", ".join(k.value for k in ClothIntegrator)
            raise ValueError(f"unknown cloth integrator {spec.integrator!r}; expected one of "
                             f"{valid}") from None
        self.model = ClothModel(spec)
        self.frames = max(1, math.ceil(spec.duration / spec.dt - 1e-9))
        self.sub = int(spec.substeps)
        if self.frames * self.sub > max_steps:
            raise ValueError(f"{self.frames * self.sub} cloth steps exceed max_steps={max_steps}")
        self.h = spec.duration / self.frames / self.sub
        self.state = _State(self.model.rest_positions(), np.zeros((self.model.n, 3)))
        self.stretch = np.zeros(self.frames)
        self.iters = np.zeros(self.frames, dtype=np.int64)
        self.done = 0                       # frame steps run so far

    @property
    def frame_time(self) -> float:
        """The length of one frame step, in seconds."""
        return self.h * self.sub

    def advance(self, stop: int | None,
                on_step: Callable[[float, FloatArray], None] | None = None) -> None:
        model, st, h, sub = self.model, self.state, self.h, self.sub
        stop = self.frames if stop is None else min(int(stop), self.frames)
        if stop < self.done:
            raise ValueError(f"the cloth is at step {self.done}; it cannot go back to {stop}")
        step = _STEPS[self.kind]
        track = any(not isinstance(ob, (SphereObstacle, PlaneObstacle))
                    for ob in model.spec.obstacles)
        for f in range(self.done, stop):
            for _ in range(sub):
                before = st.x.copy() if track else None
                self.iters[f] += step(model, st, h)
                _post_step(model, st, h, (f + 1) * h * sub, before)
            self.stretch[f] = model.max_strain(st.x)
            self.done = f + 1
            if on_step is not None:
                on_step((f + 1) * h * sub, st.x.reshape(model.ny, model.nx, 3))

    def result(self) -> ClothResult:
        model, st, spec = self.model, self.state, self.model.spec
        if model.mesh_vertices is None:
            u, v = unit3("u_axis", spec.u_axis), vec3("v_axis", spec.v_axis)
            fallback = np.cross(u, v)
            fallback = fallback / max(float(np.linalg.norm(fallback)), _TINY)
        else:
            fallback = np.array([0.0, 0.0, -1.0])  # vertices in no face: the default normal
        normals = vertex_normals(st.x, model.faces, fallback)
        shape = (model.ny, model.nx, 3)
        # the diagnostics of the steps run so far (all of them at the end)
        ran = max(self.done, 1)
        return ClothResult(st.x.reshape(shape).copy(), st.v.reshape(shape).copy(),
                           normals.reshape(shape), model.faces, self.stretch[:ran].copy(),
                           self.iters[:ran].copy(), self.done * self.sub * self.h)


def blown_up_strain(spec: ClothSpec) -> float:
    """The structural strain ``l / L - 1`` past which a run of ``spec`` has blown up rather than
    stretched: 2 (a spring at three times its rest length) or four times the stretch limit,
    whichever is larger; 10 without a stretch limit."""
    if spec.stretch_limit is None:
        return _BLOWN_STRAIN_UNLIMITED
    return max(_BLOWN_STRAIN, 4.0 * float(spec.stretch_limit))


def _post_step(model: ClothModel, st: _State, h: float, t: float,
               before: FloatArray | None = None) -> None:
    """Stretch limiting, collisions (``before``: the positions at the start of the sub-step)
    and the divergence check after a sub-step.

    Pinned vertices have zero inverse mass and are skipped by every correction, so they never
    move (exactly).
    """
    if model.spec.stretch_limit is not None:
        limited = model.limit_stretch(st.x)
        st.v += (limited - st.x) / h
        st.x = limited
    model.collide_self(st.x, st.v)
    ids, normals, sharp = model.collide(st.x, st.v, before)
    if model.spec.stretch_limit is not None and sharp:
        # over edges and steep sides the obstacles undid the part of the correction that moved
        # vertices into them: limit again (a few rounds) with the vertices in contact sliding
        # on their surfaces, then push out what is still in (planes and spheres, smooth,
        # settle without this)
        limited = model.limit_stretch(st.x, slide=(ids, normals), iterations=_SLIDE_ROUNDS)
        if limited is not st.x:
            # a spring along both its ends' normals could ask for a long slide: at most an
            # edge a sub-step
            move = limited - st.x
            size = np.sqrt(np.einsum("ij,ij->i", move, move))
            most = model.edge_length
            move *= np.minimum(1.0, most / np.maximum(size, _TINY))[:, None]
            st.v += move / h
            st.x = st.x + move
            model.collide(st.x, st.v)
    if not np.all(np.isfinite(st.x)) or model.max_strain(st.x) > 1e3:
        raise ValueError(
            f"cloth simulation diverged at t={t:.4g} s with integrator {model.spec.integrator!s}; "
            "use integrator implicit, a smaller dt or more substeps"
        )
