"""Emit stage, POV-Ray backend: turns an IR Scene into deterministic POV-Ray 3.7 SDL text."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from typing import Callable, Iterator

import numpy as np

from procc.backends._fmt import (array_rows, check_finite, header_text, ident, int_rows, num,
                                 unique_idents, vec)
from procc.compiler import ir
from procc.errors import BackendError, SourceSpan

# Geometry batches are written with _fmt.array_rows' number format ("%.8g", no -0); transforms
# with num()'s precision (10 significant digits).
_GEOM_DIGITS = 8
_XFORM_DIGITS = 10
_CHUNK_ROWS = 65536          # rows formatted per C-level % call (bounds temporary memory)
_TOL = 1e-12                 # "is identity / diagonal" tolerance, as ir.is_identity
_AREA_GRID = 5               # area lights: a fixed 5×5 grid, adaptive, no jitter (deterministic)
_DEFAULT = "_procc_default"  # name of the neutral texture of objects without material
_IMAGE_TYPES = {"png": "png", "jpg": "jpeg", "jpeg": "jpeg", "tga": "tga", "gif": "gif",
                "tif": "tiff", "tiff": "tiff", "bmp": "sys", "ppm": "ppm", "pgm": "pgm",
                "exr": "exr", "hdr": "hdr"}


# ---------------------------------------------------------------------------------------------
# Vectorised number formatting.


def _fill(template: str, values: np.ndarray, digits: int = _GEOM_DIGITS, spec: str = "g") -> str:
    """Format ``template`` once per row of ``values``, one row per line.

    Parameters
    ----------
    template : str
        Text with one ``#`` per column, e.g. ``"sphere{<#,#,#>,#}"``.
    values : ndarray, shape (N, k)
        Numbers; ``k`` equals the number of ``#`` in ``template``.
    digits : int
        Significant digits (``spec="g"``); ignored for integers (``spec="d"``).
    spec : {"g", "d"}
        Float or integer formatting.

    Returns
    -------
    str
        N lines joined by newlines, numbers formatted exactly as ``_fmt.array_rows`` does
        (``%.{digits}g``, ``-0`` written as ``0``) but by one C-level ``%`` per chunk of rows.
    """
    if spec == "d":
        vals = np.asarray(values, dtype=np.int64)
        slot = "%d"
    else:
        vals = np.asarray(values, dtype=float)
        check_finite(vals)
        vals = np.where(vals == 0, 0.0, vals)
        slot = f"%.{digits}g"
    if vals.ndim != 2 or vals.shape[1] != template.count("#"):
        raise ValueError(f"internal: {vals.shape} values for template {template!r}")
    row = template.replace("%", "%%").replace("#", slot) + "\n"
    chunks = []
    for i in range(0, len(vals), _CHUNK_ROWS):
        part = vals[i:i + _CHUNK_ROWS]
        chunks.append((row * len(part)) % tuple(part.ravel().tolist()))
    return "".join(chunks)[:-1]


def _transforms(mats: np.ndarray) -> np.ndarray:
    """SDL transform modifiers for a stack of IR matrices, cheapest form first.

    Parameters
    ----------
    mats : ndarray, shape (N, 4, 4)
        Column-vector affine matrices (``p' = M @ p``).

    Returns
    -------
    ndarray of object, shape (N,)
        ``""`` (identity), ``"translate <t>"``, ``"scale <s>[ translate <t>]"`` or
        ``"matrix <12 numbers>"`` in POV-Ray's row-vector order: transposed linear part, then t.
    """
    m = np.asarray(mats, dtype=float)
    if m.ndim != 3 or m.shape[1:] != (4, 4):
        raise ValueError(f"transforms must have shape (N, 4, 4), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("a transform contains a non-finite number")
    check_finite(m, "transform numbers")
    if not np.allclose(m[:, 3], [0.0, 0.0, 0.0, 1.0], rtol=0, atol=_TOL):
        raise ValueError("a transform is projective (its last row is not 0 0 0 1)")
    lin, t = m[:, :3, :3], m[:, :3, 3]
    size = np.abs(lin).max(axis=(1, 2))
    if np.any(np.abs(np.linalg.det(lin)) <= 1e-12 * size ** 3):
        raise ValueError("a transform is singular (it flattens the shape: a zero scale?)")
    diag = np.diagonal(lin, axis1=1, axis2=2)
    is_diag = np.all(np.abs(lin - diag[:, :, None] * np.eye(3)) <= _TOL, axis=(1, 2))
    is_unit = is_diag & np.all(np.abs(diag - 1.0) <= _TOL, axis=1)
    has_t = np.any(t != 0.0, axis=1)
    out = np.full(len(m), "", dtype=object)
    _put(out, is_unit & has_t, "translate <#,#,#>", t)
    _put(out, is_diag & ~is_unit & ~has_t, "scale <#,#,#>", diag)
    _put(out, is_diag & ~is_unit & has_t, "scale <#,#,#> translate <#,#,#>",
         np.concatenate([diag, t], axis=1))
    flat = np.concatenate([lin.transpose(0, 2, 1).reshape(-1, 9), t], axis=1)
    _put(out, ~is_diag, "matrix <" + ",".join(["#"] * 12) + ">", flat)
    return out


def _put(out: np.ndarray, mask: np.ndarray, template: str, values: np.ndarray) -> None:
    """Write ``_fill(template, values[mask])`` lines into ``out[mask]``."""
    if np.any(mask):
        out[mask] = _fill(template, values[mask], _XFORM_DIGITS).split("\n")


def pov_transform(m: np.ndarray) -> str:
    """The SDL modifier for one IR matrix (shape (4, 4)); ``""`` for the identity."""
    return str(_transforms(np.asarray(m, dtype=float)[None])[0])


def _placed_shapes(scene: ir.Scene) -> Iterator[ir.Placed]:
    """Every Placed of the scene: its objects and declarations, through groups and CSG."""
    todo = list(scene.objects) + list(scene.declarations.values())
    while todo:
        p = todo.pop()
        yield p
        if isinstance(p.shape, (ir.Group, ir.Csg)):
            todo.extend(p.shape.children)


def pov_assets(scene: ir.Scene) -> dict[str, bytes]:
    """The files a .pov of ``scene`` refers to, by name: the compiler's (image maps) and the
    density file of every medium, encoded here from the medium's density grid."""
    out = dict(scene.assets)
    for p in _placed_shapes(scene):
        s = p.shape
        if isinstance(s, ir.Medium) and s.asset is not None and s.asset not in out:
            out[s.asset] = df3_bytes(s.density)
    return out


def df3_bytes(density: np.ndarray) -> bytes:
    """Encode a density grid in POV-Ray's df3 format.

    Parameters
    ----------
    density : ndarray, shape (nx, ny, nz)
        Densities, clipped to [0, 1] and quantised to 8 bits; axis 0 is x, 1 is y, 2 is z.

    Returns
    -------
    bytes
        Three big-endian uint16 sizes (nx, ny, nz), then nx·ny·nz uint8 voxels, x fastest.
    """
    d = np.asarray(density, dtype=float)
    if d.ndim != 3:
        raise ValueError(f"a df3 density grid must be 3-dimensional, got shape {d.shape}")
    if min(d.shape) < 1 or max(d.shape) > 65535:
        raise ValueError(f"df3 grid sizes must be 1..65535, got {d.shape}")
    if not np.all(np.isfinite(d)):
        raise ValueError("the density grid contains a non-finite value")
    voxels = np.rint(np.clip(d, 0.0, 1.0) * 255.0).astype(np.uint8)
    return struct.pack(">HHH", *d.shape) + np.ascontiguousarray(voxels.transpose(2, 1, 0)).tobytes()


# ---------------------------------------------------------------------------------------------
# Emission context.


@dataclass(frozen=True, slots=True)
class _Body:
    """An object statement without its closing modifiers: ``keyword { inner <mods> }``.

    ``textured`` is True when every surface inside already has a texture, so a texture added
    outside would be layered over it (primitives) or be ignored (CSG) and must not be written."""

    keyword: str
    inner: str
    textured: bool


@dataclass(slots=True)
class _Ctx:
    """Identifiers chosen for the scene's names, and what the declarations written so far are."""

    textures: dict[str, str]
    interiors: dict[str, str]
    decls: dict[str, str]
    default: str
    decl_textured: dict[str, bool] = field(default_factory=dict)
    empty_decls: set[str] = field(default_factory=set)
    inline: dict[str, _Body] = field(default_factory=dict)   # single-use, written in place
    tubes: bool = False          # write cone batches as mesh2 tubes (a much-instanced declaration)
    owners: list[str] = field(default_factory=list)
    raw: dict[str, str] = field(default_factory=dict)        # a material's `render pov` text


def _texture(ctx: _Ctx, name: str) -> str:
    if name not in ctx.textures:
        raise ValueError(f"unknown material '{name}'")
    return ctx.textures[name]


def _material_mods(ctx: _Ctx, name: str) -> str:
    mods = f"texture {{ {_texture(ctx, name)} }}"
    if name in ctx.interiors:
        mods += f" interior {{ {ctx.interiors[name]} }}"
    return mods + _raw(ctx, name)


def _raw(ctx: _Ctx, name: str | None) -> str:
    """A material's raw SDL (``render pov``, checked and without comments: compiler/povraw.py),
    written after its texture and interior."""
    text = ctx.raw.get(name) if name else None
    return f" {text}" if text else ""


def _group_mods(ctx: _Ctx, name: str | None) -> str | None:
    """The modifiers of one material group of a batch: its texture and raw SDL."""
    return f"texture {{ {_texture(ctx, name)} }}{_raw(ctx, name)}" if name else None


def _obj(keyword: str, inner: str, mods: str) -> str:
    """``keyword { inner mods }`` on one line when short, else with an indented body."""
    if "\n" not in inner and len(inner) + len(mods) < 100:
        return f"{keyword} {{ {inner}{' ' + mods if mods else ''} }}"
    body = "  " + inner.replace("\n", "\n  ")
    return f"{keyword} {{\n{body}\n{'  ' + mods + chr(10) if mods else ''}}}"


def _collect(parts: list[tuple[str, int]], textured: bool) -> _Body | None:
    """A body from (text, primitive count) parts: None when empty, ``object`` for one primitive
    (POV-Ray warns about one-object unions), else ``union``."""
    parts = [p for p in parts if p[1] > 0]
    total = sum(c for _, c in parts)
    if total == 0:
        return None
    return _Body("object" if total == 1 else "union", "\n".join(t for t, _ in parts), textured)


def _group_part(text: str, count: int, mods: str | None) -> tuple[str, int]:
    """Wrap one material group of a batch with its modifiers (``_group_mods``: texture and raw
    SDL), as one primitive when textured."""
    if mods is None or count == 0:
        return text, count
    return _obj("object" if count == 1 else "union", text, mods), 1


# ---------------------------------------------------------------------------------------------
# Shapes.


def emit_sphere(s: ir.Sphere, ctx: _Ctx, material: str | None) -> _Body:
    """A sphere of the given radius at the origin."""
    return _Body("sphere", f"<0,0,0>, {num(s.radius)}", False)


def emit_box(s: ir.Box, ctx: _Ctx, material: str | None) -> _Body:
    """A box centred at the origin: ``box { -size/2, size/2 }``."""
    half = np.asarray(s.size, dtype=float) / 2.0
    return _Body("box", f"{vec(-half)}, {vec(half)}", False)


def emit_cylinder(s: ir.Cylinder, ctx: _Ctx, material: str | None) -> _Body:
    """A cylinder standing on the origin along +y."""
    return _Body("cylinder", f"<0,0,0>, <0,{num(s.height)},0>, {num(s.radius)}", False)


def emit_cone(s: ir.Cone, ctx: _Ctx, material: str | None) -> _Body:
    """A truncated cone standing on the origin along +y (r1 at the base)."""
    return _Body("cone", f"<0,0,0>, {num(s.r1)}, <0,{num(s.height)},0>, {num(s.r2)}", False)


def emit_torus(s: ir.Torus, ctx: _Ctx, material: str | None) -> _Body:
    """POV-Ray's torus (in the xz plane), major then minor radius."""
    return _Body("torus", f"{num(s.major)}, {num(s.minor)}", False)


def emit_plane(s: ir.Plane, ctx: _Ctx, material: str | None) -> _Body:
    """The IR half-space ``dot(n, p) <= offset`` as ``plane { n/|n|, offset/|n| }``."""
    n = np.asarray(s.normal, dtype=float)
    length = float(np.linalg.norm(n))
    if not length > 0.0:
        raise ValueError("a plane needs a non-zero normal")
    # POV-Ray's plane { n, d } is dot(n, p) = d with the inside opposite n: the IR half-space.
    return _Body("plane", f"{vec(n / length)}, {num(s.offset / length)}", False)


def emit_julia_fractal(s: ir.JuliaFractal, ctx: _Ctx, material: str | None) -> _Body:
    """POV-Ray's native quaternion Julia set (``sqr`` iteration)."""
    if int(s.iterations) < 1:
        raise ValueError(f"julia_fractal needs at least 1 iteration, got {s.iterations}")
    inner = (f"{vec(s.c)} quaternion sqr max_iteration {int(s.iterations)} "
             f"precision {num(s.precision)} slice {vec(s.slice_normal)}, {num(s.slice_distance)}")
    return _Body("julia_fractal", inner, False)


def emit_mesh(s: ir.Mesh, ctx: _Ctx, material: str | None) -> _Body | None:
    """A ``mesh2`` with vertex normals when given, ``inside_vector y`` when solid (so it
    works in CSG), and per-vertex colours through a ``texture_list``; None when empty."""
    v = np.asarray(s.vertices, dtype=float)
    f = np.asarray(s.faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"a mesh needs (V, 3) vertices and (F, 3) faces, got {v.shape} and "
                         f"{f.shape}")
    if len(v) == 0 or len(f) == 0:
        return None
    if f.min() < 0 or f.max() >= len(v):
        raise ValueError(f"mesh face indices must lie in 0..{len(v) - 1}")
    parts = [f"vertex_vectors {{\n{len(v)},\n{array_rows(v)}\n}}"]
    if s.normals is not None:
        n = np.asarray(s.normals, dtype=float)
        if n.shape != v.shape:
            raise ValueError(f"mesh normals must have shape {v.shape}, got {n.shape}")
        parts.append(f"normal_vectors {{\n{len(n)},\n{array_rows(n)}\n}}")
    if s.colors is None:
        parts.append(f"face_indices {{\n{len(f)},\n{int_rows(f)}\n}}")
    else:
        parts += _mesh_colours(np.asarray(s.colors, dtype=float), f, v.shape,
                               _texture(ctx, material) if material else ctx.default)
    if s.solid:
        parts.append("inside_vector y")
    return _Body("mesh2", "\n".join(parts), s.colors is not None)


def _mesh_colours(colors: np.ndarray, faces: np.ndarray, vshape: tuple[int, ...],
                  texture: str) -> list[str]:
    """``texture_list`` (one texture per distinct colour) and textured ``face_indices``."""
    if colors.shape != vshape:
        raise ValueError(f"mesh colours must have shape {vshape}, got {colors.shape}")
    uniq, inverse = np.unique(np.round(colors, 4), axis=0, return_inverse=True)
    tex = _fill(f"texture {{ {texture} pigment {{ rgb <#,#,#> }} }}", uniq, 4)
    tex = tex.replace("\n", ",\n")
    rows = np.concatenate([faces, inverse.reshape(-1)[faces]], axis=1)
    idx = _fill("<#,#,#>,#,#,#", rows, spec="d").replace("\n", ",\n")
    return [f"texture_list {{\n{len(uniq)},\n{tex}\n}}",
            f"face_indices {{\n{len(faces)},\n{idx}\n}}"]


def _check_batch(n: int, material_index: np.ndarray, materials: tuple[str | None, ...],
                 **arrays: tuple[np.ndarray, tuple[int, ...]]) -> np.ndarray:
    """Check batch array shapes and material indices; return the indices as int64."""
    for name, (a, shape) in arrays.items():
        if a.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    mi = np.asarray(material_index, dtype=np.int64).reshape(-1)
    if mi.shape != (n,):
        raise ValueError(f"material_index must have shape ({n},), got {mi.shape}")
    if n and (mi.min() < 0 or mi.max() >= len(materials)):
        raise ValueError(f"material_index must lie in 0..{len(materials) - 1}")
    return mi


def emit_sphere_batch(s: ir.SphereBatch, ctx: _Ctx, material: str | None) -> _Body | None:
    """Spheres in one union, one textured sub-union per named material; with ``colors`` each
    sphere gets the material's texture with its own pigment."""
    c = np.asarray(s.centers, dtype=float)
    r = np.asarray(s.radii, dtype=float).reshape(-1)
    n = len(r)
    if n == 0:
        return None
    mi = _check_batch(n, s.material_index, s.materials, centers=(c, (n, 3)))
    cols = None if s.colors is None else np.asarray(s.colors, dtype=float)
    if cols is not None and cols.shape != (n, 3):
        raise ValueError(f"sphere colours must have shape ({n}, 3), got {cols.shape}")
    parts = []
    for k, name in enumerate(s.materials):
        sel = mi == k
        if not np.any(sel):
            continue
        rows = np.concatenate([c[sel], r[sel, None]], axis=1)
        tex = _texture(ctx, name) if name else None
        if cols is None:
            parts.append(_group_part(_fill("sphere{<#,#,#>,#}", rows), len(rows),
                                     _group_mods(ctx, name)))
            continue
        eff = tex or (_texture(ctx, material) if material else ctx.default)
        template = f"sphere{{<#,#,#>,# texture{{{eff} pigment{{rgb <#,#,#>}}}}}}"
        parts.append((_fill(template, np.concatenate([rows, cols[sel]], axis=1)), len(rows)))
    textured = cols is not None or all(s.materials[k] for k in np.unique(mi))
    return _collect(parts, textured)


def emit_cone_batch(s: ir.ConeBatch, ctx: _Ctx, material: str | None) -> _Body | None:
    """Segments as cones and cylinders with sphere joints, grouped per material.

    Zero-length and zero-radius segments are skipped.  To keep POV-Ray's parse time near that
    of one sphere per segment, the batch is simplified within a tolerance of ``_BATCH_TOL``
    times its extent (a fifth of a pixel when the batch spans 1000 pixels): straight runs of
    segments merge into one cone or cylinder, a cone whose radii differ by less than that
    becomes a cylinder, and a joint is written only where a bend would leave a visible notch
    (see :func:`_cone_plan`)."""
    a, b, r0, r1, mi = s.checked()
    if len(a) == 0:
        return None
    for arr, what in ((a, "segment starts"), (b, "segment ends"), (r0, "radii"), (r1, "radii")):
        check_finite(arr, what)           # before the plan: its extents must stay finite
    keep = np.flatnonzero(_drawn_segments(a, b, r0, r1))
    if keep.size == 0:
        return None
    a, b, r0, r1, mi = a[keep], b[keep], r0[keep], r1[keep], mi[keep]
    plan = _cone_plan(a, b, r0, r1, mi, s.joints)
    starts, ends = _snap(plan.starts, plan.tol), _snap(plan.ends, plan.tol)
    r_start, r_end = _round_sig(plan.r_start), _round_sig(plan.r_end)
    # a primitive shorter than the rounding grid collapses to a point: POV-Ray refuses those
    # (its joint sphere, if any, stays)
    seen = np.any(starts != ends, axis=1)
    starts, ends, r_start, r_end = starts[seen], ends[seen], r_start[seen], r_end[seen]
    prim_material = plan.material[seen]
    joint_at, joint_r = _snap(plan.joint_at, plan.tol), _round_sig(plan.joint_r)
    parts = []
    for k, name in enumerate(s.materials):
        sel = prim_material == k
        jsel = plan.joint_material == k
        if ctx.tubes:
            mesh = _tube_mesh(starts[sel], ends[sel], r_start[sel], r_end[sel],
                              joint_at[jsel], joint_r[jsel])
            body = emit_mesh(mesh, ctx, name) if mesh is not None else None
            if body is not None:
                parts.append(_group_part(_obj("mesh2", body.inner, ""), 1,
                                         _group_mods(ctx, name)))
            continue
        text, count = _cone_rows(starts[sel], ends[sel], r_start[sel], r_end[sel], plan.tol)
        if np.any(jsel):
            spheres = _fill("sphere{<#,#,#>,#}", np.concatenate(
                [joint_at[jsel], joint_r[jsel, None]], axis=1))
            text = f"{text}\n{spheres}" if count else spheres
            count += int(np.count_nonzero(jsel))
        parts.append(_group_part(text, count, _group_mods(ctx, name)))
    return _collect(parts, all(s.materials[k] for k in np.unique(mi)))


_BATCH_TOL = 2e-4            # ConeBatch simplification tolerance, relative to the batch's extent


@dataclass(frozen=True, slots=True)
class _ConePlan:
    """What a ConeBatch is written as: primitives (P,) and joint spheres (J,), in input order."""

    starts: np.ndarray
    ends: np.ndarray
    r_start: np.ndarray
    r_end: np.ndarray
    material: np.ndarray
    joint_at: np.ndarray
    joint_r: np.ndarray
    joint_material: np.ndarray
    tol: float


def _drawn_segments(a: np.ndarray, b: np.ndarray, r0: np.ndarray, r1: np.ndarray) -> np.ndarray:
    """Segments worth drawing: not zero-length at the written precision, not zero-radius."""
    length = np.linalg.norm(b - a, axis=1)
    mag = np.maximum(np.abs(a).max(axis=1), np.abs(b).max(axis=1))
    return (length > 1e-7 * mag) & (length > 0) & ((r0 > 0) | (r1 > 0))


def _point_ids(pts: np.ndarray, lo: np.ndarray, ext: float) -> np.ndarray:
    """Ids (K,) of points (K, 3) equal on a grid of 2**-21 of the extent per axis.

    The grid is offset by an irrational fraction of a cell, so that round coordinates do not
    fall on cell boundaries; two nearly equal points split by one (rare) are treated as
    distinct, which only costs a joint or a run split."""
    q = np.rint((pts - lo) * ((2**21 - 2) / ext) + 0.3819660112501051).astype(np.int64)
    key = (q[:, 0] << 42) | (q[:, 1] << 21) | q[:, 2]
    return np.unique(key, return_inverse=True)[1].reshape(-1)


def _break_cycles(prev: np.ndarray) -> np.ndarray:
    """``prev`` (N,) with every cycle cut at its lowest index.

    Segments shorter than the point grid can continue one another in a loop (a particle
    resting in place draws such a trail).  Links are one-to-one, so the graph is paths and
    cycles: after log2(N) + 1 rounds of pointer jumping only the nodes of cycles still have a
    pointer, and each knows the lowest index of its cycle."""
    n = prev.size
    ptr = prev.copy()
    low = np.arange(n)
    for _ in range(max(1, math.ceil(math.log2(max(n, 2)))) + 1):
        act = np.flatnonzero(ptr >= 0)
        if act.size == 0:
            return prev
        p = ptr[act]
        low[act] = np.minimum(low[act], low[p])
        ptr[act] = ptr[p]
    cut = np.flatnonzero((ptr >= 0) & (low == np.arange(n)))
    if cut.size == 0:
        return prev
    out = prev.copy()
    out[cut] = -1
    return out


def _chains(prev: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Head of every segment's chain and the length along it before the segment (pointer
    jumping over ``prev`` (N,), -1 at heads: log2(longest chain) rounds)."""
    n = prev.size
    head = np.where(prev < 0, np.arange(n), prev)
    ptr = prev.copy()
    before = np.where(prev >= 0, length[np.maximum(prev, 0)], 0.0)
    act = np.flatnonzero(ptr >= 0)
    while act.size:
        p = ptr[act]
        up = ptr[p]
        head[act] = head[p]
        before[act] += np.where(up >= 0, before[p], 0.0)
        ptr[act] = up
        act = act[up >= 0]
    return head, before


def _cone_plan(a: np.ndarray, b: np.ndarray, r0: np.ndarray, r1: np.ndarray, mi: np.ndarray,
               joints: bool) -> _ConePlan:
    """Primitives and joints of drawn segments (N,), simplified within the batch tolerance.

    * Segment j continues segment i when it starts where i ends (on a fine grid): i is its
      predecessor.  A continuation is straight when it keeps i's direction, material and end
      radius; each segment has at most one straight continuation.
    * A chain of straight continuations whose slopes agree is written as one cone from the
      first start radius to the last end radius when no radius along it is off that cone by
      more than the tolerance; otherwise its segments are written one by one.
    * A joint (at a primitive's start, of its start radius) is written at the root of a chain
      with no predecessor, and at a bend whose notch 2 r sin(angle / 2) exceeds the tolerance,
      unless a straight continuation at least as thick fills the same place.
    * Coordinates within 1e-12 of the extent of 0 are written as 0.
    """
    n = len(a)
    pts = np.concatenate([a, b])
    lo = pts.min(axis=0)
    ext = float(np.linalg.norm(pts.max(axis=0) - lo))
    tol = _BATCH_TOL * ext
    pts[np.abs(pts) <= 1e-12 * ext] = 0.0          # rounding noise of a computed 0: write 0
    a, b = pts[:n], pts[n:]
    ids = _point_ids(pts, lo, ext)
    start_id, end_id = ids[:n], ids[n:]
    del pts, ids
    first_end = np.full(int(max(start_id.max(), end_id.max())) + 1, -1, np.int64)
    uniq, first = np.unique(end_id, return_index=True)
    first_end[uniq] = first                                   # first segment ending there
    pred = first_end[start_id]
    length = np.linalg.norm(b - a, axis=1)
    u = (b - a) / length[:, None]
    has = pred >= 0
    ps = np.maximum(pred, 0)
    cos = np.where(has, np.einsum("ij,ij->i", u, u[ps]), -1.0)
    straight = has & (cos >= 1.0 - 1e-12) & (mi == mi[ps]) & (np.abs(r0 - r1[ps]) <= tol)
    cand = np.flatnonzero(straight)
    uniq, first = np.unique(pred[cand], return_index=True)
    succ = np.full(n, -1, np.int64)                           # the straight continuation
    succ[uniq] = cand[first]
    # chains of straight continuations with matching slopes
    slope = (r1 - r0) / length
    link = straight & (succ[ps] == np.arange(n))
    link &= np.abs(slope - slope[ps]) * (length + length[ps]) <= tol
    prev = _break_cycles(np.where(link, pred, -1))
    link = prev >= 0
    head, before = _chains(prev, length)
    nxt = np.full(n, -1, np.int64)
    nxt[prev[link]] = np.flatnonzero(link)
    tail = np.full(n, -1, np.int64)
    ends_here = np.flatnonzero(nxt < 0)
    tail[head[ends_here]] = ends_here
    total = before + length
    span = total[tail[head]]                                  # chain length, per segment
    r_lin = r0[head] + (r1[tail[head]] - r0[head]) * (before / span)
    off = np.where(link, np.maximum(np.abs(r0 - r_lin), np.abs(r1[ps] - r_lin)), 0.0)
    worst = np.zeros(n)
    np.maximum.at(worst, head, off)
    whole = worst[head] <= tol                                # chain written as one primitive
    lead = np.flatnonzero(~whole | (prev < 0))                # primitives, by first segment
    last = np.where(whole[lead], tail[head[lead]], lead)
    starts, ends = a[lead], b[last]
    r_start, r_end, material = r0[lead], r1[last], mi[lead]
    if not joints:
        none = np.zeros(0, np.int64)
        return _ConePlan(starts, ends, r_start, r_end, material, np.zeros((0, 3)), np.zeros(0),
                         none, tol)
    p = pred[lead]
    q = np.maximum(p, 0)
    bend = np.sqrt(np.maximum(2.0 - 2.0 * cos[lead], 0.0))    # 2 sin(angle / 2)
    cont = succ[q]
    filled = (p >= 0) & (cont >= 0) & (cont != lead) & (r0[np.maximum(cont, 0)] >= r_start - tol)
    need = (p < 0) | ((r_start * bend > tol) & ~filled)
    need &= r_start > 0
    j = lead[need]
    # one sphere per point and material, the largest
    key = start_id[j] * (int(mi.max()) + 1) + mi[j]
    order = np.lexsort((-r0[j], key))
    keep = order[np.r_[True, key[order][1:] != key[order][:-1]]] if j.size else order
    j = j[np.sort(keep)]
    return _ConePlan(starts, ends, r_start, r_end, material, a[j], r0[j], mi[j], tol)


def _snap(pts: np.ndarray, tol: float) -> np.ndarray:
    """Points rounded to a decimal grid at most ``tol / 20`` fine, so that the written
    numbers are short (POV-Ray's parse time grows with the characters it reads)."""
    if tol <= 0:
        return pts
    q = 10.0 ** math.floor(math.log10(tol / 20.0))
    return np.round(pts / q) * q


def _round_sig(r: np.ndarray, digits: int = 5) -> np.ndarray:
    """Radii rounded to ``digits`` significant digits (zeros stay zero)."""
    mag = np.where(r > 0, r, 1.0)
    q = 10.0 ** (np.floor(np.log10(mag)) - (digits - 1))
    return np.where(r > 0, np.round(r / q) * q, 0.0)


_TUBE_SIDES = 8              # sides of a mesh tube; joints are spheres of 8 x 4 facets


def _tube_mesh(a: np.ndarray, b: np.ndarray, r0: np.ndarray, r1: np.ndarray,
               joint_at: np.ndarray, joint_r: np.ndarray) -> ir.Mesh | None:
    """Segments (P,) as open 8-sided frusta with smooth radial normals, plus a low-poly sphere
    at every joint (J,), as one triangle mesh; None when there is nothing."""
    k = _TUBE_SIDES
    theta = 2.0 * np.pi * np.arange(k) / k
    cos, sin = np.cos(theta), np.sin(theta)
    verts, norms, faces = [], [], []
    if len(a):
        u = b - a
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        helper = np.where((np.abs(u[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        p = np.cross(u, helper)
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        q = np.cross(u, p)
        radial = cos[None, :, None] * p[:, None, :] + sin[None, :, None] * q[:, None, :]
        ring0 = a[:, None, :] + r0[:, None, None] * radial          # (P, k, 3)
        ring1 = b[:, None, :] + r1[:, None, None] * radial
        verts.append(np.concatenate([ring0, ring1], axis=1).reshape(-1, 3))
        norms.append(np.concatenate([radial, radial], axis=1).reshape(-1, 3))
        base = (2 * k * np.arange(len(a)))[:, None]
        j = np.arange(k)[None, :]
        j1 = (j + 1) % k
        tri = np.stack([np.stack([base + j, base + j1, base + k + j], -1),
                        np.stack([base + k + j, base + j1, base + k + j1], -1)], axis=2)
        faces.append(tri.reshape(-1, 3))
    if len(joint_at):
        lat = np.pi * np.arange(1, 4) / 4                            # 3 rings between poles
        ring = np.stack([np.sin(lat)[:, None] * cos, np.cos(lat)[:, None] * np.ones(k),
                         np.sin(lat)[:, None] * sin], axis=-1).reshape(-1, 3)
        unit = np.concatenate([[[0.0, 1.0, 0.0]], ring, [[0.0, -1.0, 0.0]]])   # (3k + 2, 3)
        m = unit.shape[0]
        j = np.arange(k)
        j1 = (j + 1) % k
        top = np.stack([np.zeros(k, int), 1 + j1, 1 + j], -1)
        bands = [np.concatenate([np.stack([1 + r * k + j, 1 + r * k + j1, 1 + (r + 1) * k + j], -1),
                                 np.stack([1 + (r + 1) * k + j, 1 + r * k + j1,
                                           1 + (r + 1) * k + j1], -1)]) for r in range(2)]
        bottom = np.stack([1 + 2 * k + j, 1 + 2 * k + j1, np.full(k, m - 1)], -1)
        cell = np.concatenate([top] + bands + [bottom])
        offset = sum(len(v) for v in verts)
        verts.append((joint_at[:, None, :] + joint_r[:, None, None] * unit[None]).reshape(-1, 3))
        norms.append(np.broadcast_to(unit, (len(joint_at), m, 3)).reshape(-1, 3))
        faces.append((offset + m * np.arange(len(joint_at))[:, None, None] + cell[None]).reshape(-1, 3))
    if not verts:
        return None
    return ir.Mesh(np.concatenate(verts), np.concatenate(faces).astype(np.int32),
                   np.concatenate(norms), solid=False)


def _cone_rows(a: np.ndarray, b: np.ndarray, r0: np.ndarray, r1: np.ndarray,
               tol: float) -> tuple[str, int]:
    """Segments as ``cylinder`` (of the mean radius) where the radii differ by at most
    ``tol``, else ``cone``, in input order."""
    if len(a) == 0:
        return "", 0
    cyl = np.abs(r0 - r1) <= np.maximum(tol, 1e-9 * np.maximum(r0, r1))
    lines = np.empty(len(a), dtype=object)
    if np.any(cyl):
        vals = np.concatenate([a[cyl], b[cyl], (0.5 * (r0[cyl] + r1[cyl]))[:, None]], axis=1)
        lines[cyl] = _fill("cylinder{<#,#,#>,<#,#,#>,#}", vals).split("\n")
    if np.any(~cyl):
        c = ~cyl
        vals = np.concatenate([a[c], r0[c, None], b[c], r1[c, None]], axis=1)
        lines[c] = _fill("cone{<#,#,#>,#,<#,#,#>,#}", vals).split("\n")
    return "\n".join(lines.tolist()), len(a)


def emit_csg(s: ir.Csg, ctx: _Ctx, material: str | None) -> _Body | None:
    """A union/difference/intersection of the placed children (``object`` for one child)."""
    kids = [_placed(c, ctx, material, top=False) for c in s.children]
    if s.op is ir.CsgOp.DIFFERENCE and (not kids or kids[0] is None):
        return None          # nothing to subtract from
    if s.op is ir.CsgOp.INTERSECTION and any(k is None for k in kids):
        return None          # an intersection with nothing is nothing
    done = [k for k in kids if k is not None]
    if not done:
        return None
    keyword = s.op.value if len(done) > 1 else "object"
    return _Body(keyword, "\n".join(t for t, _ in done), all(tx for _, tx in done))


def emit_group(s: ir.Group, ctx: _Ctx, material: str | None) -> _Body | None:
    """A union of the placed children (``object`` for one child)."""
    done = [k for k in (_placed(c, ctx, material, top=False) for c in s.children) if k]
    if not done:
        return None
    return _Body("union" if len(done) > 1 else "object", "\n".join(t for t, _ in done),
                 all(tx for _, tx in done))


def _decl(ctx: _Ctx, name: str) -> str | None:
    """The D_ identifier of a declaration already written, None when it is empty."""
    if name not in ctx.decls:
        raise ValueError(f"'{name}' is not declared")
    if name in ctx.empty_decls:
        return None
    if name not in ctx.decl_textured:
        raise ValueError(f"'{name}' is used before its declaration")
    return ctx.decls[name]


def emit_ref(s: ir.Ref, ctx: _Ctx, material: str | None) -> _Body | None:
    """A use of a declared shape: ``object { D_name }`` (or the shape itself, when it is
    used only here and large: see :func:`_declarations`)."""
    d = _decl(ctx, s.name)
    if d is None:
        return None
    if s.name in ctx.inline:
        return ctx.inline[s.name]
    return _Body("object", d, ctx.decl_textured[s.name])


def emit_instance_batch(s: ir.InstanceBatch, ctx: _Ctx, material: str | None) -> _Body | None:
    """One ``object { D_ref [texture] <transform> }`` per instance, in one union."""
    d = _decl(ctx, s.ref)
    t = np.asarray(s.transforms, dtype=float)
    if t.ndim != 3 or t.shape[1:] != (4, 4):
        raise ValueError(f"instance transforms must have shape (N, 4, 4), got {t.shape}")
    if d is None or len(t) == 0:
        return None
    mods = _transforms(t)
    textured = ctx.decl_textured[s.ref]
    if s.materials is not None:
        if len(s.materials) != len(t):
            raise ValueError(f"{len(s.materials)} instance materials for {len(t)} instances")
        names = list(dict.fromkeys(s.materials))
        table = np.array([_material_mods(ctx, m) + " " if m and not textured else ""
                          for m in names], dtype=object)
        keys = {m: i for i, m in enumerate(names)}
        mods = table[np.array([keys[m] for m in s.materials])] + mods
        textured = textured or all(s.materials)
    # A comprehension over pre-formatted strings: the numbers were formatted vectorised.
    lines = [f"object {{ {d} {m.rstrip()} }}" if m else f"object {{ {d} }}" for m in mods]
    return _Body("object" if len(t) == 1 else "union", "\n".join(lines), textured)


def emit_medium(s: ir.Medium, ctx: _Ctx, material: str | None) -> _Body:
    """A hollow, invisible box holding a media whose density is the df3 asset, mapped from
    POV-Ray's unit cube onto the box."""
    if s.asset is None:
        raise ValueError("a medium needs its density file (Medium.asset) in the scene assets")
    half = np.asarray(s.size, dtype=float) / 2.0
    media = [f"scattering {{ 1, rgb {vec(s.scattering)} }}"] if any(s.scattering) else []
    if any(s.absorption):
        media.append(f"absorption rgb {vec(s.absorption)}")
    if any(s.emission):
        media.append(f"emission rgb {vec(s.emission)}")
    media.append(f"density {{ density_file df3 {_string(s.asset)} interpolate 1 "
                 f"translate <-0.5,-0.5,-0.5> scale {vec(2.0 * half)} }}")
    inner = (f"{vec(-half)}, {vec(half)}\nhollow\ntexture {{ pigment {{ rgbt 1 }} }}\n"
             "interior { media {\n  " + "\n  ".join(media) + "\n} }")
    return _Body("box", inner, True)


_EMITTERS: dict[type, Callable[..., _Body | None]] = {
    ir.Sphere: emit_sphere, ir.Box: emit_box, ir.Cylinder: emit_cylinder, ir.Cone: emit_cone,
    ir.Torus: emit_torus, ir.Plane: emit_plane, ir.Mesh: emit_mesh,
    ir.SphereBatch: emit_sphere_batch, ir.ConeBatch: emit_cone_batch, ir.Csg: emit_csg,
    ir.Group: emit_group, ir.Ref: emit_ref, ir.InstanceBatch: emit_instance_batch,
    ir.JuliaFractal: emit_julia_fractal, ir.Medium: emit_medium,
}


def _describe(p: ir.Placed, ctx: _Ctx) -> str:
    kind = type(p.shape).__name__
    if p.name:
        return f"object '{p.name}' ({kind})"
    return f"an unnamed {kind}" + (f" inside '{ctx.owners[-1]}'" if ctx.owners else "")


def _placed(p: ir.Placed, ctx: _Ctx, inherited: str | None, top: bool) -> tuple[str, bool] | None:
    """One placed shape as SDL text and whether it is fully textured; None when it is empty.

    The material goes after the shape's body and before its transform, so it moves with it;
    a shape without material inherits its CSG parent's texture, as in POV-Ray."""
    if p.name:
        ctx.owners.append(p.name)
    try:
        emitter = _EMITTERS.get(type(p.shape))
        if emitter is None:
            raise BackendError(f"the POV-Ray backend cannot write a {type(p.shape).__name__}")
        body = emitter(p.shape, ctx, p.material or inherited)
        if body is None:
            return None
        mods, textured = [], body.textured
        if not textured and (p.material or top):
            mods.append(_material_mods(ctx, p.material) if p.material else
                        f"texture {{ {ctx.default} }}")
            textured = True
        xf = pov_transform(p.transform)
        if xf:
            mods.append(xf)
        return _obj(body.keyword, body.inner, " ".join(mods)), textured
    except ValueError as exc:
        raise BackendError(f"cannot write {_describe(p, ctx)}: {exc}", span=p.origin) from None
    except BackendError as exc:
        raise exc.with_span(p.origin)
    finally:
        if p.name:
            ctx.owners.pop()


# ---------------------------------------------------------------------------------------------
# Scene-level statements.


def _string(s: str) -> str:
    """An SDL string literal."""
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _guard(what: str, span: SourceSpan | None, fn: Callable[[], str]) -> str:
    """Run a formatter, turning a bad number into a BackendError about ``what``."""
    try:
        return fn()
    except ValueError as exc:
        raise BackendError(f"cannot write {what}: {exc}", span=span) from None


def _camera(cam: ir.Camera, size: tuple[int, int]) -> str:
    loc, at = np.asarray(cam.location, dtype=float), np.asarray(cam.look_at, dtype=float)
    d = at - loc
    if not np.linalg.norm(d) > 0:
        raise ValueError("the camera location and look_at point are the same")
    if not (0.0 < cam.angle < 180.0):
        raise ValueError(f"the camera angle must be in (0, 180) degrees, got {num(cam.angle)}")
    w, h = size
    lines = ["orthographic" if cam.orthographic else "perspective", f"location {vec(loc)}",
             "up y", f"right x*{int(w)}/{int(h)}"]
    if np.linalg.norm(np.cross(d, [0.0, 1.0, 0.0])) <= 1e-9 * np.linalg.norm(d):
        lines.append("sky z")    # looking straight up or down: y cannot be the sky vector
    lines += [f"angle {num(cam.angle)}", f"look_at {vec(at)}"]
    return "camera {\n  " + "\n  ".join(lines) + "\n}"


def _light(light: ir.Light) -> str:
    lines = [vec(light.location), f"color rgb {vec(light.color)}"]
    if light.area > 0:
        a = num(light.area)
        lines.append(f"area_light <{a},0,0>, <0,0,{a}>, {_AREA_GRID}, {_AREA_GRID} "
                     "adaptive 1 circular orient")
    if not light.shadows:
        lines.append("shadowless")
    return "light_source {\n  " + "\n  ".join(lines) + "\n}"


def _sky(colors: tuple[tuple[float, float, float], ...]) -> str:
    """Background and sky sphere; a gradient runs from the first colour at the horizon (and
    below it) to the last at the zenith."""
    if not colors:
        return ""
    out = f"background {{ rgb {vec(colors[0])} }}\n"
    if len(colors) == 1:
        return out + f"sky_sphere {{ pigment {{ rgb {vec(colors[0])} }} }}"
    n = len(colors) - 1
    entries = [f"[0 rgb {vec(colors[0])}]"]
    entries += [f"[{num(0.5 + 0.5 * i / n)} rgb {vec(c)}]" for i, c in enumerate(colors)]
    return out + ("sky_sphere { pigment {\n  gradient y\n  color_map {\n    "
                  + "\n    ".join(entries) + "\n  }\n  scale 2 translate -y\n} }")


# The image's own mapping (ir.Material.image_axis): POV-Ray maps the unit square of the xy
# plane along z; these turn that square onto the plane across the axis.
_AXIS_TURN = {"z": "", "y": "rotate x*90", "x": "rotate y*-90"}


def image_size(data: bytes | None) -> tuple[int, int] | None:
    """Width and height of an image file's contents (PNG read from its header, other formats
    through Pillow); None when unknown."""
    if data is None:
        return None
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) >= 24:
        w, h = struct.unpack(">II", data[16:24])
        return int(w), int(h)
    try:
        import io
        from PIL import Image
        with Image.open(io.BytesIO(data)) as im:
            return int(im.size[0]), int(im.size[1])
    except Exception:                   # noqa: BLE001 - any unreadable image: size unknown
        return None


def _image_pigment(m: ir.Material, size: tuple[int, int] | None) -> str:
    """``pigment { image_map { … } <mapping> }``.  ``mirror`` flips every other copy (POV-Ray's
    repeat warps) and moves the lookups half a pixel in from the image's edges: POV-Ray's
    bilinear interpolation wraps around there, which would draw the opposite edge's pixels as a
    seam where two flipped copies meet."""
    assert m.image is not None
    ext = m.image.rsplit(".", 1)[-1].lower() if "." in m.image else "png"
    kind = _IMAGE_TYPES.get(ext, "png")
    once = " once" if m.image_repeat == "once" else ""
    mods = []
    if m.image_repeat == "mirror":
        if size is not None and min(size) > 1:
            w, h = size
            mods.append(f"translate <{num(-0.5 / w)},{num(-0.5 / h)},0> "
                        f"scale <{num(w / (w - 1))},{num(h / (h - 1))},1>")
        mods.append("warp { repeat x flip x } warp { repeat y flip y }")
    if isinstance(m.image_scale, tuple):
        mods.append(f"scale <{num(m.image_scale[0])},{num(m.image_scale[1])},1>")
    elif m.image_scale != 1.0:
        mods.append(f"scale {num(m.image_scale)}")
    if m.image_rotate:
        mods.append(f"rotate z*{num(m.image_rotate)}")
    if any(m.image_translate):
        mods.append(f"translate <{num(m.image_translate[0])},{num(m.image_translate[1])},0>")
    if _AXIS_TURN.get(m.image_axis) is None:
        raise ValueError(f"unknown image axis {m.image_axis!r}")
    if _AXIS_TURN[m.image_axis]:
        mods.append(_AXIS_TURN[m.image_axis])
    tail = "".join(" " + x for x in mods)
    return f"pigment {{ image_map {{ {kind} {_string(m.image)}{once} interpolate 2 }}{tail} }}"


def _material(m: ir.Material, tname: str, iname: str | None,
              size: tuple[int, int] | None = None) -> str:
    colour = f"pigment {{ rgbft {vec((*m.color, m.filter, m.transmit))} }}"
    if m.image_repeat not in ("tiled", "once", "mirror"):
        raise ValueError(f"unknown image repeat {m.image_repeat!r}")
    pigment = _image_pigment(m, size) if m.image is not None else colour
    back = m.diffuse * m.translucency
    diffuse = num(m.diffuse - back) + (f", {num(back)}" if m.translucency > 0 else "")
    finish = [f"ambient {num(m.ambient)}", f"diffuse {diffuse}", f"specular {num(m.specular)}"]
    if m.roughness > 0:                  # POV-Ray warns about (and ignores) zero roughness
        finish.append(f"roughness {num(m.roughness)}")
    finish.append(f"phong {num(m.phong)}")
    if m.metallic > 0:
        finish.append(f"metallic {num(m.metallic)}")
    if m.reflection > 0:
        metal = f" metallic {num(m.metallic)}" if m.metallic > 0 else ""
        finish.append(f"reflection {{ {num(m.reflection)}{metal} }}")
    finish.append(f"emission {num(m.emission)}")
    rest = ["finish { " + " ".join(finish) + " }"]
    if m.normal_bumps > 0:
        rest.append(f"normal {{ bumps {num(m.normal_bumps)} scale {num(m.normal_scale)} }}")
    out = f"#declare {tname} = texture {{\n  " + "\n  ".join([pigment, *rest]) + "\n}"
    if m.image is not None and m.image_repeat == "once":
        # one copy of the image over the material's colour: outside its square the image_map
        # is clear, and the layer below shows
        out = (f"#declare {tname} = texture {{\n  " + "\n  ".join([colour, *rest]) + "\n}\n"
               "texture {\n  " + "\n  ".join([pigment, *rest]) + "\n}")
    if iname is not None:
        out += f"\n#declare {iname} = interior {{ ior {num(m.ior)} }}"
    return out


def _materials(scene: ir.Scene, ctx: _Ctx) -> list[str]:
    out = [f"#declare {ctx.default} = texture {{ pigment {{ rgb <0.8,0.8,0.8> }} "
           "finish { ambient 0 diffuse 0.7 } }"]
    for name, m in scene.materials.items():
        size = image_size(scene.assets.get(m.image)) if m.image_repeat == "mirror" else None
        out.append(_guard(f"material '{name}'", m.origin,
                          lambda m=m, name=name, size=size: _material(
                              m, ctx.textures[name], ctx.interiors.get(name), size)))
    return out


INLINE_MIN = 2000   # primitives from which a single-use declaration is written in place
TUBES_FROM_USES = 8  # a declaration used this often writes its cone batches as mesh2 tubes


def _uses(scene: ir.Scene) -> dict[str, int]:
    """How many copies of each declaration the scene makes: a Ref is one, an InstanceBatch one
    per instance, and a use inside another declaration counts once per copy of that one."""

    def refs(shape: ir.Shape, out: dict[str, int]) -> dict[str, int]:
        if isinstance(shape, ir.Placed):
            refs(shape.shape, out)
        elif isinstance(shape, (ir.Group, ir.Csg)):
            for c in shape.children:
                refs(c, out)
        elif isinstance(shape, ir.Ref):
            out[shape.name] = out.get(shape.name, 0) + 1
        elif isinstance(shape, ir.InstanceBatch):
            out[shape.ref] = out.get(shape.ref, 0) + max(len(shape.transforms), 2)
        return out

    counts: dict[str, int] = {}
    for p in scene.objects:
        refs(p, counts)
    # a declaration only refers to earlier ones: settle the users first
    for name, p in reversed(list(scene.declarations.items())):
        copies = counts.get(name, 0)
        for inner, k in refs(p, {}).items():
            counts[inner] = counts.get(inner, 0) + k * copies
    return counts


def _primitives(shape: ir.Shape) -> int:
    """Primitives POV-Ray would copy with a declared object (meshes are shared, not copied)."""
    if isinstance(shape, ir.Placed):
        return _primitives(shape.shape)
    if isinstance(shape, (ir.Group, ir.Csg)):
        return sum(_primitives(c) for c in shape.children)
    if isinstance(shape, ir.ConeBatch):
        return 2 * len(shape.starts) if shape.joints else len(shape.starts)
    if isinstance(shape, ir.SphereBatch):
        return len(shape.centers)
    return 0 if isinstance(shape, (ir.Mesh, ir.Ref, ir.InstanceBatch)) else 1


def _declarations(scene: ir.Scene, ctx: _Ctx) -> list[str]:
    """``#declare`` every declaration, except a large one used exactly once: POV-Ray copies a
    declared union of primitives on every use, which for a 100 000-cone tree costs a fifth of
    its parse time, so that one is written where it is used (as ``object { … }``).  For the
    same reason a declaration used ``TUBES_FROM_USES`` times or more (the plants of an
    ecosystem) writes its branches as ``mesh2`` tubes, whose triangles every copy shares."""
    uses = _uses(scene)
    out = []
    for name, placed in scene.declarations.items():
        ctx.tubes = uses.get(name, 0) >= TUBES_FROM_USES
        try:
            done = _placed(placed, ctx, None, top=False)
        finally:
            ctx.tubes = False
        if done is None:
            ctx.empty_decls.add(name)
            continue
        ctx.decl_textured[name] = done[1]
        if uses.get(name, 0) == 1 and _primitives(placed) >= INLINE_MIN:
            ctx.inline[name] = _Body("object", done[0], done[1])
            continue
        out.append(f"#declare {ctx.decls[name]} = {done[0]};")
    return out


def _context(scene: ir.Scene) -> _Ctx:
    taken: set[str] = {ident(_DEFAULT, "T_")}
    textures = unique_idents(list(scene.materials), "T_", taken)
    with_ior = [n for n, m in scene.materials.items() if m.ior != 1.0]
    interiors = unique_idents(with_ior, "I_", taken)
    decls = unique_idents(list(scene.declarations), "D_", taken)
    raw = {n: " ".join(m.pov) for n, m in scene.materials.items() if m.pov}
    return _Ctx(textures, interiors, decls, ident(_DEFAULT, "T_"), raw=raw)


def _ground(scene: ir.Scene, ctx: _Ctx) -> str:
    if scene.ground is None:
        return ""
    ground = scene.ground
    return _guard("the ground", None, lambda: f"plane {{ y, 0 {_material_mods(ctx, ground)} }}")


def _raw_scene(scene: ir.Scene) -> list[str]:
    """The scene's ``render pov``: ``#include`` lines, then its raw top-level SDL (checked by
    compiler/povraw.py), before procc's camera, lights and textures so that what they declare
    can be used in a material's raw text."""
    out = [f"#include {_string(name)}" for name in scene.pov_includes]
    if scene.pov:
        out.append("// render pov (raw SDL from the scene)\n" + "\n".join(scene.pov))
    return out


def warn_pov_only(scene: ir.Scene, target: str) -> None:
    """Warn (procc.errors.warn) that the scene's raw POV-Ray SDL is left out of ``target``
    (``OpenSCAD``, ``STL`` …): once for the scene's ``render pov`` and once per material."""
    from procc.errors import warn
    if scene.pov or scene.pov_includes:
        warn(f"the scene's raw POV-Ray SDL (render pov) is left out of the {target} output",
             scene.pov_origin, hint="render pov is written only to .pov files and POV-Ray stills")
    for name, m in scene.materials.items():
        if m.pov:
            warn(f"material '{name}': its raw POV-Ray SDL (render pov) is left out of the "
                 f"{target} output", m.origin,
                 hint="render pov is written only to .pov files and POV-Ray stills")


def emit_pov(scene: ir.Scene, version: str = "0.1.0") -> str:
    """Write a scene as POV-Ray 3.7 SDL.

    Parameters
    ----------
    scene : ir.Scene
        The resolved scene.  Its assets (image maps, df3 density files) are not written here:
        the caller puts them beside the .pov file.
    version : str
        procc's version for the header comment.

    Returns
    -------
    str
        The SDL text: a header comment, ``#version 3.7;``, global settings, camera, lights, sky,
        textures, ``#declare``d shapes (in insertion order), the ground and the objects.

    Raises
    ------
    BackendError
        A non-finite number, a singular transform, an unknown material or declaration; the
        error names the object and keeps its source span.
    """
    with np.errstate(all="ignore"):        # every number is checked before it is written
        return _emit_pov(scene, version)


def _emit_pov(scene: ir.Scene, version: str) -> str:
    source = header_text(scene.source or "<memory>")
    ctx = _context(scene)
    out = [f"// Generated by procc {version} from {source}", "#version 3.7;",
           "global_settings { assumed_gamma 1.0 max_trace_level 10 }"]
    out += _raw_scene(scene)
    out.append(_guard("the camera", scene.camera.origin,
                      lambda: _camera(scene.camera, scene.size)))
    out += [_guard("a light", lt.origin, lambda lt=lt: _light(lt)) for lt in scene.lights]
    out.append(_guard("the sky", None, lambda: _sky(scene.sky)))
    out += _materials(scene, ctx)
    out += _declarations(scene, ctx)
    out.append(_ground(scene, ctx))
    for p in scene.objects:
        done = _placed(p, ctx, None, top=True)
        if done is not None:
            out.append(done[0])
    return "\n".join(s for s in out if s) + "\n"
