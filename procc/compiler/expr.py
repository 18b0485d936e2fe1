"""Evaluate stage: .proc expressions compiled to closures over numpy arrays (never Python eval).

A compiled expression is called with a `Ctx`: the runtime bindings (e.g. an L-system module's
parameters as arrays over all its instances), the number of instances ``n`` and the random
generator.  Numbers are floats or float64 arrays; vectors are arrays of shape (k,) or (n, k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from procc.compiler.generators import LazySet, LazyTable
from procc.dsl import ast
from procc.errors import EvalError, SourceSpan, did_you_mean

Value = Any
Compiled = Callable[["Ctx"], Value]


@dataclass(slots=True)
class Ctx:
    """Runtime bindings for one evaluation of a compiled expression."""

    env: Mapping[str, Value] = field(default_factory=dict)
    n: int = 1
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    extra: dict[str, Any] = field(default_factory=dict)   # e.g. terrain grid for field functions


@dataclass(frozen=True, slots=True)
class Symbol:
    """A bare word used as an option (`chaos`, `rk4`) or a function reference (`simplex`)."""

    name: str
    span: SourceSpan | None = None


@dataclass(frozen=True, slots=True)
class CallValue:
    """An unevaluated call used as a description: `cone(axis: …, angle: 10)`, `spheres(…)`."""

    name: str
    args: tuple[Value, ...]
    kwargs: dict[str, Value]
    span: SourceSpan | None = None


class Resolver:
    """Looks up names at compile time: returns a value, or raises KeyError."""

    def lookup(self, name: tuple[str, ...], span: SourceSpan) -> Value:  # pragma: no cover
        raise KeyError(name)

    def visible_names(self) -> list[str]:  # pragma: no cover
        return []


# ---- numeric helpers ---------------------------------------------------------------------------


def _num(v: Value, span: SourceSpan, what: str = "a number") -> Value:
    if isinstance(v, (bool, np.bool_)):
        return float(v)
    if isinstance(v, (int, float, np.floating, np.integer)):
        return float(v)
    if isinstance(v, np.ndarray) and v.dtype.kind in "fiub":
        return v.astype(float, copy=False)
    raise EvalError(f"expected {what}, got {describe(v)}", span)


def describe(v: Value) -> str:
    if isinstance(v, str):
        return f"the string {v!r}"
    if isinstance(v, Symbol):
        return f"the name '{v.name}'"
    if isinstance(v, CallValue):
        return f"'{v.name}(…)'"
    if isinstance(v, np.ndarray):
        return f"a vector of {v.shape[-1]}" if v.ndim >= 1 else "a number"
    if isinstance(v, (float, int)):
        return "a number"
    return type(v).__name__


def _align(a: Value, b: Value, n: int | None = None) -> tuple[Value, Value]:
    """Broadcast per-instance scalars (n,) against per-instance vectors (n, k) or vectors (k,).

    With ``n == 1`` there are no per-instance values, so two vectors of different sizes stay
    as they are (and their sum is an error, not an outer sum)."""
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        if a.ndim == 1 and b.ndim == 2 and a.shape[0] == b.shape[0]:
            return a[:, None], b
        if b.ndim == 1 and a.ndim == 2 and b.shape[0] == a.shape[0]:
            return a, b[:, None]
        if a.ndim == 1 and b.ndim == 1 and a.shape[0] != b.shape[0] and n != 1:
            if a.shape[0] in (2, 3, 4) and b.shape[0] not in (2, 3, 4):
                return a, b[:, None]
            return a[:, None], b
    return a, b


_ARITH: dict[str, Callable[[Value, Value], Value]] = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "%": np.fmod,
    "^": np.power,
}
_CMP: dict[str, Callable[[Value, Value], Value]] = {
    "==": np.equal, "!=": np.not_equal, "<": np.less, "<=": np.less_equal, ">": np.greater,
    ">=": np.greater_equal,
}


def _finite(v: Value, span: SourceSpan) -> Value:
    if isinstance(v, float):
        if not math.isfinite(v):
            raise EvalError(f"the expression gives {v} (not a finite number)", span,
                            hint="check for a division by zero or an overflow")
    elif isinstance(v, np.ndarray) and v.dtype.kind == "f" and v.size and not np.isfinite(v).all():
        raise EvalError("the expression gives a non-finite value (NaN or infinity)", span,
                        hint="check for a division by zero, sqrt/log of a negative, or an overflow")
    return v


def component(v: Value, idx: int, what: str, span: SourceSpan) -> Value:
    """``v.x`` / ``.y`` / ``.z`` / ``.w``: one component of a vector (per instance if (n, k))."""
    a = np.asarray(v) if isinstance(v, (np.ndarray, float, int)) else None
    if a is None or a.ndim == 0 or a.shape[-1] <= idx or a.dtype.kind not in "fiub":
        raise EvalError(f"'{what}': {describe(v)} has no .{'xyzw'[idx]} component", span)
    return _scalarize(a[..., idx].astype(float))


def _scalarize(v: Value) -> Value:
    if isinstance(v, np.ndarray) and v.ndim == 0:
        return float(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


# ---- built-in functions ------------------------------------------------------------------------

Builtin = Callable[[Ctx, list[Value], dict[str, Value], SourceSpan], Value]
BUILTINS: dict[str, tuple[Builtin, int, int]] = {}   # name -> (impl, min args, max args)


def builtin(name: str, lo: int, hi: int) -> Callable[[Builtin], Builtin]:
    def deco(fn: Builtin) -> Builtin:
        BUILTINS[name] = (fn, lo, hi)
        return fn
    return deco


def _unary_math(name: str, f: Callable[[Value], Value], degrees_in: bool = False,
                degrees_out: bool = False) -> None:
    def impl(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
        x = _num(a[0], span)
        with np.errstate(all="ignore"):
            r = f(np.radians(x) if degrees_in else x)
        return _finite(_scalarize(np.degrees(r) if degrees_out else r), span)
    BUILTINS[name] = (impl, 1, 1)


def _sind(deg: Value) -> Value:
    """sin of an angle in degrees, exact at multiples of 15° (sin(30) is 0.5, sin(180) is 0,
    and tan(45) is 1)."""
    r = np.mod(deg, 360.0)
    out = np.sin(np.radians(r))
    k = r / 15.0
    exact = np.isclose(k, np.round(k), rtol=0, atol=1e-12)
    return np.where(exact, _SIN15[np.round(k).astype(int) % 24], out)


_q = [0.0, (np.sqrt(6) - np.sqrt(2)) / 4, 0.5, np.sqrt(2) / 2, np.sqrt(3) / 2,
      (np.sqrt(6) + np.sqrt(2)) / 4, 1.0]
_SIN15 = np.array(_q + _q[-2::-1] + [-v for v in _q[1:]] + [-v for v in _q[-2:0:-1]])


def _cosd(deg: Value) -> Value:
    return _sind(np.add(deg, 90.0))


def _tand(deg: Value) -> Value:
    return np.divide(_sind(deg), _cosd(deg))


for _n, _f in (("sin", _sind), ("cos", _cosd), ("tan", _tand)):
    _unary_math(_n, _f)
for _n, _f in (("asin", np.arcsin), ("acos", np.arccos), ("atan", np.arctan)):
    _unary_math(_n, _f, degrees_out=True)
def _round_half_away(x: Value) -> Value:
    """round(2.5) = 3 and round(-2.5) = -3, as in POV-Ray and OpenSCAD (numpy rounds to even)."""
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


for _n, _f in (("sqrt", np.sqrt), ("exp", np.exp), ("log", np.log), ("abs", np.abs),
               ("floor", np.floor), ("ceil", np.ceil), ("round", _round_half_away)):
    _unary_math(_n, _f)


@builtin("atan2", 2, 2)
def _atan2(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    return _scalarize(np.degrees(np.arctan2(_num(a[0], span), _num(a[1], span))))


def _extremum(name: str, whole: Callable[[np.ndarray], Value],
              pairwise: Callable[[Value, Value], Value]) -> None:
    """min/max: of one vector's components, or element-wise over several arguments."""
    def impl(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
        vals = [_num(v, span) for v in a]
        if len(vals) == 1 and isinstance(vals[0], np.ndarray):
            if vals[0].size == 0:
                raise EvalError(f"{name}() of an empty vector", span)
            return float(whole(vals[0]))
        out = vals[0]
        for v in vals[1:]:
            out = pairwise(out, v)
        return _scalarize(out)
    BUILTINS[name] = (impl, 1, 64)


_extremum("min", np.min, np.minimum)
_extremum("max", np.max, np.maximum)


@builtin("clamp", 3, 3)
def _clamp(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    return _scalarize(np.clip(_num(a[0], span), _num(a[1], span), _num(a[2], span)))


@builtin("mix", 3, 3)
def _mix(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    x, y, t = (_num(v, span) for v in a)
    x, t = _align(x, t)
    y, t = _align(y, t)
    return _scalarize(x + (y - x) * t)


@builtin("smoothstep", 3, 3)
def _smoothstep(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    e0, e1, x = (np.asarray(_num(v, span)) for v in a)
    with np.errstate(all="ignore"):
        t = np.clip(np.divide(x - e0, e1 - e0), 0.0, 1.0)
    t = np.where(e1 == e0, (x >= e0).astype(float), t)      # equal edges: a step at the edge
    return _finite(_scalarize(t * t * (3 - 2 * t)), span)


def _vec(v: Value, span: SourceSpan) -> np.ndarray:
    x = _num(v, span, "a vector")
    if not isinstance(x, np.ndarray) or x.ndim == 0:
        raise EvalError(f"expected a vector, got {describe(v)}", span)
    return x


@builtin("length", 1, 1)
def _length(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    return _scalarize(np.linalg.norm(_vec(a[0], span), axis=-1))


@builtin("normalize", 1, 1)
def _normalize(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    v = _vec(a[0], span)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n == 0):
        raise EvalError("cannot normalize a zero vector", span)
    return v / n


@builtin("dot", 2, 2)
def _dot(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    return _scalarize(np.sum(_vec(a[0], span) * _vec(a[1], span), axis=-1))


@builtin("cross", 2, 2)
def _cross(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    u, v = _vec(a[0], span), _vec(a[1], span)
    if u.shape[-1] != 3 or v.shape[-1] != 3:
        raise EvalError("cross needs two 3-vectors", span)
    return np.cross(u, v)


def _draw(ctx: Ctx, a: Value, b: Value, f: Callable[[int | tuple[int, ...]], np.ndarray],
          span: SourceSpan) -> Value:
    """Draw one value per instance (``ctx.n``), or per component when the arguments are vectors."""
    try:
        shape = np.broadcast_shapes(np.shape(a), np.shape(b))
        if ctx.n > 1 and shape not in ((), (ctx.n,)):
            shape = (ctx.n,) + shape
        elif ctx.n > 1:
            shape = (ctx.n,)
        out = f(shape)
        return float(out) if out.ndim == 0 else out
    except ValueError:
        raise EvalError("the arguments have different sizes", span) from None


@builtin("rand", 0, 2)
def _rand(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    lo, hi = (0.0, 1.0) if not a else ((0.0, _num(a[0], span)) if len(a) == 1
                                      else (_num(a[0], span), _num(a[1], span)))
    # lo + (hi - lo) * u is numpy's own uniform(), and also allows hi < lo
    return _draw(ctx, lo, hi, lambda shape: lo + (hi - lo) * ctx.rng.random(shape), span)


@builtin("gauss", 0, 2)
def _gauss(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    m = _num(a[0], span) if a else 0.0
    sd = _num(a[1], span) if len(a) > 1 else 1.0
    if np.any(np.asarray(sd) < 0):
        raise EvalError(f"gauss() standard deviation must be ≥ 0, got {np.min(sd):g}", span)
    return _draw(ctx, m, sd, lambda shape: ctx.rng.normal(m, sd, shape), span)


@builtin("keys", 3, 4)
def _keys(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    """keys(t, [t0, t1, …], [v0, v1, …], "ease"): a keyframed value at time t."""
    from procc.compiler.kernels import keyframes
    ease = a[3] if len(a) > 3 else "linear"
    if not isinstance(ease, str):
        raise EvalError(f"the ease of keys() is a string like \"in_out\", got {describe(ease)}",
                        span, hint=f"choose one of: {', '.join(keyframes.EASES)}")
    try:
        out = keyframes.interpolate(_num(a[0], span), _vec(a[1], span),
                                    _num(a[2], span, "a vector of values"), ease)
    except ValueError as err:
        raise EvalError(f"keys(): {err}", span) from None
    return _scalarize(out)


@builtin("spline", 2, 2)
def _spline(ctx: Ctx, a: list[Value], kw: dict[str, Value], span: SourceSpan) -> Value:
    """spline(u, [p0, p1, …]): the point at u in [0, 1] of a smooth curve through the points."""
    from procc.compiler.kernels import keyframes
    try:
        return _scalarize(keyframes.path(_num(a[0], span), _num(a[1], span, "a list of points")))
    except ValueError as err:
        raise EvalError(f"spline(): {err}", span) from None


#: The names of the moment a scene shows: ``frame`` (0 .. frames - 1) and ``time`` (= frame /
#: fps, in seconds); both 0 in a still.  A param or declaration of the same name hides them.
CLOCK_NAMES = ("frame", "time")

CONSTANTS: dict[str, float] = {"pi": math.pi, "tau": math.tau, "e": math.e, "phi": (1 + 5 ** 0.5) / 2}


def hex_color(text: str, span: SourceSpan) -> np.ndarray:
    """``"#1a2b3c"`` (or ``"#abc"``), an sRGB colour as web pages and paint programs write it,
    as the linear [r, g, b] procc computes with (POV-Ray's ``assumed_gamma 1.0``): each
    channel through the sRGB transfer function (IEC 61966-2-1)."""
    h = text[1:] if text.startswith("#") else text
    if len(h) == 3:
        h = "".join(c * 2 for c in h)
    if len(h) != 6 or any(c not in "0123456789abcdefABCDEF" for c in h):
        raise EvalError(f"bad colour {text!r}: expected \"#rrggbb\" or \"#rgb\"", span)
    c = np.array([int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4)])
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# ---- the compiler ------------------------------------------------------------------------------


# Vectors nest at most this deep: a number, a vector, a list of vectors (a palette, a polygon's
# points), a list of those (IFS maps as matrices).  numpy itself stops at 32 dimensions.
MAX_VECTOR_NESTING = 4


def _check_nesting(e: ast.Vector) -> None:
    """Refuse a vector literal nested deeper than MAX_VECTOR_NESTING, at the innermost
    literal past the limit (iteratively: a deep literal must not exhaust the stack)."""
    level: list[ast.Expr] = [e]
    for _ in range(MAX_VECTOR_NESTING):
        level = [x for v in level for x in v.items  # type: ignore[attr-defined]
                 if isinstance(x, ast.Vector)]
        if not level:
            return
    raise EvalError(f"vectors nested more than {MAX_VECTOR_NESTING} deep", level[0].span,
                    hint="a vector holds numbers, or vectors of numbers (a palette, points, "
                         "matrices)")


def _value_error_message(err: ValueError) -> str:
    text = str(err)
    if "broadcast" in text or "shape" in text:
        return "the sizes of these values do not match" + (
            f" ({text[text.index('shapes'):].strip()})" if "shapes" in text else "")
    return text


class ExprCompiler:
    """Compiles AST expressions to closures.

    ``runtime`` names are looked up in ``ctx.env`` when the closure runs; every other name is
    resolved now through ``resolver`` (constants, params, declarations)."""

    def __init__(self, resolver: Resolver, runtime: frozenset[str] = frozenset(),
                 symbols_ok: bool = False) -> None:
        self.resolver = resolver
        self.runtime = runtime
        self.symbols_ok = symbols_ok

    def compile(self, e: ast.Expr) -> Compiled:
        fn = getattr(self, "c_" + type(e).__name__)(e)
        span = e.span

        def run(ctx: Ctx) -> Value:
            try:
                return fn(ctx)
            except ValueError as err:     # numpy shape mismatches, kernel parameter checks
                raise EvalError(_value_error_message(err), span) from None
            except (OverflowError, FloatingPointError, ZeroDivisionError):
                # Python float arithmetic in a kernel (``gain ** octave``) overflowing
                raise EvalError("the expression gives a number too large to compute", span,
                                hint="check for an overflow (a huge value or exponent)") from None
        return run

    def c_Num(self, e: ast.Num) -> Compiled:
        v = e.value
        return lambda ctx: v

    def c_Str(self, e: ast.Str) -> Compiled:
        v = e.value
        return lambda ctx: v

    def c_Bool(self, e: ast.Bool) -> Compiled:
        v = e.value
        return lambda ctx: v

    def c_Rgb(self, e: ast.Rgb) -> Compiled:
        v = hex_color(e.hex, e.span)
        return lambda ctx: v

    def c_Name(self, e: ast.Name) -> Compiled:
        name = e.parts[0]
        if len(e.parts) == 1 and name in self.runtime:
            span = e.span
            def get(ctx: Ctx) -> Value:
                try:
                    return ctx.env[name]
                except KeyError:
                    raise EvalError(f"'{name}' has no value here", span) from None
            return get
        if len(e.parts) == 2 and name in self.runtime and e.parts[1] in ("x", "y", "z", "w"):
            idx = "xyzw".index(e.parts[1])
            span = e.span
            return lambda ctx: component(ctx.env[name], idx, e.dotted, span)
        try:
            v = self.resolver.lookup(e.parts, e.span)
        except KeyError:
            if len(e.parts) == 1 and name in CONSTANTS:
                c = CONSTANTS[name]
                return lambda ctx: c
            if self.symbols_ok or (len(e.parts) == 1 and name in SYMBOL_FUNCS):
                s = Symbol(e.dotted, e.span)
                return lambda ctx: s
            cands = list(self.runtime) + self.resolver.visible_names() + list(CONSTANTS)
            raise EvalError(f"unknown name '{e.dotted}'", e.span,
                            hint=did_you_mean(e.dotted, cands)) from None
        return lambda ctx: v

    def c_Vector(self, e: ast.Vector) -> Compiled:
        _check_nesting(e)
        parts = [self.compile(x) for x in e.items]
        span = e.span

        def vec(ctx: Ctx) -> Value:
            vals = [p(ctx) for p in parts]
            if all(isinstance(v, (int, float, bool, np.floating)) for v in vals):
                return np.array(vals, dtype=float)
            try:
                arrs = [np.asarray(_num(v, span, "a number or vector")) for v in vals]
                if max(a.ndim for a in arrs) >= MAX_VECTOR_NESTING + (ctx.n > 1):
                    raise EvalError(f"vectors nested more than {MAX_VECTOR_NESTING} deep", span)
                if ctx.n == 1 and len({a.shape for a in arrs}) == 1:
                    return np.stack(arrs, axis=0)           # a list of vectors (or of lists)
                if all(a.ndim == 1 for a in arrs) and len({a.shape for a in arrs}) == 1:
                    if all(a.shape[0] == ctx.n for a in arrs) and ctx.n > 1:
                        return np.stack(arrs, axis=-1)      # per-instance components
                    return np.stack(arrs, axis=0)           # a list of vectors
                return np.stack(np.broadcast_arrays(*arrs), axis=-1)
            except ValueError:
                raise EvalError("the items of this vector have different sizes", span) from None
        return vec

    def c_BinOp(self, e: ast.BinOp) -> Compiled:
        a, b = self.compile(e.left), self.compile(e.right)
        span, op = e.span, e.op
        if op in ("and", "or"):
            f = np.logical_and if op == "and" else np.logical_or
            return lambda ctx: _scalarize(f(_num(a(ctx), span), _num(b(ctx), span)))
        fn = _ARITH.get(op) or _CMP[op]
        is_cmp = op in _CMP

        def run(ctx: Ctx) -> Value:
            x, y = _align(_num(a(ctx), e.left.span), _num(b(ctx), e.right.span), ctx.n)
            with np.errstate(all="ignore"):
                try:
                    r = fn(x, y)
                except ValueError:
                    raise EvalError(f"'{op}' between {describe(x)} and {describe(y)}: the sizes "
                                    f"do not match", span) from None
            r = _scalarize(r)
            if is_cmp:
                return bool(r) if isinstance(r, (bool, np.bool_)) else r
            return _finite(r, span)
        return run

    def c_Unary(self, e: ast.Unary) -> Compiled:
        a = self.compile(e.operand)
        span = e.span
        if e.op == "not":
            return lambda ctx: _scalarize(np.logical_not(_num(a(ctx), span)))
        return lambda ctx: _scalarize(np.negative(_num(a(ctx), span)))

    def c_Cond(self, e: ast.Cond) -> Compiled:
        t, x, y = self.compile(e.test), self.compile(e.then), self.compile(e.other)
        span = e.span

        def run(ctx: Ctx) -> Value:
            c = t(ctx)
            if isinstance(c, np.ndarray) and c.ndim >= 1:
                xv, yv = _num(x(ctx), span), _num(y(ctx), span)
                if c.ndim == 1 and ctx.n > 1 and c.shape[0] == ctx.n and any(
                        isinstance(w, np.ndarray) and w.shape[-1:] != (ctx.n,) and w.ndim >= 1
                        for w in (xv, yv)):
                    c = c[:, None]           # one test per instance, choosing whole vectors
                try:
                    return np.where(c, xv, yv)
                except ValueError:
                    raise EvalError("the condition and the two values have different sizes",
                                    span) from None
            return x(ctx) if c else y(ctx)
        return run

    def c_Spread(self, e: ast.Spread) -> Compiled:
        c, w = self.compile(e.center), self.compile(e.half_width)
        span = e.span

        def run(ctx: Ctx) -> Value:
            cv, wv = _num(c(ctx), span), _num(w(ctx), span)
            if ctx.n == 1:
                shape = np.shape(cv) if isinstance(cv, np.ndarray) else ()
                u = ctx.rng.uniform(-1.0, 1.0, shape) if shape else float(ctx.rng.uniform(-1, 1))
            else:
                u = ctx.rng.uniform(-1.0, 1.0, ctx.n)
                if isinstance(cv, np.ndarray) and cv.ndim >= 1 and cv.shape[0] != ctx.n:
                    u = ctx.rng.uniform(-1.0, 1.0, (ctx.n,) + cv.shape)
            cv, u = _align(cv, u)
            with np.errstate(all="ignore"):
                r = cv + wv * u
            return _finite(_scalarize(r), span)
        return run

    def c_Call(self, e: ast.Call) -> Compiled:
        name = e.name.dotted
        args = [self.compile(a) for a in e.args]
        kwargs = [(k, self.compile(v)) for k, v in e.kwargs]
        span = e.span
        entry = BUILTINS.get(name)
        if entry is None:
            ext = EXTERNAL_FUNCS.get(name)
            if ext is not None:
                hooked = ext(self, e, args, kwargs)
                return lambda ctx: _finite(hooked(ctx), span)
            try:
                target = self.resolver.lookup(e.name.parts, e.name.span)
            except KeyError:
                target = None
            if target is not None and callable(getattr(target, "call_value", None)):
                return lambda ctx: target.call_value([a(ctx) for a in args],
                                                     {k: v(ctx) for k, v in kwargs}, span)
            if self.symbols_ok or name in SYMBOL_FUNCS:
                return lambda ctx: CallValue(name, tuple(a(ctx) for a in args),
                                             {k: v(ctx) for k, v in kwargs}, span)
            cands = list(BUILTINS) + list(EXTERNAL_FUNCS)
            raise EvalError(f"unknown function '{name}'", e.name.span,
                            hint=did_you_mean(name, cands))
        impl, lo, hi = entry
        if not lo <= len(args) <= hi:
            want = f"{lo}" if lo == hi else f"{lo} to {hi}"
            noun = "argument" if want == "1" else "arguments"
            raise EvalError(f"'{name}' takes {want} {noun}, got {len(args)}", span)
        if kwargs:
            raise EvalError(f"'{name}' takes no named arguments", span)

        def run(ctx: Ctx) -> Value:
            vals = [a(ctx) for a in args]
            with np.errstate(all="ignore"):        # checked: a non-finite result is an error
                return _finite(impl(ctx, vals, {}, span), span)
        return run


# Functions implemented elsewhere (noise, terrain generators) register a compile hook here:
# hook(compiler, call_node, compiled_args, compiled_kwargs) -> Compiled.
EXTERNAL_FUNCS: dict[str, Callable[[ExprCompiler, ast.Call, list[Compiled],
                                    list[tuple[str, Compiled]]], Compiled]] = \
    LazyTable("functions")

# Names that stand for themselves when not otherwise defined (shape and distribution calls,
# option words); the evaluator interprets them by context.
SYMBOL_FUNCS: set[str] = LazySet({
    "sphere", "box", "cylinder", "cone", "torus", "plane", "mesh", "disc", "point", "heightfield",
    "spheres", "trails", "blobs", "self", "surface_of",
})


def evaluate_const(e: ast.Expr, resolver: Resolver, rng: np.random.Generator | None = None,
                   symbols_ok: bool = False) -> Value:
    """Compile and run an expression with no runtime bindings."""
    fn = ExprCompiler(resolver, symbols_ok=symbols_ok).compile(e)
    return fn(Ctx(rng=rng if rng is not None else np.random.default_rng(0)))
