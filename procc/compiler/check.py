"""Check stage: unknown properties and unknown names, all collected before evaluation."""

from __future__ import annotations

from typing import Iterator

from procc.compiler.expr import BUILTINS, CONSTANTS, EXTERNAL_FUNCS, SYMBOL_FUNCS, did_you_mean
from procc.compiler.schema import DECLS, SCENE, SYMBOLIC, Schema
from procc.compiler.scope import ModuleScope
from procc.dsl import ast
from procc.errors import CheckError, ProcError

_DECL_HINT = {"place", "param", "let", "import", "scene", "repeat"}

# Names a property binds while it is evaluated: (block, property) -> names.  An ecosystem
# species' model arguments see the representative's radius, age and vigor; density maps see x, z.
_RUNTIME: dict[tuple[str, str], frozenset[str]] = {
    ("species", "model"): frozenset({"radius", "age", "vigor"}),
    ("species", "density"): frozenset({"x", "z"}),
    ("ecosystem", "density"): frozenset({"x", "z"}),
    ("species", "image"): frozenset({"x", "z"}),       # `density image("m.png") * x` (see
    ("ecosystem", "image"): frozenset({"x", "z"}),     # gen_ecosystem.image_calls)
    ("terrain", "height"): frozenset({"x", "z"}),
    ("cloud", "density"): frozenset({"x", "y", "z"}),
    ("cloth", "color"): frozenset({"u", "v"}),      # per-vertex cloth colours
}


def check_module(scope: ModuleScope) -> list[ProcError]:
    """Every problem found in one module, in source order."""
    from procc.compiler import generators  # noqa: F401  (noise and shape functions register)
    errors: list[ProcError] = list(scope.errors)
    c = _Checker(scope, errors)
    for s in scope.module.statements:
        c.stmt(s, frozenset())
    errors.sort(key=lambda e: (e.span.line, e.span.column) if e.span else (0, 0))
    return errors


