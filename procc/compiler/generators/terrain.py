"""Evaluate stage: `terrain`, `planet`, `cloud` and `rock` declarations, and the noise and terrain
functions usable in expressions (`perlin`, `simplex`, `fbm`, `diamond_square`, …).

Expression functions
--------------------
Registered in ``procc.compiler.expr.EXTERNAL_FUNCS`` when this module is imported (the evaluator
and ``procc eval`` import every generator module):

* ``perlin(x, y[, z])`` and ``simplex(x, y[, z])``: point noise (Perlin 2002, Gustavson).  With
  no coordinates (``perlin()``) they are sampled at the object's own coordinates (below).
* ``fbm(f, …)``, ``ridged(f, …)``, ``billow(f, …)``, ``warp(f, amount, …)``: fractal sums of a
  noise ``f`` (``perlin``, ``simplex`` or another of these calls, e.g. ``warp(fbm(simplex), 0.4)``),
  with named ``octaves``, ``gain``, ``lacunarity``, ``frequency`` (alias ``scale``), ``seed``, and
  ``offset``/``sharpness`` for ``ridged``.  Coordinates may follow ``f`` (``fbm(perlin, x, y)``);
  without them the function is sampled at the object's coordinates: a terrain's ``(x, z)`` in
  the unit square, a cloud's ``(x, y, z)`` in the unit cube.  ``frequency`` defaults to 4 for the
  outermost function sampled at implicit coordinates and to 1 otherwise.
* ``diamond_square(roughness: r)`` and ``midpoint_displacement(roughness: r)`` (also ``hurst``,
  ``sigma``, ``wrap``): a whole heightfield of the terrain's grid, scaled to [-1, 1].
* ``midpoint1d(x, roughness: r)`` (also ``levels``, ``hurst``, ``seed``): one 1D
  midpoint-displacement curve over x in [0, 1], scaled to [-1, 1] (a ridge line as a height).

A terrain with ``method triangles`` is built by midpoint displacement on a subdivided triangle
mesh (``levels``, ``roughness``) instead of a ``height`` expression.

Noise permutation seed: ``seed:`` if given; inside a terrain or cloud a seed drawn from the
object's random stream (its name and ``seed``); elsewhere 0, Perlin's own table.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from procc.compiler.generators import declare
from procc.compiler import ir
from procc.compiler.plugin import Built, GenContext, generator
from procc.compiler.expr import (EXTERNAL_FUNCS, SYMBOL_FUNCS, Compiled, Ctx, ExprCompiler, Symbol,
                                 Value, describe, did_you_mean)
from procc.compiler.kernels import noise
from procc.compiler.kernels.heightfield import grid_cell
from procc.compiler.kernels import terrain
from procc.compiler.props import Props, as_float, as_vec
from procc.dsl import ast
from procc.errors import EvalError, LimitExceeded, SourceSpan


TERRAIN = declare("terrain", {
    "size": None, "resolution": 257, "height": None, "material": None, "seed": None,
    "erosion": None, "water": None, "smooth": True, "export": False, "method": "grid",
    "levels": 8, "roughness": 0.5,
}, blocks={"material": {}, "erosion": {k: None for k in (
    "kind", "iterations", "rate", "talus", "rain", "solubility", "evaporation", "capacity")}},
   symbolic={"material", "erosion", "method", "kind"}, runtime={("terrain", "height"): {"x", "z"}})

PLANET = declare("planet", {
    "radius": 10.0, "faults": 1000, "amplitude": None, "subdivisions": 6, "seed": None,
    "material": None, "water": None,
}, symbolic={"material"})

CLOUD = declare("cloud", {
    "size": None, "density": None, "resolution": 64, "seed": None, "color": (1.0, 1.0, 1.0),
    "material": None,
}, symbolic={"material"}, runtime={("cloud", "density"): {"x", "y", "z"}})

ROCK = declare("rock", {
    "size": None, "roughness": 0.5, "depth": 4, "seed": None, "material": None,
    "amplitude": 0.12, "smooth": True,
}, symbolic={"material"})

# ---- noise functions in expressions ------------------------------------------------------------

_BASES = ("perlin", "simplex")
_COMMON_KW = ("octaves", "gain", "lacunarity", "frequency", "scale", "seed")
_COMBINATOR_KW: dict[str, tuple[str, ...]] = {
    "fbm": _COMMON_KW, "billow": _COMMON_KW, "ridged": _COMMON_KW + ("offset", "sharpness"),
    "warp": _COMMON_KW + ("amount",),
}
_BASIS_KW = ("seed", "frequency", "scale")
_GRID_KW = ("roughness", "hurst", "sigma", "wrap")
_IMPLICIT_FREQUENCY = 4.0
_MAX_NOISE_SEED = 2**31 - 1

NoiseFn = Callable[..., np.ndarray]


@dataclass(frozen=True, slots=True)
class NoiseSpec:
    """One node of a noise graph: a basis (perlin/simplex) or a combinator over ``inner``."""

    kind: str
    inner: "NoiseSpec | None"
    kwargs: dict[str, Compiled]
    span: SourceSpan
    kw_spans: dict[str, SourceSpan] = field(default_factory=dict)


def _compile_kwargs(compiler: ExprCompiler, e: ast.Call, allowed: tuple[str, ...]
                    ) -> tuple[dict[str, Compiled], dict[str, SourceSpan]]:
    out: dict[str, Compiled] = {}
    spans: dict[str, SourceSpan] = {}
    for k, v in e.kwargs:
        if k not in allowed:
            raise EvalError(f"{e.name.dotted}() has no parameter '{k}'", v.span,
                            hint=did_you_mean(k, list(allowed)) or
                            f"its parameters are: {', '.join(allowed)}")
        if k in out:
            raise EvalError(f"{e.name.dotted}() got '{k}' twice", v.span)
        out[k] = compiler.compile(v)
        spans[k] = v.span
    return out, spans


def _spec(compiler: ExprCompiler, node: ast.Expr, outer: str) -> NoiseSpec:
    """Read the noise-function argument of ``outer`` (a basis name or a combinator call)."""
    if isinstance(node, ast.Name) and len(node.parts) == 1 and node.parts[0] in _BASES:
        return NoiseSpec(node.parts[0], None, {}, node.span)
    if isinstance(node, ast.Call) and node.name.dotted in _BASES and not node.args:
        kw, spans = _compile_kwargs(compiler, node, _BASIS_KW)
        return NoiseSpec(node.name.dotted, None, kw, node.span, spans)
    if isinstance(node, ast.Call) and node.name.dotted in _COMBINATOR_KW:
        return _combinator(compiler, node, nested=True)[0]
    raise EvalError(f"{outer}() sums a noise function: its first argument must be perlin, simplex "
                    f"or a call like fbm(perlin), ridged(simplex), billow(…), warp(…)", node.span)


def _combinator(compiler: ExprCompiler, e: ast.Call, nested: bool
                ) -> tuple[NoiseSpec, list[Compiled]]:
    """A combinator call: its spec and the compiled explicit coordinates (top level only)."""
    name = e.name.dotted
    if not e.args:
        raise EvalError(f"{name}() needs a noise function to sum: {name}(perlin) or "
                        f"{name}(simplex)", e.span)
    kw, spans = _compile_kwargs(compiler, e, _COMBINATOR_KW[name])
    rest = list(e.args[1:])
    if name == "warp" and rest and "amount" not in kw:
        kw["amount"] = compiler.compile(rest[0])
        spans["amount"] = rest[0].span
        rest = rest[1:]
    if rest and nested:
        raise EvalError("a noise function inside another takes no coordinates", rest[0].span)
    if rest and len(rest) not in (2, 3):
        raise EvalError(f"{name}() takes 2 or 3 coordinates after the noise function, got "
                        f"{len(rest)}", e.span)
    inner = _spec(compiler, e.args[0], name)
    return NoiseSpec(name, inner, kw, e.span, spans), [compiler.compile(a) for a in rest]


def _kw_float(spec: NoiseSpec, ctx: Ctx, key: str, default: float) -> float:
    fn = spec.kwargs.get(key)
    if fn is None:
        return default
    return as_float(fn(ctx), spec.kw_spans.get(key, spec.span), f"{spec.kind} {key}")


def _kw_int(spec: NoiseSpec, ctx: Ctx, key: str, default: int, lo: int, hi: int) -> int:
    v = _kw_float(spec, ctx, key, float(default))
    span = spec.kw_spans.get(key, spec.span)
    if v != round(v) or not lo <= v <= hi:
        raise EvalError(f"{spec.kind}() {key} must be a whole number from {lo} to {hi}, got {v:g}",
                        span)
    return int(v)


def _seed(spec: NoiseSpec, ctx: Ctx) -> int:
    if "seed" in spec.kwargs:
        return _kw_int(spec, ctx, "seed", 0, 0, _MAX_NOISE_SEED)
    return int(ctx.extra.get("noise_seed", 0))


def _frequency(spec: NoiseSpec, ctx: Ctx, default: float) -> float:
    key = "frequency" if "frequency" in spec.kwargs else "scale"
    f = _kw_float(spec, ctx, key, default)
    if not f > 0:
        raise EvalError(f"{spec.kind}() {key} must be > 0, got {f:g}",
                        spec.kw_spans.get(key, spec.span))
    return f


def noise_function(spec: NoiseSpec, ctx: Ctx, default_frequency: float = 1.0) -> NoiseFn:
    """The vectorised function ``f(x, y[, z])`` of a noise graph (kwargs evaluated in ``ctx``)."""
    freq = _frequency(spec, ctx, default_frequency)
    seed = _seed(spec, ctx)
    if spec.inner is None:
        basis = noise.perlin if spec.kind == "perlin" else noise.simplex

        def base(x: np.ndarray, y: np.ndarray, z: np.ndarray | None = None) -> np.ndarray:
            if z is None:
                return noise.perlin(x * freq, y * freq, 0.0, seed=seed) if basis is noise.perlin \
                    else noise.simplex(x * freq, y * freq, seed=seed)
            return basis(x * freq, y * freq, z * freq, seed=seed)
        return base
    inner = noise_function(spec.inner, ctx)
    params: dict[str, Any] = {
        "octaves": _kw_int(spec, ctx, "octaves", 1 if spec.kind == "warp" else 6, 1, 32),
        "gain": _kw_float(spec, ctx, "gain", 0.5),
        "lacunarity": _kw_float(spec, ctx, "lacunarity", 2.0),
    }
    if spec.kind == "ridged":
        params["offset"] = _kw_float(spec, ctx, "offset", 1.0)
        params["sharpness"] = _kw_float(spec, ctx, "sharpness", 2.0)
    kernel = {"fbm": noise.fbm, "ridged": noise.ridged, "billow": noise.billow,
              "warp": noise.warp}[spec.kind]
    amount = _kw_float(spec, ctx, "amount", 0.5) if spec.kind == "warp" else 0.0

    def combined(x: np.ndarray, y: np.ndarray, z: np.ndarray | None = None) -> np.ndarray:
        zz = None if z is None else z * freq
        if spec.kind == "warp":
            return noise.warp(inner, x * freq, y * freq, zz, amount, **params)
        return kernel(inner, x * freq, y * freq, zz, **params)
    return combined


def implicit_coordinates(ctx: Ctx, span: SourceSpan, what: str
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The object's own sample points: a terrain's (x, z), a cloud's (x, y, z)."""
    coords = ctx.extra.get("coords")
    if coords == "xz":
        return ctx.env["x"], ctx.env["z"], None
    if coords == "xyz":
        return ctx.env["x"], ctx.env["y"], ctx.env["z"]
    raise EvalError(f"{what} has no points to sample here", span,
                    hint=f"give it coordinates, like {what.rstrip('()')}(perlin, 1.5, 2.5), or "
                         f"use it in a terrain's height or a cloud's density")


