"""Evaluate stage: `particles` declarations -> a simulated particle system in the IR.

A particle system is read into kinds of particles (an emitter's shape, a rate or a burst, and
per-particle ``velocity`` / ``speed`` / ``lifetime`` / ``mass`` expressions evaluated once per
spawned batch with ``n`` = the batch size; sub-emitters ``spawn on death N { … }``), forces and
colliders: a :class:`procc.compiler.kernels.particles.ParticleSystem`, run by the kernel's
:class:`~procc.compiler.kernels.particles.Simulation` (whose failures are located here).  Its
state at ``duration`` is drawn by :mod:`procc.compiler.generators.particle_looks`.  The block reading
shared with cloth (:mod:`procc.compiler.generators.cloth`) lives here too.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Callable, cast

import numpy as np

from procc import progress
from procc.compiler.generators import Schema, declare
from procc.compiler import ir
from procc.compiler.evaluate import make_primitive, transform_of
from procc.compiler.plugin import Built, GenContext, Unbuilt, generator
from procc.compiler.expr import (EXTERNAL_FUNCS, CallValue, Compiled, Ctx, ExprCompiler, Symbol,
                                 Value, describe, did_you_mean)
from procc.compiler.generators.terrain import TerrainSampler
from procc.compiler.kernels import forces
from procc.compiler.kernels import particles
from procc.compiler.kernels import sdf
from procc.compiler.kernels.collide import (MeshCollider, PlaneCollider, SolidCollider,
                                           SphereCollider)
from procc.compiler.kernels.heightfield import HeightfieldCollider
from procc.compiler.kernels.integrate import Integrator
from procc.compiler.kernels.particles import Colliders, SimResult
from procc.compiler.generators.particle_looks import (RENDER, RENDER_DEFAULTS, ColourBy, RenderSpec,
                                           check_render, draw)
from procc.compiler.props import Props, as_choice, as_float, as_vec
from procc.compiler.scope import DeclInstance, DeclRef
from procc.dsl import ast
from procc.errors import EvalError, LimitExceeded, SourceSpan


# `force drag 0.02` and `material water` reach the checker as `force` + `drag 0.02` and
# `material` + `water` (both words are property keywords); the reader joins them again.
FORCE_WORDS = {"force": None, "collide": None, "integrator": None, "dt": None, "duration": None,
               "seed": None, "material": None, "scale": None, "drag": None, "water": None}
EMITTER_BLOCK: Schema = {k: None for k in ("rate", "count", "lifetime", "velocity", "speed", "mass",
                                           "size", "color", "inherit", "seed", "spawn")}
EMITTER_BLOCK["spawn"] = EMITTER_BLOCK      # sub-emitters nest: spawn on death { … spawn … }
COLLIDE_BLOCK: Schema = {"restitution": None, "friction": None, "kill": None, "radius": None,
                         "margin": None}
# `collide box(1) at [0, 1, 0] rotate [0, 30, 0] { … }`: a collider's placement, whose last
# word takes the collider's block
COLLIDE_MODIFIERS = ("at", "rotate", "scale")

PARTICLES = declare("particles", {
    **FORCE_WORDS, "integrator": "rk4", "render": None, "spawn": None, "emitter": None,
    "speed": None, "radius": None, "damping": None, "pin": None, "color_by": None,
    "height": None, "at": None, "rotate": None,     # at, rotate (and scale) place a collider
}, blocks={"emitter": EMITTER_BLOCK, "collide": COLLIDE_BLOCK, "spawn": EMITTER_BLOCK,
           **{k: COLLIDE_BLOCK for k in COLLIDE_MODIFIERS}},
   symbolic={"force", "collide", "integrator", "material", "render", "spawn", "emitter", "pin",
             "color_by"})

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
    # a collider's placement (`collide box(1) at [0, 1, 0] rotate [0, 30, 0]`): key, value,
    # where, in the written order, and the items it was read from
    modifiers: list[tuple[str, ast.Expr, SourceSpan]] = field(default_factory=list)
    joined: list[ast.Item] = field(default_factory=list)


def entries(block: ast.Block | None, force_options: tuple[str, ...] = _FORCE_OPTIONS
            ) -> list[Entry]:
    """The items of ``block`` with ``force drag k`` / ``material water`` joined into one entry,
    ``scale`` / ``speed`` / ``radius`` after a force attached to that force, and ``at`` /
    ``rotate`` / ``scale`` on the line of a ``collide`` (before its block) attached to that
    collider.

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
        if last is not None and _collider_modifier(last, e):
            if len(e.args) != 1:
                raise EvalError(f"'{e.key}' of a collider takes one value", e.span)
            last.modifiers.append((e.key, e.args[0].value, e.span))
            last.joined.append(e)
            last.block = e.block
            continue
        if e.key in force_options and last is not None and last.key == "force":
            if len(e.args) != 1 or e.block is not None:
                raise EvalError(f"'{e.key}' of a force takes one value", e.span)
            last.options[e.key] = (e.args[0].value, e.span)
            continue
        out.append(Entry(e.key, [a.value for a in e.args], e.block, e.span))
    return out


