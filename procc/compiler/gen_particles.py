"""Evaluate stage: `particles` and `cloth` declarations -> simulated particles and cloth in the IR.

A particle system is read into emitters (a shape, a rate or a burst, and per-particle
``velocity`` / ``speed`` / ``lifetime`` / ``mass`` expressions evaluated once per spawned batch
with ``n`` = the batch size), sub-emitters (``spawn on death N { … }``), forces and colliders;
it is simulated with the kernels of :mod:`procc.compiler.kernels.particles` (one Python loop
over time steps, everything inside vectorised over particles) and its state at ``duration`` is
drawn as spheres, trails (cones through the last positions), blobs (an isosurface mesh) or
participating media (fire and smoke).  A cloth maps onto
:func:`procc.compiler.kernels.cloth.simulate_cloth` and becomes a smooth, double-sided mesh.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import math
import re
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy import ndimage

from procc import progress
from procc.compiler import ir
from procc.compiler.evaluate import Built, GenContext, Unbuilt, generator, make_primitive
from procc.compiler.expr import (EXTERNAL_FUNCS, CallValue, Compiled, Ctx, ExprCompiler, Symbol,
                                 Value, describe, did_you_mean)
from procc.compiler.kernels import cloth as C
from procc.compiler.gen_terrain import TerrainSampler
from procc.compiler.kernels import particles as K
from procc.compiler.kernels.heightfield import HeightfieldCollider
from procc.compiler.props import Props, as_choice, as_float, as_vec
from procc.compiler.scope import DeclInstance, DeclRef
from procc.dsl import ast
from procc.errors import EvalError, LimitExceeded, SourceSpan, warn

MAX_GRID = 256                  # cells along the longest side of a media / blobs grid

# ---- the block's entries, with keyword-split properties joined again --------------------------

_JOINED = ("force", "material", "color_by", "pin")   # `force drag 0.02`, `pin center`
_FORCE_OPTIONS = ("scale", "speed", "radius", "damping")


@dataclass
class Entry:
    """One property of a particles / cloth block as written (after joining split keywords)."""

    key: str
    args: list[ast.Expr]
    block: ast.Block | None
    span: SourceSpan
    options: dict[str, tuple[ast.Expr, SourceSpan]] = field(default_factory=dict)


def entries(block: ast.Block | None, force_options: tuple[str, ...] = _FORCE_OPTIONS
            ) -> list[Entry]:
    """The items of ``block`` with ``force drag k`` / ``material water`` joined into one entry
    and ``scale`` / ``speed`` / ``radius`` after a force attached to that force.

    Property words are keywords where a property may start, so ``force drag 0.02`` reaches the
    compiler as an empty ``force`` followed by ``drag 0.02``."""
    out: list[Entry] = []
    for e in block.entries if block is not None else ():
        if isinstance(e, ast.EntryRepeat):
            raise EvalError("repeat is not available inside particles or cloth; write each "
                            "emitter or force out", e.span)
        if not isinstance(e, ast.Item) or e.key is None:
            continue                      # bare values: reported by the checker
        last = out[-1] if out else None
        if last is not None and last.key in _JOINED and not last.args and last.block is None:
            last.args = [ast.Name((e.key,), e.key_span)] + [a.value for a in e.args]
            last.block = e.block
            continue
        if e.key in force_options and last is not None and last.key == "force":
            if len(e.args) != 1 or e.block is not None:
                raise EvalError(f"'{e.key}' of a force takes one value", e.span)
            last.options[e.key] = (e.args[0].value, e.span)
            continue
        out.append(Entry(e.key, [a.value for a in e.args], e.block, e.span))
    return out


def style_value(p: Props, e: ast.Expr, words: Any) -> Value:
    """The value of an option call such as ``disc(radius: 0.1)`` or ``smoke(…)``: a word of
    ``words`` is the option itself (a Symbol or CallValue), even where a declaration has that
    name."""
    if isinstance(e, ast.Name) and e.dotted in words:
        return Symbol(e.dotted, e.span)
    if isinstance(e, ast.Call) and e.name.dotted in words:
        return CallValue(e.name.dotted, tuple(p.value(a) for a in e.args),
                         {k: p.value(v) for k, v in e.kwargs}, e.span)
    return p.value(e, symbols_ok=True)


# ---- per-particle expressions -----------------------------------------------------------------


def _bind_call(name: str, params: tuple[str, ...], args: list[Any], kwargs: list[tuple[str, Any]],
               span: SourceSpan) -> dict[str, Any]:
    """Positional and named arguments of a call, by parameter name."""
    if len(args) > len(params):
        raise EvalError(f"{name}() takes at most {len(params)} arguments, got {len(args)}", span)
    out = dict(zip(params, args))
    for k, v in kwargs:
        if k not in params:
            raise EvalError(f"{name}() has no parameter '{k}'", span,
                            hint=did_you_mean(k, list(params)) or
                            f"its parameters are: {', '.join(params)}")
        if k in out:
            raise EvalError(f"{name}() got '{k}' twice", span)
        out[k] = v
    return out


def _cone_hook(e: ast.Call, args: list[Compiled], kwargs: list[tuple[str, Compiled]]
               ) -> Compiled:
    """``cone(axis: v, angle: deg)`` in a velocity: one unit direction per particle, uniform
    on the spherical cap of half-angle ``angle`` around ``axis``."""
    bound = _bind_call("cone", ("axis", "angle"), args, kwargs, e.span)
    axis_fn, angle_fn = bound.get("axis"), bound.get("angle")
    span = e.span

    def run(ctx: Ctx) -> Value:
        axis = as_vec(axis_fn(ctx), span, "cone axis") if axis_fn else np.array([0.0, 1.0, 0.0])
        angle = as_float(angle_fn(ctx), span, "cone angle") if angle_fn else 15.0
        try:
            d = K.sample_cone(axis, angle, ctx.n, ctx.rng)
        except ValueError as err:
            raise EvalError(str(err), span) from None
        return d[0] if ctx.n == 1 else d
    return run


def _sphere_dir_hook(e: ast.Call, args: list[Compiled], kwargs: list[tuple[str, Compiled]]
                     ) -> Compiled:
    """``sphere_dir()``: one unit direction per instance, uniform on the sphere."""
    if args or kwargs:
        raise EvalError("sphere_dir() takes no arguments", e.span)

    def run(ctx: Ctx) -> Value:
        d = K.sample_sphere_directions(ctx.n, ctx.rng)
        return d[0] if ctx.n == 1 else d
    return run


_Hook = Callable[[ast.Call, list[Compiled], list[tuple[str, Compiled]]], Compiled]
_PARTICLE_FUNCS: dict[str, _Hook] = {"cone": _cone_hook, "sphere_dir": _sphere_dir_hook}

# `sphere_dir()` means the same everywhere; `cone(…)` is a direction only inside a particle's
# velocity (elsewhere it is the primitive), so it is handled by _ParticleExpr alone.
EXTERNAL_FUNCS["sphere_dir"] = lambda comp, e, args, kwargs: _sphere_dir_hook(e, args, kwargs)


class _ParticleExpr(ExprCompiler):
    """The expression compiler for per-particle properties: ``cone(…)`` and ``sphere_dir()``
    sample one direction per particle of the batch being spawned."""

    def c_Call(self, e: ast.Call) -> Compiled:
        hook = _PARTICLE_FUNCS.get(e.name.dotted)
        if hook is None:
            return super().c_Call(e)
        args = [self.compile(a) for a in e.args]
        kwargs = [(k, self.compile(v)) for k, v in e.kwargs]
        return hook(e, args, kwargs)


@dataclass
class Sampler:
    """A compiled per-particle expression: ``sampler(n, rng)`` gives ``(n,)`` or ``(n, 3)``."""

    fn: Compiled
    what: str
    span: SourceSpan
    vector: bool = False
    positive: bool = False

    def __call__(self, n: int, rng: np.random.Generator) -> np.ndarray:
        v = self.fn(Ctx(n=n, rng=rng))
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.ndarray,
                                                                  np.floating)):
            raise EvalError(f"'{self.what}' must be {'a vector' if self.vector else 'a number'}"
                            f", got {describe(v)}", self.span)
        a = np.asarray(v, dtype=float)
        want = (n, 3) if self.vector else (n,)
        if self.vector and a.shape == (3,) or not self.vector and a.ndim == 0:
            a = np.broadcast_to(a, want)
        if a.shape != want:
            got = "a number" if a.ndim == 0 else f"values of shape {a.shape}"
            raise EvalError(f"'{self.what}' must be {'a 3-vector' if self.vector else 'a number'}"
                            f" per particle, got {got}", self.span)
        if not np.all(np.isfinite(a)):
            raise EvalError(f"'{self.what}' gives a non-finite value", self.span)
        if self.positive and a.size and float(a.min()) <= 0.0:
            raise EvalError(f"'{self.what}' must be > 0, got {float(a.min()):g}", self.span)
        return a


def _sampler(p: Props, key: str, what: str, vector: bool = False, positive: bool = False
             ) -> Sampler | None:
    it = p.item(key)
    if it is None:
        return None
    if len(it.args) != 1 or it.block is not None:
        raise EvalError(f"'{key}' takes one expression", it.span)
    e = it.args[0].value
    return Sampler(_ParticleExpr(p.resolver).compile(e), what, e.span, vector, positive)


# ---- emitters ---------------------------------------------------------------------------------


@dataclass
class KindSpec:
    """One kind of particle: the particles of one emitter, or of one sub-emitter."""

    label: str
    root: int                               # index of the emitter it descends from
    generation: int
    shape: str | None                       # kernel emitter shape; None: born where the parent dies
    params: dict[str, Any]
    cone: tuple[tuple[float, float, float], float] | None
    rate: float
    count: int                              # burst at t = 0, or children per dying parent
    velocity: Sampler | None
    speed: Sampler | None
    lifetime: Sampler | None
    mass: Sampler | None
    inherit: float
    size: K.Keyframes | None
    colour: K.Keyframes | None
    span: SourceSpan
    trigger: str = ""                       # children: "death" (any) or "hit" (kill colliders)
    children: list[int] = field(default_factory=list)


_SHAPES: dict[str, tuple[str, ...]] = {
    "point": ("center",), "sphere": ("center", "radius", "surface"), "box": ("center", "size"),
    "disc": ("center", "radius", "normal"), "cone": ("center", "axis", "angle"),
    "surface_of": ("shape",),
}


def _emitter_shape(ctx: GenContext, v: Value, span: SourceSpan
                   ) -> tuple[str, dict[str, Any], tuple[tuple[float, float, float], float] | None]:
    """(kernel shape, its parameters, direction cone) of an emitter shape value."""
    if isinstance(v, Symbol):
        v = CallValue(v.name, (), {}, v.span)
    if not isinstance(v, CallValue) or v.name not in _SHAPES:
        shown = v.name if isinstance(v, CallValue) else describe(v)
        raise EvalError(f"unknown emitter shape {shown}", span,
                        hint=(did_you_mean(v.name, list(_SHAPES)) if isinstance(v, CallValue)
                              else None) or f"use one of: {', '.join(_SHAPES)}")
    span = v.span or span
    b = _bind_call(v.name, _SHAPES[v.name], list(v.args), list(v.kwargs.items()), span)
    center = as_vec(b.get("center", np.zeros(3)), span, f"{v.name} center")
    if v.name == "surface_of":
        if "shape" not in b:
            raise EvalError("surface_of() needs a shape: surface_of(sphere(1))", span)
        verts, faces = _surface_mesh(ctx, b["shape"], span)
        return "mesh", {"vertices": verts, "faces": faces}, None
    params: dict[str, Any] = {"center": center}
    if v.name == "cone":
        axis = as_vec(b.get("axis", np.array([0.0, 1.0, 0.0])), span, "cone axis")
        angle = as_float(b.get("angle", 15.0), span, "cone angle")
        if not 0.0 <= angle <= 180.0 or not np.linalg.norm(axis) > 0:
            raise EvalError("cone() needs a non-zero axis and an angle in 0..180", span)
        return "point", params, ((float(axis[0]), float(axis[1]), float(axis[2])), angle)
    if v.name in ("sphere", "disc"):
        params["radius"] = as_float(b.get("radius", 1.0), span, f"{v.name} radius")
    if v.name == "sphere":
        params["surface"] = bool(b.get("surface", False))
    if v.name == "disc":
        params["normal"] = as_vec(b.get("normal", np.array([0.0, 1.0, 0.0])), span, "disc normal")
    if v.name == "box":
        size = b.get("size", 1.0)
        params["size"] = as_vec(size, span, "box size")
    return v.name, params, None


def _surface_mesh(ctx: GenContext, v: Value, span: SourceSpan, what: str = "surface_of()"
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of a primitive call or of a built declaration, in its own coordinates."""
    if isinstance(v, CallValue) and v.name in _PRIMITIVE_MESH:
        n = len(v.args) + len(v.kwargs)
        shape = make_primitive(v.name, list(v.args), dict(v.kwargs), v.span or span,
                               [v.span or span] * n, ctx.ev.program.main)
        return _shape_triangles(ctx, shape, np.eye(4), span, what)
    if isinstance(v, DeclRef):
        v = v.call_value([], {}, span)
    if isinstance(v, DeclInstance):
        name = ctx.ev.build(v, span)
        if ctx.ev.built[name].extra.get("checked"):
            raise Unbuilt(name)       # check mode: its triangles are not made
        placed = ctx.ev.built[name].placed
        return _shape_triangles(ctx, placed.shape, placed.transform, span, what)
    raise EvalError(f"{what} takes a shape such as sphere(1) or a declared object, got "
                    f"{describe(v)}", span)