def _coords(vals: list[Value], span: SourceSpan) -> list[np.ndarray]:
    out = []
    for v in vals:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.floating,
                                                                  np.ndarray)):
            raise EvalError(f"noise coordinates must be numbers, got {describe(v)}", span)
        out.append(np.asarray(v, dtype=float))
    return out


def _result(v: np.ndarray) -> Value:
    a = np.asarray(v, dtype=float)
    return float(a) if a.ndim == 0 else a


def _combinator_hook(compiler: ExprCompiler, e: ast.Call, args: list[Compiled],
                     kwargs: list[tuple[str, Compiled]]) -> Compiled:
    spec, coord_fns = _combinator(compiler, e, nested=False)
    span = e.span

    def run(ctx: Ctx) -> Value:
        if coord_fns:
            pts = _coords([c(ctx) for c in coord_fns], span)
            fn = noise_function(spec, ctx, 1.0)
        else:
            pts = list(c for c in implicit_coordinates(ctx, span, f"{spec.kind}()")
                       if c is not None)
            fn = noise_function(spec, ctx, _IMPLICIT_FREQUENCY)
        return _result(fn(*pts))
    return run


def _basis_hook(compiler: ExprCompiler, e: ast.Call, args: list[Compiled],
                kwargs: list[tuple[str, Compiled]]) -> Compiled:
    name = e.name.dotted
    if len(args) not in (0, 2, 3):
        raise EvalError(f"{name}() takes 2 or 3 coordinates (x, y[, z]), got {len(args)}", e.span)
    kw, spans = _compile_kwargs(compiler, e, _BASIS_KW)
    spec = NoiseSpec(name, None, kw, e.span, spans)
    span = e.span

    def run(ctx: Ctx) -> Value:
        seed = _seed(spec, ctx)
        if not args:
            x, y, z = implicit_coordinates(ctx, span, f"{name}()")
            return _result(noise_function(spec, ctx, _IMPLICIT_FREQUENCY)(x, y, z))
        pts = _coords([a(ctx) for a in args], span)
        freq = _frequency(spec, ctx, 1.0)
        pts = [p * freq for p in pts]
        if name == "perlin":
            return _result(noise.perlin(*pts, seed=seed))
        return _result(noise.simplex(*pts, seed=seed))
    return run


