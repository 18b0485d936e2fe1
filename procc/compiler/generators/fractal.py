"""Evaluate stage: `ifs` (iterated function systems) and `escape` (Mandelbrot, Julia, Multibrot,
quaternion Julia) declarations, and the `heightfield(escape, size: …)` shape.

IFS maps
--------
``maps { … }`` holds one map per line, each a sequence of transforms applied in the written order
(``scale``, ``rotate``, ``translate``/``at``, ``matrix``) with an optional probability ``p w``;
a ``repeat … where … { … }`` inside it yields its lines once per iteration.  ``maps2d { [a, b, c,
d, e, f] p w … }`` takes Barnsley's coefficient rows (x' = a x + b y + e, y' = c x + d y + f, in
the xy plane) and ``maps3d { [12 numbers] p w … }`` 3×4 matrices ``[A | t]`` written row by row.

``method deterministic`` (the default when there is a ``base``) applies every word of ``depth``
maps to the base and emits the copies as one ir.InstanceBatch of the declared base shape
(``segment`` bases become tubes, ``point`` bases spheres); ``method chaos`` (the default without a
base) samples ``points`` points of the attractor with the chaos game, emitted as an
ir.SphereBatch of ``point_radius`` spheres.  Bases: a primitive (``box(1)``, ``sphere(0.5)``…),
``segment`` (from [-1/2, 0, 0] to [1/2, 0, 0], drawn as a tube of ``width``), ``triangle``
(equilateral, side 1, centred on its centroid in the xy plane), ``tetrahedron`` (regular, side 1,
centred, one face down), ``point``, or any placeable declaration.

The ``box_dimension`` stat is counted exactly on the cells of the construction when the base is
a box and the maps keep boxes axis-aligned (kernels.ifs.cell_box_counting_dimension), and on
chaos-game points of the attractor otherwise.
"""

from __future__ import annotations

import functools
import io
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from procc.compiler.generators import declare
from procc.compiler import ir
from procc.compiler.evaluate import Evaluator, make_primitive, transform_of
from procc.compiler.plugin import SHAPE_FUNCS, Built, GenContext, generator
from procc.compiler.expr import CallValue, Symbol, Value, describe
from procc.compiler.generators.terrain import quantise
from procc.compiler.kernels import escape
from procc.compiler.kernels import ifs
from procc.compiler.kernels import terrain
from procc.compiler.props import Props, as_float, as_vec
from procc.compiler.scope import ChainResolver, DeclInstance, DeclRef, eval_in
from procc.dsl import ast
from procc.errors import (EvalError, LimitExceeded, SourceSpan, check_memory, did_you_mean,
                          warn)


IFS = declare("ifs", {
    "base": None, "depth": None, "maps": None, "maps2d": None, "maps3d": None, "points": None,
    "method": None, "point_radius": None, "seed": None, "material": None, "levels": None,
    "width": None,
}, blocks={"maps": {k: None for k in ("scale", "translate", "rotate", "matrix", "p", "at")}},
   symbolic={"base", "method", "material"})

ESCAPE = declare("escape", {
    "kind": None, "center": None, "width": 3.0, "iterations": None, "resolution": (640, 480),
    "palette": None, "smooth": True, "c": None, "power": None, "seed": None, "material": None,
}, symbolic={"kind", "palette", "material"})

_TRANSFORM_KEYS = ("scale", "rotate", "translate", "at", "matrix")
_BASE_SYMBOLS = ("segment", "triangle", "tetrahedron", "point")
_BOX_POINTS = 100_000          # chaos-game points behind the box-counting estimate
_BOX_CELLS = 4_000_000         # cells behind the exact box count of a box-based construction
_BOX_GRID = 1 << 27            # ... boxes of the smallest size in a dense occupancy array
_BOX_KEYS = 1 << 21            # ... or else box keys sorted by np.unique


@dataclass(frozen=True, eq=False)
class MapSet:
    """The maps of one IFS, with where each was written (for error messages)."""

    maps: np.ndarray               # (M, D+1, D+1) homogeneous
    probs: np.ndarray | None       # (M,) normalised, or None
    spans: list[SourceSpan]
    labels: list[str]

    @property
    def dim(self) -> int:
        """2 for maps of the plane, 3 for maps of space."""
        return int(self.maps.shape[1] - 1)


def _span_of(items: list[ast.Item]) -> SourceSpan:
    a, b = items[0].span, items[-1].span
    return SourceSpan(a.path, a.line, a.column, b.end_line, b.end_column)


def _lines(items: list[ast.Item]) -> list[list[ast.Item]]:
    """Group consecutive items by source line: one map per line."""
    out: list[list[ast.Item]] = []
    for it in items:
        if out and out[-1][-1].span.end_line >= it.span.line:
            out[-1].append(it)
        else:
            out.append([it])
    return out


