"""Evaluate stage: typed reading of a block's properties (`angle 40`, `size 800 x 600`)."""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import numpy as np

from procc.dsl import ast
from procc.compiler.expr import (Ctx, ExprCompiler, Resolver, Symbol, Value, describe,
                                 hex_color)
from procc.compiler.schema import SYMBOLIC
from procc.errors import EvalError, SourceSpan


class Props:
    """The properties of one block, evaluated on demand in ``resolver`` with ``rng``.

    ``symbolic``: the properties whose first value is an option word (the block's declaration
    says which: compiler/schema.py); ``defaults``: the declared default of each property, used
    by the typed getters when the block does not set it and the caller gives no default."""

    def __init__(self, block: ast.Block | None, resolver: Resolver, rng: np.random.Generator,
                 span: SourceSpan | None = None, symbolic: frozenset[str] = SYMBOLIC,
                 defaults: Mapping[str, Any] | None = None) -> None:
        self.block = block
        self.resolver = resolver
        self.rng = rng
        self.span = span or (block.span if block is not None else None)
        self.entries = list(block.entries) if block is not None else []
        self.symbolic = symbolic
        self.defaults: Mapping[str, Any] = defaults or {}

    def sub(self, block: ast.Block | None, span: SourceSpan | None = None) -> Props:
        """The properties of a ``{ }`` sub-block (``emitter { … }``): same resolver, stream and
        option words; its defaults are the reader's."""
        return Props(block, self.resolver, self.rng, span, self.symbolic)

    def _default(self, key: str, given: Any) -> Any:
        return self.defaults.get(key) if given is None else given

    # -- raw access --
    def items(self, key: str) -> list[ast.Item]:
        return [e for e in self.entries if isinstance(e, ast.Item) and e.key == key]

    def item(self, key: str) -> ast.Item | None:
        """The last ``key`` item (a property given again overrides, as in POV-Ray); an earlier
        one with nothing after it (``angle angle 40``, a value lost in an edit) is an error."""
        found = self.items(key)
        for it in found[:-1]:
            if not it.args and it.block is None:
                raise EvalError(f"'{key}' needs a value", it.key_span or it.span,
                                hint=f"'{key}' is given again later; delete this one")
        return found[-1] if found else None

    def has(self, key: str) -> bool:
        return self.item(key) is not None

    def bare(self) -> list[ast.Item]:
        return [e for e in self.entries if isinstance(e, ast.Item) and e.key is None]

    def of_type(self, cls: type) -> list[Any]:
        return [e for e in self.entries if isinstance(e, cls)]

    def value(self, e: ast.Expr, symbols_ok: bool = False, env: dict[str, Value] | None = None,
             n: int = 1) -> Value:
        fn = ExprCompiler(self.resolver, runtime=frozenset(env or ()),
                          symbols_ok=symbols_ok).compile(e)
        return fn(Ctx(env=env or {}, n=n, rng=self.rng))

    def args(self, item: ast.Item, symbolic: bool | None = None) -> list[Value]:
        sym = item.key in self.symbolic if symbolic is None else symbolic
        out = []
        for i, a in enumerate(item.args):
            out.append(self.value(a.value, symbols_ok=sym and i == 0 or
                                 isinstance(a.value, ast.Name) and sym))
        return out

    def first(self, key: str, symbolic: bool | None = None) -> tuple[Value, ast.Item] | None:
        it = self.item(key)
        if it is None:
            return None
        if not it.args:
            raise EvalError(f"'{key}' needs a value", it.span)
        sym = key in self.symbolic if symbolic is None else symbolic
        return self.value(it.args[0].value, symbols_ok=sym), it

    # -- typed getters --
    def _required(self, key: str, given: Any) -> Any:
        """``given``, else the declared default, else the error for a missing property."""
        value = self._default(key, given)
        if value is None:
            raise EvalError(f"missing '{key}'", self.span)
        return value

    def num(self, key: str, default: float | None = None, lo: float | None = None,
            hi: float | None = None, lo_open: bool = False) -> float:
        got = self.first(key)
        if got is None:
            return self._required(key, default)
        v, it = got
        return check_range(as_float(v, it.args[0].value.span, key), it.args[0].value.span, key,
                           lo, hi, lo_open)

    def int(self, key: str, default: int | None = None, lo: int | None = None,
            hi: int | None = None) -> int:
        got = self.first(key)
        if got is None:
            return self._required(key, default)
        v, it = got
        span = it.args[0].value.span
        if isinstance(v, (bool, np.bool_)):      # `substeps on`: a switch is not a count
            raise EvalError(f"'{key}' must be a whole number, got {'on' if v else 'off'}", span)
        f = as_float(v, span, key)
        if f != round(f):
            raise EvalError(f"'{key}' must be a whole number, got {f:g}", span)
        return int(check_range(f, span, key, lo, hi))

    def vec(self, key: str, default: Iterable[float] | None = None, size: int = 3) -> np.ndarray:
        got = self.first(key)
        if got is None:
            return np.asarray(list(self._required(key, default)), dtype=float)
        v, it = got
        return as_vec(v, it.args[0].value.span, key, size)

    def color(self, key: str, default: Iterable[float] | None = None) -> tuple[float, float, float]:
        """A linear colour: ``[r, g, b]`` in 0..1, or an sRGB hex string ``"#1a2b3c"``."""
        got = self.first(key)
        if got is not None and isinstance(got[0], str):
            c = hex_color(got[0], got[1].args[0].value.span)
            return (float(c[0]), float(c[1]), float(c[2]))
        v = self.vec(key, default, 3)
        return (float(v[0]), float(v[1]), float(v[2]))

    def boolean(self, key: str, default: bool | None = None) -> bool:
        it = self.item(key)
        if it is None:
            return bool(self._required(key, default))
        if not it.args:
            return True
        v = self.value(it.args[0].value)
        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        if isinstance(v, (int, float)):
            return bool(v)
        raise EvalError(f"'{key}' must be on or off, got {describe(v)}", it.args[0].value.span)

    def sym(self, key: str, default: str | None, choices: Iterable[str]) -> str:
        got = self.first(key, symbolic=True)
        if got is None:
            return str(self._required(key, default))
        v, it = got
        return as_choice(v, it.args[0].value.span, key, list(choices))

    def dims(self, key: str, default: tuple[int, int] | None = None) -> tuple[int, int]:
        """``key W x H`` or ``key N`` (square)."""
        it = self.item(key)
        if it is None:
            return tuple(self._required(key, default))  # type: ignore[return-value]
        vals = [as_float(self.value(a.value), a.value.span, key) for a in it.args]
        if len(vals) == 1:
            vals = vals * 2
        if len(vals) != 2:
            raise EvalError(f"'{key}' takes W x H", it.span)
        for v, a in zip(vals, it.args):
            if v != round(v) or v < 1:
                raise EvalError(f"'{key}' must be whole numbers ≥ 1, got {v:g}", a.value.span)
        return int(vals[0]), int(vals[1])