def _ground_hook(compiler: ExprCompiler, e: ast.Call, args: list[Compiled],
                 kwargs: list[tuple[str, Compiled]]) -> Compiled:
    """``height(T, x, z)``: the height of terrain T at (x, z); ``normal(T, x, z)``: its unit
    normal there, both in the terrain's own frame (the scene's when it is placed as it is).
    x and z may be per-instance values (``repeat``, a `place … count`).  T is built (once) for
    it; in check mode, where nothing is built, the height is 0 and the normal straight up."""
    name = e.name.dotted
    if len(args) != 3 or kwargs or not isinstance(e.args[0], ast.Name):
        raise EvalError(f"{name} takes a terrain and a point on the ground: "
                        f"{name}(valley, x, z)", e.span)
    target, span = e.args[0], e.span
    x_fn, z_fn = args[1], args[2]

    def sampler() -> TerrainSampler | None:
        from procc.compiler.plugin import EVALUATING
        from procc.compiler.scope import DeclRef
        ev = EVALUATING.get()
        ref = compiler.resolver.lookup(target.parts, target.span)
        if not isinstance(ref, DeclRef) or ref.decl.kind != "terrain":
            what = f"the {ref.decl.kind} '{ref.decl.name}'" if isinstance(ref, DeclRef) \
                else describe(ref)
            raise EvalError(f"{name}() takes a terrain declaration, not {what}", target.span)
        if ev is None or ev.options.check_only:
            return None
        key = ev.build(ref.call_value([], {}, target.span), target.span)
        return ev.built[key].extra.get("sampler")

    def run(ctx: Ctx) -> Value:
        s = sampler()
        x, z = (np.asarray(_num_arg(f(ctx), span), dtype=float) for f in (x_fn, z_fn))
        if name == "height":
            return _result(s.height(x, z) if s is not None else np.zeros(np.broadcast(x, z).shape))
        shape = np.broadcast(x, z).shape
        if s is None:
            return _result(np.broadcast_to(np.array([0.0, 1.0, 0.0]), shape + (3,)).copy())
        d = 1e-3 * min(s.size[0], s.size[2])
        gx = (s.height(x + d, z) - s.height(x - d, z)) / (2 * d)
        gz = (s.height(x, z + d) - s.height(x, z - d)) / (2 * d)
        n = np.stack([-gx, np.ones(shape), -gz], axis=-1)
        return _result(n / np.linalg.norm(n, axis=-1, keepdims=True))
    return run


def _num_arg(v: Value, span: SourceSpan) -> Value:
    if isinstance(v, (int, float, np.floating)) or (isinstance(v, np.ndarray) and v.ndim <= 1):
        return v
    raise EvalError(f"expected a coordinate (a number), got {describe(v)}", span)


def _resample(h: np.ndarray, n: int) -> np.ndarray:
    """Bilinear resampling of a square (m, m) grid to (n, n), corners kept."""
    m = h.shape[0]
    if m == n:
        return h
    t = np.linspace(0.0, m - 1.0, n)
    i = np.minimum(np.floor(t).astype(np.int64), m - 2)
    f = t - i
    rows = h[i] * (1 - f)[:, None] + h[i + 1] * f[:, None]
    return rows[:, i] * (1 - f)[None, :] + rows[:, i + 1] * f[None, :]


def _grid_hook(compiler: ExprCompiler, e: ast.Call, args: list[Compiled],
               kwargs: list[tuple[str, Compiled]]) -> Compiled:
    name = e.name.dotted
    if len(args) > 1:
        raise EvalError(f"{name}() takes only named arguments (roughness: r), and at most the "
                        f"roughness by position", e.span)
    kw, spans = _compile_kwargs(compiler, e, _GRID_KW)
    if args:
        if "roughness" in kw:
            raise EvalError(f"{name}() got 'roughness' twice", e.span)
        kw["roughness"] = args[0]
        spans["roughness"] = e.args[0].span
    spec = NoiseSpec(name, None, kw, e.span, spans)
    span = e.span

    def run(ctx: Ctx) -> Value:
        n = ctx.extra.get("grid")
        if n is None:
            raise EvalError(f"{name}() makes a whole heightfield, so it only works in a "
                            f"terrain's height", span)
        rough = _kw_float(spec, ctx, "roughness", 0.5)
        hurst = _kw_float(spec, ctx, "hurst", 0.0) if "hurst" in kw else None
        sigma = _kw_float(spec, ctx, "sigma", 1.0)
        rng = ctx.extra.get("rng", ctx.rng)
        levels = max(1, math.ceil(math.log2(n - 1)))
        if name == "diamond_square":
            wrap = bool(_kw_float(spec, ctx, "wrap", 0.0))
            h = terrain.diamond_square(levels, rough, rng, wrap=wrap, hurst=hurst, sigma=sigma)
        else:
            if "wrap" in kw:
                raise EvalError("midpoint_displacement() cannot wrap; use diamond_square(wrap: on)",
                                spans["wrap"])
            h = terrain.midpoint_displacement_2d(levels, rough, rng, hurst=hurst, sigma=sigma)
        return (terrain.normalise(_resample(h, n)) * 2.0 - 1.0).reshape(-1)
    return run


_PROFILE_KW = ("roughness", "hurst", "levels", "seed")
_PROFILE_LEVELS = 10


@functools.lru_cache(maxsize=32)
def midpoint_profile(seed: int, levels: int, roughness: float) -> np.ndarray:
    """The 1D midpoint-displacement curve of ``midpoint1d``: ``2**levels + 1`` samples over
    [0, 1] from the stream ``default_rng(seed)``, rescaled to [-1, 1] (read-only, memoised: one
    curve however often an expression samples it)."""
    h = terrain.midpoint_displacement_1d(levels, roughness, np.random.default_rng(seed))
    out = terrain.normalise(h) * 2.0 - 1.0
    out.flags.writeable = False
    return out


