"""AST stage: lark Tree -> procc.dsl.ast nodes, with a span on every node."""

from __future__ import annotations

import re

from typing import Any, Callable

from lark import Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedInput, VisitError

from procc.dsl import ast, fastparse
from procc.dsl.fastparse import unescape as _unescape
from procc.dsl import parser as P
from procc.errors import LimitExceeded, ProcError, ProcSyntaxError, SourceSpan


class _ToAst(Transformer):  # type: ignore[type-arg]
    """Builds AST nodes bottom-up.  Chunks (L-system words) are parsed afterwards."""

    def __init__(self, path: str) -> None:
        super().__init__(visit_tokens=False)
        self.path = path

    # -- spans --
    def span(self, meta: Any) -> SourceSpan:
        if meta is None or getattr(meta, "empty", True):
            return SourceSpan(self.path, 1, 1, 1, 2)
        return SourceSpan(self.path, meta.line, meta.column, meta.end_line, meta.end_column)

    def tspan(self, tok: Token) -> SourceSpan:
        return SourceSpan(self.path, tok.line or 1, tok.column or 1, tok.end_line or tok.line or 1,
                          tok.end_column or (tok.column or 1) + len(tok))

    # -- statements --
    @v_args(meta=True)
    def start(self, meta: Any, children: list[Any]) -> tuple[Any, ...]:
        return tuple(c for c in children if c is not None and not isinstance(c, Token))

    @v_args(meta=True)
    def import_stmt(self, meta: Any, ch: list[Any]) -> ast.Import:
        names = ch[1] if len(ch) > 1 else None
        return ast.Import(_unescape(str(ch[0])), names, self.span(meta))

    def import_names(self, ch: list[Token]) -> tuple[str, ...]:
        return tuple(str(t) for t in ch)

    @v_args(meta=True)
    def param_stmt(self, meta: Any, ch: list[Any]) -> ast.Param:
        rng = step = doc = None
        for c in ch[2:]:
            if isinstance(c, ast.ParamRange):
                rng = c
            elif isinstance(c, Token):
                doc = _unescape(str(c))
            else:
                step = c[1]
        return ast.Param(str(ch[0]), ch[1], True, self.span(meta), rng, step, doc)

    @v_args(meta=True)
    def param_range(self, meta: Any, ch: list[Any]) -> ast.ParamRange:
        return ast.ParamRange(ch[0], ch[1], self.span(meta))

    def param_step(self, ch: list[Any]) -> tuple[str, Any]:
        return ("step", ch[0])

    @v_args(meta=True)
    def let_stmt(self, meta: Any, ch: list[Any]) -> ast.Param:
        return ast.Param(str(ch[0]), ch[1], False, self.span(meta))

    @v_args(meta=True)
    def scene_stmt(self, meta: Any, ch: list[Any]) -> ast.SceneStmt:
        return ast.SceneStmt(ch[0], self.span(meta))

    def decl_kind(self, ch: list[Token]) -> str:
        return str(ch[0])

    @v_args(meta=True)
    def decl(self, meta: Any, ch: list[Any]) -> ast.Decl:
        kind, name = ch[0], ch[1]
        formals = ch[2] if len(ch) == 4 else None
        return ast.Decl(kind, str(name), formals, ch[-1], self.span(meta), self.tspan(name))

    def formals(self, ch: list[Any]) -> tuple[ast.Formal, ...]:
        return tuple(c for c in ch if c is not None)

    @v_args(meta=True)
    def formal(self, meta: Any, ch: list[Any]) -> ast.Formal:
        return ast.Formal(str(ch[0]), ch[1] if len(ch) > 1 else None, self.span(meta))

    @v_args(meta=True)
    def decl_body(self, meta: Any, ch: list[Any]) -> ast.Block:
        return ast.Block(tuple(c for c in ch if c is not None and not isinstance(c, Token)),
                         self.span(meta))

    block = decl_body

    @v_args(meta=True)
    def place_stmt(self, meta: Any, ch: list[Any]) -> ast.Place:
        return ast.Place(ch[0], self.span(meta))

    def _loop(self, ch: list[Any]) -> tuple[tuple[ast.LoopVar, ...], ast.Expr | None, list[Any]]:
        loops = ch[0]
        rest = ch[1:]
        where = None
        if rest and isinstance(rest[0], tuple) and rest[0] and rest[0][0] == "where":
            where = rest[0][1]
            rest = rest[1:]
        return loops, where, rest

    @v_args(meta=True)
    def repeat_stmt(self, meta: Any, ch: list[Any]) -> ast.Repeat:
        loops, where, rest = self._loop(ch)
        body = tuple(c for c in rest if c is not None and not isinstance(c, Token))
        return ast.Repeat(loops, where, body, self.span(meta))

    def loop_vars(self, ch: list[ast.LoopVar]) -> tuple[ast.LoopVar, ...]:
        return tuple(ch)

    @v_args(meta=True)
    def loop_var(self, meta: Any, ch: list[Any]) -> ast.LoopVar:
        return ast.LoopVar(str(ch[0]), ch[1], ch[2], self.span(meta))

    def where(self, ch: list[Any]) -> tuple[str, Any]:
        return ("where", ch[0])

    # -- shapes --
    @v_args(meta=True)
    def shape_item(self, meta: Any, ch: list[Any]) -> ast.ShapeItem:
        return ast.ShapeItem(ch[0], tuple(ch[1:]), self.span(meta))

    @v_args(meta=True)
    def shape_ref(self, meta: Any, ch: list[Any]) -> ast.ShapeRef:
        return ast.ShapeRef(ch[0], self.span(meta))

    @v_args(meta=True)
    def shape_call(self, meta: Any, ch: list[Any]) -> ast.ShapeCall:
        return ast.ShapeCall(ch[0], self.span(meta))

    def csg_op(self, ch: list[Token]) -> str:
        return str(ch[0])

    @v_args(meta=True)
    def csg(self, meta: Any, ch: list[Any]) -> ast.CsgShape:
        return ast.CsgShape(ch[0], tuple(ch[1:]), self.span(meta))

    @v_args(meta=True)
    def shape_repeat(self, meta: Any, ch: list[Any]) -> ast.ShapeRepeat:
        loops, where, rest = self._loop(ch)
        return ast.ShapeRepeat(loops, where, tuple(rest), self.span(meta))

    def modkey(self, ch: list[Token]) -> Token:
        return ch[0]

    @v_args(meta=True)
    def modifier(self, meta: Any, ch: list[Any]) -> ast.Modifier:
        return ast.Modifier(str(ch[0]), ch[1], self.span(meta))

    # -- generic entries --
    def key(self, ch: list[Token]) -> Token:
        return ch[0]

    def sep(self, ch: list[Token]) -> tuple[str, str]:
        return ("sep", str(ch[0]))

    def arglist(self, ch: list[Any]) -> tuple[ast.Arg, ...]:
        out: list[ast.Arg] = []
        sep: str | None = None
        for c in ch:
            if isinstance(c, tuple) and len(c) == 2 and c[0] == "sep":
                sep = None if c[1] == "," else c[1]
            else:
                out.append(ast.Arg(c, sep))
                sep = None
        return tuple(out)

    @v_args(meta=True)
    def item(self, meta: Any, ch: list[Any]) -> ast.Item:
        key = ch[0]
        args: tuple[ast.Arg, ...] = ()
        block = None
        for c in ch[1:]:
            if isinstance(c, ast.Block):
                block = c
            elif isinstance(c, tuple):
                args = c
        return ast.Item(str(key), args, block, self.span(meta), self.tspan(key))

    @v_args(meta=True)
    def bare(self, meta: Any, ch: list[Any]) -> ast.Item:
        block = ch[1] if len(ch) > 1 else None
        sp = self.span(meta)
        return ast.Item(None, ch[0], block, sp, sp)

    @v_args(meta=True)
    def entry_repeat(self, meta: Any, ch: list[Any]) -> ast.EntryRepeat:
        loops, where, rest = self._loop(ch)
        return ast.EntryRepeat(loops, where, rest[0], self.span(meta))

    @v_args(meta=True)
    def chunk_item(self, meta: Any, ch: list[Any]) -> tuple[str, Any, Any]:
        key = str(ch[0].children[0]) if isinstance(ch[0], Tree) else str(ch[0])
        chunk = ch[1] if len(ch) > 1 else None
        return ("chunk_item", (key, chunk), self.span(meta))

    def chunk_key(self, ch: list[Token]) -> Token:
        return ch[0]

    ignore_key = chunk_key

    @v_args(meta=True)
    def define_item(self, meta: Any, ch: list[Any]) -> ast.DefineItem:
        return ast.DefineItem(tuple(c for c in ch if isinstance(c, tuple)), self.span(meta))

    @v_args(meta=True)
    def define_binding(self, meta: Any, ch: list[Any]) -> tuple[str, Any, SourceSpan]:
        return (str(ch[0]), ch[1], self.span(meta))

    def rules_key(self, ch: list[Token]) -> str:
        return str(ch[0])

    @v_args(meta=True)
    def lsys_rules(self, meta: Any, ch: list[Any]) -> tuple[str, Any, Any]:
        return ("rules", (ch[0], [c for c in ch[1:] if c is not None]), self.span(meta))

    @v_args(meta=True)
    def production(self, meta: Any, ch: list[Any]) -> tuple[str, Any, Any]:
        pred = ch[0]
        guard = prob = succ = None
        for c in ch[1:]:
            if isinstance(c, tuple) and c and c[0] == "guard":
                guard = c[1]
            elif isinstance(c, tuple) and c and c[0] == "prob":
                prob = c[1]
            elif isinstance(c, Token):
                succ = c
        return ("production", (pred, guard, succ, prob), self.span(meta))

    def pred_plain(self, ch: list[Token]) -> tuple[Any, Any, Any]:
        return (None, ch[0], None)

    # `*` for a context or a condition is cpfg's and ABOP's "any": none at all
    def pred_left(self, ch: list[Token]) -> tuple[Any, Any, Any]:
        return (_any(ch[0]), ch[1], None)

    def pred_right(self, ch: list[Token]) -> tuple[Any, Any, Any]:
        return (None, ch[0], _any(ch[1]))

    def pred_both(self, ch: list[Token]) -> tuple[Any, Any, Any]:
        return (_any(ch[0]), ch[1], _any(ch[2]))

    def guard(self, ch: list[Any]) -> tuple[str, Any]:
        return ("guard", ch[0])

    def guard_any(self, ch: list[Any]) -> tuple[str, Any]:
        return ("guard", None)

    def prob(self, ch: list[Any]) -> tuple[str, Any]:
        return ("prob", ch[0])

    # -- expressions --
    def _bin(op: str):  # type: ignore[no-untyped-def]
        @v_args(meta=True)
        def f(self, meta: Any, ch: list[Any]) -> ast.BinOp:  # type: ignore[no-untyped-def]
            return ast.BinOp(op, ch[0], ch[-1], self.span(meta))
        return f

    add, sub, mul, div, mod, pow = _bin("+"), _bin("-"), _bin("*"), _bin("/"), _bin("%"), _bin("^")
    eq, ne, lt, le, gt, ge = _bin("=="), _bin("!="), _bin("<"), _bin("<="), _bin(">"), _bin(">=")
    or_op, and_op = _bin("or"), _bin("and")

    @v_args(meta=True)
    def neg(self, meta: Any, ch: list[Any]) -> ast.Expr:
        if isinstance(ch[0], ast.Num):
            return ast.Num(-ch[0].value, self.span(meta))
        return ast.Unary("-", ch[0], self.span(meta))

    @v_args(meta=True)
    def pos(self, meta: Any, ch: list[Any]) -> ast.Expr:
        return ch[0]

    @v_args(meta=True)
    def not_op(self, meta: Any, ch: list[Any]) -> ast.Unary:
        return ast.Unary("not", ch[0], self.span(meta))

    @v_args(meta=True)
    def cond(self, meta: Any, ch: list[Any]) -> ast.Cond:
        return ast.Cond(ch[0], ch[1], ch[2], self.span(meta))

    @v_args(meta=True)
    def spread(self, meta: Any, ch: list[Any]) -> ast.Spread:
        return ast.Spread(ch[0], ch[-1], self.span(meta))

    @v_args(meta=True)
    def number(self, meta: Any, ch: list[Token]) -> ast.Num:
        return ast.Num(float(ch[0]), self.span(meta))

    @v_args(meta=True)
    def string(self, meta: Any, ch: list[Token]) -> ast.Str:
        return ast.Str(_unescape(str(ch[0])), self.span(meta))

    @v_args(meta=True)
    def bool_lit(self, meta: Any, ch: list[Token]) -> ast.Bool:
        return ast.Bool(str(ch[0]) in ("on", "true"), self.span(meta))

    @v_args(meta=True)
    def name(self, meta: Any, ch: list[Any]) -> ast.Name:
        return ast.Name(ch[0].parts, self.span(meta))

    @v_args(meta=True)
    def dotted_name(self, meta: Any, ch: list[Token]) -> ast.Name:
        return ast.Name(tuple(str(t) for t in ch), self.span(meta))

    @v_args(meta=True)
    def vector(self, meta: Any, ch: list[Any]) -> ast.Vector:
        return ast.Vector(tuple(c for c in ch if c is not None), self.span(meta))

    @v_args(meta=True)
    def rgb(self, meta: Any, ch: list[Token]) -> ast.Rgb:
        return ast.Rgb(_unescape(str(ch[0])), self.span(meta))

    @v_args(meta=True)
    def named_arg(self, meta: Any, ch: list[Any]) -> tuple[str, str, Any]:
        return ("kw", str(ch[0]), ch[1])

    @v_args(meta=True)
    def call(self, meta: Any, ch: list[Any]) -> ast.Call:
        args, kwargs = [], []
        for c in ch[1:]:
            if c is None:
                continue
            if isinstance(c, tuple) and c[0] == "kw":
                kwargs.append((c[1], c[2]))
            else:
                args.append(c)
        return ast.Call(ch[0], tuple(args), tuple(kwargs), self.span(meta))

    # -- words --
    def _wmod(kind: str):  # type: ignore[no-untyped-def]
        def f(self, ch: list[Any]) -> ast.WModule:  # type: ignore[no-untyped-def]
            tok = ch[0] if ch and isinstance(ch[0], Token) else None
            args = ch[1] if len(ch) > 1 else None
            text = str(tok) if tok is not None else ""
            span = self.tspan(tok) if tok is not None else SourceSpan(self.path, 1, 1, 1, 2)
            return ast.WModule(text, args, span, kind)
        return f

    wmodule, wsymbol = _wmod("module"), _wmod("symbol")
    wsurface, wquery, wat = _wmod("surface"), _wmod("query"), _wmod("at")

    def _wplain(kind: str, text: str):  # type: ignore[no-untyped-def]
        @v_args(meta=True)
        def f(self, meta: Any, ch: list[Any]) -> ast.WModule:  # type: ignore[no-untyped-def]
            return ast.WModule(text, None, self.span(meta), kind)
        return f

    wpush, wpop = _wplain("push", "["), _wplain("pop", "]")
    wpoly_start, wpoly_end = _wplain("poly_start", "{"), _wplain("poly_end", "}")

    def wargs(self, ch: list[Any]) -> tuple[Any, ...]:
        return tuple(c for c in ch if c is not None)

    def word(self, ch: list[Any]) -> tuple[ast.WModule, ...]:
        return tuple(ch)

    def lecture_word(self, ch: list[Any]) -> tuple[ast.WModule, ...]:
        out: list[ast.WModule] = []
        for c in ch:
            out.extend(c if isinstance(c, tuple) else (c,))
        return tuple(out)

    def _branch(turn: str):  # type: ignore[no-untyped-def]
        @v_args(meta=True)
        def f(self, meta: Any, ch: list[Any]  # type: ignore[no-untyped-def]
              ) -> tuple[ast.WModule, ...]:
            inner = ch[0] if ch else ()
            sp = self.span(meta)
            opener = SourceSpan(self.path, sp.line, sp.column, sp.line, sp.column + 1)
            closer = SourceSpan(self.path, sp.end_line, sp.end_column - 1, sp.end_line,
                                sp.end_column)
            return (ast.WModule("[", None, opener, "push"),
                    ast.WModule(turn, None, opener, "symbol"),
                    *inner, ast.WModule("]", None, closer, "pop"))
        return f

    lleft, lright = _branch("+"), _branch("-")


