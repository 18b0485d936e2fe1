"""`place X on TERRAIN count N …`: exactly N copies of X on a terrain's surface.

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


def _terrain(ev: Any, m: ast.Modifier, resolver: Any) -> tuple[str, Any]:
    v = eval_in(m.value, resolver, np.random.default_rng(0), symbols_ok=True)
    if isinstance(v, DeclRef):
        v = v.call_value([], {}, m.value.span)
    if not isinstance(v, DeclInstance) or v.ref.decl.kind != "terrain":
        what = f"the {v.ref.decl.kind} '{v.ref.decl.name}'" if isinstance(v, DeclInstance) \
            else describe(v)
        raise EvalError(f"`on` takes a terrain, not {what}", m.value.span,
                        hint="scatter on a terrain declaration: place tree on valley count 30")
    key = ev.build(v, m.value.span)
    return key, ev.built[key].extra.get("sampler")


def scatter(ev: Any, item: ast.ShapeItem, mods: dict[str, ast.Modifier], resolver: Any,
            rng: np.random.Generator, shape: ir.Placed, m: np.ndarray, material: str | None,
            variants_of: DeclInstance | None) -> ir.Placed:
    """The copies of ``shape`` on the terrain; ``m`` is its transform with the other
    modifiers applied (each copy is ``m`` then its turn, tilt and place on the ground)."""
    terrain, sampler = _terrain(ev, mods["on"], resolver)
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
    slope = _pair(values["slope"], mods["slope"], 0, 90) if "slope" in mods else None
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
        fn = ExprCompiler(resolver, runtime=frozenset({"x", "z"})).compile(mods["density"].value)
        span = mods["density"].value.span

        def density(x: np.ndarray, z: np.ndarray) -> np.ndarray:
            v = fn(Ctx(env={"x": x, "z": z}, n=len(x), rng=rng))
            out = np.broadcast_to(np.asarray(v, dtype=float), x.shape)
            if out.dtype.kind != "f":
                raise EvalError(f"the density must be a number, got {describe(v)}", span)
            return out
    if ev.options.check_only or sampler is None:
        return ir.Placed(ir.Group(()), name=shape.name, origin=item.span)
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
