"""Evaluate stage: `ecosystem` declarations -> simulated plant populations instanced in the IR.

Reads an ecosystem's area, ground and species, runs the self-thinning simulation
(kernels/ecosystem.py), clusters each species' survivors into a few representative variants
(Deussen et al. 1998's approximate instancing), builds every variant's model once (one
declaration each) and places the plants with one InstanceBatch per variant: moved to the ground,
turned about y at random, scaled so the model's crown matches the plant's ecological radius and
tilted a few degrees away from taller neighbours, toward the light.  A model with a `light`
parameter grows toward the light instead: a leaning plant uses the variant built with `light`
tilted toward +x, turned about y so that +x points away from its taller neighbours.  Density
maps may be greyscale images, `density image("map.png")`, laid over the area.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
from dataclasses import dataclass
from typing import Any, Callable, TypeGuard

import numpy as np

from procc import progress, sandbox
from procc.compiler.generators import Schema, declare
from procc.compiler import ir
from procc.compiler.evaluate import PRIMITIVES, make_primitive
from procc.compiler.plugin import GENERATORS, Built, GenContext, generator
from procc.compiler.expr import (EXTERNAL_FUNCS, CallValue, Compiled, Ctx, ExprCompiler, Resolver,
                                 Symbol, Value, describe, did_you_mean)
from procc.compiler.kernels import ecosystem
from procc.compiler.props import Props, as_float, as_vec
from procc.compiler.scope import ChainResolver, DeclInstance, DeclRef, eval_in
from procc.dsl import ast
from procc.errors import EvalError, LimitExceeded, SourceSpan

#: Names bound, per representative, in the arguments of a species' `model` call.
MODEL_NAMES = frozenset({"radius", "age", "vigor"})
#: Runtime names of a `density` expression (scene coordinates on the ground plane).
FIELD_NAMES = frozenset({"x", "z"})


# `image` only as in `density image("map.png")`: the word after an empty `density` (see
# image_calls).
SPECIES_BLOCK: Schema = {k: None for k in (
    "model", "seedlings", "radius", "growth", "max_radius", "vigor", "shade_tolerance", "old_age",
    "prefer_height", "prefer_slope", "density", "material", "seed_steps", "spacing", "image")}

ECOSYSTEM = declare("ecosystem", {
    "area": None, "species": None, "steps": 50, "representatives": 8, "seed": None, "lod": None,
    "density": None, "image": None,
}, blocks={"species": SPECIES_BLOCK},
   symbolic={"area", "species", "image", "model", "material"},
   runtime={("species", "model"): MODEL_NAMES, ("species", "density"): FIELD_NAMES,
            ("ecosystem", "density"): FIELD_NAMES, ("species", "image"): FIELD_NAMES,
            ("ecosystem", "image"): FIELD_NAMES})

#: Parameters of a model that count its derivation steps; LOD lowers them.
LOD_PARAMS = ("age", "n")
MAX_TILT = 5.0                   # degrees a plant leans toward the light, at most
#: A model parameter of this name is bound to the direction of the light for leaning plants.
LIGHT_PARAM = "light"
LIGHT_ANGLE = 30.0               # degrees from vertical of the light a leaning plant grows toward
#: The light of a leaning variant, in the model's frame (toward +x); plants are turned onto it.
LEAN_LIGHT = np.array([math.sin(math.radians(LIGHT_ANGLE)), math.cos(math.radians(LIGHT_ANGLE)),
                       0.0])
MAX_IMAGE_PIXELS = 4096 * 4096   # largest density image read
SCALE_CLAMP = (0.7, 1.4)         # plant radius / variant radius is clamped to this range
_FALLBACK_BBOX = np.array([[-0.5, 0.0, -0.5], [0.5, 1.0, 0.5]])


# ---- what one declaration says ----------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SpeciesDecl:
    """One `species` block: the kernel's numbers plus what it takes to draw the plants."""

    spec: ecosystem.SpeciesSpec
    model: ast.Expr              # evaluated per representative with MODEL_NAMES bound
    props: Props                 # the species block, to evaluate the model in
    material: str | None
    span: SourceSpan


@dataclass(frozen=True, slots=True)
class EcoDecl:
    """Everything read from one `ecosystem` declaration."""

    spec: ecosystem.EcosystemSpec
    species: tuple[SpeciesDecl, ...]
    representatives: int
    lod: tuple[float, ...]
    ground: str | None           # the terrain named by `on`, None on flat ground at y = 0


@dataclass(frozen=True, slots=True)
class Variant:
    """A declared model variant: its declaration name, default material and bounding box."""

    ref: str
    material: str | None
    bbox: np.ndarray             # (2, 3) min and max corner in the model's own coordinates

    @property
    def half_width(self) -> float:
        """Horizontal half-extent: the mean of the half-widths along x and z."""
        w = float((self.bbox[1, 0] - self.bbox[0, 0] + self.bbox[1, 2] - self.bbox[0, 2]) / 4)
        return w if w > 1e-12 else 1.0

    @property
    def height(self) -> float:
        """Top of the model above its base."""
        return max(float(self.bbox[1, 1]), 1e-12)


class _Streams:
    """Random streams shared by the closures of one ecosystem (reset for `dump --step`)."""

    def __init__(self, field: np.random.Generator) -> None:
        self.field = field


# ---- reading ----------------------------------------------------------------------------------


def words_as_values(block: ast.Block, names: frozenset[str]) -> ast.Block:
    """Read ``steps steps`` as ``steps (steps)`` when the second word is a parameter name.

    A property word is a keyword wherever a property may start, so a parameter that shares its
    name with a property parses as a second, empty property; two empty properties on one line
    whose second word is a parameter are merged back into one property with that value."""
    out: list[Any] = []
    entries = list(block.entries)
    i = 0
    while i < len(entries):
        e, nxt = entries[i], entries[i + 1] if i + 1 < len(entries) else None
        if (_empty_item(e) and _empty_item(nxt) and nxt.key in names
                and nxt.span.line == e.span.line):
            value = ast.Name((nxt.key,), nxt.key_span)
            out.append(dataclasses.replace(e, args=(ast.Arg(value),)))
            i += 2
            continue
        out.append(e)
        i += 1
    return ast.Block(tuple(out), block.span)