def _transform_map(group: list[ast.Item], resolver: Any, rng: np.random.Generator
                   ) -> tuple[np.ndarray, float | None]:
    """One ``maps { … }`` line: the composed 4×4 matrix and its probability (or None)."""
    m = np.eye(4)
    prob = None
    for it in group:
        if it.key is None or it.key not in _TRANSFORM_KEYS + ("p",):
            where = it.args[0].value.span if it.args else it.span
            raise EvalError("a map is a list of transforms: scale, rotate, translate, matrix "
                            "(and p for its probability)", where)
        values = [a for a in it.args if a.sep != "p"]
        for a in it.args:
            if a.sep == "p" or it.key == "p":
                prob = as_float(eval_in(a.value, resolver, rng), a.value.span, "probability")
        if it.key == "p":
            continue
        if len(values) != 1:
            raise EvalError(f"'{it.key}' takes one value", it.span)
        v = eval_in(values[0].value, resolver, rng)
        m = transform_of(it.key, v, values[0].value.span) @ m
    return m, prob


def _label(bound: dict[str, Value]) -> str:
    return "(" + ", ".join(f"{k} = {v:g}" for k, v in bound.items()) + ")"


def _maps_block(ctx: GenContext, block: ast.Block, resolver: Any
                ) -> tuple[list[np.ndarray], list[float | None], list[SourceSpan], list[str]]:
    mats: list[np.ndarray] = []
    probs: list[float | None] = []
    spans: list[SourceSpan] = []
    labels: list[str] = []

    def add(items: list[ast.Item], res: Any, label: str) -> None:
        for group in _lines(items):
            m, pr = _transform_map(group, res, ctx.rng)
            mats.append(m)
            probs.append(pr)
            spans.append(_span_of(group))
            labels.append(label)

    pending: list[ast.Item] = []
    for e in block.entries:
        if isinstance(e, ast.Item):
            pending.append(e)
            continue
        add(pending, resolver, "")
        pending = []
        if isinstance(e, ast.EntryRepeat):
            for bound in ctx.ev.loop(e.vars, e.where, resolver, e.span):
                inner = [x for x in e.block.entries if isinstance(x, ast.Item)]
                add(inner, ChainResolver(bound, resolver), " " + _label(bound))
    add(pending, resolver, "")
    return mats, probs, spans, labels


def _rows_block(p: Props, block: ast.Block, size: int, key: str
                ) -> tuple[list[np.ndarray], list[float | None], list[SourceSpan]]:
    """``maps2d`` / ``maps3d`` rows: each vector starts a map; a number after it (``p w``) is
    its probability."""
    rows: list[np.ndarray] = []
    probs: list[float | None] = []
    spans: list[SourceSpan] = []
    for it in p.sub(block).bare():
        for a in it.args:
            v = p.value(a.value)
            if isinstance(v, np.ndarray) and a.sep != "p":
                arr = np.asarray(v, dtype=float).reshape(-1)
                if arr.size != size or not np.isfinite(arr).all():
                    shape = "[a, b, c, d, e, f]" if size == 6 else "12 numbers, a 3×4 [A | t]"
                    raise EvalError(f"a {key} row takes {shape}, got {describe(v)}", a.value.span)
                rows.append(arr)
                probs.append(None)
                spans.append(a.value.span)
                continue
            if not rows or probs[-1] is not None:
                raise EvalError(f"a probability belongs after a map row: [ … ] p {describe(v)}",
                                a.value.span)
            probs[-1] = as_float(v, a.value.span, "probability")
    for e in block.entries:
        if isinstance(e, ast.Item) and e.key is not None:
            raise EvalError(f"{key} takes rows of numbers, not '{e.key}'", e.key_span)
    return rows, probs, spans


def read_maps(ctx: GenContext, p: Props) -> MapSet:
    """Read ``maps`` / ``maps2d`` / ``maps3d`` into homogeneous matrices, checked contractive."""
    given = [it for k in ("maps", "maps2d", "maps3d") for it in p.items(k)]
    if not given:
        raise EvalError(f"ifs '{ctx.decl.name}' has no maps", ctx.decl.name_span,
                        hint="add maps { scale 0.5 … } or maps2d { [a, b, c, d, e, f] p 0.5 … }")
    if len(given) > 1:
        raise EvalError("an ifs takes one block of maps (maps, maps2d or maps3d)", given[1].span)
    it = given[0]
    if it.block is None:
        raise EvalError(f"'{it.key}' needs a block: {it.key} {{ … }}", it.span)
    if it.key == "maps":
        mats, probs, spans, labels = _maps_block(ctx, it.block, p.resolver)
        maps = np.stack(mats) if mats else np.zeros((0, 4, 4))
    else:
        size = 6 if it.key == "maps2d" else 12
        rows, probs, spans = _rows_block(p, it.block, size, it.key)
        labels = [""] * len(rows)
        if not rows:
            maps = np.zeros((0, 3, 3))
        elif size == 6:
            maps = ifs.from_coefficients_2d(np.stack(rows))
        else:
            maps = ifs.from_matrices_3d(np.stack(rows).reshape(-1, 3, 4))
    if len(maps) == 0:
        raise EvalError(f"'{it.key}' holds no maps", it.span)
    if not np.isfinite(maps).all():
        raise EvalError("a map has a non-finite number", it.span)
    return MapSet(maps, _probabilities(probs, spans), spans, labels)


def _probabilities(probs: list[float | None], spans: list[SourceSpan]) -> np.ndarray | None:
    if all(pr is None for pr in probs):
        return None
    for pr, sp in zip(probs, spans):
        if pr is None:
            raise EvalError("give every map a probability (p w), or none", sp)
        if pr < 0:
            raise EvalError(f"a probability must be ≥ 0, got {pr:g}", sp)
    arr = np.array(probs, dtype=float)
    if arr.sum() <= 0:
        raise EvalError("the probabilities add up to 0", spans[0])
    return arr / arr.sum()


