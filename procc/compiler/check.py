"""Check stage: unknown properties and unknown names, all collected before evaluation."""

from __future__ import annotations


from procc.compiler.expr import (BUILTINS, CLOCK_NAMES, CONSTANTS, EXTERNAL_FUNCS, SYMBOL_FUNCS,
                                 did_you_mean)
from procc.compiler.schema import SCENE_BLOCK, BlockInfo, Schema, block
from procc.compiler.scope import ModuleScope
from procc.dsl import ast
from procc.errors import CheckError, ProcError, warn

_DECL_HINT = {"place", "param", "let", "import", "scene", "repeat"}

def check_module(scope: ModuleScope) -> list[ProcError]:
    """Every problem found in one module, in source order."""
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
        self.top = set(scope.visible_names()) | set(CLOCK_NAMES)

    def err(self, msg: str, span: ast.SourceSpan, hint: str | None = None) -> None:
        self.errors.append(CheckError(msg, span, hint))

    # -- statements --
    def stmt(self, s: ast.Stmt, bound: frozenset[str]) -> None:
        if isinstance(s, ast.Param):
            self.expr(s.value, bound)
        elif isinstance(s, ast.SceneStmt):
            self.block(s.body, SCENE_BLOCK.schema, "scene", bound, SCENE_BLOCK)
        elif isinstance(s, ast.Decl):
            names = bound | {f.name for f in s.formals or ()}
            for f in s.formals or ():
                if f.default is not None:
                    self.expr(f.default, names)
            info = block(s.kind)
            self.block(s.body, info.schema, s.kind, names | self._defines(s.body), info)
            if s.kind == "lsystem":
                self.errors.extend(check_brackets(s))
                property_words_in_words(s, info.schema)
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
            if m.key == "density":                  # a map over the ground: x and z
                self.expr(m.value, bound | {"x", "z"})
            elif m.key not in ("material", "texture"):
                self.expr(m.value, bound)

    # -- blocks --
    def block(self, block: ast.Block, schema: Schema, where: str, bound: frozenset[str],
              info: BlockInfo) -> None:
        for e in block.entries:
            if isinstance(e, ast.Item):
                self.item(e, schema, where, bound, info)
            elif isinstance(e, ast.DefineItem):
                for _, ex, _ in e.bindings:
                    self.expr(ex, bound)
            elif isinstance(e, ast.EntryRepeat):
                self._loop(e.vars, e.where, bound)
                self.block(e.block, schema, where, bound | {v.name for v in e.vars}, info)
            elif isinstance(e, ast.RulesBlock):
                for p in e.productions:
                    self.production(p, bound)

    def item(self, it: ast.Item, schema: Schema, where: str, bound: frozenset[str],
             info: BlockInfo) -> None:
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
                         did_you_mean(first.dotted, sorted(schema)) or
                         f"properties here: {', '.join(sorted(schema)[:14])}")
            else:
                self.err(f"a value without a property name in {where}", it.span,
                         f"properties here: {', '.join(sorted(schema)[:12])}")
            return
        if it.key not in schema:
            self.err(f"'{it.key}' is not a property of {where}", it.key_span,
                     did_you_mean(it.key, sorted(schema)) or
                     f"properties here: {', '.join(sorted(schema)[:14])}")
            return
        bound = bound | info.runtime.get((where, it.key), frozenset())
        symbolic = it.key in info.symbolic
        for i, a in enumerate(it.args):
            if i > 0 and not symbolic and self._stray_property(
                    a.value, schema, where, bound, followed=i + 1 < len(it.args)):
                continue
            if i == 0 and symbolic and isinstance(a.value, (ast.Name, ast.Call)):
                if isinstance(a.value, ast.Call):
                    for x in a.value.args:
                        self.expr(x, bound)
                    for _, x in a.value.kwargs:
                        self.expr(x, bound)
                continue
            if symbolic and isinstance(a.value, ast.Name):
                continue
            self.expr(a.value, bound)
        sub = schema.get(it.key)
        if it.block is not None and sub is not None:
            self.block(it.block, sub, it.key if sub or it.key != "material" else "by_height",
                       bound, info)

    def _stray_property(self, v: ast.Expr, schema: Schema, where: str,
                        bound: frozenset[str], followed: bool = False) -> bool:
        """A misspelled property word after a value (`look_at [0, 2, 0] angel 40`) reads as one
        more value of the property before it: report it as the property it resembles.  A word
        that also resembles a name in scope is taken for that name, unless a value follows it
        (`angel 40` reads as a property with its value)."""
        if not isinstance(v, ast.Name) or len(v.parts) != 1:
            return False
        word = v.parts[0]
        known = bound | self.top | set(CONSTANTS)
        if word in known:
            return False
        as_name = did_you_mean(word, sorted(known))
        if as_name is not None and not followed:
            return False
        hint = did_you_mean(word, sorted(schema))
        if hint is None:
            return False
        if as_name is not None:
            hint = f"{hint[:-1]}, or the name {as_name.removeprefix('did you mean ')}"
        self.err(f"unknown property '{word}' in {where}", v.span, hint)
        return True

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
        if type(e) is ast.Num:
            return
        names: list[ast.Name] = []
        calls: list[ast.Call] = []
        _collect(e, names, calls)
        if calls:                   # bare names given to expression functions are their words
            words = {id(a) for c in calls if c.name.dotted in EXTERNAL_FUNCS
                     for a in c.args if type(a) is ast.Name}
            names = [n for n in names if id(n) not in words]
        for n in names:
            head = n.parts[0]
            if head in bound or head in self.top or head in CONSTANTS:
                continue
            self.err(f"unknown name '{n.dotted}'", n.span,
                     did_you_mean(head, sorted(bound | self.top | set(CONSTANTS))))
        for c in calls:
            name = c.name.dotted
            known = (name in BUILTINS or name in EXTERNAL_FUNCS or name in SYMBOL_FUNCS
                     or c.name.parts[0] in self.top)
            if not known:
                self.err(f"unknown function '{name}'", c.name.span,
                         did_you_mean(name, sorted(set(BUILTINS) | set(EXTERNAL_FUNCS))))


