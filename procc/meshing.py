"""Solid geometry below the compiler and the backends: evaluates IR shapes and CSG into
manifold3d Manifolds and triangle arrays (the mesh and OpenSCAD backends write them; the
compiler meshes shapes for emitters on surfaces and cloth rest shapes).  Imports only the IR.

Pipeline
--------
A placed IR tree is evaluated in three passes:

1. **Lowering** walks the IR with the accumulated world matrix and turns every primitive into
   triangle arrays already in world coordinates (procc's y-up, left-handed numbers; no axis
   conversion happens here).  Batches (spheres, cones, instances) are lowered as one
   ``(N, V, 3)`` vertex array built by numpy, never one Python object per item.
2. **Welding.** Coordinates that should coincide but were reached by different float
   arithmetic (``0.1 + 0.1/9`` against ``1/9 + 0.1``) differ in the last bits, and manifold3d
   then keeps slivers and internal faces where two parts touch.  Before any boolean, every
   axis's coordinates are clustered: values closer than ``2**-40`` times the scene's extent
   are replaced by their cluster's smallest value (clusters wider than 16 such steps are left
   alone).  This moves no vertex by more than about 1e-11 of the scene size.
3. **Evaluation.** Unions are *layered*: the parts (with bounding boxes inflated by 1e-9 of
   the extent, so parts that touch count as overlapping) are split into layers of pairwise
   disjoint parts by repeated maximal-independent-set rounds on the overlap graph.  A layer is
   concatenated into one mesh on arrays (evaluated sub-results join it through their
   triangles), and the layers are fused by one ``batch_boolean(..., OpType.Add)``.  That batch
   union is a real boolean: faces where two parts touch cancel, and parts sharing a face are
   joined into one shell, so instanced cubes of a Menger sponge give one welded solid with the
   published volume and area (level 3: 8000 cubes, to 1e-14).  A balanced tree of binary
   ``+`` is *not* used: a binary union of operands that touch along faces and edges resolves
   the coincidences one pair at a time and keeps a few internal faces (level 3: area 99.0398
   instead of 99.0288).  Differences are ``first`` minus the layered union of the rest;
   intersections use ``batch_boolean(..., OpType.Intersect)``.

Planes
------
A plane is the half-space ``dot(n, p) <= d``.  It can only be meshed as an operand of an
intersection or as a cutter (non-first operand) of a difference, where it is replaced by a
box: centred under the other operands, of half-size ``H = 2 (rho + |s|) + m`` across the
plane and depth ``2 H`` behind it, where ``rho`` is the half-diagonal of the other operands'
bounding box, ``s`` the signed distance of that box's centre from the plane and
``m = 1e-3 rho``.  Only its face on the plane meets the other operands.

Precision of the files
----------------------
manifold3d works in float64; STL and glTF store float32 and OBJ and 3MF ten significant
digits.  Rounding can merge two vertices a few 1e-10 apart or flatten a sliver triangle, and
the file is then no longer watertight although the Manifold was.  ``export_solid`` rounds the
mesh to both precisions, merges vertices by rounded position as a mesh reader does, and checks
every edge is shared by two oppositely wound triangles and none is degenerate
(``rounding_defects``).  Only if that fails is the Manifold given a coarser precision
(``2**-21``, then ``2**-18`` of its extent) and ``remove_degenerates`` collapses what lies below
it; features that small cannot be written anyway.  Parts that touch only along an edge stay
non-manifold: that is the shape, not a rounding defect.

Declarations are meshed once per builder and reused by every ``Ref`` and ``InstanceBatch``.
Open (non-solid) meshes are kept aside as plain triangles where no boolean needs them.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import manifold3d
import numpy as np
from manifold3d import Manifold

from procc.compiler import ir
from procc.errors import (BackendError, LimitExceeded, SourceSpan, check_memory, check_time,
                          out_of_memory, time_left)

_WELD_STEP = 2.0 ** -40       # weld tolerance, relative to the scene extent
_WELD_SPAN = 16               # widest cluster welded, in weld tolerances
_TOUCH = 1e-9                 # bbox inflation (relative to extent): touching parts overlap
_MAX_CANDIDATES = 4_000_000   # candidate pairs tested at once when building the overlap graph
_MAX_OVERLAPS = 20_000_000    # overlapping pairs kept in the overlap graph
_MIN_SEGMENTS = 3
_MAX_SEGMENTS = 4096
_CLEAN_PRECISIONS = (2.0 ** -21, 2.0 ** -18)   # relative precisions tried by export_solid
_TEXT_DIGITS = 10             # significant digits of OBJ and 3MF coordinates (backends.mesh)

Arrays = tuple[np.ndarray, np.ndarray]      # (V, 3) float64 vertices, (F, 3) int64 faces


# ---------------------------------------------------------------------------------------------
# Lowered nodes.


@dataclass(eq=False)
class _Items:
    """N copies of one triangle template, already placed in world coordinates.

    ``verts`` is (N, V, 3); ``faces`` (F, 3) indexes one copy; ``flip`` (N,) marks copies whose
    transform mirrors (their faces are written reversed).  ``centers``/``radii`` are set for
    true spheres so that the overlap test can be exact.  ``origins`` says where the copies
    come from, as runs (how many copies, the source span of the object they belong to), for
    the errors of evaluation (set by ``ManifoldBuilder.lower``; merged sets concatenate)."""

    verts: np.ndarray
    faces: np.ndarray
    flip: np.ndarray
    centers: np.ndarray | None = None
    radii: np.ndarray | None = None
    origins: tuple[tuple[int, SourceSpan | None], ...] = ()


@dataclass(eq=False)
class _Union:
    children: list["_Node"]
    layers: np.ndarray | None = None           # layer of every part, filled by the plan pass
    origin: SourceSpan | None = None           # the object it was lowered from


@dataclass(eq=False)
class _Op:
    op: ir.CsgOp                               # DIFFERENCE: children = [first, union of rest]
    children: list["_Node"]
    origin: SourceSpan | None = None


_Node = _Items | _Union | _Op


@dataclass
class _Lowered:
    node: _Node | None
    open: list[Arrays] = field(default_factory=list)


@dataclass(frozen=True)
class _Decl:
    verts: np.ndarray
    faces: np.ndarray
    open: tuple[Arrays, ...]


@dataclass(frozen=True, eq=False)
class SceneGeometry:
    """A scene's meshable geometry.

    Attributes
    ----------
    solid : manifold3d.Manifold
        Every closed object, unioned.
    open_vertices : ndarray, shape (V, 3)
        Vertices of open surface meshes (``ir.Mesh(solid=False)``) outside any CSG.
    open_faces : ndarray, shape (F, 3), int32
        Their triangles, counter-clockwise seen from the front.
    """

    solid: Manifold
    open_vertices: np.ndarray
    open_faces: np.ndarray


# ---------------------------------------------------------------------------------------------
# Small geometric helpers.


def _check_transform(m: np.ndarray) -> np.ndarray:
    m = np.asarray(m, dtype=float)
    if m.shape != (4, 4):
        raise BackendError(f"a transform must be a 4x4 matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise BackendError("a transform contains a non-finite number")
    if np.abs(m[3] - (0.0, 0.0, 0.0, 1.0)).max() > 1e-12:
        raise BackendError("only affine transforms can be meshed (last row must be 0 0 0 1)")
    det = float(np.linalg.det(m[:3, :3]))
    if abs(det) < 1e-300 or not np.isfinite(det):
        raise BackendError("a transform is singular (a scale of 0 flattens the shape)")
    return m


def _place(verts: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) matrix to (..., 3) points."""
    out: np.ndarray = verts @ m[:3, :3].T + m[:3, 3]
    return out