def check_contractive(ms: MapSet, name: str) -> None:
    """EvalError at the first map whose linear part has operator 2-norm ≥ 1."""
    d = ms.dim
    norms = np.linalg.norm(ms.maps[:, :d, :d], ord=2, axis=(1, 2))
    for k in np.flatnonzero(norms >= 1.0):
        raise EvalError(f"map {k + 1}{ms.labels[k]} of ifs '{name}' is not a contraction: its "
                        f"linear part has norm {norms[k]:.6g} (every map needs a norm < 1)",
                        ms.spans[k], hint="scale it down, e.g. scale 0.5")


def embed_3d(maps: np.ndarray) -> np.ndarray:
    """2D maps (M, 3, 3) as 3D maps (M, 4, 4) of the xy plane, z scaled by sqrt(|det A|)."""
    if maps.shape[1] == 4:
        return maps
    out = np.zeros((len(maps), 4, 4))
    out[:, :2, :2] = maps[:, :2, :2]
    out[:, :2, 3] = maps[:, :2, 2]
    out[:, 2, 2] = np.sqrt(np.abs(np.linalg.det(maps[:, :2, :2])))
    out[:, 3, 3] = 1.0
    return out


def option(p: Props, key: str, default: str, choices: tuple[str, ...]) -> str:
    """An option word; a bare word that is one of ``choices`` wins over a declaration of that
    name (``kind julia`` in a file that declares an object named julia)."""
    it = p.item(key)
    if it is not None and it.args:
        a = it.args[0].value
        if isinstance(a, ast.Name) and len(a.parts) == 1 and a.parts[0] in choices:
            return a.parts[0]
    return p.sym(key, default, choices)


# ---- bases ------------------------------------------------------------------------------------