def _empty_item(e: object) -> TypeGuard[ast.Item]:
    return isinstance(e, ast.Item) and e.key is not None and not e.args and e.block is None


_LEFT_FIELD = {ast.BinOp: "left", ast.Cond: "test", ast.Spread: "center"}


def _call_first(e: ast.Expr, fn: str, key_span: SourceSpan) -> ast.Expr:
    """``fn`` applied to the parenthesised group that starts ``e``: ``("m.png") * 0.5`` becomes
    ``fn("m.png") * 0.5``.  The operators outside the group start at its ``(``, the group one
    column later: it is the first node down the left operands that starts after ``e`` does
    (``e`` itself when none does)."""
    spine = [e]
    while type(spine[-1]) in _LEFT_FIELD and spine[-1].span.column == e.span.column:
        spine.append(getattr(spine[-1], _LEFT_FIELD[type(spine[-1])]))
    at = next((k for k, n in enumerate(spine) if n.span.column > e.span.column), 0)
    group = spine[at]
    call_span = SourceSpan(key_span.path, key_span.line, key_span.column, group.span.end_line,
                           group.span.end_column + 1)
    out: ast.Expr = ast.Call(ast.Name((fn,), key_span), (group,), (), call_span)
    for node in reversed(spine[:at]):       # rebuild the operators around the call
        out = dataclasses.replace(node, **{_LEFT_FIELD[type(node)]: out})
    return out


def image_calls(block: ast.Block) -> ast.Block:
    """Read ``density image("map.png") …`` as one `density` property whose value calls image.

    `image` is a property word (of materials), so after the empty property `density` it starts
    a property of its own whose value is the parenthesised file name and whatever operators
    follow; the two are merged back into ``density image(…) …`` when they share a line."""
    out: list[Any] = []
    entries = list(block.entries)
    i = 0
    while i < len(entries):
        e, nxt = entries[i], entries[i + 1] if i + 1 < len(entries) else None
        if (_empty_item(e) and e.key == "density" and isinstance(nxt, ast.Item)
                and nxt.key == "image" and nxt.args and nxt.block is None
                and nxt.span.line == e.span.line):
            first = ast.Arg(_call_first(nxt.args[0].value, "image", nxt.key_span))
            out.append(dataclasses.replace(e, args=(first,) + tuple(nxt.args[1:]),
                                           span=dataclasses.replace(
                                               e.span, end_line=nxt.span.end_line,
                                               end_column=nxt.span.end_column)))
            i += 2
            continue
        if isinstance(e, ast.Item) and e.key == "image":
            raise EvalError("an image here is a density map: write density image(\"map.png\")",
                            e.span)
        out.append(e)
        i += 1
    return ast.Block(tuple(out), block.span)


def _block(block: ast.Block, formals: frozenset[str]) -> ast.Block:
    """An ecosystem or species block with parameters and image maps read back as values."""
    return image_calls(words_as_values(block, formals))


def _spread(p: Props, key: str, default: float | None, where: str, span: SourceSpan
            ) -> tuple[float, float, SourceSpan]:
    """``key c ± w`` read as its centre and half width (not sampled), with the value's span."""
    it = p.item(key)
    if it is None:
        if default is None:
            raise EvalError(f"{where} needs {key} N", span,
                            hint=f"for example: {key} 0.2 ± 0.05")
        return default, 0.0, span
    if not it.args:
        raise EvalError(f"'{key}' needs a value", it.span)
    e = it.args[0].value
    if isinstance(e, ast.Spread):
        c = as_float(p.value(e.center), e.center.span, key)
        w = as_float(p.value(e.half_width), e.half_width.span, f"{key} spread")
        if w < 0:
            raise EvalError(f"the spread of '{key}' must be ≥ 0, got {w:g}", e.half_width.span)
        return c, w, e.span
    return as_float(p.value(e), e.span, key), 0.0, e.span


def field_function(expr: ast.Expr, resolver: Resolver, streams: _Streams, what: str,
                   area: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0)
                   ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Compile a density expression over the runtime names x and z into a vectorised map.

    Parameters
    ----------
    expr : ast.Expr
        The expression; names other than x and z resolve now (params, constants).
    resolver : Resolver
        Compile-time names.
    streams : _Streams
        Holds the generator that ``rand()`` inside the expression draws from.
    what : str
        The map's name for messages.
    area : (xmin, zmin, xmax, zmax)
        The ground rectangle an ``image(…)`` inside the expression is laid over.

    Returns
    -------
    callable
        ``f(x (N,), z (N,)) -> (N,)`` with values in ``[0, 1]``; raises EvalError at the
        expression otherwise.
    """
    fn = ExprCompiler(resolver, runtime=FIELD_NAMES).compile(expr)
    span = expr.span

    def field(x: np.ndarray, z: np.ndarray) -> np.ndarray:
        v = fn(Ctx(env={"x": x, "z": z}, n=int(x.shape[0]), rng=streams.field,
                   extra={"density_area": area}))
        if isinstance(v, (bool, int, float, np.bool_, np.floating, np.integer)):
            v = np.full(x.shape, float(v))
        if not isinstance(v, np.ndarray) or v.shape != x.shape or v.dtype.kind not in "fiub":
            raise EvalError(f"{what} must give one number per point, got {describe(v)}", span)
        a = v.astype(float)
        if a.size and (not np.isfinite(a).all() or a.min() < 0.0 or a.max() > 1.0):
            raise EvalError(f"{what} must stay between 0 and 1, got values from "
                            f"{np.nanmin(a):.4g} to {np.nanmax(a):.4g}", span,
                            hint="clamp it: clamp(…, 0, 1)")
        return a
    return field


def _product(fields: list[Callable[[np.ndarray, np.ndarray], np.ndarray]]
             ) -> Callable[[np.ndarray, np.ndarray], np.ndarray] | None:
    """The pointwise product of density maps (None when there are none)."""
    if not fields:
        return None
    if len(fields) == 1:
        return fields[0]

    def both(x: np.ndarray, z: np.ndarray) -> np.ndarray:
        out = np.ones(x.shape)
        for f in fields:            # the species' map and the ecosystem's: at most two
            out = out * f(x, z)
        return out
    return both


def _density(p: Props, streams: _Streams, what: str, area: tuple[float, float, float, float]
             ) -> list[Callable[[np.ndarray, np.ndarray], np.ndarray]]:
    """The block's `density EXPR` map, as a list of zero or one map."""
    it = p.item("density")
    if it is None:
        return []
    if len(it.args) != 1:
        raise EvalError("density takes one expression over x and z, e.g. density 1 - x / 50",
                        it.span)
    return [field_function(it.args[0].value, p.resolver, streams, what, area)]