def _collider_modifier(last: Entry, e: ast.Item) -> bool:
    """``e`` places the collider ``last``: ``at`` / ``rotate`` / ``scale`` on the same line,
    with no block given yet."""
    if last.key != "collide" or e.key not in COLLIDE_MODIFIERS or last.block is not None \
            or not last.args:
        return False
    end = last.modifiers[-1][2] if last.modifiers else last.args[-1].span
    return e.span.line == end.end_line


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


def bind_call(name: str, params: tuple[str, ...], args: list[Any], kwargs: list[tuple[str, Any]],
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
    bound = bind_call("cone", ("axis", "angle"), args, kwargs, e.span)
    axis_fn, angle_fn = bound.get("axis"), bound.get("angle")
    span = e.span

    def run(ctx: Ctx) -> Value:
        axis = as_vec(axis_fn(ctx), span, "cone axis") if axis_fn else np.array([0.0, 1.0, 0.0])
        angle = as_float(angle_fn(ctx), span, "cone angle") if angle_fn else 15.0
        try:
            d = particles.sample_cone(axis, angle, ctx.n, ctx.rng)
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
        d = particles.sample_sphere_directions(ctx.n, ctx.rng)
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


@dataclass(eq=False)
class KindSpec(particles.ParticleKind):
    """One kind of particle as written: the kernel's kind plus its label, looks and place."""

    label: str = ""
    size: particles.Keyframes | None = None
    colour: particles.Keyframes | None = None
    span: SourceSpan | None = None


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
    b = bind_call(v.name, _SHAPES[v.name], list(v.args), list(v.kwargs.items()), span)
    center = as_vec(b.get("center", np.zeros(3)), span, f"{v.name} center")
    if v.name == "surface_of":
        if "shape" not in b:
            raise EvalError("surface_of() needs a shape: surface_of(sphere(1))", span)
        verts, faces = surface_mesh(ctx, b["shape"], span)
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


def surface_mesh(ctx: GenContext, v: Value, span: SourceSpan, what: str = "surface_of()"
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


def _primitive_mesh(shape: ir.Shape) -> tuple[np.ndarray, np.ndarray] | None:
    """Triangles of a primitive or a mesh in its own coordinates (procc.meshing, the same
    tessellation the mesh backends write), or None for other shapes."""
    if isinstance(shape, ir.Mesh):
        return np.asarray(shape.vertices, float), np.asarray(shape.faces, np.int64)
    if isinstance(shape, (ir.Sphere, ir.Box, ir.Cylinder, ir.Cone, ir.Torus)):
        from procc import meshing            # manifold3d: only when a scene needs it
        v, f = meshing.mesh_arrays(meshing.ManifoldBuilder(ir.Scene()).build(ir.Placed(shape)))
        return v, f.astype(np.int64)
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


def _keyframes(p: Props, key: str, colour: bool) -> particles.Keyframes | None:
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
        return particles.Keyframes(times, values if colour else values[:, 0])
    except ValueError as err:
        raise EvalError(f"'{key}': {err}", span) from None


def _kind(p: Props, label: str, root: int, gen: int, span: SourceSpan, child: bool) -> KindSpec:
    """The per-particle properties shared by emitters and sub-emitters."""
    inherit = p.num("inherit", 0.0)
    if not child and p.has("inherit"):
        raise EvalError("'inherit' belongs to a sub-emitter (spawn on death { inherit 0.5 })",
                        p.item("inherit").span)
    return KindSpec(
        root, gen, velocity=_sampler(p, "velocity", "velocity", True),
        speed=_sampler(p, "speed", "speed"),
        lifetime=_sampler(p, "lifetime", "lifetime", positive=True),
        mass=_sampler(p, "mass", "mass", positive=True), inherit=inherit, label=label,
        size=_keyframes(p, "size", False), colour=_keyframes(p, "color", True), span=span)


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
        body = p.sub(it.block, it.span)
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
        body = p.sub(ent.block, ent.span)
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
        body = p.sub(ent.block, ent.span)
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


def force_values(p: Props, ent: Entry) -> tuple[str, dict[str, Value], SourceSpan]:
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
    return name, bind_call(name, _FORCE_PARAMS[name], pos, list(kw.items()), span), span


def num_arg(b: dict[str, Value], key: str, span: SourceSpan, what: str,
            default: float | None = None) -> float:
    if key not in b:
        if default is None:
            raise EvalError(f"{what} needs '{key}'", span)
        return default
    return as_float(b[key], span, f"{what} {key}")


def vec_arg(b: dict[str, Value], key: str, span: SourceSpan, what: str,
            default: tuple[float, float, float] | None = None) -> tuple[float, float, float]:
    if key not in b:
        if default is None:
            raise EvalError(f"{what} needs '{key}'", span)
        return default
    v = as_vec(b[key], span, f"{what} {key}")
    return (float(v[0]), float(v[1]), float(v[2]))


def read_forces(p: Props, ents: list[Entry], rng: np.random.Generator
                ) -> tuple[list[Any], list[SourceSpan]]:
    """Kernel force objects for the ``force`` entries of a particle system, and where each
    was written."""
    out: list[Any] = []
    spans: list[SourceSpan] = []
    for ent in ents:
        if ent.key != "force":
            continue
        name, b, span = force_values(p, ent)
        what = f"force {name}"
        try:
            out.append(_make_force(name, b, span, what, rng))
        except ValueError as err:
            raise EvalError(f"{what}: {err}", span) from None
        spans.append(span)
    return out, spans


def _make_force(name: str, b: dict[str, Value], span: SourceSpan, what: str,
                rng: np.random.Generator) -> Any:
    if name == "gravity":
        return forces.Gravity(vec_arg(b, "acceleration", span, what, (0.0, -9.81, 0.0)))
    if name == "drag":
        return forces.Drag(num_arg(b, "k", span, what))
    if name == "wind":
        return forces.Wind(vec_arg(b, "velocity", span, what), num_arg(b, "k", span, what, 1.0))
    if name == "turbulence":
        modes = num_arg(b, "modes", span, what, 16.0)
        if modes != round(modes):
            raise EvalError("turbulence modes must be a whole number", span)
        return forces.turbulence(num_arg(b, "strength", span, what),
                                 num_arg(b, "scale", span, what, 1.0), rng, modes=int(modes),
                                 speed=num_arg(b, "speed", span, what, 0.0))
    if name == "vortex":
        return forces.Vortex(vec_arg(b, "center", span, what, (0.0, 0.0, 0.0)),
                             vec_arg(b, "axis", span, what, (0.0, 1.0, 0.0)),
                             num_arg(b, "strength", span, what),
                             num_arg(b, "radius", span, what, 1.0))
    if name == "attractor":
        return forces.Attractor(vec_arg(b, "point", span, what), num_arg(b, "strength", span, what),
                                num_arg(b, "softening", span, what, 0.01))
    if name == "nbody":
        return forces.NBodyGravity(num_arg(b, "G", span, what, 1.0),
                                   num_arg(b, "softening", span, what, 0.0))
    damping = num_arg(b, "damping", span, what, 0.0)
    if name == "repel":
        return forces.PairRepulsion(num_arg(b, "radius", span, what),
                                    num_arg(b, "strength", span, what), damping)
    if name == "connect":
        return forces.ConnectSprings(num_arg(b, "radius", span, what), num_arg(b, "k", span, what),
                                     damping, max_pairs=MAX_CONNECT)
    return _id_springs(b, span, what, damping)


def particle_ids(v: Value, span: SourceSpan, what: str) -> np.ndarray:
    """Particle ids: one whole number ≥ 0 or a list of them."""
    arr = np.atleast_1d(np.asarray(v, dtype=float)) if isinstance(v, (int, float, np.ndarray)) \
        and not isinstance(v, bool) else None
    if arr is None or arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)) \
            or np.any(arr < 0) or np.any(arr > 2.0**53) or np.any(arr != np.round(arr)):
        raise EvalError(f"{what} must be a particle id (a whole number ≥ 0, ids count from 0 "
                        f"in birth order) or a list of them, got {describe(v)}", span)
    return arr.astype(np.int64)


