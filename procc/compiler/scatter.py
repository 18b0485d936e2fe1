"""`place X on TERRAIN count N …`: exactly N copies of X on a terrain's surface, or on any
declared object's (`place moss on boulder count 200`).

The modifiers after `on` (see docs/language.md, "Scattering"): `count N` (exact), `spacing D`
(no two copies closer than D: Poisson-disk), `density EXPR` (a map over the scene's x and z,
values in 0..1), `slope [lo, hi]` (degrees) and `height [lo, hi]` (fractions of the terrain's
height range) limits, `align A` (0: upright, 1: along the ground's normal, or on/off) and
`variants V` (V members of a stochastic declaration, so the copies differ).  Each copy gets a
random turn about y.  The other modifiers (`scale`, `rotate`, `material` …) apply to every
copy, before it is set on the ground.  The kernel is kernels/scatter.py.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from procc.compiler import ir
from procc.compiler.expr import Ctx, ExprCompiler, describe
from procc.compiler.kernels import scatter as kernel
from procc.compiler.props import as_float, as_vec
from procc.compiler.scope import DeclInstance, DeclRef, eval_in
from procc.dsl import ast
from procc.errors import EvalError, LimitExceeded

WORDS = ("on", "count", "spacing", "density", "slope", "height", "align", "variants")
MAX_VARIANTS = 64


def split(modifiers: tuple[ast.Modifier, ...]) -> tuple[dict[str, ast.Modifier],
                                                         list[ast.Modifier]]:
    """The scattering modifiers (each at most once) and the others, in order."""
    mine: dict[str, ast.Modifier] = {}
    rest = []
    for m in modifiers:
        if m.key in WORDS:
            if m.key in mine:
                raise EvalError(f"'{m.key}' is given twice", m.span)
            mine[m.key] = m
        else:
            rest.append(m)
    if mine and "on" not in mine:
        first = next(iter(mine.values()))
        raise EvalError(f"'{first.key}' scatters copies: it needs `on TERRAIN`", first.span,
                        hint="place tree on valley count 30")
    return mine, rest


def _pair(v: Any, m: ast.Modifier, lo: float, hi: float) -> tuple[float, float]:
    a = as_vec(v, m.value.span, m.key, 2)
    if not (lo <= a[0] <= a[1] <= hi):
        raise EvalError(f"'{m.key}' takes [low, high] with {lo:g} <= low <= high <= {hi:g}",
                        m.value.span)
    return float(a[0]), float(a[1])


def _surface(ev: Any, m: ast.Modifier, resolver: Any) -> tuple[str, Any, bool]:
    """The declaration to scatter on, built: its key, its terrain sampler (None in check
    mode) and whether it is an object other than a terrain."""
    v = eval_in(m.value, resolver, np.random.default_rng(0), symbols_ok=True)
    if isinstance(v, DeclRef):
        v = v.call_value([], {}, m.value.span)
    if not isinstance(v, DeclInstance) or v.ref.decl.kind in ("material", "escape"):
        what = f"the {v.ref.decl.kind} '{v.ref.decl.name}'" if isinstance(v, DeclInstance) \
            else describe(v)
        raise EvalError(f"`on` takes a terrain or a declared object, not {what}", m.value.span,
                        hint="place tree on valley count 30, place moss on boulder count 200")
    key = ev.build(v, m.value.span)
    if v.ref.decl.kind == "terrain":
        return key, ev.built[key].extra.get("sampler"), False
    return key, None, True


def _triangles(ev: Any, key: str, span: Any) -> tuple[np.ndarray, np.ndarray]:
    """The surface of a declared object as it is declared (its own placement), meshed by
    manifold3d as the mesh outputs mesh it."""
    from procc import meshing            # manifold3d: only when a scene needs it
    from procc.errors import BackendError
    try:
        v, f = meshing.placed_arrays(ev.declarations[key], ev.declarations,
                                     ev.options.max_triangles)
    except BackendError as err:
        raise EvalError(f"cannot scatter on '{key}': {err.message}", span) from None
    if len(f) == 0:
        raise EvalError(f"cannot scatter on '{key}': it has no surface", span)
    return v, f.astype(np.int64)


def scatter(ev: Any, item: ast.ShapeItem, mods: dict[str, ast.Modifier], resolver: Any,
            rng: np.random.Generator, shape: ir.Placed, m: np.ndarray, material: str | None,
            variants_of: DeclInstance | None) -> ir.Placed:
    """The copies of ``shape`` on the terrain; ``m`` is its transform with the other
    modifiers applied (each copy is ``m`` then its turn, tilt and place on the ground)."""
    terrain, sampler, on_object = _surface(ev, mods["on"], resolver)
    values = {k: eval_in(v.value, resolver, rng) for k, v in mods.items()
              if k not in ("on", "density")}
    count_mod = mods.get("count")
    if count_mod is None:
        raise EvalError("`on` needs the number of copies: count N", mods["on"].span)
    c = as_float(values["count"], count_mod.value.span, "count")
    if c != round(c) or c < 0:
        raise EvalError(f"count must be a whole number >= 0, got {c:g}", count_mod.value.span)
    count = int(c)
    if count > ev.options.max_repeat:
        raise LimitExceeded(f"{count:,} copies, more than the limit of {ev.options.max_repeat:,}",
                            count_mod.value.span, hint="raise the limit with --max-repeat N")
    spacing = as_float(values.get("spacing", 0.0), mods["spacing"].value.span, "spacing") \
        if "spacing" in mods else 0.0
    if spacing < 0:
        raise EvalError("spacing must be >= 0", mods["spacing"].value.span)
    slope = _pair(values["slope"], mods["slope"], 0, 180 if on_object else 90) \
        if "slope" in mods else None
    height = _pair(values["height"], mods["height"], 0, 1) if "height" in mods else None
    align = 0.0
    if "align" in mods:
        a = values["align"]
        align = float(a) if isinstance(a, (bool, np.bool_)) else \
            as_float(a, mods["align"].value.span, "align")
        if not 0.0 <= align <= 1.0:
            raise EvalError("align takes on, off or a fraction 0..1", mods["align"].value.span)
    variants = 1
    if "variants" in mods:
        vm = mods["variants"]
        nv = as_float(values["variants"], vm.value.span, "variants")
        if nv != round(nv) or not 1 <= nv <= MAX_VARIANTS:
            raise EvalError(f"variants takes a whole number 1..{MAX_VARIANTS}", vm.value.span)
        if variants_of is None:
            raise EvalError("variants makes members of a stochastic declaration: place a "
                            "declared generator (an lsystem, a rock …)", vm.span)
        variants = int(nv)
    density = None
    if "density" in mods:
        names = frozenset({"x", "y", "z"} if on_object else {"x", "z"})
        fn = ExprCompiler(resolver, runtime=names).compile(mods["density"].value)
        span = mods["density"].value.span

        def density(x: np.ndarray, z: np.ndarray, y: np.ndarray | None = None) -> np.ndarray:
            env = {"x": x, "z": z} if y is None else {"x": x, "y": y, "z": z}
            v = fn(Ctx(env=env, n=len(x), rng=rng))
            out = np.broadcast_to(np.asarray(v, dtype=float), x.shape)
            if out.dtype.kind != "f":
                raise EvalError(f"the density must be a number, got {describe(v)}", span)
            return out
    if ev.options.check_only or (sampler is None and not on_object):
        return ir.Placed(ir.Group(()), name=shape.name, origin=item.span)
    if on_object:
        x, y, z, normals = _on_object(ev, terrain, count, rng, spacing, slope, height, density,
                                      count_mod.value.span)
        normals = normals if align > 0 else None
        return _copies(ev, item, shape, m, material, variants_of, variants, rng, terrain,
                       count, spacing, x, y, z, normals, align)
    sx, _, sz = sampler.size
    lo_h, hi_h = float(sampler.heights.min()), float(sampler.heights.max())

    def allowed(x: np.ndarray, z: np.ndarray) -> np.ndarray:
        ok = np.ones(len(x), dtype=bool)
        if slope is not None:
            s = sampler.slope(x, z)
            ok &= (s >= slope[0]) & (s <= slope[1])
        if height is not None:
            f = (sampler.height(x, z) - lo_h) / max(hi_h - lo_h, 1e-300)
            ok &= (f >= height[0]) & (f <= height[1])
        return ok
    try:
        x, z = kernel.scatter(count, (-sx / 2, -sz / 2, sx / 2, sz / 2), rng, spacing=spacing,
                              allowed=allowed if slope or height else None, density=density)
    except ValueError as err:
        raise EvalError(f"cannot scatter {count:,} copies on '{terrain}': {err}",
                        count_mod.value.span, hint="lower the count or the spacing, or "
                        "widen the slope, height or density limits") from None
    y = sampler.height(x, z)
    normals = None
    if align > 0:
        d = 1e-3 * min(sx, sz)
        gx = (sampler.height(x + d, z) - sampler.height(x - d, z)) / (2 * d)
        gz = (sampler.height(x, z + d) - sampler.height(x, z - d)) / (2 * d)
        normals = np.stack([-gx, np.ones_like(gx), -gz], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return _copies(ev, item, shape, m, material, variants_of, variants, rng, terrain, count,
                   spacing, x, y, z, normals, align)


def _on_object(ev: Any, key: str, count: int, rng: np.random.Generator, spacing: float,
               slope: tuple[float, float] | None, height: tuple[float, float] | None,
               density: Any, span: Any) -> tuple[np.ndarray, ...]:
    """Points on a declared object's surface (x, y, z) and the normals there."""
    v, f = _triangles(ev, key, span)
    lo_y, hi_y = float(v[:, 1].min()), float(v[:, 1].max())

    def allowed(p: np.ndarray, n: np.ndarray) -> np.ndarray:
        ok = np.ones(len(p), dtype=bool)
        if slope is not None:
            s = np.degrees(np.arccos(np.clip(n[:, 1], -1.0, 1.0)))
            ok &= (s >= slope[0]) & (s <= slope[1])
        if height is not None:
            h = (p[:, 1] - lo_y) / max(hi_y - lo_y, 1e-300)
            ok &= (h >= height[0]) & (h <= height[1])
        return ok
    field = None if density is None else (lambda p: density(p[:, 0], p[:, 2], p[:, 1]))
    try:
        pts, normals = kernel.on_surface(count, v, f, rng, spacing=spacing,
                                         allowed=allowed if slope or height else None,
                                         density=field)
    except ValueError as err:
        raise EvalError(f"cannot scatter {count:,} copies on '{key}': {err}", span,
                        hint="lower the count or the spacing, or widen the slope, height or "
                        "density limits") from None
    return pts[:, 0], pts[:, 1], pts[:, 2], normals