def read_grey_image(name: str, span: SourceSpan, sandbox_root: str | None = None
                    ) -> np.ndarray:
    """A PNG (or any image Pillow reads) as greyscale values in [0, 1], shape (H, W).

    The path is relative to the folder of the file the call is written in; with
    ``sandbox_root`` (or inside ``sandbox.confined``) it must stay in that folder (see
    procc/sandbox.py).  16-bit greyscale maps 0..65535 to 0..1 and 8-bit greyscale 0..255;
    colour images are converted to their luma (ITU-R 601), and an alpha channel is ignored."""
    from PIL import Image
    base = (os.path.dirname(os.path.abspath(span.path)) if span.path and
            not span.path.startswith("<") else os.getcwd())
    path = name if os.path.isabs(name) else os.path.join(base, name)
    sandbox.check(path, sandbox_root or sandbox.active(), span, "image", written=name)
    try:
        with Image.open(path) as im:
            w, h = im.size
            if w * h > MAX_IMAGE_PIXELS:
                raise EvalError(f"image {name!r} has {w} x {h} = {w * h} pixels, more than the "
                                f"limit of {MAX_IMAGE_PIXELS}", span,
                                hint="scale the density map down; it is interpolated anyway")
            if im.mode in ("I;16", "I;16B", "I;16L", "I"):
                a = np.asarray(im, dtype=np.float64) / 65535.0
            elif im.mode == "F":
                a = np.asarray(im, dtype=np.float64)
            else:
                a = np.asarray(im.convert("L"), dtype=np.float64) / 255.0
    except EvalError:
        raise
    except (OSError, ValueError, Image.DecompressionBombError) as err:
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise EvalError(f"cannot read image {name!r}: {reason}", span) from None
    if a.ndim != 2 or not np.isfinite(a).all():
        raise EvalError(f"image {name!r} is not a greyscale picture", span)
    return np.clip(a, 0.0, 1.0)


def _image_hook(comp: ExprCompiler, e: ast.Call, args: list[Compiled],
                kwargs: list[tuple[str, Compiled]]) -> Compiled:
    """Compile ``image("map.png")``: the image's grey value at (x, z), bilinear, laid over the
    ecosystem's area (row 0 at the area's smallest z, column 0 at its smallest x)."""
    if len(args) != 1 or kwargs:
        raise EvalError('image takes one file name: image("map.png")', e.span)
    file_arg, span, cache = args[0], e.span, {}

    def run(ctx: Ctx) -> Value:
        area = ctx.extra.get("density_area")
        if area is None or "x" not in ctx.env or "z" not in ctx.env:
            raise EvalError("image(…) is a density map: use it in an ecosystem's or a species' "
                            "density", span)
        if "pixels" not in cache:
            name = file_arg(ctx)
            if not isinstance(name, str):
                raise EvalError(f'image takes a file name in quotes, got {describe(name)}',
                                e.args[0].span)
            cache["pixels"] = read_grey_image(name, span, _sandbox_root(comp.resolver))
        x, z = (np.broadcast_to(np.asarray(ctx.env[k], dtype=float), (ctx.n,)) for k in "xz")
        return ecosystem.image_density(cache["pixels"], area, x, z)
    return run


EXTERNAL_FUNCS["image"] = _image_hook


def _sandbox_root(resolver: Any) -> str | None:
    """The sandbox root of the program a resolver's chain of scopes ends in (None: none)."""
    for _ in range(10_000):
        program = getattr(resolver, "program", None)
        if program is not None:
            return getattr(program, "sandbox_root", None)
        resolver = getattr(resolver, "parent", None)
        if resolver is None:
            return None
    return None


def _seed_steps(p: Props, where: str) -> tuple[int, int | None]:
    """``seed_steps A to B`` (1-based, inclusive) as the kernel's ``[seed_from, seed_until)``."""
    it = p.item("seed_steps")
    if it is None:
        return 0, None
    if not 1 <= len(it.args) <= 2:
        raise EvalError("seed_steps takes one step or a range: seed_steps 1 to 10", it.span)
    vals = []
    for a in it.args:
        v = as_float(p.value(a.value), a.value.span, "seed_steps")
        if v != round(v) or v < 1:
            raise EvalError(f"seed_steps are step numbers ≥ 1, got {v:g}", a.value.span)
        vals.append(int(v))
    first, last = vals[0], vals[-1]
    if last < first:
        raise EvalError(f"{where}: seed_steps {first} to {last} is an empty range", it.span)
    return first - 1, last