def _manifold_arrays(m: Any) -> tuple[np.ndarray, np.ndarray]:
    """A manifold3d solid (z up, right-handed) as IR arrays (y up): swap y and z, re-wind."""
    mesh = m.to_mesh()
    v = np.asarray(mesh.vert_properties, dtype=float)[:, :3][:, [0, 2, 1]]
    f = np.asarray(mesh.tri_verts, dtype=np.int64)[:, ::-1]
    return v, f


def _primitive_mesh(shape: ir.Shape) -> tuple[np.ndarray, np.ndarray] | None:
    import manifold3d as M
    seg = 48
    if isinstance(shape, ir.Sphere):
        return _manifold_arrays(M.Manifold.sphere(shape.radius, seg))
    if isinstance(shape, ir.Box):
        sx, sy, sz = shape.size
        return _manifold_arrays(M.Manifold.cube([sx, sz, sy], True))
    if isinstance(shape, ir.Cylinder):
        return _manifold_arrays(M.Manifold.cylinder(shape.height, shape.radius, shape.radius, seg))
    if isinstance(shape, ir.Cone):
        return _manifold_arrays(M.Manifold.cylinder(shape.height, shape.r1, shape.r2, seg))
    if isinstance(shape, ir.Torus):
        ring = M.CrossSection.circle(shape.minor, 24).translate([shape.major, 0.0])
        return _manifold_arrays(M.Manifold.revolve(ring, seg))
    if isinstance(shape, ir.Mesh):
        return np.asarray(shape.vertices, float), np.asarray(shape.faces, np.int64)
    return None


_PRIMITIVE_MESH = ("sphere", "box", "cylinder", "cone", "torus", "mesh")


def _shape_triangles(ctx: GenContext, shape: ir.Shape, m: np.ndarray, span: SourceSpan,
                     what: str = "surface_of()") -> tuple[np.ndarray, np.ndarray]:
    parts: list[tuple[np.ndarray, np.ndarray]] = []

    def walk(s: ir.Shape, xf: np.ndarray, depth: int) -> None:
        if depth > 32:
            raise EvalError(f"{what}: the shape is nested too deeply", span)
        if isinstance(s, ir.Group):
            for c in s.children:
                walk(c.shape, xf @ c.transform, depth + 1)
            return
        if isinstance(s, ir.Ref):
            d = ctx.ev.declarations[s.name]
            walk(d.shape, xf @ d.transform, depth + 1)
            return
        got = _primitive_mesh(s)
        if got is None:
            raise EvalError(f"{what} cannot be made from a {type(s).__name__}", span,
                            hint="use a primitive, a mesh, a terrain or a cloth")
        v, f = got
        v = v @ xf[:3, :3].T + xf[:3, 3]
        if np.linalg.det(xf[:3, :3]) < 0:
            f = f[:, ::-1]
        parts.append((v, f))

    walk(shape, m, 0)
    if not parts:
        raise EvalError(f"{what}: the shape has no surface", span)
    base = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    return (np.concatenate([v for v, _ in parts]),
            np.concatenate([f + b for (_, f), b in zip(parts, base)]))


def _keyframes(p: Props, key: str, colour: bool) -> K.Keyframes | None:
    """``color [r, g, b]`` | ``color [[r, g, b], …]`` (evenly over life) | ``color [[t, r, g, b],
    …]``; ``size s`` | ``size [s0, s1, …]`` | ``size [[t, s], …]``."""
    got = p.first(key)
    if got is None:
        return None
    v, it = got
    span = it.args[0].value.span
    a = np.asarray(v, dtype=float) if isinstance(v, (int, float, np.ndarray)) else None
    width = 3 if colour else 1
    if a is None or a.ndim > 2 or not np.all(np.isfinite(a)):
        want = "a colour or a list of colours" if colour else "a number or a list of numbers"
        raise EvalError(f"'{key}' takes {want}, got {describe(v)}", span)
    if a.ndim == 0 or (a.ndim == 1 and colour):
        a = a.reshape(1, -1)
    elif a.ndim == 1:
        a = a.reshape(-1, 1)
    if a.shape[1] == width:
        times = np.linspace(0.0, 1.0, len(a)) if len(a) > 1 else np.zeros(1)
        values = a
    elif a.shape[1] == width + 1:
        times, values = a[:, 0], a[:, 1:]
    else:
        raise EvalError(f"'{key}' rows must have {width} values (evenly spread over life) or "
                        f"{width + 1} (life fraction first), got {a.shape[1]}", span)
    if colour and (values.min() < 0 or values.max() > 1):
        raise EvalError("colour components must be between 0 and 1", span)
    if not colour and values.min() < 0:
        raise EvalError("'size' must be ≥ 0", span)
    try:
        return K.Keyframes(times, values if colour else values[:, 0])
    except ValueError as err:
        raise EvalError(f"'{key}': {err}", span) from None


def _kind(p: Props, label: str, root: int, gen: int, span: SourceSpan, child: bool) -> KindSpec:
    """The per-particle properties shared by emitters and sub-emitters."""
    inherit = p.num("inherit", 0.0)
    if not child and p.has("inherit"):
        raise EvalError("'inherit' belongs to a sub-emitter (spawn on death { inherit 0.5 })",
                        p.item("inherit").span)
    return KindSpec(
        label, root, gen, None, {}, None, 0.0, 0, _sampler(p, "velocity", "velocity", True),
        _sampler(p, "speed", "speed"), _sampler(p, "lifetime", "lifetime", positive=True),
        _sampler(p, "mass", "mass", positive=True), inherit, _keyframes(p, "size", False),
        _keyframes(p, "color", True), span)


def _spawn_args(p: Props, it: ast.Item) -> tuple[str, int | None]:
    """``spawn [on death|on hit] [N]``: the trigger and the count if written."""
    trigger, count = "death", None
    vals = [a.value for a in it.args]
    k = 0
    while k < len(vals):
        a = vals[k]
        if isinstance(a, ast.Bool) and a.value and k + 1 < len(vals) and \
                isinstance(vals[k + 1], ast.Name):
            word = vals[k + 1].dotted
            if word not in ("death", "hit"):
                raise EvalError(f"unknown spawn event '{word}'", vals[k + 1].span,
                                hint="spawn on death (any death) or spawn on hit (killed by a "
                                     "collider with kill on)")
            trigger = word
            k += 2
            continue
        n = as_float(p.value(a), a.span, "spawn count")
        if n != round(n) or n < 1:
            raise EvalError(f"the spawn count must be a whole number ≥ 1, got {n:g}", a.span)
        count = int(n)
        k += 1
    return trigger, count


def _read_children(ctx: GenContext, p: Props, parent: int, kinds: list[KindSpec],
                   items: list[ast.Item], depth: int) -> None:
    for it in items:
        if depth >= 8:
            raise EvalError("sub-emitters nest deeper than 8 generations", it.span)
        trigger, count = _spawn_args(p, it)
        body = Props(it.block, p.resolver, p.rng, it.span)
        if body.has("count"):
            if count is not None:
                raise EvalError("give the spawn count once: spawn on death 20 { … }",
                                body.item("count").span)
            count = body.int("count", lo=1)
        if count is None:
            raise EvalError("spawn needs a count: spawn on death 20 { … }", it.span)
        for bad in ("rate",):
            if body.has(bad):
                raise EvalError(f"a sub-emitter has no '{bad}': it fires once per dying "
                                "particle", body.item(bad).span)
        par = kinds[parent]
        k = _kind(body, f"{par.label} > spawn", par.root, par.generation + 1, it.span, True)
        k.count, k.trigger = count, trigger
        kinds.append(k)
        par.children.append(len(kinds) - 1)
        _read_children(ctx, body, len(kinds) - 1, kinds, body.items("spawn"), depth + 1)


def read_emitters(ctx: GenContext, p: Props, ents: list[Entry]) -> list[KindSpec]:
    """Every kind of particle of a system: the emitters, then their sub-emitters."""
    kinds: list[KindSpec] = []
    for ent in ents:
        if ent.key != "emitter":
            continue
        if not ent.args:
            raise EvalError("emitter needs a shape: emitter point([0, 0, 0]) { count 100 }",
                            ent.span)
        shape_v = style_value(p, ent.args[0], _SHAPES)
        shape, params, cone = _emitter_shape(ctx, shape_v, ent.args[0].span)
        body = Props(ent.block, p.resolver, p.rng, ent.span)
        k = _kind(body, f"emitter {shape}", sum(1 for x in kinds if x.generation == 0), 0,
                  ent.span, False)
        k.shape, k.params, k.cone = shape, params, cone
        k.rate = body.num("rate", 0.0, lo=0.0)
        k.count = body.int("count", 0, lo=0)
        if k.rate == 0 and k.count == 0:
            raise EvalError("this emitter emits nothing", ent.span,
                            hint="give it a rate (particles per second) or a count (a burst)")
        kinds.append(k)
    roots = list(range(len(kinds)))
    if not roots:
        raise EvalError(f"particles '{ctx.decl.name}' has no emitter", ctx.decl.name_span,
                        hint="add one: emitter point([0, 0, 0]) { count 100  velocity "
                             "sphere_dir() * 2 }")
    emitter_ents = [e for e in ents if e.key == "emitter"]
    for r, ent in zip(roots, emitter_ents):
        body = Props(ent.block, p.resolver, p.rng, ent.span)
        _read_children(ctx, body, r, kinds, body.items("spawn"), 1)
    top_spawn = [ast.Item(e.key, tuple(ast.Arg(a) for a in e.args), e.block, e.span)
                 for e in ents if e.key == "spawn"]
    for r in roots:                      # a spawn outside any emitter applies to all of them
        _read_children(ctx, p, r, kinds, top_spawn, 1)
    return kinds


# ---- forces and colliders ---------------------------------------------------------------------

_FORCE_PARAMS: dict[str, tuple[str, ...]] = {
    "gravity": ("acceleration",), "drag": ("k",), "wind": ("velocity", "k"),
    "turbulence": ("strength", "scale", "speed", "modes"),
    "vortex": ("center", "axis", "strength", "radius"),
    "attractor": ("point", "strength", "softening"), "nbody": ("G", "softening"),
    "spring": ("a", "b", "k", "rest", "damping"), "connect": ("radius", "k", "damping"),
    "repel": ("radius", "strength", "damping"),
}
MAX_CONNECT = 10_000_000        # springs one `force connect` may create