def _chunk_word(tok: Token | None, path: str, start: str, fallback: SourceSpan) -> ast.Word:
    """Parse one L-system word chunk with the `word` or `lecture_word` start rule."""
    if tok is None:
        return ast.Word((), fallback)
    raw = str(tok)
    stripped = raw.lstrip()
    lead = len(raw) - len(stripped)
    text = stripped.rstrip()
    line, col = tok.line or 1, (tok.column or 1) + lead
    span = SourceSpan(path, line, col, line, col + max(len(text), 1))
    if not text:
        return ast.Word((), span)
    second = re.search(r"\s(\S+)\s*->", text)
    if second is not None:          # `A -> F  B -> G`: the next rule went into this word
        c = col + second.start(1)
        raise ProcSyntaxError("two rules on one line: this looks like the start of the next rule",
                              SourceSpan(path, line, c, line, c + len(second.group(1))),
                              hint="end each rule with a new line or ';': "
                                   "interpret { Fl -> F; Fr -> F }")
    try:
        tree = P.raw_parse(text, start)
    except UnexpectedInput as err:
        e = P.translate_error(err, text, path)
        assert e.span is not None
        c = col + e.span.column - 1
        message = e.message.replace("end of file", "end of the word")
        if message.startswith("unclosed '['"):
            message = message.replace("a vector is", "a branch is")
        raise ProcSyntaxError(f"in this L-system word: {message}",
                              SourceSpan(path, line, c, line, c + e.span.end_column
                                         - e.span.column)) from None
    items = _ToAst(path).transform(tree)
    return ast.Word(tuple(_shift(m, line, col) for m in items), span)


