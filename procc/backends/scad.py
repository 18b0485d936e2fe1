"""Emit stage, OpenSCAD backend: turns an IR Scene into deterministic OpenSCAD 2021.01 text.

Modes
-----
``"csg"``
    A readable CSG tree: native primitives, ``union() / difference() / intersection()``,
    ``translate / rotate / scale`` where a transform is only that (``multmatrix`` otherwise),
    declared shapes as ``module P_name() { … }`` called once per use (unrolled, never
    recursive), materials as ``color([r, g, b, a])``.
``"mesh"``
    The whole scene is evaluated by manifold3d (procc.meshing) and written as one
    ``polyhedron()``; OpenSCAD's CGAL then has no boolean left to do (a union of 1000 cubes:
    18.6 s as CSG, 0.27 s as one polyhedron).  Open surface meshes follow as a second
    polyhedron, which previews but cannot be rendered by CGAL.
``"auto"``
    ``"csg"`` when the scene has at most 200 primitives in all (declarations counted once per
    use, a batch counting one per item, cone joints included) and no batch of more than 200
    items; ``"mesh"`` otherwise.

Coordinates and winding
-----------------------
procc is y-up and left-handed; OpenSCAD is z-up and right-handed.  The map
``(x, y, z) -> (x, z, y)`` converts both (it is a reflection).  In csg mode it is one outer
``multmatrix([[1,0,0,0],[0,0,1,0],[0,1,0,0],[0,0,0,1]])`` around everything, and everything
inside is written in procc's own frame: a procc cylinder along +y is
``rotate([-90, 0, 0]) cylinder(…)`` (that rotation takes +z to +y).  In mesh mode the points
are mapped directly.

OpenSCAD wants polyhedron faces *clockwise* seen from outside (a polyhedron that reaches the
output without a boolean keeps its winding: counter-clockwise faces come out inside-out).
The IR stores faces counter-clockwise.  Under the reflecting map of mesh mode a
counter-clockwise face becomes clockwise, so mesh mode writes the IR's vertex order unchanged;
in csg mode the points stay in procc's frame (OpenSCAD's multmatrix re-winds mirrored
polyhedra itself), so the vertex order is reversed there.  Both were checked by rendering to
STL with OpenSCAD 2021.01: positive signed volume and a cone's tip at +z.

The ground plane, camera and lights are not written.  Output is deterministic: one number
formatter (procc.backends._fmt), stable order, no timestamps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from procc import meshing
from procc.backends._fmt import (array_rows, check_finite, header_text, int_rows, num,
                                 unique_idents, vec)
from procc.compiler import ir
from procc.errors import BackendError

AUTO_LIMIT = 200          # primitives (and largest batch) up to which "auto" writes CSG
_SWAP = "multmatrix(m=[[1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])"
_TOL = 1e-9               # tolerance of the translate/rotate/scale decomposition
_INDENT = "  "
_CHUNK = 65536            # rows formatted per C-level % call


@dataclass
class _Ctx:
    scene: ir.Scene
    segments: int
    used: set[str] = field(default_factory=set)
    builder: meshing.ManifoldBuilder | None = None
    modules: dict[str, str] = field(default_factory=dict)
    owners: list[str] = field(default_factory=list)     # names of the objects being written

    def __post_init__(self) -> None:
        # one module name per declaration, distinct even where two names sanitise alike
        # (an imported `nsx.tree` and a local `nsx_tree`)
        self.modules = unique_idents(self.scene.declarations, "P_", set())

    def geometry(self) -> meshing.ManifoldBuilder:
        """A manifold builder, for the bounding boxes that half-space boxes need."""
        if self.builder is None:
            self.builder = meshing.ManifoldBuilder(self.scene, segments=self.segments)
        return self.builder


# ---------------------------------------------------------------------------------------------
# Formatting helpers.


def _denoise(a: np.ndarray) -> np.ndarray:
    """Zero the entries of each row below 1e-12 of the row's largest (rotation round-off)."""
    a = np.asarray(a, dtype=float)
    if a.size == 0:
        return a
    big = np.abs(a).max(axis=-1, keepdims=True)
    return np.where(np.abs(a) < 1e-12 * big, 0.0, a)


def _v(x: np.ndarray | tuple[float, ...] | list[float]) -> str:
    """An OpenSCAD vector, with round-off noise (as ``6.1e-17`` beside 1) written as 0."""
    return vec(_denoise(np.asarray(x, dtype=float)), brackets="[]")