def _id_springs(b: dict[str, Value], span: SourceSpan, what: str, damping: float
                ) -> forces.IdSprings:
    """``force spring a b k [rest]``: one spring, or one per element of equal-length lists."""
    for key in ("a", "b", "k"):
        if key not in b:
            raise EvalError(f"{what} needs '{key}': force spring(a: 0, b: 1, k: 20, rest: 0.5)",
                            span)
    a, bb = particle_ids(b["a"], span, f"{what} a"), particle_ids(b["b"], span, f"{what} b")
    if a.size != bb.size and 1 not in (a.size, bb.size):
        raise EvalError(f"{what}: a has {a.size} ids and b has {bb.size}; give lists of the "
                        "same length (or one id on either side)", span)
    a, bb = np.broadcast_arrays(a, bb)
    if np.any(a == bb):
        raise EvalError(f"{what}: a spring joins two different particles (id "
                        f"{int(a[a == bb][0])} is on both ends)", span)
    rest = num_arg(b, "rest", span, what, math.nan)
    if not math.isnan(rest) and rest < 0:
        raise EvalError(f"{what} rest must be ≥ 0, got {rest:g}", span)
    k = num_arg(b, "k", span, what)
    if k < 0 or damping < 0:
        raise EvalError(f"{what}: k and damping must be ≥ 0", span)
    n = a.size
    return forces.IdSprings(np.stack([a, bb], axis=1), np.full(n, k), np.full(n, rest),
                            np.full(n, damping))