def _profile_hook(compiler: ExprCompiler, e: ast.Call, args: list[Compiled],
                  kwargs: list[tuple[str, Compiled]]) -> Compiled:
    if len(args) not in (1, 2):
        raise EvalError(f"midpoint1d() takes a position x in [0, 1] (and the roughness): "
                        f"midpoint1d(x, roughness: 0.5), got {len(args)} arguments", e.span)
    kw, spans = _compile_kwargs(compiler, e, _PROFILE_KW)
    if len(args) == 2:
        if "roughness" in kw:
            raise EvalError("midpoint1d() got 'roughness' twice", e.span)
        kw["roughness"] = args[1]
        spans["roughness"] = e.args[1].span
    spec = NoiseSpec("midpoint1d", None, kw, e.span, spans)
    x_fn, x_span = args[0], e.args[0].span

    def run(ctx: Ctx) -> Value:
        (x,) = _coords([x_fn(ctx)], x_span)
        if "hurst" in kw:
            if "roughness" in kw:
                raise EvalError("midpoint1d() takes roughness or hurst, not both", spans["hurst"])
            hurst = _kw_float(spec, ctx, "hurst", 1.0)
            if not hurst > 0:
                raise EvalError(f"midpoint1d() hurst must be > 0, got {hurst:g}", spans["hurst"])
            rough = 2.0 ** -hurst
        else:
            rough = _kw_float(spec, ctx, "roughness", 0.5)
            if not 0.0 < rough < 1.0:
                raise EvalError(f"midpoint1d() roughness must be between 0 and 1 (exclusive), "
                                f"got {rough:g}", spans.get("roughness", e.span))
        levels = _kw_int(spec, ctx, "levels", _PROFILE_LEVELS, 1, 20)
        curve = midpoint_profile(_seed(spec, ctx), levels, rough)
        return _result(np.interp(np.clip(x, 0.0, 1.0), np.linspace(0.0, 1.0, curve.size),
                                 curve))
    return run


def _register() -> None:
    for name in _BASES:
        EXTERNAL_FUNCS[name] = _basis_hook
    for name in _COMBINATOR_KW:
        EXTERNAL_FUNCS[name] = _combinator_hook
    for name in ("diamond_square", "midpoint_displacement"):
        EXTERNAL_FUNCS[name] = _grid_hook
    EXTERNAL_FUNCS["midpoint1d"] = _profile_hook
    EXTERNAL_FUNCS["height"] = _ground_hook
    EXTERNAL_FUNCS["normal"] = _ground_hook
    # bare `perlin` / `simplex` as a function argument: `fbm(simplex, octaves: 6)`
    SYMBOL_FUNCS.update(_BASES)


_register()


def sample_field(p: Props, item: ast.Item, rng: np.random.Generator, env: dict[str, np.ndarray],
                 extra: dict[str, Any], what: str) -> np.ndarray:
    """Evaluate a field expression (``height``, ``density``) at flattened sample points.

    Returns
    -------
    ndarray, shape (P,) with P the length of the env arrays
    """
    expr = item.args[0].value if item.args else None
    if expr is None:
        raise EvalError(f"'{item.key}' needs an expression", item.span)
    npts = len(next(iter(env.values())))
    fn = ExprCompiler(p.resolver, runtime=frozenset(env)).compile(expr)
    v = fn(Ctx(env=env, n=npts, rng=rng, extra=extra))
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.floating,
                                                              np.ndarray)):
        raise EvalError(f"{what} must be a number at each point, got {describe(v)}", expr.span)
    a = np.asarray(v, dtype=float)
    if a.ndim > 1 or (a.ndim == 1 and a.shape[0] != npts):
        raise EvalError(f"{what} must be one number at each point, got {describe(v)}", expr.span)
    a = np.broadcast_to(a, (npts,)).copy()
    if not np.isfinite(a).all():
        raise EvalError(f"{what} is not finite at some points", expr.span)
    return a


# ---- shared helpers ---------------------------------------------------------------------------


def _noise_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(1, _MAX_NOISE_SEED))