def _copies(ev: Any, item: ast.ShapeItem, shape: ir.Placed, m: np.ndarray,
            material: str | None, variants_of: DeclInstance | None, variants: int,
            rng: np.random.Generator, terrain: str, count: int, spacing: float,
            x: np.ndarray, y: np.ndarray, z: np.ndarray, normals: np.ndarray | None,
            align: float) -> ir.Placed:
    """The copies at the points (x, y, z), turned at random, tilted toward the normals."""
    frames = kernel.frames(x, y, z, rng.uniform(0.0, 360.0, count), normals, align) @ m
    ev.scatter_stats.append({
        "name": f"{shape.name or type(shape.shape).__name__.lower()} on {terrain}",
        "kind": "scatter", "count": count,
        "spacing": spacing, "variants": variants,
        "bbox": [[float(x.min()), float(y.min()), float(z.min())],
                 [float(x.max()), float(y.max()), float(z.max())]] if count else None,
    })
    if variants_of is not None:
        which = rng.integers(0, variants, count) if variants > 1 else np.zeros(count, int)
        parts = []
        for k in range(variants):
            inst = variants_of if variants == 1 else DeclInstance(
                variants_of.ref, variants_of.args, member=k)
            key = ev.build(inst, item.span)
            sel = frames[which == k]
            if len(sel):
                parts.append(ir.Placed(ir.InstanceBatch(key, sel), name=key, origin=item.span))
        return ir.Placed(ir.Group(tuple(parts)), material=material, name=shape.name,
                         origin=item.span)
    copies = tuple(ir.Placed(shape.shape, t, origin=item.span) for t in frames)
    return ir.Placed(ir.Group(copies), material=material, name=shape.name, origin=item.span)