_SOLIDS = ("box", "cylinder", "cone", "torus")
_COLLIDER_CALLS: dict[str, tuple[str, ...]] = {
    "plane": ("normal", "offset"), "sphere": ("center", "radius", "inside"), "self": ()}
_COLLIDER_WORDS = (*_COLLIDER_CALLS, *_SOLIDS, "mesh")
_COLLIDER_HINT = ("colliders: plane(normal, offset), sphere(center, radius), box(size), "
                  "cylinder(h, r), cone(h, r1, r2), torus(R, r), mesh(\"file\"), self, or the "
                  "name of a terrain or another object")
# Peak bytes of a mesh collider's signed-distance grid while it is made (its arrays, the
# triangle lists near the surface and the temporaries of one chunk of pairs).
_MESH_COLLIDER_BYTES = sdf.MAX_NODES * 64 + 200 * 1024 * 1024


@dataclass
class ColliderShape:
    """What one ``collide …`` names.

    ``kind`` is ``plane``, ``sphere`` or ``self`` (``args`` by parameter name), ``solid``
    (``shape``: the primitive's IR), ``mesh`` (``shape``: the read mesh) or ``object`` (``value``:
    a declared object); ``matrix`` is the placement written after it (``at``, ``rotate``,
    ``scale``), None without one."""

    kind: str
    name: str
    span: SourceSpan
    args: dict[str, Value] = field(default_factory=dict)
    shape: ir.Shape | None = None
    value: Value = None
    matrix: np.ndarray | None = None


def collide_shape(ctx: GenContext, p: Props, ent: Entry) -> ColliderShape:
    """The shape and placement of a ``collide`` entry, checked."""
    if not ent.args:
        raise EvalError("collide needs a shape: collide plane([0, 1, 0], 0)", ent.span)
    if len(ent.args) > 1:
        raise EvalError("collide takes one shape, then its placement (at, rotate, scale) and a "
                        "block: collide box(1) at [0, 0.5, 0] { friction 0.5 }", ent.args[1].span)
    for it in ent.block.entries if ent.block is not None else ():   # a placement's block
        if not isinstance(it, ast.Item) or it.key in COLLIDE_BLOCK:     # is not checked before
            continue
        first = it.args[0].value if it.key is None and it.args else None
        word, where = (it.key, it.key_span) if it.key is not None else (
            (first.dotted, first.span) if isinstance(first, ast.Name) else (None, it.span))
        if word is None:
            raise EvalError("a value without a property name in collide", where,
                            hint=f"properties here: {', '.join(COLLIDE_BLOCK)}")
        raise EvalError(f"unknown property '{word}' in collide", where,
                        hint=did_you_mean(word, list(COLLIDE_BLOCK)) or
                        f"properties here: {', '.join(COLLIDE_BLOCK)}")
    e = ent.args[0]
    span = e.span
    v = style_value(p, e, _COLLIDER_WORDS)
    matrix = None
    for key, expr, mspan in ent.modifiers:
        m = transform_of(key, p.value(expr), expr.span)
        matrix = m if matrix is None else m @ matrix
    if isinstance(v, (DeclRef, DeclInstance)):
        return ColliderShape("object", v.decl.name if isinstance(v, DeclRef) else v.ref.decl.name,
                             span, value=v, matrix=matrix)
    if isinstance(v, Symbol):
        v = CallValue(v.name, (), {}, span)
    if not isinstance(v, CallValue) or v.name not in _COLLIDER_WORDS:
        shown = v.name if isinstance(v, CallValue) else describe(v)
        scope = ctx.ev.scopes.get(ctx.ev.program.main)
        names = [*_COLLIDER_WORDS, *(scope.decls if scope is not None else ())]
        raise EvalError(f"cannot collide with {shown}", span,
                        hint=(did_you_mean(shown, names) if isinstance(v, CallValue) else None)
                        or _COLLIDER_HINT)
    if v.name in _COLLIDER_CALLS:
        if v.name == "self" and matrix is not None:
            raise EvalError("collide self has no placement", ent.modifiers[0][2])
        return ColliderShape(v.name, v.name, span, args=bind_call(
            v.name, _COLLIDER_CALLS[v.name], list(v.args), list(v.kwargs.items()), span),
            matrix=matrix)
    n = len(v.args) + len(v.kwargs)
    shape = make_primitive(v.name, list(v.args), dict(v.kwargs), span, [span] * n,
                           ctx.ev.program.main)
    return ColliderShape("mesh" if v.name == "mesh" else "solid", v.name, span, shape=shape,
                         matrix=matrix)