def _single(verts: np.ndarray, faces: np.ndarray, m: np.ndarray) -> _Items:
    flip = np.array([np.linalg.det(m[:3, :3]) < 0])
    return _Items(_place(verts, m)[None], faces, flip)


def transform_plane(normal: tuple[float, float, float] | np.ndarray, offset: float,
                    m: np.ndarray) -> tuple[np.ndarray, float]:
    """The half-space ``dot(normal, p) <= offset`` after the affine map ``m``.

    Parameters
    ----------
    normal : array_like, shape (3,)
        Outward normal of the half-space (any non-zero length).
    offset : float
        Offset along the normal.
    m : ndarray, shape (4, 4)
        Column-vector transform ``p' = m @ p``.

    Returns
    -------
    tuple of (ndarray shape (3,), float)
        Unit normal and offset of the transformed half-space.
    """
    n = np.asarray(normal, dtype=float)
    length = float(np.linalg.norm(n))
    if not np.isfinite(length) or length == 0.0 or not np.isfinite(offset):
        raise BackendError(f"a plane needs a non-zero finite normal, got {tuple(n)}")
    m = _check_transform(m)
    n2 = np.linalg.solve(m[:3, :3].T, n / length)
    d2 = offset / length + float(n2 @ m[:3, 3])
    k = float(np.linalg.norm(n2))
    return n2 / k, d2 / k


