"""Evaluate stage: name resolution across modules (params, lets, declarations, imports)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from procc.dsl import ast
from procc.dsl.imports import Program, module_name
from procc.compiler.expr import (CONSTANTS, Ctx, ExprCompiler, Resolver, Value, component,
                                 describe, evaluate_const)
from procc.errors import (CheckError, EvalError, ProcError, ProcErrors, SourceSpan,
                          did_you_mean)
from procc.settings import derive_rng


def shape_target(shape: ast.Shape) -> str:
    """What a shape places, for naming its statement: ``sphere``, ``plants.tree``, ``union``."""
    if isinstance(shape, ast.CsgShape):
        return shape.op
    if isinstance(shape, ast.ShapeRef):
        return shape.name.dotted
    return shape.call.name.dotted


def block_names(stmts: tuple[Any, ...]) -> dict[int, str]:
    """Structural names for the statements of one block (a module's top level, or a CSG
    shape's children), keyed by ``id`` of the ``ShapeItem`` or repeat node.

    A statement is named by its kind and what it places, inside the chain of its enclosing
    repeats (``repeat i/place sphere``), and numbered among the statements of the block with
    the same name, in source order (``repeat i/place sphere#1`` is the second).  Comments,
    blank lines, other declarations, a statement placing something else, a statement's own
    position, modifiers and arguments never change a name.
    """
    names: dict[int, str] = {}
    seen: dict[str, int] = {}

    def claim(node: Any, name: str) -> None:
        n = seen.get(name, 0)
        seen[name] = n + 1
        names[id(node)] = f"{name}#{n}"

    def walk(items: tuple[Any, ...], prefix: str) -> None:
        for s in items:
            if isinstance(s, (ast.Repeat, ast.ShapeRepeat)):
                name = f"{prefix}repeat {','.join(v.name for v in s.vars)}"
                claim(s, name)
                walk(s.body if isinstance(s, ast.Repeat) else s.children, name + "/")
            elif isinstance(s, (ast.Place, ast.ShapeItem)):
                item = s.item if isinstance(s, ast.Place) else s
                claim(item, f"{prefix}place {shape_target(item.shape)}")

    walk(stmts, "")
    return names


def iteration_name(bound: dict[str, Value]) -> str:
    """One repeat iteration named by its loop values (``i=2,j=0``), not by its count, so a
    longer range keeps the values of the iterations it already had."""
    return ",".join(f"{k}={int(v)}" for k, v in bound.items())


@dataclass(frozen=True, slots=True, eq=False)
class DeclRef:
    """A declaration seen as a value: placing it builds it, calling it binds its formals."""

    decl: ast.Decl
    scope: "ModuleScope"

    @property
    def qualified(self) -> str:
        return self.scope.qualify(self.decl.name)

    def call_value(self, args: list[Value], kwargs: dict[str, Value], span: SourceSpan
                   ) -> "DeclInstance":
        formals = self.decl.formals or ()
        names = [f.name for f in formals]
        if len(args) > len(names):
            raise EvalError(f"'{self.decl.name}' takes {len(names)} arguments, got {len(args)}",
                            span)
        bound: dict[str, Value] = dict(zip(names, args))
        for k, v in kwargs.items():
            if k not in names:
                raise EvalError(f"'{self.decl.name}' has no parameter '{k}'", span,
                                hint=did_you_mean(k, names) or
                                (f"its parameters are {', '.join(names)}" if names else
                                 f"declare one: {self.decl.kind} {self.decl.name}({k} = …)"))
            bound[k] = v
        return DeclInstance(self, tuple(sorted(bound.items(), key=lambda kv: kv[0])))


@dataclass(frozen=True, slots=True, eq=False)
class DeclInstance:
    ref: DeclRef
    args: tuple[tuple[str, Value], ...]
    member: int | None = None        # another member of a stochastic family (`variants`)

    def key(self) -> str:
        if not self.args and self.member is None:
            return self.ref.qualified
        parts = []
        for k, v in self.args:
            if isinstance(v, np.ndarray):
                v = tuple(np.round(v.ravel(), 9).tolist())
            elif isinstance(v, float):
                v = f"{v:.9g}"
            parts.append(f"{k}={v}")
        if self.member is not None:
            parts.append(f"seed={self.member}")
        return f"{self.ref.qualified}({', '.join(parts)})"

    def file_stem(self) -> str:
        """The instance's name made safe for a file name, and distinct per instance: the
        key sanitised (``m(cr=-0.3)`` -> ``m_cr_0_3``) plus, when that loses characters, a
        short hash of the whole key (``m_cr_0_3_1a2b3c4d``), so that ``m(cr: 0.3)`` and
        ``m(cr: -0.3)`` never write the same texture file."""
        key = self.key()
        stem = re.sub(r"[^A-Za-z0-9_]+", "_", key).strip("_") or "object"
        if stem == key:
            return stem
        return f"{stem}_{hashlib.sha256(key.encode('utf-8')).hexdigest()[:8]}"


class ChainResolver(Resolver):
    """Bindings in front of a parent resolver (formals, define blocks, loop variables)."""

    def __init__(self, bindings: dict[str, Value], parent: Resolver) -> None:
        self.bindings = bindings
        self.parent = parent

    def lookup(self, name: tuple[str, ...], span: SourceSpan) -> Value:
        if len(name) == 1 and name[0] in self.bindings:
            return self.bindings[name[0]]
        if len(name) == 2 and name[0] in self.bindings and name[1] in ("x", "y", "z", "w"):
            return component(self.bindings[name[0]], "xyzw".index(name[1]), ".".join(name), span)
        return self.parent.lookup(name, span)

    def visible_names(self) -> list[str]:
        return list(self.bindings) + self.parent.visible_names()


def top_names(module: ast.Module) -> set[str]:
    """The names a module declares at its top level (params, lets, declarations, imports)."""
    out: set[str] = set()
    for s in module.statements:
        if isinstance(s, (ast.Param, ast.Decl)):
            out.add(s.name)
        elif isinstance(s, ast.Import):
            out.update(s.names if s.names is not None else (module_name(s.path),))
    return out


class ModuleScope(Resolver):
    """The top-level names of one module: params, lets, declarations and imports."""

    def __init__(self, program: Program, path: str, scopes: dict[str, "ModuleScope"],
                 seed: int, overrides: dict[str, tuple[Value, SourceSpan | None]] | None = None,
                 ) -> None:
        self.program = program
        self.path = path
        self.scopes = scopes
        self.seed = seed
        self.module = program.modules[path]
        self.overrides = overrides or {}
        self.params: dict[str, ast.Param] = {}
        self.decls: dict[str, ast.Decl] = {}
        self.namespaces: dict[str, str] = {}
        self.imported: dict[str, tuple[str, str]] = {}
        self._values: dict[str, Value] = {}
        self._busy: set[str] = set()
        self._bounds: dict[str, Bounds] = {}
        self.errors: list[CheckError] = []
        self.clock: dict[str, float] = {}          # frame and time (set by the evaluator)
        self._index()

    # -- indexing --
    def _index(self) -> None:
        seen: dict[str, SourceSpan] = {}

        def claim(name: str, span: SourceSpan) -> None:
            if name in seen:
                prev = seen[name]
                self.errors.append(CheckError(
                    f"'{name}' is already defined (line {prev.line})", span))
            seen[name] = span

        for s in self.module.statements:
            if isinstance(s, ast.Param):
                claim(s.name, s.span)
                self.params[s.name] = s
            elif isinstance(s, ast.Decl):
                claim(s.name, s.name_span)
                self.decls[s.name] = s
            elif isinstance(s, ast.Import):
                target = self.program.links[(self.path, id(s))]
                if s.names is None:
                    ns = module_name(s.path)
                    claim(ns, s.span)
                    self.namespaces[ns] = target
                else:
                    members = top_names(self.program.modules[target])
                    for n in s.names:
                        claim(n, s.span)
                        self.imported[n] = (target, n)
                        if n not in members:
                            self.errors.append(CheckError(
                                f"module \"{s.path}\" has no member '{n}'", s.span,
                                hint=did_you_mean(n, sorted(members))))

    def scope_of(self, path: str) -> "ModuleScope":
        if path not in self.scopes:
            self.scopes[path] = ModuleScope(self.program, path, self.scopes, self.seed)
            self.scopes[path].clock = self.clock
        return self.scopes[path]

    def qualify(self, name: str) -> str:
        if self.path == self.program.main:
            return name
        return f"{module_name(self.path)}.{name}"

    # -- Resolver --
    def visible_names(self) -> list[str]:
        return list(self.params) + list(self.decls) + list(self.namespaces) + list(self.imported)

    def lookup(self, name: tuple[str, ...], span: SourceSpan) -> Value:
        head = name[0]
        if head in self.namespaces:
            if len(name) == 1:
                raise EvalError(f"'{head}' is a module; name one of its members, like "
                                f"{head}.something", span)
            return self.scope_of(self.namespaces[head]).lookup_member(name[1:], span, head)
        if head in self.imported:
            path, member = self.imported[head]
            return self.scope_of(path).lookup_member((member, *name[1:]), span, head)
        if head in self.params:
            v = self.param_value(head)
            if len(name) == 2 and name[1] in ("x", "y", "z", "w"):
                return component(v, "xyzw".index(name[1]), ".".join(name), span)
            if len(name) > 1:
                raise KeyError(name)
            return v
        if head in self.decls and len(name) == 1:
            return DeclRef(self.decls[head], self)
        if head in self.clock and len(name) == 1:
            return self.clock[head]
        raise KeyError(name)

    def lookup_member(self, name: tuple[str, ...], span: SourceSpan, ns: str) -> Value:
        try:
            return self.lookup(name, span)
        except KeyError:
            raise EvalError(f"module '{ns}' has no member '{'.'.join(name)}'", span,
                            hint=did_you_mean(name[0], self.visible_names())) from None

    def param_value(self, name: str) -> Value:
        if name in self._values:
            return self._values[name]
        if name not in self._busy:
            self._settle_dependencies(name)
        return self._compute(name)

    def _settle_dependencies(self, name: str) -> None:
        """Evaluate the params ``name`` depends on first, deepest first, with an explicit
        stack: a chain of 250 lets, each defined by the next, must not nest 250 evaluations
        (Python's recursion limit).  A dependency that fails, or is part of a cycle, is left
        to the ordinary lookup, which reports it where it is really used."""
        path, stack = {name}, [(name, iter(self._param_refs(name)))]
        while stack:
            top, deps = stack[-1]
            dep = next(deps, None)
            if dep is None:
                stack.pop()
                path.discard(top)
                if top != name:
                    try:
                        self._compute(top)
                    except EvalError:
                        pass
            elif dep not in path and dep not in self._values and dep not in self._busy:
                path.add(dep)
                stack.append((dep, iter(self._param_refs(dep))))

    def _param_refs(self, name: str) -> list[str]:
        """The params of this module that param ``name``'s expression names."""
        if name in self.overrides:
            return []
        out: list[str] = []
        todo: list[Any] = [self.params[name].value]
        while todo:
            node = todo.pop()
            if isinstance(node, ast.Name):
                if node.parts[0] in self.params and node.parts[0] not in out:
                    out.append(node.parts[0])
            elif isinstance(node, (tuple, list)):
                todo.extend(node)
            elif dataclasses.is_dataclass(node) and not isinstance(node, type):
                todo.extend(getattr(node, f.name) for f in dataclasses.fields(node))
        return out

    def _compute(self, name: str) -> Value:
        if name in self._values:
            return self._values[name]
        p = self.params[name]
        if name in self._busy:
            raise EvalError(f"'{name}' is defined in terms of itself", p.span)
        if name in self.overrides:
            v = self.overrides[name][0]
        else:
            self._busy.add(name)
            try:
                fn = ExprCompiler(self).compile(p.value)
                v = fn(Ctx(rng=derive_rng(self.seed, "param", self.qualify(name))))
            finally:
                self._busy.discard(name)
        if p.range is not None or p.step is not None:
            check_annotations(p, self.param_bounds(name), v, name in self.overrides)
        self._values[name] = v
        return v

    def param_bounds(self, name: str) -> "Bounds":
        """The range and step of param ``name``, evaluated and checked (each None if not
        given)."""
        if name not in self._bounds:
            self._bounds[name] = param_bounds(self.params[name])
        return self._bounds[name]


# ---- param annotations: `param n = 4 in 1..8 step 1 "iterations"` -----------------------------

Bounds = tuple[float | None, float | None, float | None]        # lo, hi, step


def param_bounds(p: ast.Param) -> Bounds:
    """A param's range and step, which are constant expressions (numbers, arithmetic, the
    constants pi, tau, e and phi): a step must be positive, the range not empty, and a step
    comes with a range."""
    def const(e: ast.Expr, what: str) -> float:
        for n in _names_in(e):
            if n.parts[0] not in CONSTANTS:
                raise EvalError(f"param '{p.name}': its {what} is a constant and cannot use "
                                f"'{n.dotted}'", n.span,
                                hint="write a number (or pi, tau, e, phi): `procc params` "
                                     "shows the same range whatever -D says")
        v = evaluate_const(e, Resolver())
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.floating)):
            raise EvalError(f"param '{p.name}': its {what} must be a number, got "
                            f"{describe(v)}", e.span)
        return float(v)

    lo = hi = step = None
    if p.range is not None:
        lo, hi = const(p.range.lo, "range"), const(p.range.hi, "range")
        if lo > hi:
            raise EvalError(f"param '{p.name}': the range {show_value(lo)}..{show_value(hi)} is "
                            f"empty (its low end is above its high end)", p.range.span,
                            hint=f"write it low to high: in {show_value(hi)}..{show_value(lo)}")
    if p.step is not None:
        step = const(p.step, "step")
        if p.range is None:
            raise EvalError(f"param '{p.name}': a step needs a range (the values are "
                            f"LO, LO + step, … up to HI)", p.step.span,
                            hint=f"for example: param {p.name} = … in 0..10 step "
                                 f"{show_value(step)}")
        if not step > 0:
            raise EvalError(f"param '{p.name}': the step must be positive, got "
                            f"{show_value(step)}", p.step.span)
    return lo, hi, step


def _names_in(e: Any) -> list[ast.Name]:
    out: list[ast.Name] = []
    todo = [e]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Name):
            out.append(node)
        elif isinstance(node, (tuple, list)):
            todo.extend(node)
        elif dataclasses.is_dataclass(node) and not isinstance(node, (type, SourceSpan)):
            todo.extend(getattr(node, f.name) for f in dataclasses.fields(node))
    return out