def _bbox(v: np.ndarray) -> list[list[float]]:
    return [v.min(axis=0).tolist(), v.max(axis=0).tolist()]


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of a triangle mesh, shape (V, 3), unit length."""
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    acc = np.zeros_like(v)
    for k in range(3):
        np.add.at(acc, f[:, k], fn)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    return acc / np.where(length > 0, length, 1.0)


def mesh_volume(v: np.ndarray, f: np.ndarray) -> float:
    """Signed volume of a closed mesh wound outwards (divergence theorem)."""
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6)


def is_closed(f: np.ndarray) -> bool:
    """Every edge is used exactly twice, once in each direction (closed, consistently wound)."""
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    fwd = np.unique(e, axis=0)
    back = np.unique(e[:, ::-1], axis=0)
    return len(fwd) == len(e) and np.array_equal(fwd, back)


def _material_or(ctx: GenContext, p: Props, default: ir.Material) -> str:
    got = p.first("material", symbolic=True)
    if got is not None:
        return ctx.material(got[0], got[1].args[0].value.span)
    ctx.ev.materials.setdefault(default.name, default)
    return default.name


# Peak bytes a terrain allocates per height sample (measured: about 225 for `resolution 1001`
# and 236 for `method triangles levels 10`): the grid, vertices, normals, faces, colours,
# slopes and the temporaries of the subdivision.
TERRAIN_BYTES_PER_VERTEX = 256
CLOUD_BYTES_PER_CELL = 160      # the sample coordinates, the noise octaves' temporaries


def _check_triangles(ctx: GenContext, count: int, span: SourceSpan | None, what: str) -> None:
    limit = ctx.options.max_triangles
    if count > limit:
        raise LimitExceeded(f"{what} would have {count:,} triangles, more than the limit of "
                            f"{limit:,}", span, hint="lower its resolution or subdivisions")


def _positive_size(p: Props, default: tuple[float, float, float]) -> np.ndarray:
    it = p.item("size")
    if it is None:
        return np.array(default, dtype=float)
    v = p.value(it.args[0].value) if it.args else None
    span = it.args[0].value.span if it.args else it.span
    s = as_vec(v, span, "size", 3)
    if (s <= 0).any():
        raise EvalError("size must be > 0 in every direction", span)
    return s


# ---- colours ----------------------------------------------------------------------------------

# Linear RGB (the POV-Ray backend renders with assumed_gamma 1): darker than they read in sRGB.
NAMED_COLORS: dict[str, tuple[float, float, float]] = {
    "sand": (0.56, 0.45, 0.28), "beach": (0.62, 0.52, 0.34), "grass": (0.12, 0.24, 0.05),
    "forest": (0.05, 0.12, 0.03), "dirt": (0.24, 0.17, 0.10), "soil": (0.20, 0.14, 0.08),
    "rock": (0.26, 0.23, 0.21), "stone": (0.36, 0.34, 0.31), "snow": (0.92, 0.93, 0.98),
    "ice": (0.70, 0.82, 0.92), "water": (0.05, 0.14, 0.22), "mud": (0.16, 0.12, 0.07),
}
_DEFAULT_BANDS = ((0.0, "sand"), (0.12, "grass"), (0.45, "forest"), (0.62, "rock"),
                  (0.82, "snow"))
_QUANT = 128.0          # colour quantisation: POV-Ray writes one texture per distinct colour


def _band_color(ctx: GenContext, v: Value, span: SourceSpan, resolver: Any) -> np.ndarray:
    if isinstance(v, np.ndarray):
        c = as_vec(v, span, "band colour", 3)
        if ((c < 0) | (c > 1)).any():
            raise EvalError("colour components must be between 0 and 1", span)
        return c
    if isinstance(v, Symbol):
        if v.name in NAMED_COLORS:
            return np.array(NAMED_COLORS[v.name])
        raise EvalError(f"unknown material '{v.name}'", span,
                        hint=did_you_mean(v.name, list(NAMED_COLORS) + resolver.visible_names())
                        or f"name a material, a colour [r, g, b], or one of: "
                           f"{', '.join(NAMED_COLORS)}")
    name = ctx.material(v, span)
    return np.array(ctx.ev.materials[name].color)


def read_bands(ctx: GenContext, p: Props, item: ast.Item | None
               ) -> tuple[np.ndarray, np.ndarray]:
    """``by_height { 0.0 sand  0.15 grass … }`` -> thresholds (B,) and colours (B, 3)."""
    if item is None or item.block is None:
        return (np.array([t for t, _ in _DEFAULT_BANDS]),
                np.array([NAMED_COLORS[n] for _, n in _DEFAULT_BANDS]))
    args = [a for b in p.sub(item.block).bare() for a in b.args]
    if not args or len(args) % 2:
        raise EvalError("by_height { … } takes pairs: a height from 0 to 1, then a material",
                        item.block.span)
    ts, cols = [], []
    for k in range(0, len(args), 2):
        t_arg, m_arg = args[k].value, args[k + 1].value
        t = as_float(p.value(t_arg), t_arg.span, "band height")
        if ts and t <= ts[-1]:
            raise EvalError(f"band heights must increase: {t:g} comes after {ts[-1]:g}",
                            t_arg.span)
        ts.append(t)
        cols.append(_band_color(ctx, p.value(m_arg, symbols_ok=True), m_arg.span, p.resolver))
    return np.array(ts), np.array(cols)


def band_colors(h: np.ndarray, thresholds: np.ndarray, colors: np.ndarray,
                width: float = 0.04) -> np.ndarray:
    """Colour of each normalised height: band colours with soft edges of ``width``, (..., 3)."""
    if len(thresholds) == 1:
        return np.broadcast_to(colors[0], h.shape + (3,)).copy()
    gaps = np.diff(thresholds)
    w = min(width, 0.45 * float(gaps.min()))
    xs = np.repeat(thresholds[1:], 2) + np.tile([-w, w], len(thresholds) - 1)
    cs = np.repeat(colors, 2, axis=0)[1:-1]
    return np.stack([np.interp(h, xs, cs[:, k]) for k in range(3)], axis=-1)


def quantise(c: np.ndarray) -> np.ndarray:
    """Colours rounded to steps of 1/128 and clipped to [0, 1] (few distinct POV textures)."""
    return np.clip(np.round(c * _QUANT) / _QUANT, 0.0, 1.0)


# ---- terrain ----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class TerrainSampler:
    """Height and slope of a built terrain at scene points (x, z), by bilinear interpolation.

    The terrain spans ``[-sx/2, sx/2] × [-sz/2, sz/2]`` in x and z and ``[0, sy]`` in y, in the
    terrain's own frame (the scene's, when it is placed without a transform).  Points outside
    take the value of the nearest border sample.
    """

    heights: np.ndarray        # (n, n) y in scene units; row = z, column = x
    slopes: np.ndarray         # (n, n) slope in degrees
    size: tuple[float, float, float]
    water_level: float | None = None

    def _sample(self, grid: np.ndarray, x: Any, z: Any) -> np.ndarray:
        sx, _, sz = self.size
        xa, za = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
        cell = grid_cell(xa.reshape(-1), za.reshape(-1), grid.shape, sx, sz)
        return cell.bilinear(grid).reshape(xa.shape)

    def height(self, x: Any, z: Any) -> np.ndarray:
        """Terrain height y at (x, z); arrays broadcast, result has their shape."""
        return self._sample(self.heights, x, z)

    def slope(self, x: Any, z: Any) -> np.ndarray:
        """Terrain slope in degrees (0 flat, 90 vertical) at (x, z)."""
        return self._sample(self.slopes, x, z)

    def moisture(self, x: Any, z: Any) -> np.ndarray:
        """A wetness in [0, 1]: 1 at the water line (or the lowest ground), 0 at the top."""
        top = float(self.heights.max())
        low = self.water_level if self.water_level is not None else float(self.heights.min())
        if top <= low:
            return np.ones(np.broadcast_shapes(np.shape(x), np.shape(z)))
        return np.clip(1.0 - (self.height(x, z) - low) / (top - low), 0.0, 1.0)


def _height_grid(ctx: GenContext, p: Props, n: int) -> np.ndarray:
    """The normalised (n, n) heightfield of the terrain's ``height`` expression."""
    t = np.linspace(0.0, 1.0, n)
    xx, zz = np.meshgrid(t, t)
    env = {"x": xx.reshape(-1), "z": zz.reshape(-1)}
    extra = {"grid": n, "rng": ctx.rng, "coords": "xz", "noise_seed": _noise_seed(ctx.rng)}
    it = p.item("height")
    if it is None:
        seed = extra["noise_seed"]
        h = noise.fbm(lambda a, b: noise.perlin(a, b, 0.0, seed=seed), 4 * env["x"], 4 * env["z"],
                      octaves=6, gain=0.5)
    else:
        h = sample_field(p, it, ctx.rng, env, extra, "the height")
    return terrain.normalise(h.reshape(n, n))


_EROSION_WORDS = ("kind", "iterations", "rate", "talus", "rain", "solubility", "evaporation",
                  "capacity")


def _one_value_each(p: Props, words: tuple[str, ...], where: str) -> None:
    """Every property of the block takes one value: a stray word after it is a misspelt
    property (``kind thermal  talsu 30`` reads as kind with three values)."""
    for it in p.entries:
        if isinstance(it, ast.Item) and it.key is not None and len(it.args) > 1:
            extra = it.args[1].value
            if isinstance(extra, ast.Name):
                raise EvalError(f"'{extra.dotted}' is not a property of {where}", extra.span,
                                hint=did_you_mean(extra.dotted, list(words)))
            raise EvalError(f"'{it.key}' takes one value", it.args[1].value.span)