def _plane_placed(normal: tuple[float, float, float], offset: float, m: np.ndarray
                  ) -> tuple[tuple[float, float, float], float]:
    """The plane ``n · x = offset`` moved by ``m`` (normals move by the inverse transpose)."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    a, t = m[:3, :3], m[:3, 3]
    n2 = np.linalg.solve(a.T, n)
    n2 = n2 / np.linalg.norm(n2)
    point = a @ (n * offset) + t
    return (float(n2[0]), float(n2[1]), float(n2[2])), float(n2 @ point)


def _mesh_sdf(ctx: GenContext, placed: ir.Placed, span: SourceSpan, what: str) -> sdf.MeshSDF:
    """The signed-distance grid of a placed shape's solid (its manifold3d mesh)."""
    from procc import meshing            # manifold3d: only when a scene needs it
    from procc.errors import BackendError
    ctx.budget(_MESH_COLLIDER_BYTES, span, "the collider (simplify the shape)",
               f"collider {what}")
    try:
        v, f = meshing.placed_arrays(placed, ctx.ev.declarations, ctx.options.max_triangles)
    except BackendError as err:
        raise EvalError(f"cannot collide with {what}: {err.message}", span,
                        hint="a collider must be a closed solid") from None
    if f.shape[0] == 0:
        raise EvalError(f"cannot collide with {what}: it has no volume", span)
    try:
        return sdf.MeshSDF(v, f.astype(np.int64))
    except ValueError as err:
        raise EvalError(f"cannot collide with {what}: {err}", span) from None


def _solid_or_mesh(ctx: GenContext, shape: ir.Shape, m: np.ndarray, span: SourceSpan,
                   what: str, restitution: float, friction: float, kill: bool) -> Any:
    """An exact solid collider for a primitive whose placement keeps it one (rotations, moves,
    scales along its axes), else the signed-distance grid of its mesh (None in check mode)."""
    params: tuple[float, ...] | None = None
    if isinstance(shape, ir.Box):
        params = tuple(shape.size)
    elif isinstance(shape, ir.Sphere):
        params = (shape.radius,)
    elif isinstance(shape, ir.Cylinder):
        params = (shape.height, shape.radius)
    elif isinstance(shape, ir.Cone):
        params = (shape.height, shape.r1, shape.r2)
    elif isinstance(shape, ir.Torus):
        params = (shape.major, shape.minor)
    if params is not None:
        solid = sdf.solid_from_matrix(type(shape).__name__.lower(), params, m)
        if solid is not None:
            return SolidCollider(solid, restitution=restitution, friction=friction, kill=kill)
    if ctx.checking:
        return None                      # check mode: the grid is not made
    return MeshCollider(_mesh_sdf(ctx, ir.Placed(shape, m), span, what),
                        restitution=restitution, friction=friction, kill=kill)