def _matrix(m: np.ndarray) -> str:
    return "[" + ", ".join(_v(row) for row in np.asarray(m, dtype=float)) + "]"


def _checked(a: np.ndarray, what: str) -> None:
    """``_fmt.check_finite`` as a BackendError."""
    try:
        check_finite(a, what)
    except ValueError as exc:
        raise BackendError(str(exc)) from None


def _fill(template: str, values: np.ndarray) -> list[str]:
    """Format ``template`` (``#`` per column) for every row of ``values``, vectorised.

    Numbers are written as ``_fmt.num`` writes them (10 significant digits, no ``-0``,
    exponents without padding)."""
    vals = np.asarray(values, dtype=float)
    if vals.size == 0:
        return []
    _checked(vals, "numbers")
    rows = _denoise(vals.reshape(len(vals), -1))
    strs = np.char.mod("%.10g", np.where(rows == 0, 0.0, rows))
    for a, b in (("e+0", "e"), ("e+", "e"), ("e-0", "e-")):
        strs = np.char.replace(strs, a, b)
    fmt = template.replace("%", "%%").replace("#", "%s")
    rows = strs
    out: list[str] = []
    for start in range(0, len(rows), _CHUNK):
        chunk = rows[start:start + _CHUNK]
        # one C-level % per chunk of rows instead of one Python format per row
        out += (((fmt + "\n") * len(chunk)) % tuple(chunk.ravel().tolist()))[:-1].split("\n")
    return out


def _euler(r: np.ndarray) -> np.ndarray:
    """Angles (degrees) of OpenSCAD's ``rotate([x, y, z])`` (x, then y, then z) giving ``r``."""
    sy = -float(r[2, 0])
    b = np.arcsin(np.clip(sy, -1.0, 1.0))
    if abs(np.cos(b)) > 1e-9:
        a = np.arctan2(r[2, 1], r[2, 2])
        c = np.arctan2(r[1, 0], r[0, 0])
    else:
        a = np.arctan2(-r[1, 2], r[1, 1])
        c = 0.0
    deg = np.degrees([a, b, c])
    return np.where(np.abs(deg) < 1e-9, 0.0, deg)


def scad_transform(m: np.ndarray) -> str:
    """The OpenSCAD modifier chain for a (4, 4) transform ('' for the identity).

    ``translate(t) rotate(a) scale(s)`` when the matrix is exactly that product (to 1e-9),
    otherwise one ``multmatrix(m=…)``."""
    m = np.asarray(m, dtype=float)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise BackendError("a transform must be a finite 4x4 matrix")
    _checked(m, "transform numbers")
    if ir.is_identity(m):
        return ""
    lin, t = m[:3, :3], m[:3, 3]
    s = np.linalg.norm(lin, axis=0)
    if np.all(s > 0) and np.linalg.det(lin) > 0 and np.abs(m[3] - (0, 0, 0, 1)).max() < 1e-12:
        ang = _euler(lin / s)
        rebuilt = ir.translate(t) @ ir.rotate(ang) @ ir.scale(s)
        if np.abs(rebuilt - m).max() <= _TOL * max(1.0, float(np.abs(m).max())):
            parts = []
            if np.any(np.abs(t) > 0):
                parts.append(f"translate({_v(t)})")
            if np.any(ang != 0):
                parts.append(f"rotate({_v(ang)})")
            if np.any(np.abs(s - 1) > 1e-12):
                parts.append(f"scale({_v(s)})")
            return " ".join(parts) + " " if parts else ""
    return f"multmatrix(m={_matrix(m)}) "


def _color(ctx: _Ctx, material: str | None) -> str:
    mat = ctx.scene.materials.get(material) if material else None
    if mat is None:
        return ""
    alpha = min(max(1.0 - mat.transmit, 0.0), 1.0)
    return f"color({_v((*mat.color, alpha))}) "


def _block(head: str, body: list[str]) -> list[str]:
    """``head { body }`` with the body indented (one statement when the body is empty)."""
    if not body:
        return [head + " {}"]
    return [head + " {"] + [_INDENT + line for line in body] + ["}"]


def _prefix(prefix: str, stmt: list[str]) -> list[str]:
    return [prefix + stmt[0]] + stmt[1:] if prefix else stmt


# ---------------------------------------------------------------------------------------------
# Shape emitters (procc's own frame; the outer multmatrix does the axis swap).