def _force_values(p: Props, ent: Entry) -> tuple[str, dict[str, Value], SourceSpan]:
    """The force's name and its arguments by parameter name (word form or call form)."""
    if not ent.args:
        raise EvalError("force needs a kind: force gravity [0, -9.81, 0]", ent.span)
    head = style_value(p, ent.args[0], _FORCE_PARAMS)
    span = ent.args[0].span
    if isinstance(head, Symbol):
        name, pos, kw = head.name, [p.value(a) for a in ent.args[1:]], {}
    elif isinstance(head, CallValue):
        if len(ent.args) > 1:
            raise EvalError(f"write the arguments of {head.name}(…) inside the parentheses",
                            ent.args[1].span)
        name, pos, kw = head.name, list(head.args), dict(head.kwargs)
    else:
        raise EvalError(f"force needs a kind such as gravity or drag, got {describe(head)}", span)
    if name not in _FORCE_PARAMS:
        raise EvalError(f"unknown force '{name}'", span,
                        hint=did_you_mean(name, list(_FORCE_PARAMS)) or
                        f"forces: {', '.join(_FORCE_PARAMS)}")
    for opt, (e, ospan) in ent.options.items():
        if opt not in _FORCE_PARAMS[name]:
            raise EvalError(f"force {name} has no '{opt}'", ospan,
                            hint=f"its parameters are: {', '.join(_FORCE_PARAMS[name])}")
        kw[opt] = p.value(e)
    return name, _bind_call(name, _FORCE_PARAMS[name], pos, list(kw.items()), span), span


def _num(b: dict[str, Value], key: str, span: SourceSpan, what: str,
         default: float | None = None) -> float:
    if key not in b:
        if default is None:
            raise EvalError(f"{what} needs '{key}'", span)
        return default
    return as_float(b[key], span, f"{what} {key}")


def _vec(b: dict[str, Value], key: str, span: SourceSpan, what: str,
         default: tuple[float, float, float] | None = None) -> tuple[float, float, float]:
    if key not in b:
        if default is None:
            raise EvalError(f"{what} needs '{key}'", span)
        return default
    v = as_vec(b[key], span, f"{what} {key}")
    return (float(v[0]), float(v[1]), float(v[2]))


def read_forces(p: Props, ents: list[Entry], rng: np.random.Generator) -> list[Any]:
    """Kernel force objects for the ``force`` entries of a particle system."""
    out: list[Any] = []
    for ent in ents:
        if ent.key != "force":
            continue
        name, b, span = _force_values(p, ent)
        what = f"force {name}"
        try:
            out.append(_make_force(name, b, span, what, rng))
        except ValueError as err:
            raise EvalError(f"{what}: {err}", span) from None
    return out


def _make_force(name: str, b: dict[str, Value], span: SourceSpan, what: str,
                rng: np.random.Generator) -> Any:
    if name == "gravity":
        return K.Gravity(_vec(b, "acceleration", span, what, (0.0, -9.81, 0.0)))
    if name == "drag":
        return K.Drag(_num(b, "k", span, what))
    if name == "wind":
        return K.Wind(_vec(b, "velocity", span, what), _num(b, "k", span, what, 1.0))
    if name == "turbulence":
        modes = _num(b, "modes", span, what, 16.0)
        if modes != round(modes):
            raise EvalError("turbulence modes must be a whole number", span)
        return K.turbulence(_num(b, "strength", span, what), _num(b, "scale", span, what, 1.0),
                            rng, modes=int(modes), speed=_num(b, "speed", span, what, 0.0))
    if name == "vortex":
        return K.Vortex(_vec(b, "center", span, what, (0.0, 0.0, 0.0)),
                        _vec(b, "axis", span, what, (0.0, 1.0, 0.0)),
                        _num(b, "strength", span, what), _num(b, "radius", span, what, 1.0))
    if name == "attractor":
        return K.Attractor(_vec(b, "point", span, what), _num(b, "strength", span, what),
                           _num(b, "softening", span, what, 0.01))
    if name == "nbody":
        return K.NBodyGravity(_num(b, "G", span, what, 1.0), _num(b, "softening", span, what, 0.0))
    damping = _num(b, "damping", span, what, 0.0)
    if name == "repel":
        return K.PairRepulsion(_num(b, "radius", span, what), _num(b, "strength", span, what),
                               damping)
    if name == "connect":
        return ConnectSprings(_num(b, "radius", span, what), _num(b, "k", span, what), damping,
                              span)
    return _id_springs(b, span, what, damping)


def _ids(v: Value, span: SourceSpan, what: str) -> np.ndarray:
    """Particle ids: one whole number ≥ 0 or a list of them."""
    arr = np.atleast_1d(np.asarray(v, dtype=float)) if isinstance(v, (int, float, np.ndarray)) \
        and not isinstance(v, bool) else None
    if arr is None or arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)) \
            or np.any(arr < 0) or np.any(arr > 2.0**53) or np.any(arr != np.round(arr)):
        raise EvalError(f"{what} must be a particle id (a whole number ≥ 0, ids count from 0 "
                        f"in birth order) or a list of them, got {describe(v)}", span)
    return arr.astype(np.int64)


def _id_springs(b: dict[str, Value], span: SourceSpan, what: str, damping: float) -> IdSprings:
    """``force spring a b k [rest]``: one spring, or one per element of equal-length lists."""
    for key in ("a", "b", "k"):
        if key not in b:
            raise EvalError(f"{what} needs '{key}': force spring(a: 0, b: 1, k: 20, rest: 0.5)",
                            span)
    a, bb = _ids(b["a"], span, f"{what} a"), _ids(b["b"], span, f"{what} b")
    if a.size != bb.size and 1 not in (a.size, bb.size):
        raise EvalError(f"{what}: a has {a.size} ids and b has {bb.size}; give lists of the "
                        "same length (or one id on either side)", span)
    a, bb = np.broadcast_arrays(a, bb)
    if np.any(a == bb):
        raise EvalError(f"{what}: a spring joins two different particles (id "
                        f"{int(a[a == bb][0])} is on both ends)", span)
    rest = _num(b, "rest", span, what, math.nan)
    if not math.isnan(rest) and rest < 0:
        raise EvalError(f"{what} rest must be ≥ 0, got {rest:g}", span)
    k = _num(b, "k", span, what)
    if k < 0 or damping < 0:
        raise EvalError(f"{what}: k and damping must be ≥ 0", span)
    n = a.size
    return IdSprings(np.stack([a, bb], axis=1), np.full(n, k), np.full(n, rest),
                     np.full(n, damping), span)


@dataclass
class IdSprings:
    """Hooke springs between particles named by id (ids count from 0 in birth order).

    A spring acts while both of its particles are alive.  A rest length of NaN is taken from
    the particles' distance at the first step both are alive."""

    pairs: np.ndarray          # (S, 2) ids
    k: np.ndarray
    rest: np.ndarray
    damping: np.ndarray
    span: SourceSpan | None = None

    def fresh(self) -> IdSprings:
        """A copy with the rest lengths still to be measured unset again (for a re-run)."""
        return dataclasses.replace(self, rest=self.rest.copy())

    def largest_id(self) -> int:
        return int(self.pairs.max()) if self.pairs.size else -1

    def bind(self, ids: np.ndarray, x: np.ndarray) -> K.Springs:
        """The kernel springs between the alive particles (``ids`` sorted, rows of ``x``)."""
        if ids.size == 0 or self.pairs.size == 0:
            return K.Springs(np.zeros((0, 2), np.int64), np.zeros(0), np.zeros(0), np.zeros(0))
        pos = np.searchsorted(ids, self.pairs).clip(0, ids.size - 1)
        alive = np.all(ids[pos] == self.pairs, axis=1)
        unset = alive & np.isnan(self.rest)
        if np.any(unset):
            d = x[pos[unset, 1]] - x[pos[unset, 0]]
            self.rest[unset] = np.sqrt(np.einsum("ij,ij->i", d, d))
        return K.Springs(pos[alive], self.k[alive], self.rest[alive], self.damping[alive])


@dataclass
class ConnectSprings:
    """``force connect(radius, k, damping)``: a spring between every two particles closer than
    ``radius`` at the first step (a soft body or a net), each at its length then."""

    radius: float
    k: float
    damping: float
    span: SourceSpan | None = None
    springs: IdSprings | None = None

    def __post_init__(self) -> None:
        if self.radius <= 0 or self.k < 0 or self.damping < 0:
            raise EvalError("force connect: radius must be > 0, k and damping ≥ 0", self.span)

    def fresh(self) -> ConnectSprings:
        return dataclasses.replace(self, springs=None)

    def largest_id(self) -> int:
        return -1

    def bind(self, ids: np.ndarray, x: np.ndarray) -> K.Springs:
        if self.springs is None:
            try:
                rows = K.neighbour_pairs(x, self.radius, max_pairs=MAX_CONNECT)
            except ValueError as err:
                raise EvalError(f"force connect: {err}", self.span,
                                hint="use a smaller radius") from None
            n = rows.shape[0]
            d = x[rows[:, 1]] - x[rows[:, 0]]
            self.springs = IdSprings(ids[rows], np.full(n, self.k),
                                     np.sqrt(np.einsum("ij,ij->i", d, d)),
                                     np.full(n, self.damping), self.span)
        return self.springs.bind(ids, x)


BOUND_FORCES = (IdSprings, ConnectSprings)


@dataclass
class Colliders:
    """The static colliders and the particle–particle collision of a system."""

    static: list[Any]
    self_radius: float | None = None
    self_restitution: float = 1.0


def _collide_shape(p: Props, ent: Entry) -> tuple[str, dict[str, Value], SourceSpan]:
    if not ent.args:
        raise EvalError("collide needs a shape: collide plane([0, 1, 0], 0)", ent.span)
    v = style_value(p, ent.args[0], ("plane", "sphere", "self"))
    span = ent.args[0].span
    if isinstance(v, (DeclRef, DeclInstance)):
        return "terrain", {"object": v}, span
    if isinstance(v, Symbol):
        v = CallValue(v.name, (), {}, span)
    params = {"plane": ("normal", "offset"), "sphere": ("center", "radius", "inside"),
              "self": ()}
    if not isinstance(v, CallValue) or v.name not in params:
        shown = v.name if isinstance(v, CallValue) else describe(v)
        raise EvalError(f"cannot collide with {shown}", span,
                        hint="colliders: plane(normal, offset), sphere(center, radius), self, "
                             "or a terrain's name")
    return v.name, _bind_call(v.name, params[v.name], list(v.args), list(v.kwargs.items()),
                              span), span


def _terrain_collider(ctx: GenContext, v: Value, span: SourceSpan, restitution: float,
                      friction: float, kill: bool) -> HeightfieldCollider:
    """``collide hills``: the heightfield of a terrain declaration, in its own frame."""
    if isinstance(v, DeclRef):
        v = v.call_value([], {}, span)
    name = ctx.ev.build(v, span)
    sampler = ctx.ev.built[name].extra.get("sampler")
    if not isinstance(sampler, TerrainSampler):
        raise EvalError(f"cannot collide with '{name}': only terrains (and planes, spheres and "
                        "the particles themselves) are colliders", span)
    return HeightfieldCollider.from_sampler(sampler, restitution=restitution, friction=friction,
                                            kill=kill)


def read_colliders(ctx: GenContext, p: Props, ents: list[Entry], default_radius: float
                   ) -> Colliders:
    out = Colliders([])
    for ent in ents:
        if ent.key != "collide":
            continue
        name, b, span = _collide_shape(p, ent)
        body = Props(ent.block, p.resolver, p.rng, ent.span)
        e = body.num("restitution", 1.0, lo=0.0, hi=1.0)
        fr = body.num("friction", 0.0, lo=0.0)
        kill = body.boolean("kill", False)
        if name == "self":
            if body.has("friction") or body.has("kill"):
                it = body.item("friction") or body.item("kill")
                raise EvalError("collide self takes restitution and radius only", it.span)
            out.self_radius = body.num("radius", default_radius, lo=0.0, lo_open=True)
            out.self_restitution = e
            continue
        if body.has("radius"):
            raise EvalError("'radius' belongs to collide self (the particles' radius)",
                            body.item("radius").span)
        try:
            if name == "terrain":
                out.static.append(_terrain_collider(ctx, b["object"], span, e, fr, kill))
            elif name == "plane":
                out.static.append(K.PlaneCollider(_vec(b, "normal", span, "plane",
                                                       (0.0, 1.0, 0.0)),
                                                  _num(b, "offset", span, "plane", 0.0), e, fr,
                                                  kill))
            else:
                out.static.append(K.SphereCollider(
                    _vec(b, "center", span, "sphere"), _num(b, "radius", span, "sphere"),
                    bool(b.get("inside", False)), e, fr, kill))
        except ValueError as err:
            raise EvalError(f"collide {name}: {err}", span) from None
    return out