def check_annotations(p: ast.Param, bounds: Bounds, v: Value, overridden: bool) -> None:
    """``v``, the default of ``p`` or its ``-D`` value, inside the range and on the step grid
    (every component of a vector).  A default is blamed at itself, a -D value at the
    annotation it breaks."""
    lo, hi, step = bounds
    if p.range is None or lo is None or hi is None:
        return
    what = f"-D {p.name}={show_value(v)}" if overridden else \
        f"param '{p.name}' is {show_value(v)}"
    shown = f"{show_value(lo)}..{show_value(hi)}"
    if isinstance(v, (bool, np.bool_)) or not (
            isinstance(v, (int, float, np.floating)) or
            (isinstance(v, np.ndarray) and v.dtype.kind in "fi" and v.size)):
        kind = "a boolean" if isinstance(v, (bool, np.bool_)) else describe(v)
        raise EvalError(f"{what}: a range is for numbers and vectors, and this is {kind}",
                        p.range.span if overridden else p.value.span)
    xs = np.asarray(v, dtype=float).ravel()
    if not np.all((xs >= lo) & (xs <= hi)):
        if overridden:
            raise EvalError(f"{what} is outside the range of param '{p.name}', {shown}",
                            p.range.span, hint=f"give a value from {show_value(lo)} to "
                                               f"{show_value(hi)}")
        raise EvalError(f"{what}, outside its range {shown}", p.value.span)
    if step is None:
        return
    k = (xs - lo) / step
    off = np.abs(k - np.round(k)) > 1e-9 * np.maximum(1.0, np.abs(k))
    if np.any(off):
        x = float(xs[np.argmax(off)])
        below = lo + math.floor((x - lo) / step) * step
        top = hi + 1e-9 * max(1.0, abs(hi))
        near = [show_value(c) for c in (below, below + step) if c <= top]
        grid = f"{shown} step {show_value(step)}"
        msg = (f"{what} is not on the step grid of param '{p.name}' ({grid})" if overridden
               else f"{what}, not on its step grid {grid}")
        where = p.step.span if overridden and p.step is not None else p.value.span
        raise EvalError(msg, where, hint=f"the nearest values are {near[0]} and {near[1]}"
                        if len(near) == 2 else f"the nearest value is {near[0]}")