def emit_sphere(s: ir.Sphere, ctx: _Ctx) -> list[str]:
    return [f"sphere(r={num(s.radius)});"]


def emit_box(s: ir.Box, ctx: _Ctx) -> list[str]:
    return [f"cube(size={_v(s.size)}, center=true);"]


def emit_cylinder(s: ir.Cylinder, ctx: _Ctx) -> list[str]:
    return [f"rotate([-90, 0, 0]) cylinder(h={num(s.height)}, r={num(s.radius)});"]


def emit_cone(s: ir.Cone, ctx: _Ctx) -> list[str]:
    return [f"rotate([-90, 0, 0]) cylinder(h={num(s.height)}, r1={num(s.r1)}, r2={num(s.r2)});"]


def emit_torus(s: ir.Torus, ctx: _Ctx) -> list[str]:
    return [f"rotate([-90, 0, 0]) rotate_extrude() translate([{num(s.major)}, 0]) "
            f"circle(r={num(s.minor)});"]


def emit_plane(s: ir.Plane, ctx: _Ctx) -> list[str]:
    raise BackendError("an infinite plane cannot be written to OpenSCAD on its own; use it "
                       "inside an intersection or as a cutter in a difference")


def emit_pov_only(s: object, ctx: _Ctx) -> list[str]:
    kind = "a Julia fractal" if isinstance(s, ir.JuliaFractal) else "a participating medium"
    raise BackendError(f"{kind} exists only in POV-Ray output; OpenSCAD cannot show it")