# ---- the simulation ---------------------------------------------------------------------------


class _Pool:
    """Structure of arrays of the live particles."""

    FIELDS = ("x", "v", "m", "age", "steps", "life", "ids", "kind", "bx", "bt")

    def __init__(self) -> None:
        self.x = np.zeros((0, 3))
        self.v = np.zeros((0, 3))
        self.m = np.zeros(0)
        self.age = np.zeros(0)
        self.steps = np.zeros(0, dtype=np.int64)   # steps lived: age = steps · h, exactly
        self.life = np.zeros(0)
        self.ids = np.zeros(0, dtype=np.int64)
        self.kind = np.zeros(0, dtype=np.int64)
        self.bx = np.zeros((0, 3))          # birth position and time, for trails
        self.bt = np.zeros(0)
        self.next_id = 0

    def add(self, x: np.ndarray, v: np.ndarray, m: np.ndarray, life: np.ndarray, kind: int,
            t: float) -> None:
        n = x.shape[0]
        if n == 0:
            return
        new = {"x": x, "v": v, "m": m, "age": np.zeros(n), "steps": np.zeros(n, np.int64),
               "life": life,
               "ids": np.arange(self.next_id, self.next_id + n, dtype=np.int64),
               "kind": np.full(n, kind, dtype=np.int64), "bx": x.copy(), "bt": np.full(n, t)}
        for name in self.FIELDS:
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))
        self.next_id += n

    def keep(self, mask: np.ndarray) -> None:
        for name in self.FIELDS:
            setattr(self, name, getattr(self, name)[mask])


@dataclass
class SimSpec:
    """A particle system with resolved numbers and compiled per-particle expressions."""

    name: str
    kinds: list[KindSpec]
    forces: list[Any]
    colliders: Colliders
    integrator: K.Integrator
    steps: int
    h: float
    pins: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # ids
    trail_stride: int = 0                   # record every k-th step for trails (0: no trails)
    trail_samples: int = 0
    span: SourceSpan | None = None


@dataclass
class SimResult:
    """The particles alive at the end (arrays share the first axis N)."""

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    age: np.ndarray
    life: np.ndarray
    ids: np.ndarray
    kind: np.ndarray
    trail: np.ndarray | None               # (rows, N, 3), oldest first, NaN where not alive
    trail_age: np.ndarray | None           # (rows, N) the particle's age at each row
    born: int
    died: int
    steps: int
    time: float


def _predict(spec: SimSpec, counts: list[np.ndarray]) -> float:
    """Upper bound on the particles ever created (bursts, drawn rates, every sub-emission)."""
    made = [0.0] * len(spec.kinds)
    for k, ks in enumerate(spec.kinds):
        if ks.generation == 0:
            made[k] = float(ks.count) + float(counts[k].sum())
    for k, ks in enumerate(spec.kinds):          # children come after their parents
        for c in ks.children:
            made[c] += made[k] * spec.kinds[c].count
    return sum(made)