def as_float(v: Value, span: SourceSpan, what: str) -> float:
    if isinstance(v, (bool, np.bool_)):
        return float(v)
    if isinstance(v, (int, float, np.floating, np.integer)):
        f = float(v)
        if not math.isfinite(f):
            raise EvalError(f"'{what}' is not a finite number", span)
        return f
    raise EvalError(f"'{what}' must be a number, got {describe(v)}", span)


def as_vec(v: Value, span: SourceSpan, what: str, size: int | None = 3) -> np.ndarray:
    if isinstance(v, (int, float)) and size is not None:
        return np.full(size, float(v))
    if not isinstance(v, np.ndarray) or v.ndim != 1 or (size is not None and v.shape[0] != size):
        want = f"a {size}-vector like [1, 2, 3]" if size == 3 else f"a {size}-vector"
        raise EvalError(f"'{what}' must be {want}, got {describe(v)}", span)
    if not np.isfinite(v).all():
        raise EvalError(f"'{what}' has a non-finite component", span)
    return v.astype(float)


def check_range(v: float, span: SourceSpan, what: str, lo: float | None, hi: float | None,
                lo_open: bool = False) -> float:
    if lo is not None and (v < lo or (lo_open and v == lo)):
        rel = ">" if lo_open else "≥"
        raise EvalError(f"'{what}' must be {rel} {lo:g}, got {v:g}", span)
    if hi is not None and v > hi:
        raise EvalError(f"'{what}' must be ≤ {hi:g}, got {v:g}", span,
                        hint="a limit protects against runaway sizes; see the docs to raise it")
    return v


def as_choice(v: Value, span: SourceSpan, what: str, choices: list[str]) -> str:
    name = v.name if isinstance(v, Symbol) else v if isinstance(v, str) else None
    if name is None or name not in choices:
        from procc.errors import did_you_mean
        shown = name if name is not None else describe(v)
        raise EvalError(f"unknown {what} '{shown}'", span,
                        hint=did_you_mean(str(shown), choices) or
                        f"choose one of: {', '.join(choices)}")
    return name