def _shift(m: ast.WModule, line: int, col: int) -> ast.WModule:
    s = m.span
    ns = SourceSpan(s.path, line, col + s.column - 1, line, col + s.end_column - 1)
    args = m.args
    if args is not None:
        args = tuple(_shift_expr(a, line, col) for a in args)
    return ast.WModule(m.text, args, ns, m.kind)


def _shift_span(s: SourceSpan, line: int, col: int) -> SourceSpan:
    return SourceSpan(s.path, line, col + s.column - 1, line, col + s.end_column - 1)


def _shift_expr(e: Any, line: int, col: int) -> Any:
    """Move the spans of an expression parsed from a chunk to the chunk's place in the file."""
    import dataclasses
    if isinstance(e, tuple):
        return tuple(_shift_expr(x, line, col) for x in e)
    if not dataclasses.is_dataclass(e):
        return e
    changes = {}
    for f in dataclasses.fields(e):
        v = getattr(e, f.name)
        if f.name == "span":
            changes["span"] = _shift_span(v, line, col)
        elif dataclasses.is_dataclass(v) or isinstance(v, tuple):
            changes[f.name] = _shift_expr(v, line, col)
    return dataclasses.replace(e, **changes)


def _finish_block(block: ast.Block, path: str, lecture: bool) -> ast.Block:
    """Replace the chunk placeholders of an L-system body by parsed words and productions."""
    entries: list[Any] = []
    start = "lecture_word" if lecture else "word"
    for e in block.entries:
        if isinstance(e, tuple) and e[0] == "chunk_item":
            key, tok = e[1]
            entries.append(ast.ChunkItem(key, _chunk_word(tok, path, start, e[2]), e[2]))
        elif isinstance(e, tuple) and e[0] == "rules":
            kind, prods = e[1]
            entries.append(ast.RulesBlock(kind, tuple(_production(p, path, start)
                                                      for p in prods), e[2]))
        elif isinstance(e, ast.Item) and e.block is not None:
            entries.append(ast.Item(e.key, e.args, _finish_block(e.block, path, lecture),
                                    e.span, e.key_span))
        else:
            entries.append(e)
    return ast.Block(tuple(entries), block.span)