class Simulation:
    """Runs a :class:`SimSpec`: spawn, integrate, collide, age, fire sub-emitters, compact."""

    def __init__(self, spec: SimSpec, rng: np.random.Generator, max_particles: int) -> None:
        self.spec = spec
        self.rng_counts, self.rng = rng.spawn(2)
        self.counts = [K.spawn_counts(ks.rate, spec.h, spec.steps, self.rng_counts)
                       if ks.generation == 0 and ks.rate > 0 else np.zeros(0, dtype=np.int64)
                       for ks in spec.kinds]
        predicted = _predict(spec, self.counts)
        if predicted > max_particles:
            raise LimitExceeded(f"particles '{spec.name}' would create up to {predicted:,.0f} "
                                f"particles, more than the limit of {max_particles:,}",
                                spec.span, hint="lower the rates, counts or duration, or raise "
                                                "the limit with --max-particles N")
        self.forces = [f.fresh() if isinstance(f, BOUND_FORCES) else f for f in spec.forces]
        if spec.pins.size and spec.pins[-1] >= predicted:
            raise EvalError(f"pin: particle {int(spec.pins[-1])} is never born (this system "
                            f"makes at most {predicted:,.0f} particles)", spec.span)
        for f in self.forces:
            if isinstance(f, IdSprings) and f.largest_id() >= predicted:
                raise EvalError(f"force spring: particle {f.largest_id()} is never born (this "
                                f"system makes at most {predicted:,.0f} particles; ids count "
                                "from 0 in birth order)", f.span)
        self.pool = _Pool()
        self.work = K.Workspace()
        self.history: deque[tuple[float, np.ndarray, np.ndarray]] = deque(
            maxlen=max(spec.trail_samples, 1))
        self.died = 0

    def run(self, stop: int | None = None, label: str = "") -> SimResult:
        spec = self.spec
        steps = spec.steps if stop is None else min(stop, spec.steps)
        with progress.Progress(f"simulate {label or spec.name}", max(steps, 1)) as bar:
            for step in range(steps):
                t = step * spec.h
                for k, ks in enumerate(spec.kinds):
                    if ks.generation:
                        continue
                    n = (int(self.counts[k][step]) if self.counts[k].size else 0) + \
                        (ks.count if step == 0 else 0)
                    if n:
                        self._spawn_primary(k, n, t)
                self._advance(t)
                if spec.trail_stride and (steps - 1 - step) % spec.trail_stride == 0:
                    self.history.append((t + spec.h, self.pool.ids.copy(), self.pool.x.copy()))
                bar.update(step + 1)
        return self._result(steps)

    def _spawn_primary(self, k: int, n: int, t: float) -> None:
        ks = self.spec.kinds[k]
        axis, angle = ks.cone if ks.cone is not None else (None, 0.0)
        try:
            pos, dirs = K.emit(ks.shape or "point", n, self.rng, speed=1.0, cone_axis=axis,
                               cone_angle_deg=angle, **ks.params)
        except ValueError as err:
            raise EvalError(f"{ks.label}: {err}", ks.span) from None
        self._add(k, pos, dirs, np.zeros((n, 3)), t)

    def _add(self, k: int, pos: np.ndarray, dirs: np.ndarray, vel: np.ndarray, t: float) -> None:
        ks, n, rng = self.spec.kinds[k], pos.shape[0], self.rng
        if ks.velocity is not None:
            vel = vel + ks.velocity(n, rng)
        if ks.speed is not None:
            vel = vel + ks.speed(n, rng)[:, None] * dirs
        default_life = 1.0 if ks.generation else math.inf
        life = ks.lifetime(n, rng) if ks.lifetime is not None else np.full(n, default_life)
        mass = ks.mass(n, rng) if ks.mass is not None else np.ones(n)
        self.pool.add(pos, np.ascontiguousarray(vel), np.array(mass), np.array(life), k, t)

    def _integrate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                            np.ndarray | None]:
        """One step of the live particles: new positions and velocities, who hit a kill
        collider, and which are pinned (None: none)."""
        pool, spec = self.pool, self.spec
        forces = [f.bind(pool.ids, pool.x) if isinstance(f, BOUND_FORCES) else f
                  for f in self.forces]
        held = np.isin(pool.ids, spec.pins, assume_unique=True) if spec.pins.size else None
        if held is not None:
            pool.v[held] = 0.0                   # a pinned particle is at rest from its birth
        fieldf = K.ForceField(forces, pool.m, held)
        x1, v1 = K.advance(spec.integrator, fieldf, t, pool.x, pool.v, spec.h, work=self.work)
        x1, v1 = x1.copy(), v1.copy()
        killed = K.resolve_collisions(spec.colliders.static, pool.x, pool.v, x1, v1, spec.h)
        if spec.colliders.self_radius is not None:
            r = spec.colliders.self_radius
            v1 = K.collide_particles(x1, v1, pool.m, r, spec.colliders.self_restitution,
                                     pairs=K.neighbour_pairs(x1, 2.0 * r), fixed=held)
        return x1, v1, killed, held

    def _advance(self, t: float) -> None:
        pool, spec = self.pool, self.spec
        if pool.x.shape[0] == 0:
            return
        try:
            with np.errstate(over="ignore", invalid="ignore"):   # divergence is checked below
                x1, v1, killed, held = self._integrate(t)
        except ValueError as err:
            raise EvalError(f"particles '{spec.name}' at t = {t:.4g} s: {err}", spec.span) from None
        if not (np.all(np.isfinite(x1)) and np.all(np.isfinite(v1))):
            raise EvalError(f"particles '{spec.name}': the simulation diverged at t = {t:.4g} s",
                            spec.span, hint="use a smaller dt or another integrator (rk4, "
                                            "implicit)")
        if held is not None:               # exact already; collisions must not move them
            x1[held], v1[held] = pool.x[held], 0.0
        pool.x, pool.v = x1, v1
        pool.steps = pool.steps + 1
        pool.age = pool.steps * spec.h
        dying = killed | (pool.age >= pool.life * (1.0 - 1e-12))
        if np.any(dying):
            self._spawn_children(dying, killed, t + spec.h)
            alive = np.ones(pool.x.shape[0], dtype=bool)
            alive[: dying.size] = ~dying
            self.died += int(np.count_nonzero(dying))
            pool.keep(alive)

    def _spawn_children(self, dying: np.ndarray, killed: np.ndarray, t: float) -> None:
        pool = self.pool
        kind_now = pool.kind[: dying.size].copy()
        x_now, v_now = pool.x[: dying.size].copy(), pool.v[: dying.size].copy()
        for k, ks in enumerate(self.spec.kinds):
            for c in ks.children:
                cs = self.spec.kinds[c]
                fire = dying & (kind_now == k)
                if cs.trigger == "hit":
                    fire &= killed
                src = np.repeat(np.flatnonzero(fire), cs.count)
                if src.size == 0:
                    continue
                dirs = K.sample_sphere_directions(src.size, self.rng)
                self._add(c, x_now[src], dirs, cs.inherit * v_now[src], t)

    def _result(self, steps: int) -> SimResult:
        pool, spec = self.pool, self.spec
        trail = trail_age = None
        if spec.trail_stride:
            trail, trail_age = self._trails(steps * spec.h)
        return SimResult(pool.x, pool.v, pool.m, pool.age, pool.life, pool.ids, pool.kind, trail,
                         trail_age, pool.next_id, self.died, steps, steps * spec.h)

    def _trails(self, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions ``(rows, N, 3)`` at the recorded steps plus each particle's birth point
        (placed just before its first recorded position), oldest first."""
        pool = self.pool
        n = pool.ids.size
        rows = len(self.history) + 1
        trail = np.full((rows, n, 3), np.nan)
        times = np.empty(rows)
        times[0] = -math.inf
        for s, (t, hid, hx) in enumerate(self.history, start=1):
            times[s] = t
            if hid.size == 0 or n == 0:
                continue
            pos = np.searchsorted(hid, pool.ids).clip(0, hid.size - 1)
            found = hid[pos] == pool.ids
            trail[s, found] = hx[pos[found]]
        if n:
            valid = np.isfinite(trail[:, :, 0])
            first = np.argmax(valid, axis=0)
            window = times[1] - self.spec.trail_stride * self.spec.h if rows > 1 else -math.inf
            put = (first > 0) & (pool.bt >= np.where(first > 1, times[np.maximum(first - 1, 0)],
                                                      window))
            cols = np.flatnonzero(put)
            trail[first[cols] - 1, cols] = pool.bx[cols]
            times_of = np.where(np.isfinite(times), times, 0.0)[:, None]
            trail_age = pool.age[None, :] - (t_end - times_of)
            trail_age[first[cols] - 1, cols] = 0.0
        else:
            trail_age = np.zeros((rows, 0))
        return trail, np.maximum(trail_age, 0.0)


# ---- appearance -------------------------------------------------------------------------------


@dataclass
class ColourBy:
    """What a particle's colour and size keyframes are indexed by."""

    mode: str = "age"                        # age (life fraction) | speed | height
    lo: float | None = None
    hi: float | None = None


def _life_param(res: SimResult, by: ColourBy) -> np.ndarray:
    if by.mode == "age":
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(np.isfinite(res.life), res.age / res.life, 0.0)
    q = np.linalg.norm(res.v, axis=1) if by.mode == "speed" else res.x[:, 1]
    return _normalise(q, by)


def _normalise(q: np.ndarray, by: ColourBy) -> np.ndarray:
    if q.size == 0:
        return q
    lo = float(q.min()) if by.lo is None else by.lo
    hi = float(q.max()) if by.hi is None else by.hi
    return np.clip((q - lo) / (hi - lo), 0.0, 1.0) if hi > lo else np.zeros_like(q)


def appearance(kinds: list[KindSpec], res: SimResult, by: ColourBy
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """Sizes ``(N,)`` and colours ``(N, 3)`` (None when no kind has colours) at the end."""
    n = res.x.shape[0]
    sizes = np.ones(n)
    has_colour = any(k.colour is not None for k in kinds)
    colours = np.ones((n, 3)) if has_colour else None
    t_size = _life_param(res, ColourBy("age"))
    t_col = _life_param(res, by)
    for k, ks in enumerate(kinds):
        sel = np.flatnonzero(res.kind == k)
        if sel.size == 0:
            continue
        if ks.size is not None:
            sizes[sel] = ks.size.at(t_size[sel])
        if ks.colour is not None and colours is not None:
            colours[sel] = ks.colour.at(t_col[sel]).reshape(sel.size, 3)
    return sizes, colours


# ---- rendering --------------------------------------------------------------------------------

_RENDER: dict[str, tuple[str, ...]] = {
    "spheres": ("radius",), "trails": ("length", "radius", "tail", "segments"),
    "blobs": ("radius", "threshold", "resolution"),
    "fire": ("resolution", "radius", "intensity", "layers"),
    "smoke": ("resolution", "radius", "density", "layers"),
}


@dataclass
class RenderSpec:
    kind: str
    params: dict[str, float]
    span: SourceSpan


_RENDER_DEFAULTS: dict[str, dict[str, float]] = {
    "spheres": {"radius": 0.02},
    "trails": {"length": 0.1, "radius": 0.01, "tail": 0.0, "segments": 12},
    "blobs": {"radius": 0.05, "threshold": math.exp(-2.0), "resolution": 48},
    "fire": {"resolution": 40, "radius": 0.05, "intensity": 20.0, "layers": 3},
    "smoke": {"resolution": 40, "radius": 0.08, "density": 4.0, "layers": 1},
}


def read_render(p: Props, ents: list[Entry]) -> list[RenderSpec]:
    out = []
    for ent in ents:
        if ent.key != "render":
            continue
        if len(ent.args) != 1:
            raise EvalError("render takes one style: render spheres(radius: 0.02)", ent.span)
        v = style_value(p, ent.args[0], _RENDER)
        span = ent.args[0].span
        if isinstance(v, Symbol):
            v = CallValue(v.name, (), {}, span)
        if not isinstance(v, CallValue) or v.name not in _RENDER:
            shown = v.name if isinstance(v, CallValue) else describe(v)
            raise EvalError(f"unknown particle rendering '{shown}'", span,
                            hint=(did_you_mean(v.name, list(_RENDER)) if isinstance(v, CallValue)
                                  else None) or f"use one of: {', '.join(_RENDER)}")
        b = _bind_call(v.name, _RENDER[v.name], list(v.args), list(v.kwargs.items()), span)
        params = dict(_RENDER_DEFAULTS[v.name])
        for k, val in b.items():
            params[k] = as_float(val, span, f"{v.name} {k}")
        _check_render(v.name, params, span)
        out.append(RenderSpec(v.name, params, span))
    return out or [RenderSpec("spheres", dict(_RENDER_DEFAULTS["spheres"]), ents[0].span
                              if ents else SourceSpan("<none>", 0, 0, 0, 0))]


def _check_render(kind: str, params: dict[str, float], span: SourceSpan) -> None:
    positive = {"radius", "length", "resolution", "segments", "layers", "intensity", "density"}
    for k, v in params.items():
        if k in positive and not v > 0:
            raise EvalError(f"{kind}() {k} must be > 0, got {v:g}", span)
        if k == "tail" and v < 0:
            raise EvalError(f"{kind}() tail radius must be ≥ 0, got {v:g}", span)
    for k in ("resolution", "segments", "layers"):
        if k in params and params[k] != round(params[k]):
            raise EvalError(f"{kind}() {k} must be a whole number", span)
    if params.get("resolution", 2) > MAX_GRID or params.get("resolution", 2) < 2:
        raise LimitExceeded(f"{kind}() resolution must be in 2..{MAX_GRID}", span)
    if params.get("segments", 1) > 1000 or params.get("layers", 1) > 16:
        raise EvalError(f"{kind}(): at most 1000 segments and 16 layers", span)


def _material_variants(ctx: GenContext, base: str, colours: np.ndarray
                       ) -> tuple[np.ndarray, tuple[str | None, ...]]:
    """One material per distinct (quantised) colour, each a copy of ``base`` in that colour."""
    if colours.shape[0] == 0:
        return np.zeros(0, dtype=np.int32), (None,)
    for levels in (16, 8, 4):
        q = np.round(colours * levels) / levels
        uniq, inv = np.unique(q, axis=0, return_inverse=True)
        if len(uniq) <= 64:
            break
    mat = ctx.ev.materials[base]
    names = []
    for c in uniq:
        name = f"{base}.rgb{int(round(c[0] * 255)):02x}{int(round(c[1] * 255)):02x}" \
               f"{int(round(c[2] * 255)):02x}"
        ctx.ev.materials.setdefault(name, dataclasses.replace(
            mat, name=name, color=(float(c[0]), float(c[1]), float(c[2]))))
        names.append(name)
    return inv.reshape(-1).astype(np.int32), tuple(names)


def render_spheres(r: RenderSpec, sizes: np.ndarray, colours: np.ndarray | None,
                   res: SimResult) -> list[ir.Placed]:
    radii = r.params["radius"] * sizes
    keep = radii > 0
    if not np.any(keep):
        return []
    cols = None if colours is None else colours[keep]
    return [ir.Placed(ir.SphereBatch(res.x[keep], radii[keep],
                                     np.zeros(int(keep.sum()), dtype=np.int32), (None,), cols))]


def trail_segments(res: SimResult, head: float, tail: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                              np.ndarray]:
    """Cones along the trails: starts, ends ``(S, 3)``, radii ``(S,)`` at each end, the
    particle ``(S,)`` and the age ``(S,)`` at each segment's newer end."""
    tr, ages = res.trail, res.trail_age
    assert tr is not None and ages is not None
    valid = np.isfinite(tr[:, :, 0])
    seg = valid[:-1] & valid[1:]
    s, j = np.nonzero(seg)
    rows = tr.shape[0]
    first = np.argmax(valid, axis=0)
    span = np.maximum(rows - 1 - first, 1).astype(float)
    u0 = (s - first[j]) / span[j]            # 0 at the oldest point, 1 at the head
    u1 = (s + 1 - first[j]) / span[j]
    return (tr[s, j], tr[s + 1, j], tail + (head - tail) * u0, tail + (head - tail) * u1, j,
            ages[s + 1, j])


def render_trails(ctx: GenContext, r: RenderSpec, kinds: list[KindSpec], res: SimResult,
                  by: ColourBy, material: str) -> list[ir.Placed]:
    if res.trail is None or res.x.shape[0] == 0:
        return []
    a, b, r0, r1, j, age = trail_segments(res, r.params["radius"], r.params["tail"])
    if a.shape[0] == 0:
        return []
    colours = None
    if any(k.colour is not None for k in kinds):
        colours = np.ones((a.shape[0], 3))
        with np.errstate(invalid="ignore", divide="ignore"):
            life = np.where(np.isfinite(res.life[j]), age / res.life[j], 0.0)
        if by.mode == "height":
            life = _normalise(0.5 * (a[:, 1] + b[:, 1]), by)
        elif by.mode == "speed":
            life = _normalise(np.linalg.norm(res.v, axis=1), by)[j]
        for k, ks in enumerate(kinds):
            sel = np.flatnonzero(res.kind[j] == k)
            if ks.colour is not None and sel.size:
                colours[sel] = ks.colour.at(life[sel]).reshape(sel.size, 3)
    if colours is None:
        idx, mats = np.zeros(a.shape[0], dtype=np.int32), (None,)
    else:
        idx, mats = _material_variants(ctx, material, colours)
    return [ir.Placed(ir.ConeBatch(a, b, r0, r1, idx, mats, joints=True))]


def _grid_frame(points: np.ndarray, pad: float, resolution: int, trim: float = 0.0
                ) -> tuple[np.ndarray, float, tuple[int, int, int]]:
    """Lower corner, cell size and dims of a grid covering ``points`` padded by ``pad``
    (ignoring the outermost ``trim`` fraction of the points on each side of each axis)."""
    if trim > 0 and points.shape[0] > 100:
        lo = np.percentile(points, 100 * trim, axis=0) - pad
        hi = np.percentile(points, 100 * (1 - trim), axis=0) + pad
    else:
        lo = points.min(axis=0) - pad
        hi = points.max(axis=0) + pad
    cell = float((hi - lo).max()) / (resolution - 1)
    dims = tuple(int(d) for d in np.maximum(np.ceil((hi - lo) / cell).astype(int) + 1, 2))
    return lo, cell, dims  # type: ignore[return-value]


def splat(points: np.ndarray, weights: np.ndarray, lo: np.ndarray, cell: float,
          dims: tuple[int, int, int], sigma: float) -> np.ndarray:
    """Gaussian-splatted density ``(nx, ny, nz)`` of weighted points (sum of kernels of
    standard deviation ``sigma``, integrating to each point's weight); points outside the grid
    are left out."""
    idx = np.rint((points - lo) / cell).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array(dims)), axis=1)
    idx, weights = idx[inside], weights[inside]
    flat = np.ravel_multi_index((idx[:, 0], idx[:, 1], idx[:, 2]), dims)
    grid = np.bincount(flat, weights=weights, minlength=int(np.prod(dims))).reshape(dims)
    grid = ndimage.gaussian_filter(grid, sigma=max(sigma / cell, 0.3), mode="constant")
    return grid / cell ** 3


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", name).strip("_") or "particles"