def show_value(v: Value) -> str:
    """A param's value as messages and `procc params` show it: 140, 0.5, [1, 0, 0], "x"."""
    return _show(json_value(v))


def _show(j: Any) -> str:
    if isinstance(j, float):
        return f"{j:.10g}"
    if isinstance(j, list):
        return "[" + ", ".join(_show(x) for x in j) + "]"
    return json.dumps(j)


def json_value(v: Value) -> Any:
    """A param's value as JSON: whole numbers as integers, vectors as lists, strings as
    strings, a declaration or a name as its name."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, float, np.floating, np.integer)):
        x = float(v)
        return int(x) if x.is_integer() and abs(x) < 2 ** 53 else x
    if isinstance(v, np.ndarray):
        if v.ndim == 0:
            return json_value(v.item())
        return [json_value(x) for x in v]
    if isinstance(v, (list, tuple)):
        return [json_value(x) for x in v]
    if isinstance(v, str):
        return v
    if isinstance(v, DeclRef):
        return v.qualified
    if isinstance(v, DeclInstance):
        return v.key()
    return getattr(v, "name", None) or str(v)


def param_listing(scope: "ModuleScope") -> list[dict[str, Any]]:
    """The params of a module (not its lets), in source order, with their values (-D ones
    included), ranges, steps and descriptions: what `procc params` prints."""
    out = []
    errors: list[ProcError] = []
    for name, p in scope.params.items():
        if not p.overridable:
            continue
        try:
            value = scope.param_value(name)
            lo, hi, step = scope.param_bounds(name)
        except ProcError as err:          # every bad param at once, as `procc check` does
            errors.append(err)
            continue
        out.append({"name": name, "value": json_value(value),
                    "range": None if lo is None else [json_value(lo), json_value(hi)],
                    "step": None if step is None else json_value(step),
                    "description": p.description})
    if errors:
        raise ProcErrors(errors)
    return out


def apply_overrides(scope: ModuleScope, defines: dict[str, Value]) -> None:
    """Check ``-D name=value`` overrides against the main module's params."""
    for name in defines:
        p = scope.params.get(name)
        if p is None:
            raise CheckError(f"-D {name}: the file declares no param '{name}'",
                             hint=did_you_mean(name, list(scope.params)))
        if not p.overridable:
            raise CheckError(f"-D {name}: '{name}' is a let and cannot be overridden; declare it "
                             f"with 'param' to allow -D", p.span)
    scope.overrides = {k: (v, None) for k, v in defines.items()}


def eval_in(expr: ast.Expr, resolver: Resolver, rng: np.random.Generator,
            symbols_ok: bool = False, env: dict[str, Any] | None = None) -> Value:
    """Evaluate one expression in a resolver (compile-time constant context)."""
    kind = type(expr)
    if kind is ast.Num:          # literals, the most common values, without compiling: the
        return expr.value        # values ExprCompiler gives them
    if kind is ast.Vector and all(type(x) is ast.Num for x in expr.items):
        return np.array([x.value for x in expr.items], dtype=float)
    fn = ExprCompiler(resolver, runtime=frozenset(env or ()), symbols_ok=symbols_ok).compile(expr)
    return fn(Ctx(env=env or {}, rng=rng))