def _erode(ctx: GenContext, p: Props, h: np.ndarray, size: np.ndarray) -> tuple[np.ndarray,
                                                                                   list[str]]:
    done = []
    n = h.shape[0]
    cell = float(min(size[0], size[2])) / (n - 1)
    for it in p.items("erosion"):
        ep = p.sub(it.block, it.span)
        _one_value_each(ep, _EROSION_WORDS, "erosion")
        kind = "thermal"
        k_it = ep.item("kind")
        if k_it is not None and k_it.args and isinstance(k_it.args[0].value, ast.Name) and \
                k_it.args[0].value.dotted in ("thermal", "hydraulic"):
            kind = k_it.args[0].value.dotted
        else:
            kind = ep.sym("kind", "thermal", ("thermal", "hydraulic"))
        iters = ep.int("iterations", 50, lo=0, hi=100_000)
        iters = min(iters, 1) if ctx.checking else iters
        if kind == "thermal":
            talus = ep.num("talus", 35.0, lo=0.0, hi=89.0)
            rate = ep.num("rate", 0.25, lo=0.0, hi=0.5, lo_open=True)
            h = terrain.thermal_erosion(h, iters, math.tan(math.radians(talus)) * cell / size[1],
                                        rate)
        else:
            res = terrain.hydraulic_erosion(h, iters, ep.num("rain", 0.01, lo=0.0),
                                            ep.num("solubility", 0.01, lo=0.0, hi=1.0),
                                            ep.num("evaporation", 0.5, lo=0.0, hi=1.0), ctx.rng,
                                            capacity=ep.num("capacity", 0.01, lo=0.0))
            h = res.height
        done.append(f"{kind} {iters}")
    return (terrain.normalise(h) if done else h), done


def _water_level(p: Props) -> tuple[float | None, ast.Item | None]:
    it = p.item("water")
    if it is None:
        return None, None
    if not it.args:
        return 0.25, it
    v = p.value(it.args[0].value)
    if isinstance(v, (bool, np.bool_)):
        return (0.25 if v else None), it
    lvl = as_float(v, it.args[0].value.span, "water")
    if not 0.0 <= lvl <= 1.0:
        raise EvalError(f"the water level is a fraction of the terrain's height, from 0 to 1; "
                        f"got {lvl:g}", it.args[0].value.span)
    return lvl, it


def water_material(ctx: GenContext, p: Props, it: ast.Item | None, name: str) -> str:
    """The material of a water surface: the second value of ``water LEVEL MATERIAL`` or a
    default clear blue water."""
    if it is not None and len(it.args) > 1:
        arg = it.args[1].value
        return ctx.material(p.value(arg, symbols_ok=True), arg.span)
    mat = ir.Material(f"{name}.water", color=(0.06, 0.22, 0.32), transmit=0.4, reflection=0.18,
                      ior=1.33, specular=0.7, roughness=0.005, diffuse=0.4, ambient=0.08)
    ctx.ev.materials.setdefault(mat.name, mat)
    return mat.name


def _terrain_colors(ctx: GenContext, h: np.ndarray, slope_deg: np.ndarray, thresholds: np.ndarray,
                    colors: np.ndarray, seed: int) -> np.ndarray:
    """By-height colours, steep faces turned to rock, with a faint noise so bands look natural."""
    n = h.shape[0]
    c = band_colors(h, thresholds, colors)
    steep = np.clip((slope_deg - 38.0) / 14.0, 0.0, 1.0)[..., None]
    steep *= (h < thresholds[-1] + 0.02)[..., None]      # snow stays on steep peaks
    c = c * (1 - steep) + np.array(NAMED_COLORS["rock"]) * steep
    t = np.linspace(0.0, 24.0, n)
    var = noise.fbm(lambda a, b: noise.perlin(a, b, 0.5, seed=seed), t[None, :], t[:, None],
                    octaves=3)
    return quantise(c * (1.0 + 0.2 * var[..., None]))


def triangle_heights(levels: int, roughness: float, rng: np.random.Generator) -> np.ndarray:
    """Heights of a terrain made by midpoint displacement on a subdivided triangle mesh.

    The unit square (corners drawn from a unit gaussian) is split along its anti-diagonal into
    two triangles, which :func:`kernels.terrain.triangle_subdivision` splits 1-to-4 ``levels``
    times, moving every new edge midpoint up or down by a gaussian of ``roughness**(k+1)`` at
    level k.  All triangles keep the anti-diagonal's direction, so the vertices form the regular
    ``(2**levels + 1)``-square grid and the faces are exactly those of
    :func:`kernels.terrain.heightfield_mesh`: the mesh is returned as its height grid
    (row = z, column = x), shape ``(2**levels + 1, 2**levels + 1)``.
    """
    corners = rng.normal(0.0, 1.0, 4)
    v = np.array([[0.0, corners[0], 0.0], [1.0, corners[1], 0.0], [0.0, corners[2], 1.0],
                  [1.0, corners[3], 1.0]])
    f = np.array([[0, 2, 1], [1, 2, 3]])
    verts, _ = terrain.triangle_subdivision(v, f, levels, rng, amplitude=roughness,
                                            roughness=roughness, direction=[0.0, 1.0, 0.0],
                                            max_faces=2 * 4**levels)
    n = 2**levels + 1
    col = np.rint(verts[:, 0] * (n - 1)).astype(np.int64)
    row = np.rint(verts[:, 2] * (n - 1)).astype(np.int64)
    h = np.full((n, n), np.nan)
    h[row, col] = verts[:, 1]
    return h


def _triangle_grid(ctx: GenContext, p: Props) -> tuple[np.ndarray, int]:
    """``method triangles``: the normalised height grid and the number of levels."""
    for word in ("height", "resolution"):
        it = p.item(word)
        if it is not None:
            raise EvalError(f"a terrain with method triangles makes its own heights, "
                            f"2^levels + 1 samples a side; it takes no '{word}'", it.key_span,
                            hint="use levels N and roughness r, or method grid")
    levels = p.int("levels", lo=1, hi=12)
    lv_it = p.item("levels")
    _check_triangles(ctx, 2 * 4**levels, lv_it.span if lv_it else ctx.decl.name_span,
                     f"terrain '{ctx.decl.name}'")
    ctx.budget(TERRAIN_BYTES_PER_VERTEX * (2**levels + 1) ** 2,
               lv_it.span if lv_it else None, "its levels")
    rough = p.num("roughness", lo=0.0, lo_open=True)
    if rough >= 1.0:
        it = p.item("roughness")
        raise EvalError(f"roughness must be below 1, got {rough:g}",
                        it.args[0].value.span if it else ctx.decl.name_span)
    small = min(levels, 2) if ctx.checking else levels      # check mode: a tiny terrain
    return terrain.normalise(triangle_heights(small, rough, ctx.rng)), levels