def _preferences(p: Props, where: str) -> tuple[tuple[float, float] | None, float | None]:
    height = None
    if p.has("prefer_height"):
        lo, hi = (float(c) for c in p.vec("prefer_height", size=2))
        if lo > hi:
            it = p.item("prefer_height")
            raise EvalError(f"{where}: prefer_height [{lo:g}, {hi:g}] is empty (lo > hi)",
                            it.span if it else None)
        height = (lo, hi)
    slope = p.num("prefer_slope", lo=0.0, hi=90.0) if p.has("prefer_slope") else None
    return height, slope


def _read_species(it: ast.Item, ctx: GenContext, formals: frozenset[str],
                  streams: _Streams, eco_density: list[Callable[..., np.ndarray]],
                  area: tuple[float, float, float, float]) -> SpeciesDecl:
    first = it.args[0].value if it.args else None
    if not (isinstance(first, ast.Name) and len(first.parts) == 1) or it.block is None:
        raise EvalError("species takes a name and a block: species oak { model … }", it.span)
    name = first.parts[0]
    where = f"species '{name}'"
    p = Props(_block(it.block, formals), ctx.resolver, ctx.rng, it.span, ctx.props.symbolic)
    model = p.item("model")
    if model is None or not model.args:
        raise EvalError(f"{where} needs a model", first.span,
                        hint="for example: model plants.tree(age: 7)")
    if not p.has("seedlings"):
        raise EvalError(f"{where} needs seedlings N (seedling candidates per step)", first.span)
    seedlings = p.num("seedlings", lo=0.0)
    r, dr, rspan = _spread(p, "radius", None, where, first.span)
    g, dg, gspan = _spread(p, "growth", 0.0, where, first.span)
    if r - dr <= 0:
        raise EvalError(f"{where}: radius {r:g} ± {dr:g} must stay > 0", rspan)
    if g - dg < 0:
        raise EvalError(f"{where}: growth {g:g} ± {dg:g} must stay ≥ 0", gspan)
    if p.has("max_radius"):
        rmax = p.num("max_radius", lo=0.0, lo_open=True)
    elif g + dg == 0:
        rmax = r + dr                       # a species that never grows keeps its radius
    else:
        raise EvalError(f"{where} grows, so it needs max_radius N", first.span)
    if r + dr > rmax and r + dr <= rmax * (1 + 1e-9):
        rmax = r + dr                       # 0.1 ± 0.02 against max_radius 0.12: rounding
    if r + dr > rmax:
        mit = p.item("max_radius")
        raise EvalError(f"{where}: radius {r:g} ± {dr:g} exceeds max_radius {rmax:g}",
                        mit.span if mit else rspan)
    seed_from, seed_until = _seed_steps(p, where)
    height, slope = _preferences(p, where)
    dens = _density(p, streams, f"the density of {where}", area) + list(eco_density)
    mat = p.first("material", symbolic=True)
    spec = ecosystem.SpeciesSpec(
        name=name, seedlings=seedlings, radius=r, growth=g, max_radius=rmax, radius_spread=dr,
        growth_spread=dg, vigor=p.num("vigor", 1.0, lo=0.0),
        shade_tolerance=p.num("shade_tolerance", 0.5, lo=0.0, hi=1.0),
        old_age=p.int("old_age", lo=0) if p.has("old_age") else None,
        prefer_height=height, prefer_slope_max=slope, density=_product(dens),
        seed_from=seed_from, seed_until=seed_until,
        spacing=p.num("spacing", lo=0.0, lo_open=True) if p.has("spacing") else None)
    material = ctx.material(mat[0], mat[1].args[0].value.span) if mat is not None else None
    return SpeciesDecl(spec, model.args[0].value, p, material, first.span)


def terrain_from_built(built: Built, name: str, span: SourceSpan | None) -> ecosystem.Terrain:
    """The ground samplers of a built terrain: ``built.extra["sampler"]``.

    Parameters
    ----------
    built : Built
        A built generator; its sampler has vectorised ``height(x, z) -> y`` and (optionally)
        ``slope(x, z) -> degrees`` and ``moisture(x, z)``, in scene coordinates, arrays (N,).
    name : str
        The object's name for messages.
    span : SourceSpan or None
        Where `on NAME` is written.

    Returns
    -------
    ecosystem.Terrain
        The kernel's samplers.
    """
    sampler = built.extra.get("sampler")
    height = getattr(sampler, "height", None)
    if sampler is None or not callable(height):
        raise EvalError(f"'{name}' cannot carry plants: it has no ground height to sample", span,
                        hint="`on` takes a terrain declaration; leave it out for flat ground")
    slope = getattr(sampler, "slope", None)
    moisture = getattr(sampler, "moisture", None)
    return ecosystem.Terrain(height=height, slope=slope if callable(slope) else None,
                             moisture=moisture if callable(moisture) else None)