def halfspace_box(normal: np.ndarray, offset: float, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The matrix that maps the centred unit cube onto the box standing in for a half-space.

    Parameters
    ----------
    normal : ndarray, shape (3,)
        Unit normal of the half-space ``dot(normal, p) <= offset``.
    offset : float
        Its offset.
    lo, hi : ndarray, shape (3,)
        Bounding box of the finite operands the half-space is combined with.

    Returns
    -------
    ndarray, shape (4, 4)
        Affine matrix; the box's face ``dot(normal, p) = offset`` covers the whole bounding box
        (see the module docstring for the size rule).
    """
    n = np.asarray(normal, dtype=float)
    centre = (np.asarray(lo, dtype=float) + np.asarray(hi, dtype=float)) / 2
    rho = float(np.linalg.norm(np.asarray(hi, dtype=float) - lo)) / 2
    s = float(n @ centre) - offset
    half = 2.0 * (rho + abs(s)) + max(1e-3 * rho, 1e-9)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = helper - (helper @ n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    on_plane = centre - s * n
    m = np.eye(4)
    m[:3, :3] = np.column_stack([u, v, n]) * (2.0 * half)
    m[:3, 3] = on_plane - n * half
    return m


def segment_frames(d: np.ndarray) -> np.ndarray:
    """Right-handed orthonormal frames (N, 3, 3) whose third column is the direction ``d`` (N, 3)."""
    w = d / np.linalg.norm(d, axis=1, keepdims=True)
    helper = np.where((np.abs(w[:, 0]) < 0.9)[:, None], [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    u = helper - np.einsum("ij,ij->i", helper, w)[:, None] * w
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(w, u)
    return np.stack([u, v, w], axis=2)


def placed_arrays(placed: ir.Placed, declarations: dict[str, ir.Placed],
                  max_triangles: int) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of one placed shape (references resolved in ``declarations``), as the
    mesh outputs mesh it: what a collider or a scattering surface made of an object uses.
    Raises BackendError for a shape that cannot be meshed."""
    scene = ir.Scene(declarations=dict(declarations), max_triangles=max_triangles)
    return mesh_arrays(ManifoldBuilder(scene).build(placed))


def mesh_arrays(m: Manifold) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of a Manifold.

    Parameters
    ----------
    m : manifold3d.Manifold

    Returns
    -------
    vertices : ndarray, shape (V, 3), float64
    faces : ndarray, shape (F, 3), int32
        Counter-clockwise seen from outside in a right-handed reading of the numbers.
    """
    mesh = m.to_mesh64()
    props = np.asarray(mesh.vert_properties, dtype=np.float64)
    props = props.reshape(len(props), -1) if props.size else np.zeros((0, 3))
    tri = np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    src = np.asarray(mesh.merge_from_vert, dtype=np.int64)
    if len(src):
        # property vertices split along seams: map them onto one vertex per position
        remap = np.arange(len(props))
        remap[src] = np.asarray(mesh.merge_to_vert, dtype=np.int64)
        used, tri = np.unique(remap[tri], return_inverse=True)
        props = props[used]
        tri = tri.reshape(-1, 3)
    return np.array(props[:, :3], dtype=np.float64, order="C"), tri.astype(np.int32)


def _mesh64(verts: np.ndarray, faces: np.ndarray) -> manifold3d.Mesh64:
    return manifold3d.Mesh64(np.ascontiguousarray(verts, dtype=np.float64).reshape(-1, 3),
                             np.ascontiguousarray(faces, dtype=np.uint64).reshape(-1, 3))


def _from_mesh(mesh: manifold3d.Mesh64) -> Manifold | None:
    """The Manifold of a mesh, or None when manifold3d rejects it (not a closed manifold)."""
    try:
        return Manifold(mesh)
    except manifold3d.ManifoldError:
        return None


def _to_manifold(verts: np.ndarray, faces: np.ndarray, what: str) -> Manifold:
    mesh = _mesh64(verts, faces)
    try:
        return Manifold(mesh)
    except manifold3d.ManifoldError as err:
        raise BackendError(f"{what} is not a closed manifold mesh ({err.code.name})") from None


def _check(m: Manifold, what: str) -> Manifold:
    """Force evaluation of ``m`` (see _eval_union) and check its status."""
    try:
        status = _evaluated(m)
        m.num_tri()
    except manifold3d.ManifoldError as err:
        raise BackendError(f"manifold3d failed on {what} ({err.code.name})") from None
    if status != manifold3d.Error.NoError:
        raise BackendError(f"manifold3d failed on {what} ({status.name})")
    return m


def _evaluated(m: Manifold) -> manifold3d.Error:
    """The status of ``m``, evaluated within the run's time budget (procc/errors.py): one
    boolean can take a minute of C++ where no alarm reaches, so a timer thread cancels it
    through a manifold3d ExecutionContext when the budget runs out."""
    left = time_left()
    if left is None:
        return m.status()
    ctx = manifold3d.ExecutionContext()
    timer = threading.Timer(left, ctx.cancel)
    timer.daemon = True
    timer.start()
    try:
        status = m.with_context(ctx).status()
    finally:
        timer.cancel()
    if status == manifold3d.Error.Cancelled:
        check_time()          # raises OutOfTime (the alarm may have done so first)
    return status


# ---------------------------------------------------------------------------------------------
# Overlap graph and layering (the vectorised "which parts touch" machinery).


def _candidate_chunks(lo: np.ndarray, hi: np.ndarray, eps: float) -> Iterator[np.ndarray]:
    """Pairs (K, 2) of parts whose boxes may overlap, in chunks of bounded size.

    Parts are sorted into size classes (powers of two); each class is looked up in a uniform
    grid whose cell is its largest size, holding every part of that class or smaller.  A part
    no larger than the cell can only overlap parts whose lower corner lies in the 27 cells
    around its own, so no pair is missed and the work stays near the number of true overlaps."""
    size = (hi - lo).max(axis=1)
    floor = max(float(size.max()) * 1e-9, 1e-300)
    size = np.maximum(size, floor)
    level = np.floor(np.log2(size / size.min())).astype(np.int64)
    for lev in np.unique(level):
        queries = np.flatnonzero(level == lev)
        pool = np.flatnonzero(level <= lev)
        cell = float(size[queries].max()) + 2.0 * eps      # parts within eps count as touching
        for pairs in _grid_query(lo, cell, queries, pool):
            i, j = pairs[:, 0], pairs[:, 1]
            keep = (level[j] < lev) | (j > i)      # each pair once, no self pairs
            if np.any(keep):
                yield pairs[keep]


def _grid_query(lo: np.ndarray, cell: float, queries: np.ndarray,
                pool: np.ndarray) -> Iterator[np.ndarray]:
    """Candidate pairs (query, pool part) whose lower corners lie in neighbouring cells."""
    origin = lo[pool].min(axis=0)
    cells = np.floor((lo - origin) / cell)
    dims = cells[pool].max(axis=0) + 3
    while float(np.prod(dims)) > 2.0 ** 62:       # too sparse for one linear key: coarsen
        cell *= 2.0
        cells = np.floor((lo - origin) / cell)
        dims = cells[pool].max(axis=0) + 3
    c = cells.astype(np.int64) + 1
    d = dims.astype(np.int64)
    key = (c[:, 0] * d[1] + c[:, 1]) * d[2] + c[:, 2]
    order = pool[np.argsort(key[pool], kind="stable")]
    skey = key[order]
    qkey = key[queries]
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                target = qkey + (dx * d[1] + dy) * d[2] + dz
                start = np.searchsorted(skey, target, "left")
                count = np.searchsorted(skey, target, "right") - start
                for a, b in _chunks(count):
                    yield _expand(queries[a:b], order, start[a:b], count[a:b])


def _chunks(count: np.ndarray) -> list[tuple[int, int]]:
    """Split rows so that each chunk expands to at most _MAX_CANDIDATES pairs."""
    total = np.cumsum(count)
    bounds, a = [], 0
    while a < len(count):
        base = int(total[a - 1]) if a else 0
        b = max(int(np.searchsorted(total, base + _MAX_CANDIDATES, "right")), a + 1)
        bounds.append((a, b))
        a = b
    return bounds


def _expand(rows: np.ndarray, order: np.ndarray, start: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Pairs (row, order[start + k]) for k < count, for every row (vectorised)."""
    total = int(count.sum())
    first = np.repeat(rows, count)
    skip = np.repeat(start - (np.cumsum(count) - count), count)
    return np.column_stack([first, order[skip + np.arange(total)]])


class _TooDense(Exception):
    """More than _MAX_OVERLAPS overlapping pairs; ``part`` is the one in the most of them."""

    def __init__(self, part: int) -> None:
        super().__init__(part)
        self.part = part


def _overlaps(lo: np.ndarray, hi: np.ndarray, centers: np.ndarray, radii: np.ndarray,
              is_sphere: np.ndarray, eps: float) -> np.ndarray:
    """Edges (E, 2) between parts whose eps-inflated boxes (or true spheres) overlap; raises
    _TooDense past _MAX_OVERLAPS of them."""
    keep = []
    kept = 0
    for p in _candidate_chunks(lo, hi, eps):
        check_time()
        i, j = p[:, 0], p[:, 1]
        hit = np.all((lo[i] <= hi[j] + eps) & (lo[j] <= hi[i] + eps), axis=1)
        both = is_sphere[i] & is_sphere[j]
        if np.any(both):
            dist = np.linalg.norm(centers[i] - centers[j], axis=1)
            hit &= ~both | (dist < radii[i] + radii[j] + eps)
        keep.append(p[hit])
        kept += int(hit.sum())
        if kept > _MAX_OVERLAPS:
            hits = sum(np.bincount(e.ravel(), minlength=len(lo)) for e in keep)
            raise _TooDense(int(np.argmax(hits)))
    return np.concatenate(keep) if keep else np.zeros((0, 2), dtype=np.int64)


def _part_origin(node: "_Union", part: int) -> SourceSpan | None:
    """The source span of part ``part`` of a planned union (numbered as by :func:`_parts`)."""
    for c in node.children:
        if isinstance(c, _Items):
            for count, span in c.origins or ((len(c.verts), None),):
                if part < count:
                    return span
                part -= count
        elif part == 0:
            return c.origin
        else:
            part -= 1
    return None


def _layers(n: int, edges: np.ndarray) -> np.ndarray:
    """Assign each of ``n`` parts a layer so that no edge joins two parts of one layer.

    Each layer is a maximal independent set of the remaining parts, found by Luby rounds
    with a fixed pseudo-random priority (deterministic; no global RNG)."""
    layer = np.full(n, -1, dtype=np.int64)
    if len(edges) == 0:
        layer[:] = 0
        return layer
    prio = np.random.default_rng(0x5EED).permutation(n)
    src = np.concatenate([edges[:, 0], edges[:, 1]])
    dst = np.concatenate([edges[:, 1], edges[:, 0]])
    k = 0
    while np.any(layer < 0):
        active = layer < 0
        live = active[src] & active[dst]
        s, d = src[live], dst[live]
        while np.any(active):
            ok = active[s] & active[d]
            s, d = s[ok], d[ok]
            beaten = np.zeros(n, dtype=bool)
            beaten[s[prio[d] < prio[s]]] = True
            chosen = active & ~beaten
            layer[chosen] = k
            active &= ~chosen
            active[d[chosen[s]]] = False
        k += 1
    return layer


# ---------------------------------------------------------------------------------------------
# The builder.


# Peak bytes handed to manifold3d per triangle and per separate part (a cone, an instance),
# Python's lowered arrays included.  Fitted to measurements: the unions of 10,000 and 20,000
# cylinders of 188 triangles each peak at 1.95 and 4.0 GB, examples/meadow.proc (4.3 million
# triangles in a few hundred instances) at 3.0 GB.  A manifold3d allocation that fails aborts
# the process, so the estimate must refuse first.
MANIFOLD_BYTES_PER_TRIANGLE = 680
MANIFOLD_BYTES_PER_PART = 64 * 1024


class ManifoldBuilder:
    """Evaluates placed IR shapes of one scene into Manifolds, caching declarations.

    Parameters
    ----------
    scene : ir.Scene
        Supplies ``declarations`` for ``Ref`` and ``InstanceBatch``.
    segments : int
        Segments around a full circle (spheres, cylinders, cones, tori).
    max_triangles : int
        Limit on the triangles lowered in one build; exceeding it raises BackendError with
        the predicted count before the arrays are allocated.

    Attributes
    ----------
    declarations_meshed : int
        How many declarations were meshed (each at most once).
    """

    def __init__(self, scene: ir.Scene, *, segments: int = 48,
                 max_triangles: int | None = None) -> None:
        if not isinstance(segments, (int, np.integer)) or not (
                _MIN_SEGMENTS <= segments <= _MAX_SEGMENTS):
            raise BackendError(f"segments must be an integer in {_MIN_SEGMENTS}..{_MAX_SEGMENTS}, "
                               f"got {segments!r}")
        if max_triangles is None:               # the run's limit (--max-triangles)
            max_triangles = scene.max_triangles
        if max_triangles < 1:
            raise BackendError(f"max_triangles must be >= 1, got {max_triangles}")
        self.scene = scene
        self.segments = int(segments)
        self.max_triangles = int(max_triangles)
        self.declarations_meshed = 0
        self._decls: dict[str, _Decl] = {}
        self._building: list[str] = []
        self._templates: dict[tuple[object, ...], Arrays] = {}
        self._meshes: dict[int, tuple[ir.Mesh, Arrays]] = {}
        self._triangles = 0
        self._pieces = 0
        self._lowerers: dict[type, Callable[[Any, np.ndarray], _Lowered]] = {
            ir.Sphere: self._lower_sphere, ir.Box: self._lower_box,
            ir.Cylinder: self._lower_cylinder, ir.Cone: self._lower_cone,
            ir.Torus: self._lower_torus, ir.Plane: self._lower_plane, ir.Mesh: self._lower_mesh,
            ir.SphereBatch: self._lower_sphere_batch, ir.ConeBatch: self._lower_cone_batch,
            ir.Csg: self._lower_csg, ir.Group: self._lower_group, ir.Ref: self._lower_ref,
            ir.InstanceBatch: self._lower_instances, ir.JuliaFractal: self._lower_pov_only,
            ir.Medium: self._lower_pov_only,
        }

    # -- public -------------------------------------------------------------------------------

    def build(self, placed: ir.Placed) -> Manifold:
        """Evaluate one placed shape (its own transform included) into a Manifold."""
        self._triangles = 0
        self._pieces = 0
        low = self.lower(placed, ir.IDENTITY)
        if low.open:
            raise BackendError("an open surface mesh (solid = false) is not a solid", placed.origin)
        if low.node is None:
            return Manifold()
        return self.evaluate(low.node)

    def build_scene(self) -> SceneGeometry:
        """Every object of the scene (camera, lights and ground plane ignored)."""
        self._triangles = 0
        self._pieces = 0
        parts: list[_Node] = []
        opened: list[Arrays] = []
        for p in self.scene.objects:
            low = self.lower(p, ir.IDENTITY)
            opened.extend(low.open)
            if low.node is not None:
                parts.append(low.node)
        solid = self.evaluate(_Union(parts)) if parts else Manifold()
        verts, faces = _concat(opened)
        return SceneGeometry(solid, verts, faces.astype(np.int32))

    def bounds(self, placed: ir.Placed, world: np.ndarray = ir.IDENTITY) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box (lo, hi) of a placed shape's lowered triangles under ``world``."""
        self._triangles = 0
        self._pieces = 0
        low = self.lower(placed, world)
        boxes = [_node_bbox(low.node)] if low.node is not None else []
        boxes += [(v.min(axis=0), v.max(axis=0)) for v, f in low.open if len(v)]
        if not boxes:
            raise BackendError("an empty shape has no extent")
        return (np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0))

    # -- lowering -----------------------------------------------------------------------------

    def lower(self, placed: ir.Placed, world: np.ndarray) -> _Lowered:
        """Lower a placed shape under the parent's world matrix (errors get its source span)."""
        try:
            m = world @ _check_transform(placed.transform)
            fn = self._lowerers.get(type(placed.shape))
            if fn is None:
                raise BackendError(f"cannot mesh a {type(placed.shape).__name__}")
            check_time()
            low = fn(placed.shape, m)
            if low.node is not None and placed.origin is not None:
                _stamp(low.node, placed.origin)
            return low
        except (BackendError, LimitExceeded) as exc:
            raise exc.with_span(placed.origin)
        except ValueError as exc:
            raise BackendError(f"cannot mesh {_describe(placed)}: {exc}", placed.origin) from None

    def _count(self, n: int, faces: int, what: str) -> None:
        predicted = self._triangles + n * faces
        if predicted > self.max_triangles:
            raise BackendError(f"{what} would need {predicted:,} triangles, more than the limit of "
                               f"{self.max_triangles:,}",
                               hint="lower the detail, or raise the limit with --max-triangles N")
        self._pieces += n
        need = predicted * MANIFOLD_BYTES_PER_TRIANGLE + self._pieces * MANIFOLD_BYTES_PER_PART
        check_memory(need, f"meshing {what}", self.scene.max_memory, None,
                     "the detail (fewer objects, segments or L-system iterations)")
        self._triangles = predicted

    def _template(self, key: tuple[object, ...], make: Callable[[], Manifold]) -> Arrays:
        if key not in self._templates:
            self._templates[key] = mesh_arrays(make())
        return self._templates[key]

    def _sphere_template(self) -> Arrays:
        return self._template(("sphere",), lambda: Manifold.sphere(1.0, self.segments))

    def _leaf(self, verts: np.ndarray, faces: np.ndarray, m: np.ndarray, what: str) -> _Lowered:
        self._count(1, len(faces), what)
        return _Lowered(_single(verts, faces, m))

    def _lower_sphere(self, s: ir.Sphere, m: np.ndarray) -> _Lowered:
        _positive(s.radius, "sphere radius")
        v, f = self._sphere_template()
        low = self._leaf(v * s.radius, f, m, "a sphere")
        a = m[:3, :3]
        scale = abs(np.linalg.det(a)) ** (1 / 3)
        if np.allclose(a @ a.T, np.eye(3) * scale ** 2, rtol=0, atol=1e-12 * scale ** 2):
            items = low.node
            assert isinstance(items, _Items)
            items.centers = m[:3, 3][None].copy()
            items.radii = np.array([s.radius * scale])
        return low

    def _lower_box(self, s: ir.Box, m: np.ndarray) -> _Lowered:
        size = np.asarray(s.size, dtype=float)
        if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
            raise BackendError(f"box size must be three positive numbers, got {s.size}")
        v, f = self._template(("cube",), lambda: Manifold.cube((1.0, 1.0, 1.0), center=True))
        return self._leaf(v * size, f, m, "a box")

    def _cone_template(self, r1: float, r2: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit-height cone along +y: (verts, faces, per-vertex radius factor selector)."""
        kind = (r1 > 0, r2 > 0)
        lo, hi = (1.0 if kind[0] else 0.0), (1.0 if kind[1] else 0.0)
        v, f = self._template(("cone", kind), lambda: Manifold.cylinder(
            1.0, lo, hi, self.segments))
        # manifold builds along +z; rotate -90 degrees about x so that +z becomes +y
        v = np.column_stack([v[:, 0], v[:, 2], -v[:, 1]])
        return v, f, v[:, 1] > 0.5

    def _cone_verts(self, h: float, r1: float, r2: float) -> Arrays:
        v, f, top = self._cone_template(r1, r2)
        r = np.where(top, r2, r1)[:, None]
        return np.column_stack([v[:, 0:1] * r, v[:, 1:2] * h, v[:, 2:3] * r]), f

    def _lower_cylinder(self, s: ir.Cylinder, m: np.ndarray) -> _Lowered:
        _positive(s.height, "cylinder height")
        _positive(s.radius, "cylinder radius")
        v, f = self._cone_verts(s.height, s.radius, s.radius)
        return self._leaf(v, f, m, "a cylinder")

    def _lower_cone(self, s: ir.Cone, m: np.ndarray) -> _Lowered:
        _positive(s.height, "cone height")
        if not (np.isfinite(s.r1) and np.isfinite(s.r2)) or s.r1 < 0 or s.r2 < 0 or (
                s.r1 == 0 and s.r2 == 0):
            raise BackendError(f"cone radii must be >= 0 and not both 0, got {s.r1}, {s.r2}")
        v, f = self._cone_verts(s.height, s.r1, s.r2)
        return self._leaf(v, f, m, "a cone")

    def _lower_torus(self, s: ir.Torus, m: np.ndarray) -> _Lowered:
        _positive(s.minor, "torus minor radius")
        if not (np.isfinite(s.major) and s.major > s.minor):
            raise BackendError(f"a torus needs major radius > minor radius to be a closed solid, "
                               f"got {s.major} and {s.minor}")
        n = self.segments

        def make() -> Manifold:
            circle = manifold3d.CrossSection.circle(s.minor, n).translate((s.major, 0.0))
            return Manifold.revolve(circle, n)

        v, f = self._template(("torus", s.major, s.minor), make)
        # revolve's axis is +z; the IR torus lies in the xz plane (axis +y)
        v = np.column_stack([v[:, 0], v[:, 2], -v[:, 1]])
        return self._leaf(v, f, m, "a torus")

    def _lower_plane(self, s: ir.Plane, m: np.ndarray) -> _Lowered:
        raise BackendError("an infinite plane cannot be meshed; use it inside an intersection or "
                           "as a cutter in a difference")

    def _lower_pov_only(self, s: object, m: np.ndarray) -> _Lowered:
        kind = "a Julia fractal" if isinstance(s, ir.JuliaFractal) else "a participating medium"
        raise BackendError(f"{kind} exists only in POV-Ray output; it cannot be meshed "
                           "(write a .pov file instead)")

    def _mesh_arrays_of(self, s: ir.Mesh) -> Arrays:
        got = self._meshes.get(id(s))
        if got is not None:
            return got[1]
        v = np.asarray(s.vertices, dtype=float)
        f = np.asarray(s.faces)
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
            raise BackendError(f"a mesh needs (V, 3) vertices and (F, 3) faces, got {v.shape} "
                               f"and {f.shape}")
        if not np.all(np.isfinite(v)):
            raise BackendError("a mesh has non-finite vertices")
        if len(f) and (f.min() < 0 or f.max() >= len(v)):
            raise BackendError(f"mesh face indices must lie in 0..{len(v) - 1}")
        f = f.astype(np.int64)
        if s.solid:
            # seams with duplicated vertices are welded by position
            solid = _from_mesh(_mesh64(v, f).merge())
            if solid is None:
                raise BackendError("a mesh marked solid is not closed and manifold")
            v, f = mesh_arrays(solid)
        self._meshes[id(s)] = (s, (v, f.astype(np.int64)))
        return v, f

    def _lower_mesh(self, s: ir.Mesh, m: np.ndarray) -> _Lowered:
        v, f = self._mesh_arrays_of(s)
        if not s.solid:
            self._count(1, len(f), "an open mesh")
            fo = f[:, ::-1] if np.linalg.det(m[:3, :3]) < 0 else f
            return _Lowered(None, [(_place(v, m), fo)])
        if len(f) == 0:
            return _Lowered(None)
        return self._leaf(v, f, m, "a mesh")

    def _lower_sphere_batch(self, s: ir.SphereBatch, m: np.ndarray) -> _Lowered:
        c = np.asarray(s.centers, dtype=float).reshape(-1, 3)
        r = np.asarray(s.radii, dtype=float).reshape(-1)
        if len(c) != len(r):
            raise BackendError(f"a sphere batch has {len(c)} centres but {len(r)} radii")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r))) or np.any(r < 0):
            raise BackendError("sphere batch radii must be finite and >= 0")
        keep = r > 0
        c, r = c[keep], r[keep]
        if len(r) == 0:
            return _Lowered(None)
        v, f = self._sphere_template()
        self._count(len(r), len(f), f"a batch of {len(r)} spheres")
        verts = _place(c[:, None, :] + r[:, None, None] * v[None], m)
        flip = np.full(len(r), np.linalg.det(m[:3, :3]) < 0)
        items = _Items(verts, f, flip)
        a = m[:3, :3]
        scale = abs(np.linalg.det(a)) ** (1 / 3)
        if np.allclose(a @ a.T, np.eye(3) * scale ** 2, rtol=0, atol=1e-12 * scale ** 2):
            items.centers, items.radii = _place(c, m), r * scale
        return _Lowered(items)

    def _lower_cone_batch(self, s: ir.ConeBatch, m: np.ndarray) -> _Lowered:
        try:
            a, b, r0, r1, _ = s.checked()
        except ValueError as exc:
            raise BackendError(str(exc)) from None
        length = np.linalg.norm(b - a, axis=1)
        keep = (length > 0) & ((r0 > 0) | (r1 > 0))
        parts: list[_Node] = []
        for lo_pos, hi_pos in ((True, True), (True, False), (False, True)):
            sel = keep & ((r0 > 0) == lo_pos) & ((r1 > 0) == hi_pos)
            if np.any(sel):
                parts.append(self._cones(a[sel], b[sel], r0[sel], r1[sel], m, lo_pos, hi_pos))
        if s.joints:
            joint = joint_mask(a, b, r0, r1, keep)
            if np.any(joint):
                sb = ir.SphereBatch(a[joint], r0[joint], np.zeros(int(joint.sum()), np.int32))
                low = self._lower_sphere_batch(sb, m)
                if low.node is not None:
                    parts.append(low.node)
        if not parts:
            return _Lowered(None)
        return _Lowered(parts[0] if len(parts) == 1 else _Union(parts))

    def _cones(self, a: np.ndarray, b: np.ndarray, r0: np.ndarray, r1: np.ndarray,
               m: np.ndarray, lo_pos: bool, hi_pos: bool) -> _Items:
        v, f, top = self._cone_template(1.0 if lo_pos else 0.0, 1.0 if hi_pos else 0.0)
        self._count(len(a), len(f), f"a batch of {len(a)} cones")
        d = b - a
        frames = segment_frames(d)                                   # (N, 3, 3), columns u, v, w
        radius = np.where(top[None, :], r1[:, None], r0[:, None])         # (N, V)
        local = np.stack([v[None, :, 0] * radius, -v[None, :, 2] * radius,
                          np.broadcast_to(v[None, :, 1], radius.shape)], axis=2)
        length = np.linalg.norm(d, axis=1)
        local[:, :, 2] *= length[:, None]
        verts = a[:, None, :] + np.einsum("nij,nvj->nvi", frames, local)
        flip = np.full(len(a), np.linalg.det(m[:3, :3]) < 0)
        return _Items(_place(verts, m), f, flip)

    def _lower_csg(self, s: ir.Csg, m: np.ndarray) -> _Lowered:
        if not s.children:
            return _Lowered(None)
        planes: list[tuple[int, np.ndarray, float]] = []
        lowered: list[tuple[int, _Lowered]] = []
        for i, child in enumerate(s.children):
            plane = self.as_plane(child, m)
            if plane is not None:
                planes.append((i, *plane))
            else:
                lowered.append((i, self.lower(child, m)))
        if any(low.open for _, low in lowered):
            raise BackendError(f"an open surface mesh (solid = false) cannot take part in a "
                               f"{s.op.value}")
        if planes and s.op is ir.CsgOp.UNION:
            raise BackendError("a union with an infinite plane is infinite and cannot be meshed")
        if planes and s.op is ir.CsgOp.DIFFERENCE and planes[0][0] == 0:
            raise BackendError("an infinite plane cannot be meshed (it is the first operand of "
                               "a difference)")
        nodes = [(i, low.node) for i, low in lowered]
        if s.op is ir.CsgOp.UNION:
            kept = [n for _, n in nodes if n is not None]
            return _Lowered(_Union(kept) if kept else None)
        if s.op is ir.CsgOp.INTERSECTION:
            return self._intersection(nodes, planes)
        return self._difference(nodes, planes)

    def as_plane(self, child: ir.Placed, m: np.ndarray) -> tuple[np.ndarray, float] | None:
        """The world half-space of a CSG operand that is a plane (directly or through a Ref)."""
        shape, mat = child.shape, m @ _check_transform(child.transform)
        seen = 0
        while isinstance(shape, ir.Ref) and seen < 64:
            decl = self.scene.declarations.get(shape.name)
            if decl is None:
                return None
            shape, mat = decl.shape, mat @ _check_transform(decl.transform)
            seen += 1
        if isinstance(shape, ir.Plane):
            return transform_plane(shape.normal, shape.offset, mat)
        return None

    def _plane_items(self, planes: list[tuple[int, np.ndarray, float]],
                     lo: np.ndarray, hi: np.ndarray) -> list[_Node]:
        v, f = self._template(("cube",), lambda: Manifold.cube((1.0, 1.0, 1.0), center=True))
        out: list[_Node] = []
        for _, n, d in planes:
            self._count(1, len(f), "a half-space")
            out.append(_single(v, f, halfspace_box(n, d, lo, hi)))
        return out

    def _intersection(self, nodes: list[tuple[int, _Node | None]],
                      planes: list[tuple[int, np.ndarray, float]]) -> _Lowered:
        if not nodes:
            raise BackendError("an intersection of infinite planes only cannot be meshed")
        if any(n is None for _, n in nodes):
            return _Lowered(None)                       # an empty operand empties the result
        finite = [n for _, n in nodes if n is not None]
        if planes:
            boxes = [_node_bbox(n) for n in finite]
            lo = np.max([b[0] for b in boxes], axis=0)
            hi = np.min([b[1] for b in boxes], axis=0)
            if np.any(lo > hi):
                return _Lowered(None)
            finite += self._plane_items(planes, lo, hi)
        return _Lowered(finite[0] if len(finite) == 1 else _Op(ir.CsgOp.INTERSECTION, finite))

    def _difference(self, nodes: list[tuple[int, _Node | None]],
                    planes: list[tuple[int, np.ndarray, float]]) -> _Lowered:
        first = nodes[0][1]
        if first is None:
            return _Lowered(None)
        rest = [n for _, n in nodes[1:] if n is not None]
        if planes:
            lo, hi = _node_bbox(first)
            rest += self._plane_items(planes, lo, hi)
        if not rest:
            return _Lowered(first)
        return _Lowered(_Op(ir.CsgOp.DIFFERENCE, [first, _Union(rest)]))

    def _lower_group(self, s: ir.Group, m: np.ndarray) -> _Lowered:
        nodes: list[_Node] = []
        opened: list[Arrays] = []
        for child in s.children:
            low = self.lower(child, m)
            opened.extend(low.open)
            if low.node is not None:
                nodes.append(low.node)
        node: _Node | None = None
        if nodes:
            node = nodes[0] if len(nodes) == 1 else _Union(nodes)
        return _Lowered(node, opened)

    def _declaration(self, name: str) -> _Decl:
        if name in self._decls:
            return self._decls[name]
        if name in self._building:
            chain = " -> ".join(self._building[self._building.index(name):] + [name])
            raise BackendError(f"declaration '{name}' uses itself ({chain})")
        decl = self.scene.declarations.get(name)
        if decl is None:
            raise BackendError(f"unknown declaration '{name}'")
        self._building.append(name)
        saved = self._triangles, self._pieces
        try:
            low = self.lower(decl, ir.IDENTITY)
            if low.node is None:
                verts, faces = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
            else:
                verts, faces = mesh_arrays(self.evaluate(low.node))
        finally:
            self._building.pop()
            self._triangles, self._pieces = saved
        self.declarations_meshed += 1
        out = _Decl(verts, faces.astype(np.int64), tuple(low.open))
        self._decls[name] = out
        return out

    def _lower_ref(self, s: ir.Ref, m: np.ndarray) -> _Lowered:
        d = self._declaration(s.name)
        flip = np.linalg.det(m[:3, :3]) < 0
        opened = [(_place(v, m), f[:, ::-1] if flip else f) for v, f in d.open]
        self._count(1, len(d.faces) + sum(len(f) for _, f in d.open), f"a use of '{s.name}'")
        node = _single(d.verts, d.faces, m) if len(d.faces) else None
        return _Lowered(node, opened)

    def _lower_instances(self, s: ir.InstanceBatch, m: np.ndarray) -> _Lowered:
        t = np.asarray(s.transforms, dtype=float)
        if t.ndim != 3 or t.shape[1:] != (4, 4):
            raise BackendError(f"instance transforms must have shape (N, 4, 4), got {t.shape}")
        if len(t) == 0:
            return _Lowered(None)
        if not np.all(np.isfinite(t)):
            raise BackendError("instance transforms contain non-finite numbers")
        d = self._declaration(s.ref)
        mats = np.einsum("ij,njk->nik", m, t)
        det = np.linalg.det(mats[:, :3, :3])
        if np.any(np.abs(det) < 1e-300):
            raise BackendError("an instance transform is singular (a scale of 0)")
        per = len(d.faces) + sum(len(f) for _, f in d.open)
        self._count(len(t), per, f"{len(t)} instances of '{s.ref}'")
        node = None
        if len(d.faces):
            verts = np.einsum("nij,vj->nvi", mats[:, :3, :3], d.verts) + mats[:, None, :3, 3]
            node = _Items(verts, d.faces, det < 0)
        opened = []
        for v, f in d.open:
            pv = np.einsum("nij,vj->nvi", mats[:, :3, :3], v) + mats[:, None, :3, 3]
            fs = np.where((det < 0)[:, None, None], f[None, :, ::-1], f[None])
            opened.append(_flatten(pv, fs))
        return _Lowered(node, opened)

    # -- evaluation ---------------------------------------------------------------------------

    def evaluate(self, node: _Node) -> Manifold:
        """Plan, weld and evaluate a lowered tree (see the module docstring)."""
        root = node if isinstance(node, (_Union, _Op)) else _Union([node])
        items = [it for it in _all_items(root) if it.verts.size]
        if not items:
            return Manifold()
        lo = np.min([it.verts.min(axis=(0, 1)) for it in items], axis=0)
        hi = np.max([it.verts.max(axis=(0, 1)) for it in items], axis=0)
        extent = max(float(np.abs(lo).max()), float(np.abs(hi).max()), 1e-300)
        try:
            if _plan(root, _TOUCH * extent):
                _weld(_all_items(root), _WELD_STEP * extent)
            return _check(_eval(root), "the scene")
        except MemoryError:
            raise out_of_memory("meshing the scene", self.scene.max_memory,
                                lower="the detail") from None


def _stamp(node: _Node, span: SourceSpan) -> None:
    """Give ``span`` to the nodes of a lowered tree that have no origin yet (those lowered
    from a placed shape without one: the parts a generator made)."""
    if isinstance(node, _Items):
        if not node.origins:
            node.origins = ((len(node.verts), span),)
        return
    if node.origin is None:
        node.origin = span
        for c in node.children:
            _stamp(c, span)


def _positive(x: float, what: str) -> None:
    if not (np.isfinite(x) and x > 0):
        raise BackendError(f"{what} must be a positive number, got {x}")


def _describe(p: ir.Placed) -> str:
    kind = type(p.shape).__name__
    return f"'{p.name}' ({kind})" if p.name else f"a {kind}"


def joint_mask(a: np.ndarray, b: np.ndarray, r0: np.ndarray, r1: np.ndarray,
            keep: np.ndarray) -> np.ndarray:
    """Segments (N,) bool that get a joint sphere at their start.

    Every drawn segment with a positive start radius, except where it continues the previous
    segment straight on (same point, direction and radius), as the POV-Ray backend does."""
    need = keep & (r0 > 0)
    if len(a) < 2:
        return need
    d = b - a
    u = d / np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None]
    straight = (np.all(a[1:] == b[:-1], axis=1) & keep[:-1]
                & (np.einsum("ij,ij->i", u[1:], u[:-1]) > 1.0 - 1e-12)
                & np.isclose(r0[1:], r1[:-1], rtol=1e-9, atol=0.0))
    need[1:] &= ~straight
    return need


def _flatten(verts: np.ndarray, faces: np.ndarray) -> Arrays:
    """(N, V, 3) copies and (N, F, 3) per-copy faces as one triangle list."""
    n, nv = verts.shape[:2]
    offs = (np.arange(n, dtype=np.int64) * nv)[:, None, None]
    return verts.reshape(-1, 3), (faces + offs).reshape(-1, 3)


def _concat(parts: list[Arrays]) -> Arrays:
    if not parts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    offs = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    return (np.concatenate([v for v, _ in parts]),
            np.concatenate([f + o for (_, f), o in zip(parts, offs)]).astype(np.int64))


def _all_items(node: _Node) -> list[_Items]:
    if isinstance(node, _Items):
        return [node]
    return [it for c in node.children for it in _all_items(c)]


def _node_bbox(node: _Node) -> tuple[np.ndarray, np.ndarray]:
    """A conservative world bounding box (lo, hi) of a lowered node."""
    if isinstance(node, _Items):
        return node.verts.min(axis=(0, 1)), node.verts.max(axis=(0, 1))
    boxes = [_node_bbox(c) for c in node.children]
    if isinstance(node, _Op) and node.op is ir.CsgOp.INTERSECTION:
        return np.max([b[0] for b in boxes], axis=0), np.min([b[1] for b in boxes], axis=0)
    if isinstance(node, _Op):
        return boxes[0]
    return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)


def _parts(node: _Union) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-part boxes and sphere data of a union: (lo, hi, centres, radii, is_sphere)."""
    lo, hi, cen, rad, sph = [], [], [], [], []
    for c in node.children:
        if isinstance(c, _Items):
            n = len(c.verts)
            lo.append(c.verts.min(axis=1))
            hi.append(c.verts.max(axis=1))
            if c.centers is not None and c.radii is not None:
                cen.append(c.centers)
                rad.append(c.radii)
                sph.append(np.ones(n, dtype=bool))
            else:
                cen.append(np.zeros((n, 3)))
                rad.append(np.zeros(n))
                sph.append(np.zeros(n, dtype=bool))
        else:
            a, b = _node_bbox(c)
            lo.append(a[None])
            hi.append(b[None])
            cen.append(np.zeros((1, 3)))
            rad.append(np.zeros(1))
            sph.append(np.zeros(1, dtype=bool))
    return (np.concatenate(lo), np.concatenate(hi), np.concatenate(cen), np.concatenate(rad),
            np.concatenate(sph))


def _flat_union(node: _Union) -> None:
    """Inline nested unions (union is associative) and merge item sets sharing a template.

    Merging turns 8000 placed boxes into one (8000, 8, 3) array, so that the layering and the
    layer assembly stay vectorised."""
    flat: list[_Node] = []
    for c in node.children:
        if isinstance(c, _Union):
            _flat_union(c)
            flat.extend(c.children)
        else:
            flat.append(c)
    groups: dict[tuple[int, bool], list[_Items]] = {}
    out: list[_Node] = []
    for c in flat:
        if isinstance(c, _Items):
            key = (id(c.faces), c.centers is not None)
            if key not in groups:
                groups[key] = []
                out.append(c)            # placeholder, replaced below
            groups[key].append(c)
        else:
            out.append(c)
    merged = {id(g[0]): _merge_items(g) for g in groups.values()}
    node.children = [merged.get(id(c), c) if isinstance(c, _Items) else c for c in out]


def _merge_items(group: list[_Items]) -> _Items:
    if len(group) == 1:
        return group[0]
    merged = _Items(np.concatenate([g.verts for g in group]), group[0].faces,
                    np.concatenate([g.flip for g in group]),
                    origins=tuple(run for g in group
                                  for run in g.origins or ((len(g.verts), None),)))
    centers = [g.centers for g in group if g.centers is not None]
    radii = [g.radii for g in group if g.radii is not None]
    if len(centers) == len(radii) == len(group):
        merged.centers, merged.radii = np.concatenate(centers), np.concatenate(radii)
    return merged


def _plan(node: _Union | _Op, eps: float) -> bool:
    """Compute the layers of every union; return whether any boolean will run.

    Bare item sets under an operation are wrapped in unions first, so that overlapping items
    of one batch are unioned before the operation sees them."""
    if isinstance(node, _Op):
        node.children = [_Union([c]) if isinstance(c, _Items) else c for c in node.children]
        for c in node.children:
            _plan(c, eps)  # type: ignore[arg-type]
        return True
    _flat_union(node)
    booleans = False
    for c in node.children:
        if not isinstance(c, _Items):
            booleans |= _plan(c, eps)
    if node.children:
        lo, hi, cen, rad, sph = _parts(node)
        try:
            edges = _overlaps(lo, hi, cen, rad, sph, eps)
        except _TooDense as err:
            raise BackendError(f"more than {_MAX_OVERLAPS:,} pairs of overlapping parts in one "
                               "union: too dense to mesh", _part_origin(node, err.part),
                               hint="fewer or smaller parts where they crowd together"
                               ) from None
        node.layers = _layers(len(lo), edges)
        booleans |= int(node.layers.max()) > 0
    return booleans


def _weld(items: list[_Items], tol: float) -> None:
    """Snap nearly equal coordinates to one value per axis, in place (see module docstring)."""
    sizes = [it.verts.size // 3 for it in items]
    if sum(sizes) == 0:
        return
    for axis in range(3):
        vals = np.concatenate([it.verts[..., axis].ravel() for it in items])
        order = np.argsort(vals, kind="stable")
        s = vals[order]
        brk = np.empty(len(s), dtype=bool)
        brk[0] = True
        brk[1:] = np.diff(s) > tol
        start = np.flatnonzero(brk)
        stop = np.append(start[1:], len(s)) - 1
        ok = (s[stop] - s[start]) <= _WELD_SPAN * tol
        cid = np.cumsum(brk) - 1
        s = np.where(ok[cid], s[start][cid], s)
        vals[order] = s
        pos = 0
        for it, n in zip(items, sizes):
            it.verts[..., axis] = vals[pos:pos + n].reshape(it.verts.shape[:-1])
            pos += n


def _eval(node: _Node) -> Manifold:
    if isinstance(node, _Union):
        return _eval_union(node)
    assert isinstance(node, _Op)
    parts = [_eval(c) for c in node.children]
    if node.op is ir.CsgOp.INTERSECTION:
        return _check(Manifold.batch_boolean(parts, manifold3d.OpType.Intersect), "an intersection")
    return _check(parts[0] - parts[1], "a difference")


def _eval_union(node: _Union) -> Manifold:
    """Layered union (see the module docstring): one batch union of the composed layers."""
    if not node.children:
        return Manifold()
    assert node.layers is not None
    layers = [_layer(node, k) for k in range(int(node.layers.max()) + 1)]
    if len(layers) == 1:
        return _check(layers[0], "a union")
    return _check(Manifold.batch_boolean(layers, manifold3d.OpType.Add), "a union")


def _layer(node: _Union, k: int) -> Manifold:
    """The parts of layer ``k`` (pairwise disjoint) as one Manifold built from their arrays."""
    assert node.layers is not None
    arrays: list[Arrays] = []
    solids: list[Manifold] = []
    pos = 0
    for c in node.children:
        n = len(c.verts) if isinstance(c, _Items) else 1
        sel = node.layers[pos:pos + n] == k
        pos += n
        if not np.any(sel):
            continue
        if isinstance(c, _Items):
            faces = np.where(c.flip[sel][:, None, None], c.faces[None, :, ::-1], c.faces[None])
            arrays.append(_flatten(c.verts[sel], faces))
        else:
            solids.append(_eval(c))
    if len(solids) == 1 and not arrays:
        return solids[0]
    v, f = _concat(arrays + [mesh_arrays(m) for m in solids])
    return _to_manifold(v, f, "a part")


# ---------------------------------------------------------------------------------------------
# Module-level API.


def to_manifold(placed: ir.Placed, scene: ir.Scene, *, segments: int = 48) -> Manifold:
    """Evaluate one placed IR shape (transform included) into a Manifold.

    Parameters
    ----------
    placed : ir.Placed
        Any solid shape; planes only inside intersections/differences.
    scene : ir.Scene
        Supplies the declarations that ``Ref`` and ``InstanceBatch`` name.
    segments : int
        Segments around a full circle.

    Returns
    -------
    manifold3d.Manifold
        In procc's own coordinates (y up, left-handed numbers).
    """
    return ManifoldBuilder(scene, segments=segments).build(placed)


def scene_manifold(scene: ir.Scene, *, segments: int = 48) -> Manifold:
    """The union of every object of ``scene`` (ground plane, lights and camera ignored)."""
    geo = ManifoldBuilder(scene, segments=segments).build_scene()
    if len(geo.open_faces):
        raise BackendError("the scene contains open surface meshes (solid = false), which are "
                           "not solids")
    return geo.solid


def scene_geometry(scene: ir.Scene, *, segments: int = 48,
                   max_triangles: int | None = None) -> SceneGeometry:
    """Solid union of the scene's objects plus its open surface meshes (see SceneGeometry)."""
    return ManifoldBuilder(scene, segments=segments, max_triangles=max_triangles).build_scene()


# ---------------------------------------------------------------------------------------------
# Export precision (see the module docstring).


def weld(verts: np.ndarray, faces: np.ndarray) -> Arrays:
    """One vertex per position: vertices at equal coordinates (parts of a solid that touch
    at a point or along an edge) become the first of them; the order is otherwise kept.

    Parameters
    ----------
    verts : ndarray, shape (V, 3)
    faces : ndarray, shape (F, 3), integer

    Returns
    -------
    vertices : ndarray, shape (U, 3)
    faces : ndarray, shape (F, 3), int64
    """
    v = np.asarray(verts, dtype=float)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(v) == 0:
        return v.reshape(0, 3), f
    _, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    if len(first) == len(v):
        return v, f
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return v[np.sort(first)], rank[inverse.reshape(-1)][f]


def round_significant(a: np.ndarray, digits: int) -> np.ndarray:
    """``a`` rounded to ``digits`` significant decimal digits (what ``%.{digits}g`` keeps)."""
    a = np.asarray(a, dtype=float)
    mag = np.abs(a)
    exp = np.floor(np.log10(np.where(mag > 0, mag, 1.0)))
    scale = 10.0 ** (digits - 1 - exp)
    return np.where(mag > 0, np.round(a * scale) / scale, 0.0)


def rounding_defects(verts: np.ndarray, faces: np.ndarray, *,
                     exact: bool = False) -> dict[str, int]:
    """What a mesh reader finds in a file of this mesh: the worse of float32 and 10 digits.

    Vertices are rounded and merged by rounded position, as trimesh and slicers do.

    Parameters
    ----------
    verts : ndarray, shape (V, 3)
    faces : ndarray, shape (F, 3), integer
    exact : bool
        Merge by exact position instead (no rounding): the baseline that rounding adds to.

    Returns
    -------
    dict
        ``merged`` (vertices lost to merging), ``degenerate`` (triangles with a repeated
        vertex or of zero area), ``open_edges`` (shared by one face), ``nonmanifold_edges``
        (by more than two), ``misoriented_edges`` (two faces running the same way).
    """
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    v = np.asarray(verts, dtype=float)
    out = dict.fromkeys(_DEFECTS, 0)
    if len(f) == 0:
        return out
    roundings = [v] if exact else [v.astype(np.float32).astype(float),
                                   round_significant(v, _TEXT_DIGITS)]
    for r in roundings:
        uniq, inverse = np.unique(r, axis=0, return_inverse=True)
        g = inverse.reshape(-1)[f]
        found = _topology_defects(uniq, g)
        found["merged"] = len(np.unique(f)) - len(np.unique(g))
        out = {k: max(out[k], found[k]) for k in _DEFECTS}
    return out


def _topology_defects(v: np.ndarray, f: np.ndarray) -> dict[str, int]:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    repeated = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = max(len(v), 1)
    lo, hi = directed.min(axis=1), directed.max(axis=1)
    _, ucount = np.unique(lo * n + hi, return_counts=True)
    _, dcount = np.unique(directed[:, 0] * n + directed[:, 1], return_counts=True)
    return {"degenerate": int(np.count_nonzero(repeated | (area == 0))),
            "open_edges": int(np.count_nonzero(ucount == 1)),
            "nonmanifold_edges": int(np.count_nonzero(ucount > 2)),
            "misoriented_edges": int(np.count_nonzero(dcount > 1))}


_DEFECTS = ("merged", "degenerate", "open_edges", "nonmanifold_edges", "misoriented_edges")


def export_solid(m: Manifold) -> Manifold:
    """``m`` ready to be written to a mesh file (see the module docstring).

    Returns ``m`` itself when rounding adds no defect to those its exactly merged mesh has
    (parts touching at a point or along an edge); otherwise the copy, cleaned at a coarser
    precision, with the fewest defects (``m`` if none is better).
    """
    if m.is_empty():
        return m
    v, f = mesh_arrays(m)
    base = sum(rounding_defects(v, f, exact=True).values())
    best, worst = m, sum(rounding_defects(v, f).values())
    for precision in _CLEAN_PRECISIONS:
        if worst <= base:
            break
        try:
            cleaned = _check(m.with_precision(precision).remove_degenerates(), "a clean-up")
        except BackendError:
            continue
        count = sum(rounding_defects(*mesh_arrays(cleaned)).values())
        if count < worst:
            best, worst = cleaned, count
    return best