def _production(p: tuple[str, Any, SourceSpan], path: str, start: str) -> ast.Production:
    (left, pred, right), guard, succ, prob = p[1]
    span = p[2]
    ctx = "word"  # contexts and predecessors are always in the parametric notation
    return ast.Production(
        pred=_chunk_word(pred, path, ctx, span),
        left=_chunk_word(left, path, ctx, span) if left is not None else None,
        right=_chunk_word(right, path, ctx, span) if right is not None else None,
        guard=guard, successor=_chunk_word(succ, path, start, span), prob=prob, span=span)


def _is_lecture(block: ast.Block) -> bool:
    for e in block.entries:
        if isinstance(e, ast.Item) and e.key == "branches" and e.args:
            v = e.args[0].value
            if isinstance(v, ast.Name) and v.dotted == "left_right":
                return True
    return False


def _finish(stmt: Any, path: str) -> Any:
    if isinstance(stmt, ast.Decl):
        return ast.Decl(stmt.kind, stmt.name, stmt.formals,
                        _finish_block(stmt.body, path, _is_lecture(stmt.body)), stmt.span,
                        stmt.name_span)
    if isinstance(stmt, ast.Repeat):
        return ast.Repeat(stmt.vars, stmt.where, tuple(_finish(s, path) for s in stmt.body),
                          stmt.span)
    if isinstance(stmt, ast.SceneStmt):
        return ast.SceneStmt(_finish_block(stmt.body, path, False), stmt.span)
    return stmt