def render_media(ctx: GenContext, r: RenderSpec, kinds: list[KindSpec], res: SimResult,
                 sizes: np.ndarray, by: ColourBy) -> list[ir.Placed]:
    """Fire (emitting media) or smoke (scattering and absorbing media) splatted from the
    particles, one medium per band of life so colours can change along the flame."""
    from procc.backends.pov import df3_bytes
    n = res.x.shape[0]
    if n == 0:
        return []
    layers = int(r.params["layers"])
    t = _life_param(res, by)
    band = np.minimum((t * layers).astype(int), layers - 1)
    base_sigma = r.params["radius"]
    sig_max = base_sigma * max(float(sizes.max()), 1e-3)
    # a medium is ray-marched through its whole box: keep the box tight (outliers dropped)
    lo, cell, dims = _grid_frame(res.x, 2.5 * sig_max, int(r.params["resolution"]), trim=0.005)
    grids, colours = [], []
    for b in range(layers):
        sel = band == b
        if not np.any(sel):
            continue
        sigma = base_sigma * max(float(np.mean(sizes[sel])), 1e-3)
        grids.append(splat(res.x[sel], np.ones(int(sel.sum())), lo, cell, dims, sigma))
        centre = (b + 0.5) / layers
        colours.append(_band_colour(kinds, res, sel, centre))
    total = np.sum(grids, axis=0)
    if float(total.max()) <= 0:
        return []
    # Particle counts pile up where particles are slow (at the emitter): a saturating map,
    # 1 - exp(-g / g95), keeps the thin parts of a flame or plume visible in 8 bits.
    scale = float(np.percentile(total[total > 1e-3 * total.max()], 95))
    size = tuple(float(c) for c in (np.array(dims) - 1) * cell)
    centre_pt = lo + 0.5 * np.array(size)
    out = []
    base = _safe_name(ctx.name)
    for k, (g, c) in enumerate(zip(grids, colours)):
        asset = f"{base}_{r.kind}{k}.df3"
        n_try = 2
        while asset in ctx.ev.assets:
            asset = f"{base}_{r.kind}{k}_{n_try}.df3"
            n_try += 1
        dens = (1.0 - np.exp(-total / scale)) * g / np.maximum(total, 1e-300)
        # drop the faint Gaussian tails: over a long ray they add up to a visible haze that
        # ends at the box
        dens = np.clip((dens - 0.03) / 0.97, 0.0, 1.0)
        # POV-Ray loses the media of containers whose surfaces coincide: nest the layers'
        # boxes by padding layer k with k empty cells on every side
        dens = np.pad(dens, k)
        size_k = tuple(float(c) + 2 * k * cell for c in size)
        ctx.ev.assets[asset] = df3_bytes(dens)
        if r.kind == "fire":
            medium = ir.Medium(size_k, dens, scattering=(0.0, 0.0, 0.0),
                               emission=tuple(float(x) * r.params["intensity"] for x in c),
                               asset=asset)
        else:
            d = r.params["density"]
            medium = ir.Medium(size_k, dens, scattering=tuple(float(x) * d for x in c),
                               absorption=tuple(float(1.0 - x) * d * 0.5 + 0.1 * d for x in c),
                               asset=asset)
        out.append(ir.Placed(medium, ir.translate(centre_pt)))
    return out


def _band_colour(kinds: list[KindSpec], res: SimResult, sel: np.ndarray, centre: float
                 ) -> np.ndarray:
    ks_ids = np.unique(res.kind[sel])
    cols = [kinds[int(k)].colour.at(np.array([centre])).reshape(3)  # type: ignore[union-attr]
            for k in ks_ids if kinds[int(k)].colour is not None]
    if not cols:
        return np.array([0.8, 0.8, 0.8])
    return np.mean(cols, axis=0)


# Marching tetrahedra: each grid cube is cut into six tetrahedra along its main diagonal; a
# tetrahedron crossed by the isosurface holds one triangle (one corner on the other side) or
# two (two and two).  _TET_CASES[case] lists triangles as three edges, each a corner pair.
_CUBE = np.array([(dx, dy, dz) for dz in (0, 1) for dy in (0, 1) for dx in (0, 1)])
_TETS = np.array([[0, (1 << p[0]), (1 << p[0]) | (1 << p[1]), 7]
                  for p in itertools.permutations(range(3))])


def _tet_cases() -> np.ndarray:
    table = np.full((16, 2, 3, 2), -1, dtype=np.int64)
    for case in range(1, 15):
        inside = [c for c in range(4) if case >> c & 1]
        outside = [c for c in range(4) if not case >> c & 1]
        if len(inside) in (1, 3):
            o, rest = (inside[0], outside) if len(inside) == 1 else (outside[0], inside)
            table[case, 0] = [(o, rest[0]), (o, rest[1]), (o, rest[2])]
        else:
            (a, b), (c, d) = inside, outside
            table[case, 0] = [(a, c), (a, d), (b, d)]
            table[case, 1] = [(a, c), (b, d), (b, c)]
    return table


_TET_CASES = _tet_cases()