@generator("terrain")
def build_terrain(ctx: GenContext) -> Built:
    """A heightfield terrain: mesh2 with normals and by-height vertex colours, optional water."""
    p = ctx.props
    size = _positive_size(p, (100.0, 20.0, 100.0))
    method = p.sym("method", None, ("grid", "triangles"))
    if method == "triangles":
        h, levels = _triangle_grid(ctx, p)
        n = h.shape[0]
    else:
        for word in ("levels", "roughness"):
            it = p.item(word)
            if it is not None:
                raise EvalError(f"'{word}' belongs to a terrain with method triangles",
                                it.key_span, hint="add method triangles, or give the roughness "
                                "in the height: diamond_square(roughness: r)")
        n = p.int("resolution", lo=2, hi=8193)
        res_it = p.item("resolution")
        _check_triangles(ctx, 2 * (n - 1) ** 2, res_it.span if res_it else ctx.decl.name_span,
                         f"terrain '{ctx.decl.name}'")
        ctx.budget(TERRAIN_BYTES_PER_VERTEX * n * n, res_it.span if res_it else None,
                   "its resolution")
        h = _height_grid(ctx, p, min(n, 9) if ctx.checking else n)  # check mode: a tiny one
    h, erosion = _erode(ctx, p, h, size)
    verts, normals, faces = terrain.heightfield_mesh(h, size)
    slope_deg = np.degrees(np.arctan(terrain.slope(h, size)))
    level, water_it = _water_level(p)
    parts: list[ir.Placed] = []
    mat_it = p.item("material")
    if mat_it is not None and not mat_it.args:
        raise EvalError("a terrain's material needs a value: material by_height { 0 sand … } "
                        "or material NAME", mat_it.span)
    mat_val = p.value(mat_it.args[0].value, symbols_ok=True) if mat_it and mat_it.args else None
    by_height = mat_it is None or (isinstance(mat_val, Symbol) and mat_val.name == "by_height")
    smooth = p.boolean("smooth")
    if by_height:
        th, cols = read_bands(ctx, p, mat_it)
        colors = _terrain_colors(ctx, h, slope_deg, th, cols, _noise_seed(ctx.rng))
        # some ambient light stands in for the sky's light in the shadows
        ground = ir.Material(f"{ctx.name}.ground", diffuse=0.85, roughness=0.6, ambient=0.12)
        ctx.ev.materials.setdefault(ground.name, ground)
        mesh = ir.Mesh(verts, faces, normals if smooth else None, solid=False,
                       colors=colors.reshape(-1, 3))
        parts.append(ir.Placed(mesh, material=ground.name))
        default_mat: str | None = ground.name
    else:
        default_mat = ctx.material(mat_val, mat_it.args[0].value.span)
        parts.append(ir.Placed(ir.Mesh(verts, faces, normals if smooth else None, solid=False)))
    water_y = None
    if level is not None:
        water_y = float(level * size[1])
        bottom = -0.01 * float(size[1])
        box = ir.Box((float(size[0]), water_y - bottom, float(size[2])))
        parts.append(ir.Placed(box, ir.translate((0.0, (water_y + bottom) / 2, 0.0)),
                               material=water_material(ctx, p, water_it, ctx.name)))
    if p.boolean("export"):
        ctx.ev.assets[ctx.new_asset("_height.png")] = terrain.export_png16(h)
    sampler = TerrainSampler(h * size[1], slope_deg, tuple(float(s) for s in size), water_y)
    stats: dict[str, Any] = {
        "name": ctx.name, "kind": "terrain", "method": method, "resolution": n,
        "vertices": int(len(verts)),
        "triangles": int(len(faces)), "height": [float(verts[:, 1].min()),
                                                 float(verts[:, 1].max())],
        "mean_slope": float(slope_deg.mean()), "max_slope": float(slope_deg.max()),
        "erosion": erosion, "water": water_y, "bbox": _bbox(verts),
    }
    if method == "triangles":
        stats["levels"] = levels
    placed = ir.Placed(ir.Group(tuple(parts)), material=default_mat, name=ctx.name,
                       origin=ctx.decl.span)
    return Built(placed, stats, {"sampler": sampler, "heightfield": h})


# ---- planet -----------------------------------------------------------------------------------

_OCEAN = np.array([[0.02, 0.08, 0.25], [0.10, 0.35, 0.60]])
_LAND = np.array([[0.80, 0.74, 0.52], [0.25, 0.45, 0.15], [0.20, 0.32, 0.10],
                  [0.42, 0.35, 0.28], [0.95, 0.96, 1.0]])
_LAND_AT = np.array([0.0, 0.06, 0.4, 0.7, 0.9])


def _planet_colors(t: np.ndarray, sea: float) -> np.ndarray:
    """Ocean blues below ``sea`` (normalised height), then beach, green, brown and snow."""
    below = t < sea
    depth = np.where(below, t / max(sea, 1e-9), 0.0)
    ocean = _OCEAN[0] + (_OCEAN[1] - _OCEAN[0]) * depth[:, None]
    u = np.where(below, 0.0, (t - sea) / max(1.0 - sea, 1e-9))
    land = np.stack([np.interp(u, _LAND_AT, _LAND[:, k]) for k in range(3)], axis=-1)
    return quantise(np.where(below[:, None], ocean, land))


@generator("planet")
def build_planet(ctx: GenContext) -> Built:
    """A random-fault planet coloured by height (ocean, land, snow), with an optional sea."""
    p = ctx.props
    radius = p.num("radius", lo=0.0, lo_open=True)
    faults = p.int("faults", lo=0, hi=1_000_000)
    amp = p.num("amplitude", 0.05 * radius, lo=0.0)
    if amp >= radius:
        it = p.item("amplitude")
        raise EvalError(f"amplitude {amp:g} must be smaller than the radius {radius:g}",
                        it.args[0].value.span if it else ctx.decl.name_span)
    subdiv = p.int("subdivisions", lo=0, hi=10)
    sub_it = p.item("subdivisions")
    _check_triangles(ctx, 20 * 4 ** subdiv, sub_it.span if sub_it else ctx.decl.name_span,
                     f"planet '{ctx.decl.name}'")
    v, f = terrain.random_fault_planet(min(subdiv, 1) if ctx.checking else subdiv, faults,
                                       amp / radius, ctx.rng, max_vertices=1 << 24)
    r = np.linalg.norm(v, axis=1)
    lo, hi = float(r.min()), float(r.max())
    t = (r - lo) / (hi - lo) if hi > lo else np.full(len(r), 0.5)
    sea_t = (1.0 - lo) / (hi - lo) if hi > lo else 0.5
    wit = p.item("water")
    water = False
    if wit is not None:
        wv = p.value(wit.args[0].value) if wit.args else True
        if isinstance(wv, (bool, np.bool_)):
            water = bool(wv)
        else:
            sea_t = as_float(wv, wit.args[0].value.span, "water")
            if not 0.0 <= sea_t <= 1.0:
                raise EvalError(f"the sea level is a fraction of the height range, from 0 to 1; "
                                f"got {sea_t:g}", wit.args[0].value.span)
            water = True
    verts = v * radius
    faces = f.astype(np.int32)
    parts: list[ir.Placed] = []
    mat = p.first("material", symbolic=True)
    if mat is not None:
        default: str = ctx.material(mat[0], mat[1].args[0].value.span)
        parts.append(ir.Placed(ir.Mesh(verts, faces, vertex_normals(verts, faces))))
    else:
        ground = ir.Material(f"{ctx.name}.ground", diffuse=0.85, roughness=0.5, ambient=0.08)
        ctx.ev.materials.setdefault(ground.name, ground)
        default = ground.name
        parts.append(ir.Placed(ir.Mesh(verts, faces, vertex_normals(verts, faces),
                                       colors=_planet_colors(t, sea_t)), material=default))
    sea_r = None
    if water:
        sea_r = radius * (lo + sea_t * (hi - lo))
        parts.append(ir.Placed(ir.Sphere(sea_r), material=water_material(ctx, p, wit, ctx.name)))
    stats = {"name": ctx.name, "kind": "planet", "vertices": int(len(verts)),
             "triangles": int(len(faces)), "faults": faults,
             "radius_range": [lo * radius, hi * radius], "sea_radius": sea_r,
             "land_fraction": float(np.mean(t >= sea_t)), "bbox": _bbox(verts)}
    return Built(ir.Placed(ir.Group(tuple(parts)), material=default, name=ctx.name,
                           origin=ctx.decl.span), stats)