_LEAVES = (ast.Num, ast.Str, ast.Bool, ast.Rgb)


def _collect(e: object, names: list[ast.Name], calls: list[ast.Call]) -> None:
    """The names and the calls in an expression, in the order of a walk from its root (one
    pass: the checker looks at every expression of a file)."""
    t = type(e)
    if t is ast.Name:
        names.append(e)  # type: ignore[arg-type]
    elif t in _LEAVES:
        return
    elif t is ast.BinOp:
        _collect(e.left, names, calls)  # type: ignore[attr-defined]
        _collect(e.right, names, calls)  # type: ignore[attr-defined]
    elif t is ast.Vector:
        for x in e.items:  # type: ignore[attr-defined]
            _collect(x, names, calls)
    elif t is ast.Call:
        calls.append(e)  # type: ignore[arg-type]
        for x in e.args:  # type: ignore[attr-defined]
            _collect(x, names, calls)
        for _, x in e.kwargs:  # type: ignore[attr-defined]
            _collect(x, names, calls)
    elif t is ast.Unary:
        _collect(e.operand, names, calls)  # type: ignore[attr-defined]
    elif t is ast.Cond:
        for x in (e.test, e.then, e.other):  # type: ignore[attr-defined]
            _collect(x, names, calls)
    elif t is ast.Spread:
        _collect(e.center, names, calls)  # type: ignore[attr-defined]
        _collect(e.half_width, names, calls)  # type: ignore[attr-defined]


def property_words_in_words(decl: ast.Decl, schema: Schema) -> None:
    """Warn where an L-system word holds a property word (`axiom F  iterations 2` on one line:
    a word runs to the end of its line, so `iterations 2` is read as modules of the axiom)."""
    declared = {a.value.parts[0] for e in decl.body.entries if isinstance(e, ast.Item)
                and e.key == "modules" for a in e.args if isinstance(a.value, ast.Name)}
    for e in decl.body.entries:
        words = [e.word] if isinstance(e, ast.ChunkItem) and e.key == "axiom" else \
            [p.successor for p in e.productions] if isinstance(e, ast.RulesBlock) else []
        for w in words:
            hit = next((m for m in w.items if m.kind == "module" and m.text in schema
                        and len(m.text) > 1 and m.text not in declared), None)
            if hit is not None:
                warn(f"'{hit.text}' is read as modules of this L-system word: a word runs to "
                     f"the end of its line", hit.span,
                     f"put {hit.text} on a line of its own (or end the word with ';')")
                break


# ---- brackets of L-system productions -----------------------------------------------------------

_Profile = tuple[int, int]          # (net depth change, lowest depth reached) of a word
_Symbols = list[tuple[str, ast.WModule]]
_MAX_TRACED = 200                   # iterations beyond this are not traced for an empty pop


def _unmatched(word: ast.Word) -> tuple[list[ast.WModule], list[ast.WModule]]:
    """The ']' of ``word`` without a '[' before them, and the '[' it never closes."""
    opened: list[ast.WModule] = []
    stray: list[ast.WModule] = []
    for m in word.items:
        if m.kind == "push":
            opened.append(m)
        elif m.kind == "pop":
            if opened:
                opened.pop()
            else:
                stray.append(m)
    return stray, opened