def isosurface(f: np.ndarray, level: float, lo: np.ndarray, cell: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles where the grid field ``f`` ``(nx, ny, nz)`` crosses ``level``.

    Returns
    -------
    vertices ``(3T, 3)``, faces ``(T, 3)`` wound so that ``cross(v1 - v0, v2 - v0)`` points to
    lower values of ``f`` (outward for a density), and unit normals ``(3T, 3)`` from the
    field's gradient.
    """
    nx, ny, nz = f.shape
    gx, gy, gz = np.gradient(f, cell)
    grad = np.stack([gx, gy, gz], axis=-1)
    ci = np.stack(np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), np.arange(nz - 1),
                              indexing="ij"), axis=-1).reshape(-1, 3)
    corner = ci[:, None, :] + _CUBE[None]                       # (cubes, 8, 3)
    inside_c = f[corner[..., 0], corner[..., 1], corner[..., 2]] > level
    some = inside_c.any(axis=1) & ~inside_c.all(axis=1)
    corner = corner[some]
    tet = corner[:, _TETS].reshape(-1, 4, 3)                    # (tets, 4, 3)
    val = f[tet[..., 0], tet[..., 1], tet[..., 2]]
    case = ((val > level) * (1 << np.arange(4))).sum(axis=1)
    keep = (case > 0) & (case < 15)
    tet, val, case = tet[keep], val[keep], case[keep]
    tris = _TET_CASES[case]                                     # (tets, 2, 3, 2)
    used = tris[:, :, 0, 0] >= 0
    t_idx, slot = np.nonzero(used)
    edges = tris[t_idx, slot]                                   # (T, 3, 2)
    ta, tb = edges[..., 0], edges[..., 1]
    pa = tet[t_idx[:, None], ta]                                # (T, 3, 3) grid coords
    pb = tet[t_idx[:, None], tb]
    fa, fb = val[t_idx[:, None], ta], val[t_idx[:, None], tb]
    w = np.clip((level - fa) / np.where(fb != fa, fb - fa, 1.0), 0.0, 1.0)[..., None]
    verts = lo + cell * (pa + w * (pb - pa))
    ga = grad[pa[..., 0], pa[..., 1], pa[..., 2]]
    gb = grad[pb[..., 0], pb[..., 1], pb[..., 2]]
    g = ga + w * (gb - ga)
    normal = -g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-300)
    face_n = np.cross(verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0])
    flip = np.einsum("ij,ij->i", face_n, normal.sum(axis=1)) < 0
    verts[flip] = verts[flip][:, ::-1]
    normal[flip] = normal[flip][:, ::-1]
    t = verts.shape[0]
    return (verts.reshape(-1, 3), np.arange(3 * t, dtype=np.int32).reshape(t, 3),
            normal.reshape(-1, 3))


def render_blobs(r: RenderSpec, res: SimResult, sizes: np.ndarray) -> list[ir.Placed]:
    """An isosurface around the particles: each particle is a Gaussian of standard deviation
    ``radius / 2`` peaking at 1; the surface is where the sum is ``threshold`` (the default,
    e⁻², puts a lone particle's surface at distance ``radius``)."""
    if res.x.shape[0] == 0:
        return []
    rad = r.params["radius"]
    sigma = rad / 2.0
    lo, cell, dims = _grid_frame(res.x, 2.0 * rad, int(r.params["resolution"]))
    dens = splat(res.x, sizes, lo, cell, dims, sigma) * (2 * math.pi * sigma ** 2) ** 1.5
    v, fcs, nrm = isosurface(dens, float(r.params["threshold"]), lo, cell)
    if fcs.shape[0] == 0:
        return []
    return [ir.Placed(ir.Mesh(v, fcs, nrm, solid=False))]


# ---- the particles generator ------------------------------------------------------------------

_INTEGRATORS = [m.value for m in K.Integrator]


def _steps(p: Props, name: str, default_dt: float, default_duration: float,
           span: SourceSpan, max_steps: int) -> tuple[int, float, float]:
    dt = p.num("dt", default_dt, lo=0.0, lo_open=True)
    duration = p.num("duration", default_duration, lo=0.0, lo_open=True)
    steps = max(1, math.ceil(duration / dt - 1e-9))
    if steps > max_steps:
        it = p.item("dt") or p.item("duration")
        raise LimitExceeded(f"{name}: duration {duration:g} s with dt {dt:g} s is {steps:,} steps, "
                            f"more than {max_steps:,}", it.span if it else span,
                            hint="use a larger dt or a shorter duration, or raise the limit "
                                 "with --max-steps N")
    return steps, duration / steps, duration


def _colour_by(p: Props, ents: list[Entry]) -> ColourBy:
    ent = next((e for e in reversed(ents) if e.key == "color_by"), None)
    if ent is None:
        return ColourBy()
    if not ent.args:
        raise EvalError("color_by takes age, speed or height", ent.span)
    mode = as_choice(p.value(ent.args[0], symbols_ok=True), ent.args[0].span, "color_by",
                     ["age", "speed", "height"])
    rest = [as_float(p.value(a), a.span, "color_by range") for a in ent.args[1:]]
    if mode == "age" and rest:
        raise EvalError("color_by age takes no range (it is the fraction of the lifetime)",
                        ent.args[1].span)
    if len(rest) not in (0, 2):
        raise EvalError("color_by takes a range as two numbers: color_by speed 0 to 8",
                        ent.span)
    return ColourBy(mode, *(rest or [None, None]))


def _check_leftovers(ents: list[Entry]) -> None:
    for ent in ents:
        if ent.key == "drag":
            raise EvalError("drag is a force: write force drag 0.02", ent.span)
        if ent.key == "water":
            raise EvalError("'water' is not a property here (did you mean material water?)",
                            ent.span)
        if ent.key in _FORCE_OPTIONS:
            raise EvalError(f"'{ent.key}' belongs to a force: force turbulence 0.5 scale 2",
                            ent.span)
        if ent.key == "height":
            raise EvalError("'height' belongs to color_by: color_by height 0 to 2", ent.span)


def _default_material(ctx: GenContext, name: str, colour: tuple[float, float, float]) -> str:
    ctx.ev.materials.setdefault(name, ir.Material(name, color=colour, diffuse=0.7,
                                                  specular=0.3, roughness=0.05))
    return name


def _material(ctx: GenContext, p: Props, ents: list[Entry], fallback: str,
              colour: tuple[float, float, float]) -> str:
    ent = next((e for e in reversed(ents) if e.key == "material"), None)
    if ent is None:
        return _default_material(ctx, fallback, colour)
    if len(ent.args) != 1:
        raise EvalError("material takes one material name", ent.span)
    return ctx.material(p.value(ent.args[0], symbols_ok=True), ent.args[0].span)


def read_particles(ctx: GenContext) -> tuple[SimSpec, list[RenderSpec], ColourBy, list[Entry]]:
    p = ctx.props
    ents = entries(ctx.decl.body)
    _check_leftovers(ents)
    kinds = read_emitters(ctx, p, ents)
    renders = read_render(p, ents)
    sphere_r = next((r.params["radius"] for r in renders if r.kind == "spheres"), 0.02)
    force_rng, _ = ctx.rng.spawn(2)
    forces = read_forces(p, ents, force_rng)
    colliders = read_colliders(ctx, p, ents, sphere_r)
    integrator = K.Integrator(p.sym("integrator", "rk4", _INTEGRATORS))
    steps, h, _ = _steps(p, f"particles '{ctx.decl.name}'", 1.0 / 240.0, 1.0,
                         ctx.decl.name_span, ctx.options.max_steps)
    spec = SimSpec(ctx.decl.name, kinds, forces, colliders, integrator, steps, h,
                   pins=_particle_pins(p, ents), span=ctx.decl.name_span)
    trails = [r for r in renders if r.kind == "trails"]
    if trails:
        length = max(r.params["length"] for r in trails)
        segments = max(int(r.params["segments"]) for r in trails)
        window = max(1, int(round(length / h)))
        spec.trail_stride = max(1, math.ceil(window / segments))
        spec.trail_samples = window // spec.trail_stride + 1
    return spec, renders, _colour_by(p, ents), ents


def _particle_pins(p: Props, ents: list[Entry]) -> np.ndarray:
    """``pin 0`` / ``pin [0, 7]``: particle ids that stay where they were born."""
    out = [np.zeros(0, dtype=np.int64)]
    for ent in ents:
        if ent.key != "pin":
            continue
        if len(ent.args) != 1 or ent.block is not None:
            raise EvalError("pin takes particle ids: pin 0 or pin [0, 7]", ent.span)
        out.append(_ids(p.value(ent.args[0]), ent.args[0].span, "pin"))
    return np.unique(np.concatenate(out))


def _bbox(points: list[np.ndarray]) -> list[list[float]]:
    pts = [q.reshape(-1, 3) for q in points if q.size]
    if not pts:
        return [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    allp = np.concatenate(pts)
    allp = allp[np.isfinite(allp).all(axis=1)]
    if not allp.size:
        return [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    return [allp.min(axis=0).tolist(), allp.max(axis=0).tolist()]


def state_lines(res: SimResult) -> str:
    """One JSON object per live particle: id, position, velocity, age (and lifetime, mass)."""
    lines = []
    for i in range(res.x.shape[0]):   # text output, one line per particle
        life = float(res.life[i])
        lines.append(json.dumps({
            "id": int(res.ids[i]), "position": res.x[i].tolist(), "velocity": res.v[i].tolist(),
            "age": float(res.age[i]), "lifetime": life if math.isfinite(life) else None,
            "mass": float(res.m[i]), "kind": int(res.kind[i])}))
    return "".join(line + "\n" for line in lines)


@generator("particles")
def build_particles(ctx: GenContext) -> Built:
    spec, renders, by, ents = read_particles(ctx)
    start_rng = copy.deepcopy(ctx.rng)
    sim = Simulation(spec, ctx.rng, ctx.options.max_particles)
    if ctx.checking:                   # the limits are checked; the simulation is not run
        return ctx.stand_in(_material(ctx, ctx.props, ents, f"{ctx.name}.particles",
                                      (0.85, 0.88, 0.95)))
    res = sim.run(label=ctx.name)
    material = _material(ctx, ctx.props, ents, f"{ctx.name}.particles", (0.85, 0.88, 0.95))
    sizes, colours = appearance(spec.kinds, res, by)
    parts: list[ir.Placed] = []
    counts = {"spheres": 0, "trail_segments": 0, "media": 0, "triangles": 0}
    for r in renders:
        if r.kind == "spheres":
            got = render_spheres(r, sizes, colours, res)
            counts["spheres"] += sum(len(g.shape.radii) for g in got)  # type: ignore[union-attr]
        elif r.kind == "trails":
            got = render_trails(ctx, r, spec.kinds, res, by, material)
            counts["trail_segments"] += sum(len(g.shape.starts) for g in got)  # type: ignore
        elif r.kind == "blobs":
            got = render_blobs(r, res, sizes)
            counts["triangles"] += sum(len(g.shape.faces) for g in got)  # type: ignore
        else:
            got = render_media(ctx, r, spec.kinds, res, sizes, by)
            counts["media"] += len(got)
        parts.extend(got)
    trail_pts = [res.trail] if res.trail is not None else []
    stats = {
        "name": ctx.name, "kind": "particles", "particles": int(res.x.shape[0]),
        "emitted": int(res.born), "died": int(res.died), "steps": int(res.steps),
        "dt": spec.h, "duration": res.time, "integrator": spec.integrator.value,
        "emitters": sum(1 for k in spec.kinds if k.generation == 0), **counts,
        "bbox": _bbox([res.x] + trail_pts),
    }

    def dump_state(step: int | None) -> str:
        if step is None or step >= spec.steps:
            return state_lines(res)
        if step < 0:
            raise EvalError("--step must be ≥ 0")
        again = Simulation(spec, copy.deepcopy(start_rng), ctx.options.max_particles)
        return state_lines(again.run(stop=step, label=ctx.name))

    placed = ir.Placed(ir.Group(tuple(parts)), material=material, name=ctx.name,
                       origin=ctx.decl.span)
    return Built(placed, stats, {"dump_state": dump_state, "state": res, "spec": spec})


# ---- cloth ------------------------------------------------------------------------------------

_CLOTH_INTEGRATORS = [m.value for m in C.ClothIntegrator]


def _pins(p: Props, ents: list[Entry], nx: int, ny: int) -> tuple[tuple[int, int], ...]:
    pins: set[tuple[int, int]] = set()
    for ent in ents:
        if ent.key != "pin":
            continue
        if not ent.args:
            raise EvalError("pin takes edge words (pin corners top) or grid points "
                            "(pin [[0, 0], [39, 0]])", ent.span)
        if all(isinstance(a, ast.Name) for a in ent.args):
            try:
                pins.update(C.pins_from_names([a.dotted for a in ent.args], nx, ny))
            except ValueError as err:
                raise EvalError(str(err), ent.span) from None
            continue
        for a in ent.args:
            v = p.value(a)
            arr = np.asarray(v, dtype=float) if isinstance(v, np.ndarray) else None
            if arr is not None and arr.ndim == 1:
                arr = arr.reshape(1, -1)
            if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or \
                    not np.all(arr == np.round(arr)):
                raise EvalError("pin points are [column, row] pairs of whole numbers: "
                                "pin [[0, 0], [39, 0]]", a.span)
            for i, j in arr.astype(int).tolist():
                if not (0 <= i < nx and 0 <= j < ny):
                    raise EvalError(f"pin [{i}, {j}] is outside the {nx} x {ny} grid "
                                    f"(columns 0..{nx - 1}, rows 0..{ny - 1})", a.span)
                pins.add((i, j))
    return tuple(sorted(pins, key=lambda q: (q[1], q[0])))


def _cloth_forces(p: Props, ents: list[Entry]) -> dict[str, Any]:
    out: dict[str, Any] = {"gravity": np.zeros(3), "air_drag": 0.0, "wind": (0.0, 0.0, 0.0),
                           "wind_drag": 0.0}
    for ent in ents:
        if ent.key != "force":
            continue
        name, b, span = _force_values(p, ent)
        what = f"force {name}"
        if name == "gravity":
            out["gravity"] = out["gravity"] + np.array(_vec(b, "acceleration", span, what,
                                                            (0.0, -9.81, 0.0)))
        elif name == "drag":
            out["air_drag"] += _nonneg(_num(b, "k", span, what), span, "drag")
        elif name == "wind":
            if out["wind_drag"]:
                raise EvalError("a cloth takes one wind", span)
            out["wind"] = _vec(b, "velocity", span, what)
            out["wind_drag"] = _nonneg(_num(b, "k", span, what, 1.0), span, "wind")
        else:
            raise EvalError(f"a cloth takes the forces gravity, drag and wind, not {name}", span)
    out["gravity"] = tuple(float(c) for c in out["gravity"])
    return out


def _nonneg(v: float, span: SourceSpan, what: str) -> float:
    if v < 0:
        raise EvalError(f"{what} must be ≥ 0, got {v:g}", span)
    return v


def _cloth_obstacles(ctx: GenContext, p: Props, ents: list[Entry]) -> tuple[Any, ...]:
    out: list[Any] = []
    for ent in ents:
        if ent.key != "collide":
            continue
        name, b, span = _collide_shape(p, ent)
        body = Props(ent.block, p.resolver, p.rng, ent.span)
        takes = "radius" if name == "self" else "friction"
        for bad in ("restitution", "kill", "radius", "friction"):
            if bad != takes and body.has(bad):
                what = "cloth self-collision" if name == "self" else "a cloth collision"
                raise EvalError(f"{what} takes {takes} only, not {bad}", body.item(bad).span)
        if name == "self":
            continue                      # read by _cloth_self
        fr = body.num("friction", 0.0, lo=0.0)
        if name == "terrain":
            out.append(_terrain_collider(ctx, b["object"], span, 0.0, fr, False))
        elif name == "plane":
            out.append(C.PlaneObstacle(_vec(b, "normal", span, "plane", (0.0, 1.0, 0.0)),
                                       _num(b, "offset", span, "plane", 0.0), fr))
        else:
            if b.get("inside"):
                raise EvalError("a cloth collides with the outside of a sphere", span)
            out.append(C.SphereObstacle(_vec(b, "center", span, "sphere"),
                                        _num(b, "radius", span, "sphere"), fr))
    return tuple(out)


def _cloth_self(p: Props, ents: list[Entry], edge: float) -> float | None:
    """``collide self { radius r }``: the thickness kept between unjoined vertices (default
    0.6 of the mean edge length ``edge``), or None."""
    out = None
    for ent in ents:
        if ent.key != "collide" or not ent.args or not (
                isinstance(ent.args[0], ast.Name) and ent.args[0].dotted == "self"):
            continue
        body = Props(ent.block, p.resolver, p.rng, ent.span)
        out = body.num("radius", 0.6 * edge, lo=0.0, lo_open=True)
    return out


def read_cloth(ctx: GenContext) -> tuple[C.ClothSpec, list[Entry]]:
    p = ctx.props
    ents = entries(ctx.decl.body, ())
    for ent in ents:
        if ent.key == "center":
            raise EvalError("'center' is not a cloth property (pin center pins the middle "
                            "vertex; move a cloth with at)", ent.span)
        if ent.key in ("drag", "water", "scale"):
            raise EvalError(f"'{ent.key}' is not a cloth property" +
                            (" (write force drag 0.5)" if ent.key == "drag" else ""), ent.span)
    name = f"cloth '{ctx.decl.name}'"
    if p.has("shape"):
        return _read_mesh_cloth(ctx, ents, name), ents
    if p.has("pressure"):
        raise EvalError("pressure needs a closed shape (shape sphere(0.3)), not a grid",
                        p.item("pressure").span)
    if not p.has("grid"):
        raise EvalError(f"{name} needs a grid (grid 40 x 30) or a shape (shape disc(radius: 0.5,"
                        " rings: 12), shape sphere(0.3) or a declared object)",
                        ctx.decl.name_span)
    nx, ny = p.dims("grid", None)
    if nx < 2 or ny < 2:
        raise EvalError(f"a cloth grid needs at least 2 x 2 vertices, got {nx} x {ny}",
                        p.item("grid").span)
    if nx * ny > ctx.options.max_particles:
        raise LimitExceeded(f"{name}: a {nx} x {ny} grid has {nx * ny:,} vertices, more than "
                            f"the limit of {ctx.options.max_particles:,}", p.item("grid").span,
                            hint="use a coarser grid, or raise the limit with --max-particles N")
    u, v = np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])
    axes = p.item("axes")
    if axes is not None:
        vals = p.args(axes)
        if len(vals) != 2:
            raise EvalError("axes takes two directions: axes [1, 0, 0] [0, 0, 1] (columns, rows)",
                            axes.span)
        u = as_vec(vals[0], axes.args[0].value.span, "axes")
        v = as_vec(vals[1], axes.args[1].value.span, "axes")
        if np.linalg.norm(np.cross(u, v)) < 1e-9 * max(np.linalg.norm(u) * np.linalg.norm(v),
                                                       1e-300):
            raise EvalError("the two cloth axes must not be parallel", axes.span)
    spacing = p.num("spacing", 0.05, lo=0.0, lo_open=True)
    spec = C.ClothSpec(
        nx=nx, ny=ny, spacing=spacing,
        origin=tuple(float(c) for c in p.vec("at", (0.0, 0.0, 0.0))),
        u_axis=tuple(float(c) for c in u), v_axis=tuple(float(c) for c in v),
        pins=_pins(p, ents, nx, ny), self_collision=_cloth_self(p, ents, spacing),
        **_cloth_common(ctx, ents, name))
    return spec, ents


def _cloth_common(ctx: GenContext, ents: list[Entry], name: str) -> dict[str, Any]:
    """The ClothSpec fields a grid and a mesh cloth share: springs, forces, obstacles, time."""
    p = ctx.props
    springs = Props(p.item("springs").block if p.has("springs") else None, p.resolver, p.rng)
    limit_it = p.item("stretch_limit")
    stretch: float | None = 0.1
    if limit_it is not None:
        val = p.value(limit_it.args[0].value) if limit_it.args else None
        if isinstance(val, (bool, np.bool_)) and not val:
            stretch = None
        else:
            stretch = p.num("stretch_limit", lo=0.0, lo_open=True)
    steps_sub = p.int("substeps", 1, lo=1, hi=1000)
    frames, h, duration = _steps(p, name, 1.0 / 60.0, 2.0, ctx.decl.name_span,
                                 ctx.options.max_steps)
    if frames * steps_sub > ctx.options.max_steps:
        raise LimitExceeded(f"{name}: {frames * steps_sub:,} sub-steps, more than "
                            f"{ctx.options.max_steps:,}",
                            p.item("substeps").span if p.has("substeps") else ctx.decl.name_span)
    forces = _cloth_forces(p, ents)
    return dict(
        mass=p.num("mass", 0.01, lo=0.0, lo_open=True),
        structural=springs.num("structural", 800.0, lo=0.0),
        shear=springs.num("shear", 300.0, lo=0.0), bend=springs.num("bend", 50.0, lo=0.0),
        damping=springs.num("damping", 2.0, lo=0.0), air_drag=forces["air_drag"],
        gravity=forces["gravity"], wind=forces["wind"],
        wind_drag=forces["wind_drag"], obstacles=_cloth_obstacles(ctx, p, ents),
        stretch_limit=stretch,
        integrator=p.sym("integrator", "implicit", _CLOTH_INTEGRATORS), dt=h,
        duration=duration, substeps=steps_sub, max_vertices=ctx.options.max_particles)


_MESH_PIN_WORDS = ("center", "top", "bottom", "left", "right", "front", "back", "boundary",
                   "all")


def _cloth_mesh(ctx: GenContext, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The rest mesh of ``shape …``: ``disc(radius, rings)``, a primitive or a declared
    object, welded, and moved by ``at``."""
    p = ctx.props
    it = p.item("shape")
    if len(it.args) != 1 or it.block is not None:
        raise EvalError("shape takes one shape: shape disc(radius: 0.5, rings: 12)", it.span)
    e = it.args[0].value
    span = e.span
    v = style_value(p, e, ("disc",))
    if isinstance(v, CallValue) and v.name == "disc":
        b = _bind_call("disc", ("radius", "rings"), list(v.args), list(v.kwargs.items()), span)
        rings = _num(b, "rings", span, "disc", 12.0)
        try:
            verts, faces = C.disc_mesh(_num(b, "radius", span, "disc", 0.5), rings)
        except ValueError as err:
            raise EvalError(f"{name}: {err}", span) from None
    else:
        raw_v, raw_f = _surface_mesh(ctx, v, span, "a cloth's shape")
        ext = float(np.ptp(raw_v, axis=0).max()) if raw_v.size else 0.0
        verts, faces = C.dedupe_vertices(raw_v, raw_f, 1e-9 * max(ext, 1e-300))
    n = verts.shape[0]
    if n > ctx.options.max_particles:
        raise LimitExceeded(f"{name}: the shape has {n:,} vertices, more than the limit of "
                            f"{ctx.options.max_particles:,}", span,
                            hint="use a coarser shape, or raise the limit with --max-particles N")
    return verts + p.vec("at", (0.0, 0.0, 0.0)), faces


def _mesh_pins(p: Props, ents: list[Entry], verts: np.ndarray, faces: np.ndarray
               ) -> tuple[int, ...]:
    """Pinned vertex ids of a mesh cloth: words (extremes of the rest shape, its centre, its
    boundary) or vertex ids."""
    pins = [np.zeros(0, dtype=np.int64)]
    ext = float(np.ptp(verts, axis=0).max())
    tol = 1e-6 * max(ext, 1e-300)
    n = verts.shape[0]
    for ent in ents:
        if ent.key != "pin":
            continue
        if not ent.args:
            raise EvalError(f"pin takes words ({', '.join(_MESH_PIN_WORDS)}) or vertex ids "
                            "(pin [0, 12])", ent.span)
        for a in ent.args:
            if isinstance(a, ast.Name):
                word = a.dotted
                if word not in _MESH_PIN_WORDS:
                    raise EvalError(f"unknown pin '{word}' for a cloth shape", a.span,
                                    hint=did_you_mean(word, list(_MESH_PIN_WORDS)) or
                                    f"use {', '.join(_MESH_PIN_WORDS)} or vertex ids")
                pins.append(_pin_word(word, verts, faces, tol))
                continue
            ids = _ids(p.value(a), a.span, "pin")
            if ids.max() >= n:
                raise EvalError(f"pin {int(ids.max())}: the shape has vertices 0..{n - 1}",
                                a.span)
            pins.append(ids)
    return tuple(np.unique(np.concatenate(pins)).tolist())


def _pin_word(word: str, verts: np.ndarray, faces: np.ndarray, tol: float) -> np.ndarray:
    if word == "all":
        return np.arange(verts.shape[0])
    if word == "center":
        return np.array([int(np.argmin(np.linalg.norm(verts - verts.mean(axis=0), axis=1)))])
    if word == "boundary":              # vertices of edges used by one triangle
        edges, uses, _ = C.mesh_edges(faces)
        return np.unique(edges[uses == 1])
    axis, high = {"top": (1, True), "bottom": (1, False), "left": (0, False),
                  "right": (0, True), "front": (2, False), "back": (2, True)}[word]
    c = verts[:, axis]
    return np.flatnonzero(c >= c.max() - tol) if high else np.flatnonzero(c <= c.min() + tol)


def _read_mesh_cloth(ctx: GenContext, ents: list[Entry], name: str) -> C.ClothSpec:
    p = ctx.props
    for key in ("grid", "spacing", "axes"):
        if p.has(key):
            raise EvalError(f"'{key}' belongs to a grid cloth; this cloth has a shape",
                            p.item(key).span)
    verts, faces = _cloth_mesh(ctx, name)
    edges = C.mesh_edges(faces)[0]
    edge = float(np.linalg.norm(verts[edges[:, 1]] - verts[edges[:, 0]], axis=1).mean())
    return C.ClothSpec(mesh_vertices=verts, mesh_faces=faces,
                       self_collision=_cloth_self(p, ents, edge),
                       pin_vertices=_mesh_pins(p, ents, verts, faces),
                       pressure=p.num("pressure", 0.0, lo=0.0),
                       **_cloth_common(ctx, ents, name))


def cloth_state_lines(res: C.ClothResult, nx: int) -> str:
    """One JSON object per cloth vertex: id, column, row, position, velocity."""
    x = res.positions.reshape(-1, 3)
    v = res.velocities.reshape(-1, 3)
    return "".join(json.dumps({"id": k, "i": k % nx, "j": k // nx, "position": x[k].tolist(),
                               "velocity": v[k].tolist()}) + "\n"
                   for k in range(x.shape[0]))   # text output, one line per vertex


def _cloth_uv(spec: C.ClothSpec, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-vertex ``u, v`` in [0, 1]: column and row fractions of a grid, or the rest shape's
    x and z across its bounding box."""
    if spec.mesh_vertices is None:
        j, i = np.divmod(np.arange(n), spec.nx)
        return i / max(spec.nx - 1, 1), j / max(spec.ny - 1, 1)
    rest = np.asarray(spec.mesh_vertices, dtype=float)
    lo, span = rest.min(axis=0), np.ptp(rest, axis=0)
    span = np.where(span > 0, span, 1.0)
    return (rest[:, 0] - lo[0]) / span[0], (rest[:, 2] - lo[2]) / span[2]


def _cloth_colours(p: Props, spec: C.ClothSpec, n: int
                   ) -> tuple[tuple[float, float, float], np.ndarray | None]:
    """``color c`` (one colour) or an expression of ``u`` and ``v`` (one colour per vertex,
    e.g. the stripes of a flag): the material colour and the per-vertex colours or None."""
    it = p.item("color")
    default = (0.75, 0.12, 0.12)
    if it is None or not it.args:
        return default, None
    u, v = _cloth_uv(spec, n)
    e = it.args[0].value
    got = p.value(e, env={"u": u, "v": v}, n=n)
    val = np.asarray(got, dtype=float) if isinstance(got, (np.ndarray, int, float)) else None
    if val is None or val.shape not in ((3,), (n, 3)) or not np.all(np.isfinite(val)):
        raise EvalError("a cloth's color is a colour [r, g, b], or an expression of u and v "
                        "giving one per vertex", e.span)
    if val.shape == (3,):
        return (float(val[0]), float(val[1]), float(val[2])), None
    return tuple(float(c) for c in val.mean(axis=0)), np.clip(val, 0.0, 1.0)  # type: ignore


def _warn_blown_up(ctx: GenContext, spec: C.ClothSpec, res: C.ClothResult) -> None:
    """A run whose structural strain went past :func:`cloth.blown_up_strain` is a warning."""
    if not res.max_stretch.size:
        return
    peak, limit = float(res.max_stretch.max()), C.blown_up_strain(spec)
    if peak > limit:
        at = int(np.argmax(res.max_stretch) + 1) * res.time / res.max_stretch.size
        cause = ("or a stretch_limit (stretch_limit 0.1)" if spec.stretch_limit is None else
                 f"(collisions pushed it past stretch_limit {spec.stretch_limit:g})")
        warn(f"cloth '{ctx.decl.name}' blew up: a structural spring reached {peak + 1:.3g} times "
             f"its rest length (peak_stretch {peak:.3g} at t = {at:.3g} s; more than {limit:g} "
             f"is not a stretch but a failed simulation)", ctx.decl.name_span,
             hint=f"use a smaller dt or more substeps {cause}")


@generator("cloth")
def build_cloth(ctx: GenContext) -> Built:
    spec, ents = read_cloth(ctx)
    if ctx.checking:                   # the springs and pins are made and checked, not run
        C.ClothModel(spec)
        n = spec.nx * spec.ny if spec.mesh_vertices is None else len(spec.mesh_vertices)
        colour = _cloth_colours(ctx.props, spec, n)[0]
        return ctx.stand_in(_material(ctx, ctx.props, ents, f"{ctx.name}.cloth", colour))
    frames = max(1, math.ceil(spec.duration / spec.dt - 1e-9))
    with progress.Progress(f"simulate {ctx.name}", frames) as bar:
        done = [0]

        def tick(t: float, x: np.ndarray) -> None:
            done[0] += 1
            bar.update(done[0])
        try:
            res = C.simulate_cloth(spec, ctx.rng, on_step=tick, max_steps=ctx.options.max_steps)
        except ValueError as err:
            raise EvalError(f"cloth '{ctx.decl.name}': {err}", ctx.decl.name_span) from None
    colour, vertex_colours = _cloth_colours(ctx.props, spec, len(res.positions.reshape(-1, 3)))
    material = _material(ctx, ctx.props, ents, f"{ctx.name}.cloth", colour)
    if material == f"{ctx.name}.cloth":
        ctx.ev.materials[material] = dataclasses.replace(
            ctx.ev.materials[material], specular=0.05, roughness=0.3, diffuse=0.8)
    verts = res.positions.reshape(-1, 3)
    mesh = ir.Mesh(verts.copy(), res.faces.astype(np.int32), res.normals.reshape(-1, 3).copy(),
                   solid=False, colors=vertex_colours)
    pinned = len(spec.pins) + len(spec.pin_vertices)
    stats = {
        "name": ctx.name, "kind": "cloth", "vertices": int(verts.shape[0]),
        "triangles": int(res.faces.shape[0]), "pinned": int(pinned),
        "steps": int(frames * spec.substeps), "duration": float(res.time),
        "integrator": str(C.ClothIntegrator(spec.integrator).value),
        "max_stretch": float(res.max_stretch[-1]) if res.max_stretch.size else 0.0,
        "peak_stretch": float(res.max_stretch.max()) if res.max_stretch.size else 0.0,
        "bbox": _bbox([verts]),
    }
    _warn_blown_up(ctx, spec, res)
    nx = int(res.positions.shape[1])     # a mesh cloth is one row of V vertices

    def dump_state(step: int | None) -> str:
        if step is not None:
            raise EvalError("--step is not available for a cloth; it dumps the final state")
        return cloth_state_lines(res, nx)

    placed = ir.Placed(mesh, material=material, name=ctx.name, origin=ctx.decl.span)
    return Built(placed, stats, {"dump_state": dump_state, "cloth": res, "spec": spec})


__all__ = ["build_particles", "build_cloth", "entries", "read_particles", "read_cloth",
           "Simulation", "SimSpec", "SimResult", "isosurface", "splat", "state_lines"]