# ---- cloud ------------------------------------------------------------------------------------


def _cloud_shape(size: np.ndarray, n: int) -> tuple[int, int, int]:
    """Cells per axis: ``n`` along the longest side, proportionally fewer (at least 4) elsewhere."""
    longest = float(size.max())
    return tuple(max(4, int(round(n * float(s) / longest))) for s in size)  # type: ignore


def cloud_shape(n: np.ndarray, px: np.ndarray, py: np.ndarray, pz: np.ndarray) -> np.ndarray:
    """Density from a field ``n`` in [0, 1] at unit-cube points: ``1.6 (n - 1/2) + e - 0.3``
    clipped to [0, 1], with ``e = 1 - |2p - 1|²`` an ellipsoidal falloff, so the cloud is
    puffy where the noise is high and fades out before the box's faces.

    Parameters
    ----------
    n, px, py, pz : ndarray, shape (P,)

    Returns
    -------
    ndarray, shape (P,)
    """
    r2 = (2 * px - 1) ** 2 + (2 * py - 1) ** 2 + (2 * pz - 1) ** 2
    return np.clip(1.6 * (n - 0.5) + (1.0 - r2) - 0.3, 0.0, 1.0)


@generator("cloud")
def build_cloud(ctx: GenContext) -> Built:
    """A cloud: a df3 density grid in a box, rendered by POV-Ray's scattering media."""
    p = ctx.props
    size = _positive_size(p, (20.0, 8.0, 20.0))
    n = p.int("resolution", lo=4, hi=512)
    shape = _cloud_shape(size, n)
    cells = shape[0] * shape[1] * shape[2]
    if cells > ctx.options.max_cells:
        raise LimitExceeded(f"cloud '{ctx.decl.name}' would have {cells:,} cells, more than "
                            f"{ctx.options.max_cells:,}", p.item("resolution").span
                            if p.item("resolution") else ctx.decl.name_span,
                            hint="lower its resolution, or raise the limit with --max-cells N")
    ctx.budget(CLOUD_BYTES_PER_CELL * cells, p.item("resolution").span
               if p.item("resolution") else None, "its resolution")
    shape = _cloud_shape(size, 4) if ctx.checking else shape      # check mode: a tiny one
    seed = _noise_seed(ctx.rng)
    axes = [(np.arange(k) + 0.5) / k for k in shape]
    px, py, pz = (a.reshape(-1) for a in np.meshgrid(*axes, indexing="ij"))
    it = p.item("density")
    if it is None:
        v = noise.fbm(lambda a, b, c: noise.perlin(a, b, c, seed=seed), 4 * px, 4 * py, 4 * pz,
                      octaves=5)
    else:
        env = {"x": px, "y": py, "z": pz}
        v = sample_field(p, it, ctx.rng, env, {"coords": "xyz", "noise_seed": seed}, "the density")
    d = cloud_shape(terrain.normalise(v), px, py, pz).reshape(shape)
    peak = float(d.max())
    if peak > 0:
        d = d / peak
    color = np.array(p.color("color"))
    if ((color < 0) | (color > 1)).any():
        raise EvalError("colour components must be between 0 and 1", p.item("color").span)
    # About four mean free paths across the cloud's smallest side at full density.
    sigma = 4.0 / float(size.min())
    asset = ctx.new_asset(".df3")
    medium = ir.Medium(tuple(float(s) for s in size), d, scattering=tuple(color * sigma),
                       absorption=tuple((1.0 - color) * sigma * 0.5 + 0.01 * sigma), asset=asset)
    # (a grey `color` scatters less and absorbs the rest: storm clouds)
    half = size / 2
    stats = {"name": ctx.name, "kind": "cloud", "cells": list(shape),
             "mean_density": float(d.mean()), "bbox": [(-half).tolist(), half.tolist()]}
    return Built(ir.Placed(medium, name=ctx.name, origin=ctx.decl.span), stats,
                 {"density": d})


# ---- rock -------------------------------------------------------------------------------------


@generator("rock")
def build_rock(ctx: GenContext) -> Built:
    """A closed rock mesh: midpoint displacement on a subdivided cube pulled toward a sphere."""
    p = ctx.props
    it = p.item("size")
    if it is not None and it.args:
        v = p.value(it.args[0].value)
        size = as_vec(v, it.args[0].value.span, "size", 3)
        if (size <= 0).any():
            raise EvalError("size must be > 0", it.args[0].value.span)
    else:
        size = np.ones(3)
    rough = p.num("roughness", lo=0.0, hi=1.0, lo_open=True)
    if rough >= 1.0:
        raise EvalError("roughness must be < 1", p.item("roughness").args[0].value.span)
    depth = p.int("depth", lo=0, hi=9)
    d_it = p.item("depth")
    _check_triangles(ctx, 12 * 4 ** depth, d_it.span if d_it else ctx.decl.name_span,
                     f"rock '{ctx.decl.name}'")
    amp = p.num("amplitude", lo=0.0, hi=0.9)
    verts, faces = terrain.rock(size, rough, min(depth, 1) if ctx.checking else depth, ctx.rng,
                                amplitude=amp, max_faces=1 << 24)
    faces = faces.astype(np.int32)
    normals = vertex_normals(verts, faces) if p.boolean("smooth") else None
    default = ir.Material(f"{ctx.name}.stone", color=(0.47, 0.44, 0.40), diffuse=0.8,
                          roughness=0.7, normal_bumps=0.3, normal_scale=float(size.max()) * 0.05)
    mat = _material_or(ctx, p, default)
    stats = {"name": ctx.name, "kind": "rock", "vertices": int(len(verts)),
             "triangles": int(len(faces)), "volume": mesh_volume(verts, faces),
             "closed": is_closed(faces), "bbox": _bbox(verts)}
    return Built(ir.Placed(ir.Mesh(verts, faces, normals, solid=True), material=mat, name=ctx.name,
                           origin=ctx.decl.span), stats)


__all__ = ["TerrainSampler", "NoiseSpec", "noise_function", "implicit_coordinates",
           "sample_field", "build_terrain", "build_planet", "build_cloud", "build_rock",
           "vertex_normals", "mesh_volume", "is_closed", "band_colors",
           "read_bands", "water_material", "NAMED_COLORS"]