def to_ast(tree: Tree, path: str, source: str = "") -> ast.Module:
    """Transform a parse tree of a whole file into an ast.Module."""
    try:
        stmts = _ToAst(path).transform(tree)
        stmts = tuple(_finish(s, path) for s in stmts)
    except VisitError as err:
        inner = err.orig_exc
        if isinstance(inner, ProcError):
            raise inner from None
        if isinstance(inner, RecursionError):
            raise LimitExceeded("an expression is nested too deeply",
                                SourceSpan(path, 1, 1, 1, 2)) from None
        raise
    except RecursionError:
        raise LimitExceeded("an expression is nested too deeply",
                            SourceSpan(path, 1, 1, 1, 2)) from None
    return ast.Module(path, stmts, source)


def parse_module(text: str, path: str, *, max_nesting: int = P.MAX_NESTING,
                 max_source: int = P.MAX_SOURCE_BYTES) -> ast.Module:
    """Parse and transform a whole file (limits as for :func:`procc.dsl.parser.parse`).

    The fast reader of fastparse.py reads it when it can (lark reading the statements with
    L-system words); else lark reads the whole file, and reports its syntax errors."""
    P.check_text(text, path, max_nesting=max_nesting, max_source=max_source)
    try:
        stmts, by_lark = fastparse.statements(text, path, _lark_statement(path))
    except fastparse.Fallback:
        return to_ast(P.parse_checked(text, path), path, text)
    try:
        for i in by_lark:
            stmts[i] = _finish(stmts[i], path)
    except RecursionError:
        raise LimitExceeded("an expression is nested too deeply",
                            SourceSpan(path, 1, 1, 1, 2)) from None
    return ast.Module(path, tuple(stmts), text)