class _Checker:
    def __init__(self, scope: ModuleScope, errors: list[ProcError]) -> None:
        self.scope = scope
        self.errors = errors
        self.top = set(scope.visible_names())

    def err(self, msg: str, span: ast.SourceSpan, hint: str | None = None) -> None:
        self.errors.append(CheckError(msg, span, hint))

    # -- statements --
    def stmt(self, s: ast.Stmt, bound: frozenset[str]) -> None:
        if isinstance(s, ast.Param):
            self.expr(s.value, bound)
        elif isinstance(s, ast.SceneStmt):
            self.block(s.body, SCENE, "scene", bound)
        elif isinstance(s, ast.Decl):
            names = bound | {f.name for f in s.formals or ()}
            for f in s.formals or ():
                if f.default is not None:
                    self.expr(f.default, names)
            self.block(s.body, DECLS[s.kind], s.kind, names | self._defines(s.body))
        elif isinstance(s, ast.Place):
            self.shape_item(s.item, bound)
        elif isinstance(s, ast.Repeat):
            inner = bound | {v.name for v in s.vars}
            self._loop(s.vars, s.where, bound)
            for b in s.body:
                self.stmt(b, inner)

    def _defines(self, block: ast.Block) -> frozenset[str]:
        return frozenset(n for e in block.entries if isinstance(e, ast.DefineItem)
                         for n, _, _ in e.bindings)

    def _loop(self, vars: tuple[ast.LoopVar, ...], where: ast.Expr | None,
              bound: frozenset[str]) -> None:
        names = set(bound)
        for v in vars:
            self.expr(v.start, frozenset(names))
            self.expr(v.stop, frozenset(names))
            names.add(v.name)
        if where is not None:
            self.expr(where, frozenset(names))

    def shape_item(self, it: ast.ShapeItem, bound: frozenset[str]) -> None:
        sh = it.shape
        if isinstance(sh, ast.CsgShape):
            for c in sh.children:
                if isinstance(c, ast.ShapeRepeat):
                    self._loop(c.vars, c.where, bound)
                    inner = bound | {v.name for v in c.vars}
                    for k in c.children:
                        self.shape_item(k, inner) if isinstance(k, ast.ShapeItem) else None
                else:
                    self.shape_item(c, bound)
        elif isinstance(sh, ast.ShapeCall):
            for a in sh.call.args:
                self.expr(a, bound)
            for _, a in sh.call.kwargs:
                self.expr(a, bound)
        for m in it.modifiers:
            if m.key not in ("material", "texture"):
                self.expr(m.value, bound)

    # -- blocks --
    def block(self, block: ast.Block, schema: Schema, where: str, bound: frozenset[str]) -> None:
        for e in block.entries:
            if isinstance(e, ast.Item):
                self.item(e, schema, where, bound)
            elif isinstance(e, ast.DefineItem):
                for _, ex, _ in e.bindings:
                    self.expr(ex, bound)
            elif isinstance(e, ast.EntryRepeat):
                self._loop(e.vars, e.where, bound)
                self.block(e.block, schema, where, bound | {v.name for v in e.vars})
            elif isinstance(e, ast.RulesBlock):
                for p in e.productions:
                    self.production(p, bound)

    def item(self, it: ast.Item, schema: Schema, where: str, bound: frozenset[str]) -> None:
        if it.key is None:
            if not schema and where in ("material", "by_height"):
                return
            if where in ("maps2d", "maps3d", "palette", "materials") or not schema:
                for a in it.args:
                    if not isinstance(a.value, ast.Name):
                        self.expr(a.value, bound)
                return
            first = it.args[0].value if it.args else None
            if isinstance(first, ast.Name):
                self.err(f"unknown property '{first.dotted}' in {where}", first.span,
                         did_you_mean(first.dotted, sorted(schema)))
            else:
                self.err(f"a value without a property name in {where}", it.span,
                         f"properties here: {', '.join(sorted(schema)[:12])}")
            return
        if it.key not in schema:
            self.err(f"'{it.key}' is not a property of {where}", it.key_span,
                     did_you_mean(it.key, sorted(schema)) or
                     f"properties here: {', '.join(sorted(schema)[:14])}")
            return
        bound = bound | _RUNTIME.get((where, it.key), frozenset())
        for i, a in enumerate(it.args):
            if i == 0 and it.key in SYMBOLIC and isinstance(a.value, (ast.Name, ast.Call)):
                if isinstance(a.value, ast.Call):
                    for x in a.value.args:
                        self.expr(x, bound)
                    for _, x in a.value.kwargs:
                        self.expr(x, bound)
                continue
            if it.key in SYMBOLIC and isinstance(a.value, ast.Name):
                continue
            self.expr(a.value, bound)
        sub = schema.get(it.key)
        if it.block is not None and sub is not None:
            self.block(it.block, sub, it.key if sub or it.key != "material" else "by_height",
                       bound)

    def production(self, p: ast.Production, bound: frozenset[str]) -> None:
        names = set(bound)
        for w in (p.left, p.pred, p.right):
            if w is None:
                continue
            for m in w.items:
                for a in m.args or ():
                    if isinstance(a, ast.Name) and len(a.parts) == 1:
                        names.add(a.parts[0])
        fn = frozenset(names)
        if p.guard is not None:
            self.expr(p.guard, fn)
        if p.prob is not None:
            self.expr(p.prob, fn)
        for m in p.successor.items:
            if m.kind == "query":
                continue
            for a in m.args or ():
                self.expr(a, fn)

    # -- expressions --
    def expr(self, e: ast.Expr, bound: frozenset[str]) -> None:
        for n in _names(e):
            head = n.parts[0]
            if head in bound or head in self.top or head in CONSTANTS:
                continue
            self.err(f"unknown name '{n.dotted}'", n.span,
                     did_you_mean(head, sorted(bound | self.top | set(CONSTANTS))))
        for c in _calls(e):
            name = c.name.dotted
            known = (name in BUILTINS or name in EXTERNAL_FUNCS or name in SYMBOL_FUNCS
                     or c.name.parts[0] in self.top)
            if not known:
                self.err(f"unknown function '{name}'", c.name.span,
                         did_you_mean(name, sorted(set(BUILTINS) | set(EXTERNAL_FUNCS))))


def _walk(e: object) -> Iterator[object]:
    yield e
    if isinstance(e, ast.BinOp):
        yield from _walk(e.left)
        yield from _walk(e.right)
    elif isinstance(e, ast.Unary):
        yield from _walk(e.operand)
    elif isinstance(e, ast.Cond):
        for x in (e.test, e.then, e.other):
            yield from _walk(x)
    elif isinstance(e, ast.Spread):
        yield from _walk(e.center)
        yield from _walk(e.half_width)
    elif isinstance(e, ast.Vector):
        for x in e.items:
            yield from _walk(x)
    elif isinstance(e, ast.Call):
        for x in e.args:
            yield from _walk(x)
        for _, x in e.kwargs:
            yield from _walk(x)


def _names(e: ast.Expr) -> Iterator[ast.Name]:
    calls_with_symbol_args = set()
    for x in _walk(e):
        if isinstance(x, ast.Call) and (x.name.dotted in EXTERNAL_FUNCS):
            calls_with_symbol_args.update(id(a) for a in x.args if isinstance(a, ast.Name))
    for x in _walk(e):
        if isinstance(x, ast.Name) and id(x) not in calls_with_symbol_args:
            yield x


def _calls(e: ast.Expr) -> Iterator[ast.Call]:
    for x in _walk(e):
        if isinstance(x, ast.Call):
            yield x