def check_brackets(decl: ast.Decl) -> list[ProcError]:
    """Warn at every production whose '[' and ']' do not pair up; an error when the derived word
    certainly closes a branch that was never opened (the turtle would pop an empty stack)."""
    blocks = [e for e in decl.body.entries if isinstance(e, ast.RulesBlock)]
    fatal = _empty_pop(decl, blocks)
    errors: list[ProcError] = []
    if fatal is not None:
        where = "the axiom" if fatal[1] is None else "this production"
        errors.append(CheckError(
            f"unbalanced brackets: this ']' closes a branch that was never opened (in {where}, "
            f"lsystem '{decl.name}' pops an empty branch stack after {fatal[2]} "
            f"iteration{'s' if fatal[2] != 1 else ''})", fatal[0].span,
            "every ']' needs its '[' earlier in the same production"))
    for rb in blocks:
        for p in rb.productions:
            stray, opened = _unmatched(p.successor)
            if stray and (fatal is None or fatal[1] is not p):
                warn("unbalanced brackets: this ']' closes a branch that its production did "
                     "not open", stray[0].span,
                     "a production should open and close its own branches")
            if opened:
                warn("unbalanced brackets: this '[' is never closed in its production",
                     opened[-1].span, "the branch then runs to the end of the word; add its ']'")
    return errors


def _symbols(word: ast.Word, mods: object) -> _Symbols:
    out: _Symbols = []
    for m in word.items:
        if m.kind in ("push", "pop"):
            out.append(("[" if m.kind == "push" else "]", m))
        elif m.kind == "module":
            out.extend((name, m) for name, _ in mods.split(m))  # type: ignore[attr-defined]
        else:
            out.append((m.kind + ":" + m.text, m))
    return out


def _base(name: str) -> _Profile:
    return (1, 0) if name == "[" else (-1, -1) if name == "]" else (0, 0)


def _join(a: _Profile, b: _Profile) -> _Profile:
    return a[0] + b[0], min(a[1], a[0] + b[1])


def _empty_pop(decl: ast.Decl, blocks: list[ast.RulesBlock]
               ) -> tuple[ast.WModule, ast.Production | None, int] | None:
    """The ']' that pops an empty stack in the derived word, its production (None for the
    axiom) and the iteration count, when the rules decide it whatever the random choices."""
    from procc.compiler.generators.lsystem import Modules
    entries = decl.body.entries
    axiom = next((e.word for e in entries if isinstance(e, ast.ChunkItem) and e.key == "axiom"),
                 None)
    steps = next((e.args[0].value for e in entries if isinstance(e, ast.Item)
                  and e.key == "iterations" and len(e.args) == 1), None)
    if axiom is None or not isinstance(steps, ast.Num) or not 0 <= steps.value <= _MAX_TRACED:
        return None
    mods = Modules([a.value.parts[0] for e in entries if isinstance(e, ast.Item)
                    and e.key == "modules" for a in e.args if isinstance(a.value, ast.Name)])
    n = int(steps.value)
    prods = [(rb.kind, p) for rb in blocks for p in rb.productions]
    if all(_unmatched(p.successor) == ([], []) for _, p in prods):
        return _find_pop(_symbols(axiom, mods), None, 0, 0, {}, [{}], n)  # rewriting keeps depths
    rules: dict[str, tuple[ast.Production, _Symbols]] = {}
    for kind, p in prods:
        pred = _symbols(p.pred, mods)
        if kind != "rules" or len(pred) != 1 or pred[0][0] in ("[", "]") or pred[0][0] in rules \
                or any(x is not None for x in (p.guard, p.left, p.right, p.prob)):
            return None        # a choice, a condition or a later rewriting decides the brackets
        rules[pred[0][0]] = (p, _symbols(p.successor, mods))
    return _find_pop(_symbols(axiom, mods), None, n, 0, rules, _profiles(rules, n), n)


def _profiles(rules: dict[str, tuple[ast.Production, _Symbols]], n: int
              ) -> list[dict[str, _Profile]]:
    """table[k][name]: the profile of what symbol ``name`` becomes after k rewritings."""
    table: list[dict[str, _Profile]] = [{name: (0, 0) for name in rules}]
    for _ in range(n):
        prev = table[-1]
        level = {}
        for name, (_, succ) in rules.items():
            prof: _Profile = (0, 0)
            for sym, _ in succ:
                prof = _join(prof, prev.get(sym, _base(sym)))
            level[name] = prof
        table.append(level)
    return table


def _find_pop(word: _Symbols, owner: ast.Production | None, k: int, depth: int,
              rules: dict[str, tuple[ast.Production, _Symbols]],
              table: list[dict[str, _Profile]], n: int
              ) -> tuple[ast.WModule, ast.Production | None, int] | None:
    """Follow the rewriting down to the first ']' that takes the depth below zero."""
    for name, m in word:
        prof = table[k].get(name, _base(name)) if k > 0 else _base(name)
        if depth + prof[1] >= 0:
            depth += prof[0]
            continue
        if k == 0 or name not in rules:
            return m, owner, n
        prod, succ = rules[name]
        return _find_pop(succ, prod, k - 1, depth, rules, table, n)
    return None