def _flat(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    return np.zeros(np.shape(x))


FLAT = ecosystem.Terrain(height=_flat, slope=_flat)


def _ground(ctx: GenContext, p: Props, arg: ast.Arg) -> tuple[ecosystem.Terrain, str]:
    """Build the terrain named after `on` and take its samplers."""
    span = arg.value.span
    v = p.value(arg.value, symbols_ok=True)
    if isinstance(v, Symbol):
        raise EvalError(f"unknown terrain '{v.name}'", span,
                        hint=did_you_mean(v.name, ctx.resolver.visible_names()))
    if isinstance(v, DeclRef):
        v = v.call_value([], {}, span)
    if not isinstance(v, DeclInstance):
        raise EvalError(f"`on` takes a terrain, got {describe(v)}", span)
    kind = v.ref.decl.kind
    if kind not in GENERATORS:
        raise EvalError(f"'{v.ref.decl.name}' is a {kind}, which this procc cannot build yet",
                        span, hint="leave out `on …` to grow the plants on flat ground")
    name = ctx.ev.build(v, span)
    return terrain_from_built(ctx.ev.built[name], name, span), name


def _area(ctx: GenContext, p: Props) -> tuple[tuple[float, float, float, float],
                                              ecosystem.Terrain, str | None]:
    it = p.item("area")
    if it is None or len(it.args) < 2:
        raise EvalError(f"ecosystem '{ctx.decl.name}' needs an area",
                        it.span if it is not None else ctx.decl.name_span,
                        hint="for example: area [-20, -20] to [20, 20]")
    a, b = (as_vec(p.value(x.value), x.value.span, "area corner", 2) for x in it.args[:2])
    if not (b[0] > a[0] and b[1] > a[1]):
        raise EvalError(f"area [{a[0]:g}, {a[1]:g}] to [{b[0]:g}, {b[1]:g}] is empty: the "
                        "second corner must be larger in x and z", it.span)
    rest = it.args[2:]
    area = (float(a[0]), float(a[1]), float(b[0]), float(b[1]))
    if not rest:
        return area, FLAT, None
    on = rest[0].value
    if not (isinstance(on, ast.Bool) and on.value and len(rest) == 2):
        raise EvalError("after the area's corners write `on TERRAIN`", on.span,
                        hint="area [-20, -20] to [20, 20] on hills")
    terrain, name = _ground(ctx, p, rest[1])
    return area, terrain, name


def _lod(p: Props) -> tuple[float, ...]:
    it = p.item("lod")
    if it is None:
        return ()
    vals: list[float] = []
    for a in it.args:
        v = p.value(a.value)
        if isinstance(v, np.ndarray) and v.ndim == 1:
            vals += [float(c) for c in v]
        else:
            vals.append(as_float(v, a.value.span, "lod"))
    if not vals or vals[0] < 0 or any(b <= a for a, b in zip(vals, vals[1:])):
        raise EvalError("lod takes camera distances that grow: lod [30, 60]", it.span)
    return tuple(vals)


def read_ecosystem(ctx: GenContext, streams: _Streams) -> EcoDecl:
    """Read an ecosystem declaration into kernel structures."""
    decl = ctx.decl
    formals = frozenset(f.name for f in decl.formals or ())
    p = Props(_block(decl.body, formals), ctx.resolver, ctx.rng, decl.span,
              ctx.props.symbolic, ctx.props.defaults)
    steps = p.int("steps", lo=0, hi=100_000)
    area, terrain, ground = _area(ctx, p)
    eco_density = _density(p, streams, f"the density of '{decl.name}'", area)
    species: list[SpeciesDecl] = []
    seen: dict[str, SourceSpan] = {}
    for it in p.items("species"):
        sp = _read_species(it, ctx, formals, streams, eco_density, area)
        if sp.spec.name in seen:
            raise EvalError(f"species '{sp.spec.name}' is already defined (line "
                            f"{seen[sp.spec.name].line})", sp.span)
        seen[sp.spec.name] = sp.span
        species.append(sp)
    if not species:
        raise EvalError(f"ecosystem '{decl.name}' has no species", decl.name_span,
                        hint="add one: species grass { model plants.grass  seedlings 100 "
                             "radius 0.1 }")
    spec = ecosystem.EcosystemSpec(area=area, species=tuple(s.spec for s in species), steps=steps,
                                   terrain=terrain)
    return EcoDecl(spec, tuple(species), p.int("representatives", lo=1, hi=256), _lod(p),
                   ground)


# ---- simulation -------------------------------------------------------------------------------


def _simulate(ctx: GenContext, eco: EcoDecl, rng: np.random.Generator,
              steps: int | None = None) -> ecosystem.EcosystemResult:
    spec = eco.spec if steps is None else dataclasses.replace(eco.spec, steps=steps)
    limit = ctx.options.max_particles
    with progress.Progress(f"ecosystem {ctx.name}", max(spec.steps, 1)) as bar:
        try:
            return ecosystem.simulate(spec, rng, max_plants=limit, record_steps=True,
                                      on_step=lambda s, n: bar.update(s + 1))
        except ValueError as err:
            msg = str(err)
            if "limit of" in msg and "pairs" not in msg:
                raise LimitExceeded(f"ecosystem '{ctx.decl.name}': {msg}", ctx.decl.name_span,
                                    hint="lower seedlings, or raise the limit with "
                                         "--max-particles N") from None
            raise EvalError(f"ecosystem '{ctx.decl.name}': {msg}", ctx.decl.name_span) from None


# ---- model variants ---------------------------------------------------------------------------


def lod_instance(inst: DeclInstance, level: int, rng: np.random.Generator,
                 span: SourceSpan) -> DeclInstance:
    """The model at detail ``level``: its `age` (or `n`) rounded to a whole number and lowered
    by ``level``, but not below 1 (nor above its value); models without one are unchanged."""
    formals = {f.name: f for f in inst.ref.decl.formals or ()}
    pname = next((n for n in LOD_PARAMS if n in formals), None)
    if pname is None:
        return inst
    args = dict(inst.args)
    if pname in args:
        v = as_float(args[pname], span, f"the model's {pname}")
    elif formals[pname].default is not None:
        default = formals[pname].default
        v = as_float(eval_in(default, ChainResolver(args, inst.ref.scope), rng), span, pname)
    else:
        return inst
    whole = max(int(math.floor(v + 0.5)), 0)
    if level == 0 and (pname not in args or whole == v):
        return inst
    args[pname] = float(whole if level == 0 else max(min(whole, 1), whole - level))
    return inst.ref.call_value([], args, span)


def _bbox(v: object) -> np.ndarray:
    try:
        b = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        return _FALLBACK_BBOX
    return b if b.shape == (2, 3) and np.isfinite(b).all() else _FALLBACK_BBOX


def primitive_bbox(shape: ir.Shape) -> np.ndarray:
    """The (2, 3) bounding box of a primitive shape as the IR defines it."""
    if isinstance(shape, ir.Sphere):
        return np.array([[-1.0] * 3, [1.0] * 3]) * shape.radius
    if isinstance(shape, ir.Box):
        h = np.asarray(shape.size) / 2
        return np.array([-h, h])
    if isinstance(shape, (ir.Cylinder, ir.Cone)):
        r = shape.radius if isinstance(shape, ir.Cylinder) else max(shape.r1, shape.r2)
        return np.array([[-r, 0.0, -r], [r, shape.height, r]])
    if isinstance(shape, ir.Torus):
        r = shape.major + shape.minor
        return np.array([[-r, -shape.minor, -r], [r, shape.minor, r]])
    if isinstance(shape, ir.Mesh) and len(shape.vertices):
        return np.array([shape.vertices.min(axis=0), shape.vertices.max(axis=0)])
    return _FALLBACK_BBOX


def _primitive_key(cv: CallValue) -> str:
    def fmt(v: Value) -> str:
        if isinstance(v, np.ndarray):
            return "[" + ", ".join(f"{c:.9g}" for c in v.ravel().tolist()) + "]"
        return f"{v:.9g}" if isinstance(v, float) else repr(v)
    parts = [fmt(a) for a in cv.args] + [f"{k}: {fmt(v)}" for k, v in sorted(cv.kwargs.items())]
    return f"{cv.name}({', '.join(parts)})"


def declare_model(ctx: GenContext, value: Value, span: SourceSpan) -> Variant:
    """Build (once) the model a species names and return its declaration."""
    if isinstance(value, DeclRef):
        value = value.call_value([], {}, span)
    if isinstance(value, DeclInstance):
        if value.ref.decl.kind == "material":
            raise EvalError(f"'{value.ref.decl.name}' is a material, not a plant model", span)
        name = ctx.ev.build(value, span)
        built = ctx.ev.built[name]
        return Variant(name, built.placed.material, _bbox(built.stats.get("bbox")))
    if isinstance(value, CallValue) and value.name in PRIMITIVES and value.name != "plane":
        n = len(value.args) + len(value.kwargs)
        shape = make_primitive(value.name, list(value.args), dict(value.kwargs), span,
                               [span] * n, ctx.ev.program.main)
        key = _primitive_key(value)
        ctx.ev.declarations.setdefault(key, ir.Placed(shape, name=key, origin=span))
        return Variant(key, None, primitive_bbox(shape))
    if isinstance(value, Symbol):
        raise EvalError(f"unknown model '{value.name}'", span,
                        hint=did_you_mean(value.name, ctx.resolver.visible_names()) or
                        "import \"plants\" and write, e.g., model plants.tree(age: 7)")
    raise EvalError(f"a model must be a plant declaration or a primitive, got {describe(value)}",
                    span)


def _model_value(sp: SpeciesDecl, centre: np.ndarray) -> Value:
    env = {"radius": float(centre[0]), "age": float(centre[1]), "vigor": float(sp.spec.vigor)}
    return sp.props.value(sp.model, symbols_ok=True, env=env)


# ---- placement --------------------------------------------------------------------------------


def plant_transforms(pos: np.ndarray, scale: np.ndarray, yaw: np.ndarray, up: np.ndarray
                     ) -> np.ndarray:
    """Instance matrices ``translate(pos) @ tilt(up) @ rotate_y(yaw) @ scale``.

    Parameters
    ----------
    pos : (N, 3) float
        Base points on the ground.
    scale : (N,) float
        Uniform scale factors.
    yaw : (N,) float
        Turn about y in degrees (POV-Ray's ``rotate <0, yaw, 0>``).
    up : (N, 3) float
        Unit vectors the model's +y axis is tilted onto (shortest rotation).

    Returns
    -------
    (N, 4, 4) float
        Column-vector transforms, ``p' = M @ p``.
    """
    n = pos.shape[0]
    t = np.radians(yaw)
    ry = np.zeros((n, 3, 3))
    ry[:, 0, 0], ry[:, 0, 2], ry[:, 1, 1] = np.cos(t), np.sin(t), 1.0
    ry[:, 2, 0], ry[:, 2, 2] = -np.sin(t), np.cos(t)
    h = np.hypot(up[:, 0], up[:, 2])
    safe = np.where(h > 1e-15, h, 1.0)
    kx, kz = np.where(h > 1e-15, up[:, 2] / safe, 0.0), np.where(h > 1e-15, -up[:, 0] / safe, 0.0)
    km = np.zeros((n, 3, 3))                 # cross-product matrix of the axis (kx, 0, kz)
    km[:, 0, 1], km[:, 1, 0] = -kz, kz
    km[:, 1, 2], km[:, 2, 1] = -kx, kx
    sin, cos = h, up[:, 1]
    tilt = np.eye(3) + sin[:, None, None] * km + (1.0 - cos)[:, None, None] * (km @ km)
    out = np.zeros((n, 4, 4))
    out[:, :3, :3] = (tilt @ ry) * scale[:, None, None]
    out[:, :3, 3] = pos
    out[:, 3, 3] = 1.0
    return out


def _corners(b: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 3) of a box given as (2, 3) min and max."""
    idx = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    return b[idx, np.arange(3)]


@dataclass(frozen=True, slots=True)
class Placement:
    """Where every survivor is drawn: its variant, LOD level and instance matrix."""

    variants: tuple[Variant, ...]
    variant: np.ndarray          # (N,) int index into variants
    level: np.ndarray            # (N,) int LOD level (0 = full detail)
    cluster: np.ndarray          # (N,) int representative of the plant within its species
    transforms: np.ndarray       # (N, 4, 4)
    leaning: np.ndarray          # (N,) bool: grown toward the light (a model taking `light`)


def _clusters(eco: EcoDecl, res: ecosystem.EcosystemResult, rng: np.random.Generator
              ) -> tuple[np.ndarray, list[np.ndarray]]:
    """Representative of every plant (N,) and the centres (K_s, 2) of each species."""
    labels = np.zeros(len(res.x), dtype=np.int64)
    centres: list[np.ndarray] = []
    for s in range(len(eco.species)):       # per species: a handful
        sel = np.flatnonzero(res.species == s)
        if not sel.size:
            centres.append(np.zeros((0, 2)))
            continue
        feats = np.column_stack([res.radius[sel], res.age[sel].astype(float)])
        lab, cen = ecosystem.representatives(feats, eco.representatives, rng)
        labels[sel] = lab
        centres.append(cen)
    return labels, centres


def _levels(ctx: GenContext, eco: EcoDecl, res: ecosystem.EcosystemResult) -> np.ndarray:
    if not eco.lod:
        return np.zeros(len(res.x), dtype=np.int64)
    cam = ctx.ev.scene_settings().get("camera", ir.Camera())
    pts = np.column_stack([res.x, res.y, res.z])
    d = np.linalg.norm(pts - np.asarray(cam.location, dtype=float), axis=1)
    return ecosystem.lod_levels(d, np.asarray(eco.lod))


def takes_light(value: Value) -> bool:
    """Whether a model grows toward the light: a declaration with a `light` parameter that the
    species' `model` call leaves unset."""
    if not isinstance(value, DeclInstance):
        return False
    formals = {f.name for f in value.ref.decl.formals or ()}
    return LIGHT_PARAM in formals and LIGHT_PARAM not in dict(value.args)


def with_light(inst: DeclInstance, light: np.ndarray, span: SourceSpan) -> DeclInstance:
    """The model with its `light` parameter bound to ``light`` (3,)."""
    args = dict(inst.args)
    args[LIGHT_PARAM] = np.asarray(light, dtype=float)
    return inst.ref.call_value([], args, span)


def place_plants(ctx: GenContext, eco: EcoDecl, res: ecosystem.EcosystemResult,
                 cluster_rng: np.random.Generator, place_rng: np.random.Generator) -> Placement:
    """Cluster, declare the variants and compute every plant's instance matrix.

    Every (species, representative, LOD level) is declared upright first; the upright variants'
    heights decide which neighbours are taller (``ecosystem.lean_directions``).  A plant with a
    taller neighbour whose model takes `light` then uses that model built with
    ``light = LEAN_LIGHT`` and is turned about y so that the model's +x points away from its
    taller neighbours; any other plant leans by at most MAX_TILT degrees.  Variants left without
    plants are withdrawn from the scene when this call declared them."""
    labels, centres = _clusters(eco, res, cluster_rng)
    levels = _levels(ctx, eco, res)
    kmax = max([len(c) for c in centres] + [1])
    nl = len(eco.lod) + 1
    code = (res.species * kmax + labels) * nl + levels
    uniq, inverse = np.unique(code, return_inverse=True)
    inverse = inverse.ravel()
    before = set(ctx.ev.built) | set(ctx.ev.declarations)
    models: dict[tuple[int, int], Value] = {}
    values: list[Value] = []
    variants: list[Variant] = []
    for c in uniq.tolist():                 # per variant: species × representatives × levels
        s, rem = divmod(c, kmax * nl)
        k, lvl = divmod(rem, nl)
        sp = eco.species[s]
        if (s, k) not in models:
            models[(s, k)] = _model_value(sp, centres[s][k])
        value = models[(s, k)]
        if isinstance(value, DeclRef):
            value = value.call_value([], {}, sp.model.span)
        if isinstance(value, DeclInstance):
            value = lod_instance(value, lvl, ctx.rng, sp.model.span)
        values.append(value)
        variants.append(declare_model(ctx, value, sp.model.span))
    n = len(res.x)
    half = np.array([v.half_width for v in variants])[inverse] if n else np.zeros(0)
    rc = _centre_radius(centres, kmax)[res.species * kmax + labels] if n else np.zeros(0)
    scale = rc / half * np.clip(res.radius / np.where(rc > 0, rc, 1.0), *SCALE_CLAMP)
    up = _lean(res, variants, inverse)
    yaw = place_rng.uniform(0.0, 360.0, n)
    capable = np.array([takes_light(v) for v in values], dtype=bool)
    leaning = (np.hypot(up[:, 0], up[:, 2]) > 0) & capable[inverse]
    variant = inverse.astype(np.int64)
    for j in np.unique(inverse[leaning]).tolist():   # per leaning variant
        sp = eco.species[int(uniq[j] // (kmax * nl))]
        variants.append(declare_model(ctx, with_light(values[j], LEAN_LIGHT, sp.model.span),
                                      sp.model.span))
        variant[leaning & (inverse == j)] = len(variants) - 1
    if leaning.any():
        yaw[leaning] = np.degrees(np.arctan2(-up[leaning, 2], up[leaning, 0]))
        up[leaning] = (0.0, 1.0, 0.0)
    m = plant_transforms(np.column_stack([res.x, res.y, res.z]), scale, yaw, up)
    used, variant = np.unique(variant, return_inverse=True)
    kept = [variants[j] for j in used.tolist()]
    _withdraw(ctx, {v.ref for v in variants} - {v.ref for v in kept} - before)
    return Placement(tuple(kept), variant.ravel().astype(np.int64), levels, labels, m, leaning)


def _withdraw(ctx: GenContext, refs: set[str]) -> None:
    """Take back declarations this ecosystem built only to measure them (upright variants whose
    plants all lean)."""
    for ref in refs:
        ctx.ev.declarations.pop(ref, None)
        ctx.ev.built.pop(ref, None)


def _centre_radius(centres: list[np.ndarray], kmax: int) -> np.ndarray:
    """Centre radius of representative k of species s at index ``s * kmax + k``."""
    table = np.ones((len(centres), kmax))
    for s, c in enumerate(centres):         # per species
        table[s, :len(c)] = c[:, 0]
    return table.ravel()


def _lean(res: ecosystem.EcosystemResult, variants: list[Variant], inverse: np.ndarray
          ) -> np.ndarray:
    """Up vectors (N, 3) tilted at most MAX_TILT degrees away from taller neighbours; a
    plant's height is its radius times its variant's height per half-width."""
    if not len(res.x):
        return np.zeros((0, 3))
    per_radius = np.array([v.height / v.half_width for v in variants])
    return ecosystem.lean_directions(res.x, res.z, res.radius, inverse.astype(np.int64),
                                     height_per_radius=per_radius,
                                     lean=math.tan(math.radians(MAX_TILT)))


def _batches(eco: EcoDecl, res: ecosystem.EcosystemResult, pl: Placement) -> list[ir.Placed]:
    """One InstanceBatch per declared model and material."""
    order = np.argsort(pl.variant, kind="stable")
    bounds = np.searchsorted(pl.variant[order], np.arange(len(pl.variants) + 1))
    groups: dict[tuple[str, str | None], list[np.ndarray]] = {}
    origin: dict[tuple[str, str | None], SourceSpan] = {}
    for j, v in enumerate(pl.variants):     # per variant
        idx = order[bounds[j]:bounds[j + 1]]
        sp = eco.species[int(res.species[idx[0]])]
        key = (v.ref, sp.material or v.material)
        groups.setdefault(key, []).append(idx)
        origin.setdefault(key, sp.span)
    out = []
    for (ref, mat), parts in groups.items():
        idx = np.sort(np.concatenate(parts))
        out.append(ir.Placed(ir.InstanceBatch(ref, pl.transforms[idx]), material=mat,
                             origin=origin[(ref, mat)]))
    return out


def _extent(eco: EcoDecl, pl: Placement) -> list[list[float]]:
    """The scene bounding box of every plant's transformed model box."""
    if not len(pl.variant):
        x0, z0, x1, z1 = eco.spec.area
        return [[x0, 0.0, z0], [x1, 0.0, z1]]
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for j, v in enumerate(pl.variants):     # per variant
        m = pl.transforms[pl.variant == j]
        pts = np.einsum("nij,kj->nki", m[:, :3, :3], _corners(v.bbox)) + m[:, None, :3, 3]
        lo, hi = np.minimum(lo, pts.min(axis=(0, 1))), np.maximum(hi, pts.max(axis=(0, 1)))
    return [lo.tolist(), hi.tolist()]


def state_lines(res: ecosystem.EcosystemResult | ecosystem.Snapshot, names: tuple[str, ...]) -> str:
    """Survivors as JSON lines ``{"x", "y", "z", "radius", "species", "age"}``."""
    n = len(res.x)
    if n == 0:
        return ""
    label = np.array([json.dumps(s) for s in names], dtype=object)[res.species]
    rows = np.empty((n, 6), dtype=object)
    rows[:, 0], rows[:, 1], rows[:, 2] = res.x.tolist(), res.y.tolist(), res.z.tolist()
    rows[:, 3], rows[:, 4], rows[:, 5] = res.radius.tolist(), label, res.age.tolist()
    line = '{"x": %r, "y": %r, "z": %r, "radius": %r, "species": %s, "age": %d}\n'
    return (line * n) % tuple(rows.ravel().tolist())


@generator("ecosystem")
def build_ecosystem(ctx: GenContext) -> Built:
    """Simulate an ecosystem and instance its survivors (see the module docstring)."""
    field_rng, sim_rng, cluster_rng, place_rng = ctx.rng.spawn(4)
    field0, sim0 = copy.deepcopy(field_rng), copy.deepcopy(sim_rng)
    streams = _Streams(field_rng)
    eco = read_ecosystem(ctx, streams)
    if ctx.checking:                   # no simulation: each species' model is checked once
        for sp in eco.species:
            value = _model_value(sp, np.array([sp.spec.radius, float(eco.spec.steps)]))
            if isinstance(value, DeclRef):
                value = value.call_value([], {}, sp.model.span)
            if isinstance(value, DeclInstance):       # as placed: `age` made whole
                value = lod_instance(value, 0, ctx.rng, sp.model.span)
            declare_model(ctx, value, sp.model.span)
        return ctx.stand_in()
    res = _simulate(ctx, eco, sim_rng)
    pl = place_plants(ctx, eco, res, cluster_rng, place_rng)
    names = res.species_names
    counts = np.bincount(res.species, minlength=len(names))
    stats = {
        "name": ctx.name, "kind": "ecosystem", "plants": int(len(res.x)),
        "species": {n: int(c) for n, c in zip(names, counts.tolist())},
        "representatives": eco.representatives,
        "variants": len({v.ref for v in pl.variants}), "steps": eco.spec.steps,
        "leaning": int(pl.leaning.sum()),
        "ground": eco.ground or "flat", "bbox": _extent(eco, pl),
    }

    def dump_state(step: int | None) -> str:
        if step is None or step == eco.spec.steps:
            return state_lines(res, names)
        if not 0 <= step <= eco.spec.steps:
            raise EvalError(f"--step must be between 0 and {eco.spec.steps}")
        streams.field = copy.deepcopy(field0)
        return state_lines(_simulate(ctx, eco, copy.deepcopy(sim0), steps=step), names)

    placed = ir.Placed(ir.Group(tuple(_batches(eco, res, pl))), name=ctx.name,
                       origin=ctx.decl.span)
    return Built(placed, stats, {"result": res, "placement": pl, "ecosystem": eco,
                                 "dump_state": dump_state})


__all__ = ["build_ecosystem", "read_ecosystem", "terrain_from_built", "lod_instance",
           "declare_model", "plant_transforms", "place_plants", "primitive_bbox", "state_lines",
           "words_as_values", "field_function", "SpeciesDecl", "EcoDecl", "Variant", "Placement",
           "MODEL_NAMES", "FIELD_NAMES", "FLAT"]