def emit_mesh(s: ir.Mesh, ctx: _Ctx) -> list[str]:
    v = np.asarray(s.vertices, dtype=float)
    f = np.asarray(s.faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise BackendError(f"a mesh needs (V, 3) vertices and (F, 3) faces, got {v.shape} and "
                           f"{f.shape}")
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        raise BackendError(f"mesh face indices must lie in 0..{len(v) - 1}")
    # procc frame inside the outer mirror: OpenSCAD wants clockwise faces, the IR has
    # counter-clockwise ones (see the module docstring)
    return _polyhedron(v, f[:, ::-1])


def _polyhedron(points: np.ndarray, faces: np.ndarray) -> list[str]:
    try:
        pts = array_rows(points, digits=10, brackets="[]")
    except ValueError as exc:
        raise BackendError(f"cannot write a polyhedron: {exc}") from None
    tri = int_rows(faces, brackets="[]")
    return (["polyhedron(points=["] + [_INDENT + line for line in pts.split("\n")]
            + ["], faces=["] + [_INDENT + line for line in tri.split("\n")]
            + ["], convexity=10);"])


def _batch_colors(ctx: _Ctx, n: int, material_index: np.ndarray,
                  materials: tuple[str | None, ...]) -> list[str]:
    mi = np.asarray(material_index, dtype=np.int64).reshape(-1)
    if mi.shape != (n,):
        raise BackendError(f"material_index must have shape ({n},), got {mi.shape}")
    if n and (mi.min() < 0 or mi.max() >= len(materials)):
        raise BackendError(f"material_index must lie in 0..{len(materials) - 1}")
    table = [_color(ctx, m) for m in materials]
    return [table[k] for k in mi.tolist()]


def emit_sphere_batch(s: ir.SphereBatch, ctx: _Ctx) -> list[str]:
    c = np.asarray(s.centers, dtype=float).reshape(-1, 3)
    r = np.asarray(s.radii, dtype=float).reshape(-1)
    if len(c) != len(r):
        raise BackendError(f"a sphere batch has {len(c)} centres but {len(r)} radii")
    cols = _batch_colors(ctx, len(r), s.material_index, s.materials)
    if s.colors is not None:
        rgb = np.asarray(s.colors, dtype=float).reshape(-1, 3)
        cols = _fill("color([#, #, #, 1]) ", rgb)
    rows = _fill("translate([#, #, #]) ", c)
    spheres = _fill("sphere(r=#);", r[:, None])
    return _block("union()", [a + b + d for a, b, d in zip(rows, cols, spheres)])


def emit_cone_batch(s: ir.ConeBatch, ctx: _Ctx) -> list[str]:
    try:
        a, b, r0, r1, mi = s.checked()
    except ValueError as exc:
        raise BackendError(str(exc)) from None
    n = len(a)
    for arr, what in ((a, "segment starts"), (b, "segment ends"), (r0, "radii"), (r1, "radii")):
        _checked(arr, what)
    cols = np.array(_batch_colors(ctx, n, mi, s.materials), dtype=object)
    length = np.linalg.norm(b - a, axis=1)
    keep = (length > 0) & ((r0 > 0) | (r1 > 0))
    frames = meshing.segment_frames(b[keep] - a[keep]) if np.any(keep) else np.zeros((0, 3, 3))
    mats = np.concatenate([frames, a[keep][:, :, None]], axis=2).reshape(-1, 12)
    head = "multmatrix(m=[[#, #, #, #], [#, #, #, #], [#, #, #, #], [0, 0, 0, 1]]) "
    xf = _fill(head, mats)
    body = _fill("cylinder(h=#, r1=#, r2=#);", np.column_stack(
        [length[keep], r0[keep], r1[keep]]))
    lines = [p + c + q for p, c, q in zip(xf, cols[keep].tolist(), body)]
    if s.joints:
        joint = meshing.joint_mask(a, b, r0, r1, keep)
        spheres = _fill("translate([#, #, #]) ", a[joint])
        radii = _fill("sphere(r=#);", r0[joint][:, None])
        lines += [p + c + q for p, c, q in zip(spheres, cols[joint].tolist(), radii)]
    return _block("union()", lines)


def emit_csg(s: ir.Csg, ctx: _Ctx) -> list[str]:
    planes: list[tuple[int, ir.Placed, tuple[np.ndarray, float] | None]] = []
    finite: list[tuple[int, ir.Placed, tuple[np.ndarray, float] | None]] = []
    for i, child in enumerate(s.children):
        plane = ctx.geometry().as_plane(child, ir.IDENTITY)
        (planes if plane is not None else finite).append((i, child, plane))
    if planes and (s.op is ir.CsgOp.UNION or not finite
                   or (s.op is ir.CsgOp.DIFFERENCE and planes[0][0] == 0)):
        raise BackendError(f"an infinite plane in a {s.op.value} makes it infinite; planes "
                           "can only cut (intersection, or non-first operand of a difference)")
    body = {i: _placed(child, ctx) for i, child, _ in finite}
    if planes:
        boxes = [ctx.geometry().bounds(child) for _, child, _ in finite]
        if s.op is ir.CsgOp.INTERSECTION:
            lo = np.max([b[0] for b in boxes], axis=0)
            hi = np.min([b[1] for b in boxes], axis=0)
        else:
            lo, hi = boxes[0]
        for i, _, plane in planes:
            assert plane is not None
            m = meshing.halfspace_box(plane[0], plane[1], lo, np.maximum(lo, hi))
            body[i] = [f"multmatrix(m={_matrix(m)}) cube(size=1, center=true);"]
    lines = [line for i in sorted(body) for line in body[i]]
    return _block(f"{s.op.value}()", lines)


def emit_group(s: ir.Group, ctx: _Ctx) -> list[str]:
    return _block("union()", [line for c in s.children for line in _placed(c, ctx)])


def emit_ref(s: ir.Ref, ctx: _Ctx) -> list[str]:
    if s.name not in ctx.scene.declarations:
        raise BackendError(f"unknown declaration '{s.name}'")
    ctx.used.add(s.name)
    return [f"{ctx.modules[s.name]}();"]


def emit_instance_batch(s: ir.InstanceBatch, ctx: _Ctx) -> list[str]:
    t = np.asarray(s.transforms, dtype=float)
    if t.ndim != 3 or t.shape[1:] != (4, 4):
        raise BackendError(f"instance transforms must have shape (N, 4, 4), got {t.shape}")
    call = emit_ref(ir.Ref(s.ref), ctx)[0]
    n = len(t)
    mats = s.materials if s.materials is not None else (None,) * n
    if len(mats) != n:
        raise BackendError(f"an instance batch has {n} transforms but {len(mats)} materials")
    cols = [_color(ctx, m) for m in mats]
    pure = np.abs(t[:, :3, :3] - np.eye(3)).max(axis=(1, 2)) < 1e-12 if n else np.zeros(0, bool)
    if np.all(pure):
        xf = _fill("translate([#, #, #]) ", t[:, :3, 3])
    else:
        head = "multmatrix(m=[[#, #, #, #], [#, #, #, #], [#, #, #, #], [0, 0, 0, 1]]) "
        xf = _fill(head, t[:, :3, :].reshape(-1, 12))
    return _block("union()", [p + c + call for p, c in zip(xf, cols)])


_EMITTERS: dict[type, Callable[..., list[str]]] = {
    ir.Sphere: emit_sphere, ir.Box: emit_box, ir.Cylinder: emit_cylinder, ir.Cone: emit_cone,
    ir.Torus: emit_torus, ir.Plane: emit_plane, ir.Mesh: emit_mesh,
    ir.SphereBatch: emit_sphere_batch, ir.ConeBatch: emit_cone_batch, ir.Csg: emit_csg,
    ir.Group: emit_group, ir.Ref: emit_ref, ir.InstanceBatch: emit_instance_batch,
    ir.JuliaFractal: emit_pov_only, ir.Medium: emit_pov_only,
}


def _placed(p: ir.Placed, ctx: _Ctx) -> list[str]:
    """One placed shape as one OpenSCAD statement (lines); errors get the shape's span."""
    if p.name:
        ctx.owners.append(p.name)
    try:
        emitter = _EMITTERS.get(type(p.shape))
        if emitter is None:
            raise BackendError(f"the OpenSCAD backend cannot write a {type(p.shape).__name__}")
        stmt = emitter(p.shape, ctx)
        return _prefix(scad_transform(p.transform) + _color(ctx, p.material), stmt)
    except BackendError as exc:
        raise _named(exc, p, ctx).with_span(p.origin)
    except ValueError as exc:
        raise _named(BackendError(str(exc)), p, ctx).with_span(p.origin) from None
    finally:
        if p.name:
            ctx.owners.pop()


def _named(exc: BackendError, p: ir.Placed, ctx: _Ctx) -> BackendError:
    """Say which object an error comes from, once, at the innermost shape: ``cannot write
    object 'x' (Mesh): …`` or ``cannot write an unnamed ConeBatch inside 'x': …``."""
    if getattr(exc, "named", False) or exc.message.startswith("declaration '"):
        return exc
    kind = type(p.shape).__name__
    what = (f"object '{p.name}' ({kind})" if p.name else f"an unnamed {kind}"
            + (f" inside '{ctx.owners[-2 if p.name else -1]}'" if ctx.owners else ""))
    exc.message = f"cannot write {what}: {exc.message}"
    exc.args = (exc.message,)
    exc.named = True                 # type: ignore[attr-defined]
    return exc


# ---------------------------------------------------------------------------------------------
# Scene level.


def _uses(p: ir.Placed) -> set[str]:
    """Names a placed shape refers to directly (not through other declarations)."""
    s = p.shape
    if isinstance(s, ir.Ref):
        return {s.name}
    if isinstance(s, ir.InstanceBatch):
        return {s.ref}
    if isinstance(s, (ir.Csg, ir.Group)):
        return set().union(*(_uses(c) for c in s.children)) if s.children else set()
    return set()


def _check_cycles(scene: ir.Scene) -> None:
    state: dict[str, int] = {}

    def visit(name: str, path: list[str]) -> None:
        if state.get(name) == 2 or name not in scene.declarations:
            return
        if state.get(name) == 1:
            chain = " -> ".join(path[path.index(name):] + [name])
            raise BackendError(f"declaration '{name}' uses itself ({chain})",
                               scene.declarations[name].origin)
        state[name] = 1
        for used in sorted(_uses(scene.declarations[name])):
            visit(used, path + [name])
        state[name] = 2

    for name in scene.declarations:
        visit(name, [])


def _modules(ctx: _Ctx) -> list[str]:
    """``module P_name() { … }`` for every used declaration, in declaration order."""
    bodies: dict[str, list[str]] = {}
    pending = sorted(ctx.used)
    while pending:
        name = pending.pop()
        if name in bodies:
            continue
        bodies[name] = _placed(ctx.scene.declarations[name], ctx)
        pending.extend(sorted(ctx.used - set(bodies)))
    out: list[str] = []
    for name in ctx.scene.declarations:
        if name in bodies:
            out += _block(f"module {ctx.modules[name]}()", bodies[name]) + [""]
    return out


def count_primitives(scene: ir.Scene) -> tuple[int, int]:
    """(total primitives, largest batch) of a scene, as the ``"auto"`` rule counts them."""
    memo: dict[str, tuple[int, int]] = {}

    def decl(name: str, depth: int) -> tuple[int, int]:
        if name not in memo:
            if depth > 64 or name not in scene.declarations:
                return (0, 0)
            memo[name] = count(scene.declarations[name], depth + 1)
        return memo[name]

    def count(p: ir.Placed, depth: int) -> tuple[int, int]:
        s = p.shape
        if isinstance(s, ir.SphereBatch):
            n = len(np.asarray(s.radii).reshape(-1))
            return n, n
        if isinstance(s, ir.ConeBatch):
            n = len(np.asarray(s.r_start).reshape(-1))
            return n * (2 if s.joints else 1), n
        if isinstance(s, (ir.Csg, ir.Group)):
            parts = [count(c, depth) for c in s.children] or [(0, 0)]
            return sum(t for t, _ in parts), max(b for _, b in parts)
        if isinstance(s, ir.Ref):
            return decl(s.name, depth)
        if isinstance(s, ir.InstanceBatch):
            n = len(np.asarray(s.transforms))
            total, big = decl(s.ref, depth)
            return n * total, max(n, big)
        return 1, 0

    parts = [count(p, 0) for p in scene.objects] or [(0, 0)]
    return sum(t for t, _ in parts), max(b for _, b in parts)


def _header(scene: ir.Scene, mode: str, segments: int) -> list[str]:
    src = header_text(scene.source) if scene.source else "<no source file>"
    return [f"// Generated by procc from {src}",
            f"// OpenSCAD 2021.01, mode {mode}; procc's y-up left-handed coordinates are mapped "
            "to z-up by (x, y, z) -> (x, z, y)",
            f"$fn = {segments};", ""]


def _emit_csg(scene: ir.Scene, segments: int) -> list[str]:
    _check_cycles(scene)
    ctx = _Ctx(scene, segments)
    body: list[str] = []
    for p in scene.objects:
        if p.name:
            body.append("// " + p.name.replace("\n", " "))
        body += _placed(p, ctx)
    modules = _modules(ctx)
    return modules + (_block(_SWAP, body) if body else [])


def _emit_mesh(scene: ir.Scene, segments: int) -> list[str]:
    geo = meshing.scene_geometry(scene, segments=segments)
    verts, faces = meshing.mesh_arrays(geo.solid)
    mats = {p.material for p in scene.objects}
    color = ""
    if len(mats) == 1:
        color = _color(_Ctx(scene, segments), next(iter(mats)))
    out: list[str] = []
    # the (x, z, y) map is a reflection: the IR's counter-clockwise faces become the
    # clockwise faces OpenSCAD expects, so the vertex order is kept (module docstring)
    if len(faces):
        out += _prefix(color, _polyhedron(verts[:, [0, 2, 1]], faces))
    if len(geo.open_faces):
        out += ["// open surfaces: preview only (CGAL cannot render an open polyhedron)"]
        out += _prefix(color, _polyhedron(geo.open_vertices[:, [0, 2, 1]], geo.open_faces))
    return out


def emit_scad(scene: ir.Scene, *, mode: str = "auto", segments: int = 48) -> str:
    """Write a scene as OpenSCAD 2021.01 text.

    Parameters
    ----------
    scene : ir.Scene
        The resolved scene.
    mode : {"auto", "csg", "mesh"}
        See the module docstring; ``"auto"`` picks csg for scenes of at most
        ``AUTO_LIMIT`` primitives with no larger batch, mesh otherwise.
    segments : int
        ``$fn`` of the file, and the segments of meshed circles in mesh mode.

    Returns
    -------
    str
        The .scad text, ending in a newline.
    """
    if mode not in ("auto", "csg", "mesh"):
        raise BackendError(f"unknown OpenSCAD mode '{mode}' (expected auto, csg or mesh)")
    if not isinstance(segments, (int, np.integer)) or not 3 <= segments <= 4096:
        raise BackendError(f"segments must be an integer in 3..4096, got {segments!r}")
    if mode == "auto":
        total, largest = count_primitives(scene)
        mode = "csg" if total <= AUTO_LIMIT and largest <= AUTO_LIMIT else "mesh"
    from procc.backends.pov import warn_pov_only
    warn_pov_only(scene, "OpenSCAD")
    with np.errstate(all="ignore"):        # every number is checked before it is written
        body = _emit_csg(scene, segments) if mode == "csg" else _emit_mesh(scene, segments)
    return "\n".join(_header(scene, mode, int(segments)) + body).rstrip("\n") + "\n"