def _object_collider(ctx: GenContext, cs: ColliderShape, restitution: float, friction: float,
                     kill: bool) -> Any:
    """``collide hills`` (a terrain: its heightfield) or ``collide table`` (any other
    declared object: its solid, in its own frame, moved by the placement written after it)."""
    v = cs.value
    if isinstance(v, DeclRef):
        v = v.call_value([], {}, cs.span)
    name = ctx.ev.build(v, cs.span)
    built = ctx.ev.built[name]
    sampler = built.extra.get("sampler")
    m = np.eye(4) if cs.matrix is None else cs.matrix
    if isinstance(sampler, TerrainSampler):
        if not np.allclose(m[:3, :3], np.eye(3), atol=1e-12):
            raise EvalError(f"a terrain collider ('{name}') may be moved with at, not rotated "
                            "or scaled", cs.span)
        return HeightfieldCollider.from_sampler(sampler, center=tuple(float(c) for c in m[:3, 3]),
                                                restitution=restitution, friction=friction,
                                                kill=kill)
    if built.extra.get("checked"):
        return None                      # check mode: the object is a stand-in
    placed = built.placed
    return _solid_or_mesh(ctx, placed.shape, m @ placed.transform, cs.span, f"'{name}'",
                          restitution, friction, kill)


def static_collider(ctx: GenContext, cs: ColliderShape, restitution: float, friction: float,
                    kill: bool, margin: float = 0.0) -> Any:
    """The kernel collider of a ``collide`` entry other than ``self``, its surface moved out by
    ``margin`` (None in check mode for a collider whose signed-distance grid would have to be
    made)."""
    col = _static_collider(ctx, cs, restitution, friction, kill)
    if margin == 0.0 or col is None:
        return col
    if isinstance(col, PlaneCollider):
        return dataclasses.replace(col, offset=col.offset + margin)
    if isinstance(col, SphereCollider):
        radius = col.radius - margin if col.inside else col.radius + margin
        if radius <= 0.0:
            raise EvalError(f"collide sphere: a margin of {margin:g} leaves no room inside a "
                            f"sphere of radius {col.radius:g}", cs.span)
        return dataclasses.replace(col, radius=radius)
    if isinstance(col, HeightfieldCollider):
        cx, cy, cz = col.center
        return dataclasses.replace(col, center=(cx, cy + margin, cz))
    return dataclasses.replace(col, margin=margin)


def _static_collider(ctx: GenContext, cs: ColliderShape, restitution: float, friction: float,
                     kill: bool) -> Any:
    m = cs.matrix
    span = cs.span
    try:
        if cs.kind == "object":
            return _object_collider(ctx, cs, restitution, friction, kill)
        if cs.kind == "plane":
            normal = vec_arg(cs.args, "normal", span, "plane", (0.0, 1.0, 0.0))
            offset = num_arg(cs.args, "offset", span, "plane", 0.0)
            if not np.linalg.norm(normal) > 0.0:
                raise EvalError("collide plane: the normal must not be zero", span)
            if m is not None:
                normal, offset = _plane_placed(normal, offset, m)
            return PlaneCollider(normal, offset, restitution, friction, kill)
        if cs.kind == "sphere":
            center = np.array(vec_arg(cs.args, "center", span, "sphere"))
            radius = num_arg(cs.args, "radius", span, "sphere")
            inside = bool(cs.args.get("inside", False))
            if m is not None:
                solid = sdf.solid_from_matrix("sphere", (radius,), m @ ir.translate(center)) \
                    if radius > 0 else None
                if solid is None:
                    if inside:
                        raise EvalError("a sphere kept inside (inside: on) may be moved, turned "
                                        "and scaled evenly, not stretched", span)
                    return _solid_or_mesh(ctx, ir.Sphere(radius), m @ ir.translate(center),
                                          span, "the sphere", restitution, friction, kill)
                center, radius = solid.translation, solid.params[0]
            return SphereCollider(tuple(float(c) for c in center), radius, inside, restitution,
                                  friction, kill)
        assert cs.shape is not None
        what = f"the {cs.name}"
        return _solid_or_mesh(ctx, cs.shape, np.eye(4) if m is None else m, span, what,
                              restitution, friction, kill)
    except ValueError as err:
        raise EvalError(f"collide {cs.name}: {err}", span) from None


def read_colliders(ctx: GenContext, p: Props, ents: list[Entry], default_radius: float
                   ) -> Colliders:
    out = Colliders([])
    for ent in ents:
        if ent.key in ("at", "rotate"):
            raise EvalError(f"'{ent.key}' places a collider: write it after the collider's "
                            "shape, on its line (collide box(1) at [0, 0.5, 0] { … })", ent.span)
        if ent.key != "collide":
            continue
        cs = collide_shape(ctx, p, ent)
        body = p.sub(ent.block, ent.span)
        e = body.num("restitution", 1.0, lo=0.0, hi=1.0)
        fr = body.num("friction", 0.0, lo=0.0)
        kill = body.boolean("kill", False)
        if cs.kind == "self":
            if body.has("friction") or body.has("kill") or body.has("margin"):
                it = body.item("friction") or body.item("kill") or body.item("margin")
                raise EvalError("collide self takes restitution and radius only", it.span)
            out.self_radius = body.num("radius", default_radius, lo=0.0, lo_open=True)
            out.self_restitution = e
            continue
        if body.has("radius"):
            raise EvalError("'radius' belongs to collide self (the particles' radius)",
                            body.item("radius").span)
        col = static_collider(ctx, cs, e, fr, kill, body.num("margin", 0.0, lo=0.0))
        if col is not None:
            out.static.append(col)
    return out