def _outward(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Re-wind the faces of a convex mesh so cross(v1 - v0, v2 - v0) points away from its centre."""
    c = v.mean(axis=0)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    inward = np.einsum("ij,ij->i", n, v[f].mean(axis=1) - c) < 0
    f = f.copy()
    f[inward] = f[inward][:, ::-1]
    return f.astype(np.int32)


def triangle_mesh(thickness: float = 0.04) -> ir.Mesh:
    """A flat equilateral prism of side 1 centred on its centroid in the xy plane."""
    h = math.sqrt(3) / 2
    tri = np.array([[-0.5, -h / 3], [0.5, -h / 3], [0.0, 2 * h / 3]])
    v = np.concatenate([np.column_stack([tri, np.full(3, -thickness / 2)]),
                        np.column_stack([tri, np.full(3, thickness / 2)])])
    f = np.array([[0, 1, 2], [3, 4, 5], [0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4],
                  [2, 0, 3], [2, 3, 5]])
    return ir.Mesh(v, _outward(v, f), None, solid=True)


def tetrahedron_vertices() -> np.ndarray:
    """A regular tetrahedron of side 1 centred at its centroid, one face down (y up), (4, 3)."""
    hh = math.sqrt(2.0 / 3.0)
    base = np.array([[-0.5, -math.sqrt(3) / 6], [0.5, -math.sqrt(3) / 6], [0.0, math.sqrt(3) / 3]])
    v = np.column_stack([base[:, 0], np.full(3, -hh / 4), base[:, 1]])
    return np.vstack([v, [0.0, 3 * hh / 4, 0.0]])


def tetrahedron_mesh() -> ir.Mesh:
    """The solid regular tetrahedron of :func:`tetrahedron_vertices`, wound outwards."""
    v = tetrahedron_vertices()
    f = np.array([[0, 1, 2], [0, 1, 3], [1, 2, 3], [2, 0, 3]])
    return ir.Mesh(v, _outward(v, f), None, solid=True)


def _base_bbox(shape: ir.Shape | None, built_bbox: Any, width: float) -> np.ndarray | None:
    """(2, 3) bounding box of a base shape in its own frame, None when unknown."""
    if isinstance(shape, ir.Box):
        h = np.asarray(shape.size) / 2
        return np.stack([-h, h])
    if isinstance(shape, ir.Sphere):
        return np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]) * shape.radius
    if isinstance(shape, ir.Mesh):
        return np.stack([shape.vertices.min(axis=0), shape.vertices.max(axis=0)])
    if isinstance(shape, (ir.Cylinder, ir.Cone)):
        r = shape.radius if isinstance(shape, ir.Cylinder) else max(shape.r1, shape.r2)
        return np.array([[-r, 0.0, -r], [r, shape.height, r]])
    if isinstance(shape, ir.Torus):
        a = shape.major + shape.minor
        return np.array([[-a, -shape.minor, -a], [a, shape.minor, a]])
    if built_bbox is not None:
        return np.asarray(built_bbox, dtype=float)
    return None


def _boxes_bbox(transforms: np.ndarray, box: np.ndarray) -> list[list[float]]:
    """Bounding box of a box (2, 3) under every transform (N, 4, 4), vectorised."""
    c = (box[0] + box[1]) / 2
    h = (box[1] - box[0]) / 2
    lin = transforms[:, :3, :3]
    centres = lin @ c + transforms[:, :3, 3]
    half = np.abs(lin) @ h
    return [(centres - half).min(axis=0).tolist(), (centres + half).max(axis=0).tolist()]


@dataclass
class _Base:
    kind: str                       # "instance" | "segment" | "point"
    ref: str | None = None
    shape: ir.Shape | None = None
    bbox: Any = None


def _read_base(ctx: GenContext, p: Props) -> _Base | None:
    got = p.first("base", symbolic=True)
    if got is None:
        return None
    v, it = got
    span = it.args[0].value.span
    arg = it.args[0].value
    if isinstance(arg, ast.Name) and arg.dotted in _BASE_SYMBOLS:
        v = Symbol(arg.dotted, span)
    if isinstance(v, Symbol):
        if v.name in ("segment", "point"):
            return _Base(v.name)
        if v.name in ("triangle", "tetrahedron"):
            mesh = triangle_mesh() if v.name == "triangle" else tetrahedron_mesh()
            return _declare_base(ctx, mesh, span)
        raise EvalError(f"unknown base '{v.name}'", span,
                        hint=did_you_mean(v.name, list(_BASE_SYMBOLS)
                                          + ctx.resolver.visible_names())
                        or "use a primitive like box(1), segment, triangle, tetrahedron, point, "
                           "or the name of a declaration")
    if isinstance(v, CallValue) and v.name in ("box", "sphere", "cylinder", "cone", "torus"):
        arg_spans = [a.span for a in it.args[0].value.args] + \
                    [x.span for _, x in it.args[0].value.kwargs]
        shape = make_primitive(v.name, list(v.args), dict(v.kwargs), span, arg_spans,
                               ctx.ev.program.main)
        return _declare_base(ctx, shape, span)
    if isinstance(v, DeclRef):
        v = v.call_value([], {}, span)
    if isinstance(v, DeclInstance):
        if v.ref.decl.kind == "material":
            raise EvalError(f"'{v.ref.decl.name}' is a material, not a shape", span)
        name = ctx.ev.build(v, span)
        return _Base("instance", name, None, ctx.ev.built[name].stats.get("bbox"))
    close = did_you_mean(v.name, ["box", "sphere", "cylinder", "cone", "torus"]) \
        if isinstance(v, CallValue) else None
    raise EvalError(f"base must be a shape, got {describe(v)}", span,
                    hint=close or "a primitive like box(1), segment, triangle, tetrahedron, "
                                  "point, or the name of a declaration")


def _declare_base(ctx: GenContext, shape: ir.Shape, span: SourceSpan) -> _Base:
    name = f"{ctx.name}.base"
    ctx.ev.declarations[name] = ir.Placed(shape, origin=span)
    return _Base("instance", name, shape)


# ---- the ifs generator ------------------------------------------------------------------------


def _box_dimension(ms: MapSet, rng: np.random.Generator, points: np.ndarray | None
                   ) -> tuple[float | None, list[float] | None]:
    n = _BOX_POINTS if ms.dim == 2 else 2 * _BOX_POINTS
    # at most n points: enough for the estimate, and bounded time for huge point clouds
    pts = points[:n] if points is not None else ifs.chaos_game(ms.maps, ms.probs, n, rng)
    spread = np.ptp(pts, axis=0)
    if spread.max() <= 0:
        return None, None
    # count boxes in the axes the attractor spans (a planar set in 3D gives the same counts,
    # but grid offsets along a flat axis only add noise)
    dim, sizes, _ = ifs.box_counting_dimension(pts[:, spread > 1e-12 * spread.max()])
    return dim, [float(sizes.min()), float(sizes.max())]


def _cell_box_dimension(ms: MapSet, base: _Base | None) -> tuple[float, list[float]] | None:
    """Box-counting dimension counted exactly on the cells of the construction, or None.

    Applies when the base is a box and every map keeps boxes axis-aligned (the Menger sponge,
    the Sierpinski carpet, Cantor dusts): the cells are the base under every word of the deepest
    level with at most ``_BOX_CELLS`` cells and a bounded counting effort (whatever depth is
    drawn: the count measures the attractor), counted in the axes the cells spread along, with
    box sizes over the finest level (from the cell side s to s / r for the largest ratio r of
    the maps).
    """
    if base is None or base.kind != "instance" or not isinstance(base.shape, ir.Box) \
            or len(ms.maps) < 2:
        return None
    maps3 = embed_3d(ms.maps)
    if not ifs.is_axis_aligned(maps3):
        return None
    bb = _base_bbox(base.shape, None, 0.0)
    assert bb is not None
    d = ms.dim
    ratio = float(np.linalg.norm(ms.maps[:, :d, :d], ord=2, axis=(1, 2)).max())
    return _cell_dimension(maps3.tobytes(), len(maps3), tuple(bb[0]), tuple(bb[1]),
                           max(2.0, 1.0 / ratio) if ratio > 0.0 else 2.0)


@functools.lru_cache(maxsize=8)
def _cell_dimension(maps: bytes, count: int, lo: tuple[float, ...], hi: tuple[float, ...],
                    span: float) -> tuple[float, list[float]] | None:
    """The cell count for :func:`_cell_box_dimension`, memoised: a pure function of the maps and
    the base box, worth a second per Menger sponge."""
    m = np.frombuffer(maps, dtype=np.float64).reshape(count, 4, 4)
    c_lo, c_hi = ifs.box_cells(m, 2, lo, hi)
    spread = np.ptp(c_lo + c_hi, axis=0)
    axes = int(np.count_nonzero(spread > 1e-9 * spread.max())) if spread.max() > 0 else 0
    if axes == 0:
        return None
    # the deepest level with at most _BOX_CELLS cells whose smallest boxes still fit a dense
    # occupancy array (about r^(-level * axes) of them), or else few enough keys for np.unique
    shrink = float(np.abs(m[:, :3, :3]).max())
    level = 1
    while level < 64 and count ** (level + 1) <= _BOX_CELLS and (
            shrink ** (-(level + 1) * axes) <= _BOX_GRID
            or count ** (level + 1) * 2**axes <= _BOX_KEYS):
        level += 1
    c_lo, c_hi = ifs.box_cells(m, level, lo, hi, max_cells=_BOX_CELLS)
    try:
        dim, sizes, _ = ifs.cell_box_counting_dimension(c_lo, c_hi, span=span)
    except ValueError:             # a grid too fine for the cells' extent
        return None
    return dim, [float(sizes.min()), float(sizes.max())]


def _ifs_material(ctx: GenContext, p: Props) -> str:
    got = p.first("material", symbolic=True)
    if got is not None:
        return ctx.material(got[0], got[1].args[0].value.span)
    name = f"{ctx.name}.color"
    ctx.ev.materials.setdefault(name, ir.Material(name, color=(0.78, 0.76, 0.72), diffuse=0.8,
                                                  ambient=0.08, specular=0.1, roughness=0.3))
    return name


def _deterministic(ctx: GenContext, p: Props, ms: MapSet, base: _Base
                   ) -> tuple[ir.Shape, dict[str, Any]]:
    depth_it = p.item("depth") or p.item("levels")
    depth = p.int(depth_it.key, 3, lo=0, hi=64) if depth_it else 3
    count = len(ms.maps) ** depth
    limit = ctx.options.max_repeat
    if count > limit:
        raise LimitExceeded(f"ifs '{ctx.decl.name}': {len(ms.maps)} maps at depth {depth} make "
                            f"{count:,} copies, more than the limit of {limit:,}",
                            depth_it.span if depth_it else ctx.decl.name_span,
                            hint="lower the depth, or raise the limit with --max-repeat N")
    maps3 = embed_3d(ms.maps)
    if base.kind == "instance":
        dets = np.linalg.det(maps3[:, :3, :3])
        for k in np.flatnonzero(np.abs(dets) < 1e-12):
            raise EvalError(f"map {k + 1}{ms.labels[k]} is singular: it flattens the base shape",
                            ms.spans[k], hint="use method chaos, or base point")
    width = p.num("width", 0.02, lo=0.0, lo_open=True)
    if ctx.checking:                   # check mode: the copies are not made
        if base.kind == "point":
            p.num("point_radius", width / 2, lo=0.0, lo_open=True)
        return ir.Group(()), {}
    xf = ifs.deterministic(maps3, depth, max_items=limit)
    stats: dict[str, Any] = {"depth": depth, "copies": count}
    if base.kind == "segment":
        a = xf[:, :3, :3] @ np.array([-0.5, 0.0, 0.0]) + xf[:, :3, 3]
        b = xf[:, :3, :3] @ np.array([0.5, 0.0, 0.0]) + xf[:, :3, 3]
        r = np.full(count, width / 2)
        pts = np.concatenate([a, b])
        stats["bbox"] = [(pts.min(axis=0) - width / 2).tolist(),
                         (pts.max(axis=0) + width / 2).tolist()]
        stats["segments"] = count
        return ir.ConeBatch(a, b, r, r, np.zeros(count, dtype=np.int32)), stats
    if base.kind == "point":
        r = p.num("point_radius", width / 2, lo=0.0, lo_open=True)
        c = xf[:, :3, 3]
        stats["bbox"] = [(c.min(axis=0) - r).tolist(), (c.max(axis=0) + r).tolist()]
        return ir.SphereBatch(c, np.full(count, r), np.zeros(count, dtype=np.int32)), stats
    bb = _base_bbox(base.shape, base.bbox, width)
    if bb is not None:
        stats["bbox"] = _boxes_bbox(xf, bb)
    assert base.ref is not None
    return ir.InstanceBatch(base.ref, xf), stats


def _chaos(ctx: GenContext, p: Props, ms: MapSet) -> tuple[ir.Shape, dict[str, Any], np.ndarray]:
    n_it = p.item("points")
    n = p.int("points", 100_000, lo=1)
    limit = ctx.options.max_particles
    if n > limit:
        raise LimitExceeded(f"ifs '{ctx.decl.name}' asks for {n:,} points, more than the limit "
                            f"of {limit:,}", n_it.span if n_it else ctx.decl.name_span,
                            hint="lower points, or raise the limit with --max-particles N")
    if ctx.checking:                   # check mode: the game is not played
        p.num("point_radius", 1.0, lo=0.0, lo_open=True)
        return ir.Group(()), {}, np.zeros((0, ms.dim))
    pts = ifs.chaos_game(ms.maps, ms.probs, n, ctx.rng)
    pts3 = np.column_stack([pts, np.zeros(n)]) if pts.shape[1] == 2 else pts
    extent = float(np.ptp(pts3, axis=0).max()) or 1.0
    r = p.num("point_radius", 0.003 * extent, lo=0.0, lo_open=True)
    stats = {"points": n, "bbox": [(pts3.min(axis=0) - r).tolist(),
                                   (pts3.max(axis=0) + r).tolist()]}
    shape = ir.SphereBatch(pts3, np.full(n, r), np.zeros(n, dtype=np.int32))
    return shape, stats, pts


@generator("ifs")
def build_ifs(ctx: GenContext) -> Built:
    """An iterated function system, deterministic on a base shape or by the chaos game."""
    p = ctx.props
    ms = read_maps(ctx, p)
    check_contractive(ms, ctx.decl.name)
    base = _read_base(ctx, p)
    method = option(p, "method", "deterministic" if base is not None else "chaos",
                    ("deterministic", "chaos"))
    if method == "deterministic" and base is None:
        raise EvalError(f"ifs '{ctx.decl.name}': method deterministic needs a base shape",
                        p.item("method").span, hint="add base box(1) (or segment, triangle, …), "
                                                    "or use method chaos")
    points = None
    if method == "deterministic":
        assert base is not None
        shape, stats = _deterministic(ctx, p, ms, base)
    else:
        shape, stats, points = _chaos(ctx, p, ms)
    if ctx.checking:
        return ctx.stand_in(_ifs_material(ctx, p))
    cells = _cell_box_dimension(ms, base) if method == "deterministic" else None
    if cells is not None:
        dim, sizes = cells[0], list(cells[1])
    else:
        box_rng = ctx.stream("box_dimension")
        dim, sizes = _box_dimension(ms, box_rng, points)
    stats = {"name": ctx.name, "kind": "ifs", "method": method, "maps": int(len(ms.maps)),
             "similarity_dimension": ifs.similarity_dimension(ms.maps), "box_dimension": dim,
             "box_sizes": sizes, **stats}
    mat = _ifs_material(ctx, p)
    extra: dict[str, Any] = {"maps": ms.maps, "probabilities": ms.probs}
    if points is not None:
        extra["points"] = points
    return Built(ir.Placed(shape, material=mat, name=ctx.name, origin=ctx.decl.span), stats,
                 extra)


# ---- escape-time fractals ---------------------------------------------------------------------

_KINDS = ("mandelbrot", "multibrot", "julia", "julia3d")
_SLAB = 0.002                  # thickness of the picture slab, relative to its width


def _slab_mesh() -> ir.Mesh:
    """A closed slab over [0, 1]² × [-t/2, t/2]: the image map covers its front face exactly."""
    v = np.array([[x, y, z] for z in (-_SLAB / 2, _SLAB / 2) for y in (0.0, 1.0)
                  for x in (0.0, 1.0)])
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 3, 7], [1, 7, 5]])
    return ir.Mesh(v, _outward(v, f), None, solid=True)


def png_bytes(rgb: np.ndarray) -> bytes:
    """PNG file contents of an (h, w, 3) uint8 image (no timestamps)."""
    from PIL import Image
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb), "RGB").save(buf, format="PNG")
    return buf.getvalue()


def _palette(p: Props) -> tuple[str, float]:
    it = p.item("palette")
    if it is None or not it.args:
        return "fire", 1.0
    v = p.value(it.args[0].value, symbols_ok=True)
    name = v.name if isinstance(v, Symbol) else v
    choices = [q.value for q in escape.Palette]
    if not isinstance(name, str) or name not in choices:
        raise EvalError(f"unknown palette {describe(v) if not isinstance(name, str) else name!r}",
                        it.args[0].value.span, hint=did_you_mean(str(name), choices) or
                        f"choose one of: {', '.join(choices)}")
    cycles = 1.0
    if len(it.args) > 1:
        cycles = as_float(p.value(it.args[1].value), it.args[1].value.span, "palette cycles")
        if cycles <= 0:
            raise EvalError("palette cycles must be > 0", it.args[1].value.span)
    return name, cycles


def _julia3d(ctx: GenContext, p: Props) -> Built:
    c = p.vec("c", (-0.083, 0.0, -0.83, -0.025), size=4)
    iters = p.int("iterations", 20, lo=1, hi=1000)
    got = p.first("material", symbolic=True)
    if got is not None:
        mat = ctx.material(got[0], got[1].args[0].value.span)
    else:
        mat = f"{ctx.name}.color"
        ctx.ev.materials.setdefault(mat, ir.Material(mat, color=(0.85, 0.55, 0.3), diffuse=0.75,
                                                     specular=0.4, roughness=0.05, ambient=0.08))
    shape = ir.JuliaFractal(tuple(float(x) for x in c), iters)
    stats = {"name": ctx.name, "kind": "escape", "escape": "julia3d", "iterations": iters,
             "bbox": [[-2.0, -2.0, -2.0], [2.0, 2.0, 2.0]]}
    return Built(ir.Placed(shape, material=mat, name=ctx.name, origin=ctx.decl.span), stats)


def _escape_limits(ctx: GenContext, p: Props, w: int, h: int, iters: int) -> None:
    """The image-size and work limits (``--max-image``, ``--max-work``) of one escape image."""
    o = ctx.options
    if w > o.max_image or h > o.max_image:
        it = p.item("resolution")
        raise LimitExceeded(f"escape '{ctx.decl.name}': a {w} x {h} image is larger than "
                            f"{o.max_image} x {o.max_image}",
                            it.span if it else ctx.decl.name_span,
                            hint="lower the resolution, or raise the limit with --max-image N")
    if w * h * iters > o.max_work:
        it = p.item("resolution") or p.item("iterations")
        raise LimitExceeded(f"escape '{ctx.decl.name}': {w} x {h} pixels at {iters} iterations "
                            f"is too much work ({w * h * iters:,} pixel-iterations, limit "
                            f"{o.max_work:,})", it.span if it else ctx.decl.name_span,
                            hint="lower the resolution or the iterations, or raise the limit "
                                 "with --max-work N")
    it = p.item("resolution")
    ctx.budget(ESCAPE_BYTES_PER_PIXEL * w * h, it.span if it else None, "its resolution")


# Peak bytes of one escape image per pixel (measured: about 102 at 2048 x 2048): the complex
# orbit, counts, smoothed values, palette lookups and the RGB image.
ESCAPE_BYTES_PER_PIXEL = 112


def _julia_connected(ctx: GenContext, p: Props, c: complex, power: int) -> dict[str, Any]:
    """The ``connected`` stats of a Julia set, decided from the orbit of the critical point 0
    (:func:`escape.critical_orbit`); an orbit that decides nothing is a warning."""
    orbit = escape.critical_orbit(c, power)
    if orbit.connected is None:
        it = p.item("c")
        warn(f"escape '{ctx.decl.name}': cannot tell whether this Julia set is connected: the "
             f"orbit of 0 neither escaped nor settled on a cycle in {orbit.steps:,} steps",
             it.span if it else ctx.decl.name_span,
             hint="c lies on or very near the boundary of the Mandelbrot set; `procc stats` "
                  "reports connected: \"undecided\"")
    return {"critical_escape": orbit.escape,
            "connected": "undecided" if orbit.connected is None else orbit.connected,
            "connected_by": orbit.reason}


@generator("escape")
def build_escape(ctx: GenContext) -> Built:
    """An escape-time image as a textured picture slab (and a texture material)."""
    p = ctx.props
    kind = option(p, "kind", "mandelbrot", _KINDS)
    if kind == "julia3d":
        return _julia3d(ctx, p)
    julia = kind == "julia"
    center = p.vec("center", (0.0, 0.0) if julia else (-0.75, 0.0), size=2)
    width = p.num("width", lo=0.0, lo_open=True)
    iters = p.int("iterations", 256, lo=1, hi=10_000_000)
    w, h = p.dims("resolution")
    _escape_limits(ctx, p, w, h, iters)
    power = p.int("power", 3 if kind == "multibrot" else 2, lo=2, hi=16)
    if ctx.checking:                   # check mode: a tiny image (a texture, a relief's source)
        w, h, iters = min(w, 4), min(h, 4), min(iters, 8)
    smooth = p.boolean("smooth")
    palette, cycles = _palette(p)
    c = complex(*p.vec("c", (0.353, 0.288), size=2)) if julia else None
    if julia:
        assert c is not None
        values = escape.julia(c, center, width, (w, h), iters, power=power, smooth=smooth)
    else:
        values = escape.mandelbrot(center, width, (w, h), iters, power=power, smooth=smooth)
    rgb = escape.apply_palette(values, palette, cycles=cycles, log_scale=True)
    asset = ctx.new_asset("_texture.png")
    ctx.ev.assets[asset] = png_bytes(rgb)
    mat = ir.Material(f"{ctx.name}.texture", image=asset, diffuse=0.65, emission=0.35,
                      origin=ctx.decl.span)
    ws, hs = width, width * h / w
    fit = ir.translate((-ws / 2, -hs / 2, 0.0)) @ ir.scale((ws, hs, ws))
    inner = ir.Placed(_slab_mesh(), fit, material=mat.name)
    ctx.ev.materials.setdefault(mat.name, mat)
    px = width / w
    area = escape.area_estimate(values, px * px)
    stats: dict[str, Any] = {
        "name": ctx.name, "kind": "escape", "escape": kind, "resolution": [w, h],
        "iterations": iters, "power": power, "area": area,
        "interior_fraction": float(np.mean(~(values >= 0))),
        "bbox": [[-ws / 2, -hs / 2, -ws * _SLAB / 2], [ws / 2, hs / 2, ws * _SLAB / 2]],
    }
    if julia:
        assert c is not None
        stats.update(_julia_connected(ctx, p, c, power))
    placed = ir.Placed(ir.Group((inner,)), material=mat.name, name=ctx.name, origin=ctx.decl.span)
    return Built(placed, stats, {"material": mat, "values": values, "rgb": rgb,
                                 "pixel_size": px})


# ---- heightfield(escape, size: …) -------------------------------------------------------------

_HF_PARAMS = ("size", "resolution")


def _hf_args(ev: Evaluator, call: ast.Call, resolver: Any) -> tuple[Any, dict[str, Any]]:
    rng = ev.rng_for("heightfield", call.span)
    if not call.args:
        raise EvalError("heightfield() needs an escape-time fractal: heightfield(mandel, "
                        "size: [10, 2, 10])", call.span)
    if len(call.args) > 2:
        raise EvalError(f"heightfield() takes a fractal and a size, got {len(call.args)} "
                        f"arguments", call.span)
    src = eval_in(call.args[0], resolver, rng, symbols_ok=True)
    kw: dict[str, Any] = {}
    if len(call.args) == 2:
        kw["size"] = (eval_in(call.args[1], resolver, rng), call.args[1].span)
    for k, v in call.kwargs:
        if k not in _HF_PARAMS:
            raise EvalError(f"heightfield() has no parameter '{k}'", v.span,
                            hint=did_you_mean(k, list(_HF_PARAMS)) or
                            f"its parameters are: {', '.join(_HF_PARAMS)}")
        if k in kw:
            raise EvalError(f"heightfield() got '{k}' twice", v.span)
        kw[k] = (eval_in(v, resolver, rng), v.span)
    return src, kw


def _blocks(a: np.ndarray, step: int) -> np.ndarray:
    """Means over step × step blocks (the image cropped to whole blocks), shape (h', w', ...)."""
    hb, wb = a.shape[0] // step, a.shape[1] // step
    a = a[:hb * step, :wb * step]
    return a.reshape(hb, step, wb, step, *a.shape[2:]).mean(axis=(1, 3))


def relief(values: np.ndarray, rgb: np.ndarray, step: int) -> tuple[np.ndarray, np.ndarray]:
    """Heights in [0, 1] and colours (h', w', 3) of an escape image, averaged over blocks.

    The height is the log of the smooth iteration count scaled to [0, 1]; the set itself is a
    plateau at 1, coloured like the highest tenth of the exterior (the palette's end near the
    boundary) instead of the image's black."""
    inside = ~(values >= 0)
    ext = np.log1p(np.where(inside, 0.0, values))
    if (~inside).any():
        lo, hi = float(ext[~inside].min()), float(ext[~inside].max())
    else:
        lo, hi = 0.0, 1.0
    h = np.where(inside, 1.0, (ext - lo) / (hi - lo) if hi > lo else 0.0)
    cols = rgb.astype(float) / 255.0
    top = (~inside) & (h >= 0.9)
    if top.any():
        cols[inside] = cols[top].mean(axis=0)
    return _blocks(h, step), _blocks(cols, step)


def heightfield_shape(ev: Evaluator, call: ast.Call, resolver: Any) -> ir.Placed:
    """``heightfield(escape, size: [sx, sy, sz], resolution: n)``: a relief mesh whose height is
    the smooth iteration count (log-scaled; the set itself is the plateau at the top) and whose
    vertex colours are the escape object's palette."""
    src, kw = _hf_args(ev, call, resolver)
    span0 = call.args[0].span
    if isinstance(src, DeclRef):
        src = src.call_value([], {}, span0)
    if not (isinstance(src, DeclInstance) and src.ref.decl.kind == "escape"):
        raise EvalError(f"heightfield() makes a relief from an escape-time fractal, got "
                        f"{describe(src)}", span0)
    name = ev.build(src, span0)
    built = ev.built[name]
    if "values" not in built.extra:
        raise EvalError(f"'{src.ref.decl.name}' is a julia3d, which has no image to make a "
                        f"relief of", span0)
    values, rgb = built.extra["values"], built.extra["rgb"]
    hgt, wid = values.shape
    n = 256
    if "resolution" in kw:
        n = int(as_float(kw["resolution"][0], kw["resolution"][1], "resolution"))
        if not 2 <= n <= 4097:
            raise EvalError(f"heightfield() resolution must be 2..4097, got {n}",
                            kw["resolution"][1])
    step = min(max(1, math.ceil(max(wid, hgt) / n)), max(1, min(wid, hgt) // 2))
    from procc.compiler.generators.terrain import TERRAIN_BYTES_PER_VERTEX
    check_memory(TERRAIN_BYTES_PER_VERTEX * (-(-wid // step)) * (-(-hgt // step)),
                 f"heightfield of '{src.ref.decl.name}'", ev.options.max_memory,
                 kw["resolution"][1] if "resolution" in kw else call.span, "its resolution")
    default = np.array([10.0, 2.0, 10.0 * hgt / wid])
    size = as_vec(kw["size"][0], kw["size"][1], "heightfield size", 3) if "size" in kw else default
    if (size <= 0).any():
        raise EvalError("heightfield() size must be > 0", kw["size"][1])
    h, cols = relief(values, rgb, step)
    # image row 0 is the top (largest imaginary part): it goes to the far side (+z)
    verts, normals, faces = terrain.heightfield_mesh(h[::-1], size)
    colors = quantise(cols[::-1].reshape(-1, 3))
    mat = f"{name}.relief"
    ev.materials.setdefault(mat, ir.Material(mat, diffuse=0.8, ambient=0.1, roughness=0.4))
    return ir.Placed(ir.Mesh(verts, faces, normals, solid=False, colors=colors), material=mat,
                     origin=call.span)


SHAPE_FUNCS["heightfield"] = heightfield_shape

__all__ = ["MapSet", "read_maps", "check_contractive", "embed_3d", "build_ifs", "build_escape",
           "heightfield_shape", "png_bytes", "triangle_mesh",
           "tetrahedron_mesh", "tetrahedron_vertices", "relief", "option"]