def _lark_statement(path: str) -> Callable[[str], Any]:
    """The reader of one top-level statement by lark, for the fast reader (see
    :func:`procc.dsl.fastparse.statements`): its AST node, or None."""
    def read(padded: str) -> Any:
        tree = P.parse_statement_text(padded)
        if tree is None:
            return None
        try:
            stmts = _ToAst(path).transform(tree)
        except (VisitError, RecursionError):
            return None
        return stmts[0] if len(stmts) == 1 else None
    return read


def _fast_expression(text: str, path: str) -> ast.Expr | None:
    """``text`` read by the fast reader, or else by the expression-only parser, or None: then
    the whole-language path parses it again and reports its errors as it always has."""
    if "\n" in text or not text.strip():
        return None
    P.check_text(text, path)
    fast = fastparse.expression(text, path)
    if fast is not None:
        return fast
    tree = P.parse_expression_tree(text)
    if tree is None:
        return None
    try:
        out = _ToAst(path).transform(tree)
    except VisitError as err:
        if isinstance(err.orig_exc, ProcError):
            raise err.orig_exc from None
        return None
    return out if isinstance(out, ast.Expr) else None


def parse_expression(text: str, path: str = "<expr>") -> ast.Expr:
    """Parse one expression (for `procc eval` and `-D name=value`); spans point into ``text``."""
    fast = _fast_expression(text, path)
    if fast is not None:
        return fast
    prefix = "let __expr__ = "
    try:
        mod = parse_module(f"{prefix}{text}\n", path)
    except ProcSyntaxError as err:
        s = err.span
        if s is not None and s.line == 1:
            col = max(s.column - len(prefix), 1)
            end = max(s.end_column - len(prefix), col + 1) if s.end_line == 1 else col + 1
            err.span = SourceSpan(s.path, 1, col, 1, end)
        raise
    stmt = mod.statements[0] if mod.statements else None
    if not isinstance(stmt, ast.Param) or len(mod.statements) != 1:
        raise ProcSyntaxError("expected one expression", SourceSpan(path, 1, 1, 1, 2))
    return _shift_expr(stmt.value, 1, -len(prefix) + 1)


def _any(chunk: Token) -> Token | None:
    """A context chunk, or None for `*` (any neighbours: no context)."""
    return None if str(chunk).strip() == "*" else chunk