# ---- the simulation: the kernel's driver, its failures located --------------------------------


@dataclass(eq=False)
class SimSpec(particles.ParticleSystem):
    """A particle system as read: the kernel's system plus its name and where it, and each of
    its forces, was written."""

    name: str = ""
    span: SourceSpan | None = None
    force_spans: list[SourceSpan] = field(default_factory=list)


def _located(err: particles.SimulationError, spec: SimSpec) -> EvalError:
    """The compiler error of a kernel failure, at the declaration, kind or force it concerns."""
    what = f"particles '{spec.name}'"
    if err.reason == "limit":
        return LimitExceeded(f"{what} would create {err}", spec.span,
                             hint="lower the rates, counts or duration, or raise the limit with "
                                  "--max-particles N")
    if err.reason == "emit" and err.kind is not None:
        ks = cast(KindSpec, spec.kinds[err.kind])
        return EvalError(f"{ks.label}: {err}", ks.span)
    if err.force is not None:
        span = spec.force_spans[err.force]
        if err.reason == "force":
            return EvalError(f"force connect: {err}", span, hint="use a smaller radius")
        return EvalError(str(err), span)
    if err.reason == "step":
        return EvalError(f"{what} at t = {err.t:.4g} s: {err}", spec.span)
    if err.reason == "diverged":
        return EvalError(f"{what}: {err}", spec.span,
                         hint="use a smaller dt or another integrator (rk4, implicit)")
    return EvalError(str(err), spec.span)


def simulation(spec: SimSpec, rng: np.random.Generator, max_particles: int) -> particles.Simulation:
    """The kernel's driver for ``spec`` (its limits checked)."""
    try:
        return particles.Simulation(spec, rng, max_particles)
    except particles.SimulationError as err:
        raise _located(err, spec) from None


def run(sim: particles.Simulation, spec: SimSpec, label: str, stop: int | None = None) -> SimResult:
    """Run ``sim`` (``stop`` steps, default all) with a progress bar."""
    steps = spec.steps if stop is None else min(stop, spec.steps)
    with progress.Progress(f"simulate {label or spec.name}", max(steps, 1)) as bar:
        done = [0]

        def tick(t: float, x: np.ndarray, v: np.ndarray) -> None:
            done[0] += 1
            bar.update(done[0])
        try:
            return sim.run(stop, on_step=tick)
        except particles.SimulationError as err:
            raise _located(err, spec) from None


# ---- the particles generator ------------------------------------------------------------------

_INTEGRATORS = [m.value for m in Integrator]


def read_steps(p: Props, name: str, default_dt: float, default_duration: float,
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


def read_material(ctx: GenContext, p: Props, ents: list[Entry], fallback: str,
              colour: tuple[float, float, float]) -> str:
    ent = next((e for e in reversed(ents) if e.key == "material"), None)
    if ent is None:
        return _default_material(ctx, fallback, colour)
    if len(ent.args) != 1:
        raise EvalError("material takes one material name", ent.span)
    return ctx.material(p.value(ent.args[0], symbols_ok=True), ent.args[0].span)


def read_render(p: Props, ents: list[Entry]) -> list[RenderSpec]:
    out = []
    for ent in ents:
        if ent.key != "render":
            continue
        if len(ent.args) != 1:
            raise EvalError("render takes one style: render spheres(radius: 0.02)", ent.span)
        v = style_value(p, ent.args[0], RENDER)
        span = ent.args[0].span
        if isinstance(v, Symbol):
            v = CallValue(v.name, (), {}, span)
        if not isinstance(v, CallValue) or v.name not in RENDER:
            shown = v.name if isinstance(v, CallValue) else describe(v)
            raise EvalError(f"unknown particle rendering '{shown}'", span,
                            hint=(did_you_mean(v.name, list(RENDER)) if isinstance(v, CallValue)
                                  else None) or f"use one of: {', '.join(RENDER)}")
        b = bind_call(v.name, RENDER[v.name], list(v.args), list(v.kwargs.items()), span)
        params = dict(RENDER_DEFAULTS[v.name])
        for k, val in b.items():
            params[k] = as_float(val, span, f"{v.name} {k}")
        check_render(v.name, params, span)
        out.append(RenderSpec(v.name, params, span))
    return out or [RenderSpec("spheres", dict(RENDER_DEFAULTS["spheres"]), ents[0].span
                              if ents else SourceSpan("<none>", 0, 0, 0, 0))]


def read_particles(ctx: GenContext) -> tuple[SimSpec, list[RenderSpec], ColourBy, list[Entry]]:
    p = ctx.props
    ents = entries(ctx.decl.body)
    _check_leftovers(ents)
    kinds = read_emitters(ctx, p, ents)
    renders = read_render(p, ents)
    sphere_r = next((r.params["radius"] for r in renders if r.kind == "spheres"), 0.02)
    force_rng, _ = ctx.rng.spawn(2)
    force_list, force_spans = read_forces(p, ents, force_rng)
    colliders = read_colliders(ctx, p, ents, sphere_r)
    integrator = Integrator(p.sym("integrator", None, _INTEGRATORS))
    steps, h, _ = read_steps(p, f"particles '{ctx.decl.name}'", 1.0 / 240.0,
                             ctx.length or 1.0, ctx.decl.name_span, ctx.options.max_steps)
    spec = SimSpec(kinds, force_list, colliders, integrator, steps, h, pins=_particle_pins(p, ents),
                   name=ctx.decl.name, span=ctx.decl.name_span, force_spans=force_spans)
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
        out.append(particle_ids(p.value(ent.args[0]), ent.args[0].span, "pin"))
    return np.unique(np.concatenate(out))


def bbox(points: list[np.ndarray]) -> list[list[float]]:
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


# Peak bytes per particle of a run: state, forces and the integrator's temporaries, the
# neighbour grid, the drawn result; a trail keeps 24 more per sample.
PARTICLE_BYTES = 512


@generator("particles")
def build_particles(ctx: GenContext) -> Built:
    spec, renders, by, ents = read_particles(ctx)
    start_rng = copy.deepcopy(ctx.rng)
    sim = simulation(spec, ctx.rng, ctx.options.max_particles)
    most = particles.predict_total(spec.kinds, sim.counts)
    ctx.budget(most * (PARTICLE_BYTES + 24 * max(spec.trail_samples, 1)), lower="the rates, "
               "counts or duration")
    if ctx.checking:                   # the limits are checked; the simulation is not run
        return ctx.stand_in(read_material(ctx, ctx.props, ents, f"{ctx.name}.particles",
                                          (0.85, 0.88, 0.95)))
    if ctx.frames > 1:       # an animation: run on to this frame's time, once for all frames
        stop = min(spec.steps, round(ctx.time / spec.h))
        sim = ctx.session(("simulation", spec.steps, spec.h), lambda: sim,
                          lambda old: old.step <= stop)
        res = run(sim, spec, ctx.name, stop=stop)
    else:
        res = run(sim, spec, ctx.name)
    material = read_material(ctx, ctx.props, ents, f"{ctx.name}.particles", (0.85, 0.88, 0.95))
    parts, counts = draw(ctx, renders, cast(list[KindSpec], spec.kinds), res, by, material)
    trail_pts = [res.trail] if res.trail is not None else []
    stats = {
        "name": ctx.name, "kind": "particles", "particles": int(res.x.shape[0]),
        "emitted": int(res.born), "died": int(res.died), "steps": int(res.steps),
        "dt": spec.h, "duration": res.time, "integrator": spec.integrator.value,
        "emitters": sum(1 for k in spec.kinds if k.generation == 0), **counts,
        "bbox": bbox([res.x] + trail_pts),
    }

    def dump_state(step: int | None) -> str:
        if step is None or step >= spec.steps:
            return state_lines(res)
        if step < 0:
            raise EvalError("--step must be ≥ 0")
        again = simulation(spec, copy.deepcopy(start_rng), ctx.options.max_particles)
        return state_lines(run(again, spec, ctx.name, stop=step))

    placed = ir.Placed(ir.Group(tuple(parts)), material=material, name=ctx.name,
                       origin=ctx.decl.span)
    return Built(placed, stats, {"dump_state": dump_state, "state": res, "spec": spec})


__all__ = ["build_particles", "entries", "read_particles", "simulation", "run", "SimSpec",
           "SimResult", "state_lines"]
