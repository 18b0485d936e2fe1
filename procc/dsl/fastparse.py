"""A hand-written reader of the .proc language: the same AST as lark's parser and transform.py,
about twenty times faster, for text that parses.

It reads statements, blocks, shapes and expressions with one regular expression for the tokens
and a recursive-descent parser for the grammar of grammar.lark.  It never reports a syntax
error: at the first thing it does not accept it gives up (:class:`Fallback`), and the caller
parses the whole file again with lark, whose messages, spans and carets are the language's.
A top-level statement holding L-system words (``axiom``, ``rules { }`` …) is handed to lark on
its own (``lark_statement``), with the positions of the file; the rest stays fast.

Its rules are those of lark's contextual lexer: a word is a keyword where that keyword may come
next, and a name where a name may (a property word inside an expression is a name); spans run
from the first to the last token a rule read, brackets around a sub-expression included.  The
keyword lists are read from grammar.lark.
"""

from __future__ import annotations

import bisect
import gc
import itertools
import re
from typing import Any, Callable

from procc.dsl import ast
from procc.dsl.parser import PROGRESS_BYTES, brace_pairs, grammar_text
from procc.errors import SourceSpan


class Fallback(Exception):
    """The fast reader does not accept this text: parse it with lark."""


class _Lsys(Exception):
    """An L-system entry (word chunks): this top-level statement goes to lark."""


_RULES = {m[1]: m[2] for m in re.finditer(r"^!?(\w+):(.*?)(?=^\S|\Z)", grammar_text(),
                                           re.M | re.S)}


def _rule_words(rule: str) -> frozenset[str]:
    """The quoted words of a rule of grammar.lark (``key``, ``modkey`` …)."""
    return frozenset(re.findall(r'"([a-z_0-9]+)"', _RULES[rule]))


KEYS = _rule_words("key")
MODKEYS = _rule_words("modkey")
CSG_OPS = _rule_words("csg_op")
DECL_KINDS = _rule_words("decl_kind")
SEPS = _rule_words("sep")
BOOLS = _rule_words("bool_lit")
TRUE_WORDS = frozenset({"on", "true"}) & BOOLS
LSYS_KEYS = _rule_words("chunk_key") | _rule_words("ignore_key") | _rule_words("rules_key")
# the other words of grammar.lark, which its rules spell out and the reader below reads where
# they do (tests/unit/test_fastparse.py checks that the grammar has no word besides these)
STRUCTURE_WORDS = frozenset({"import", "param", "let", "scene", "place", "repeat", "in", "where",
                             "define", "not", "rgb", "or", "and"})
STMT_WORDS = frozenset({"import", "param", "let", "scene", "place", "repeat"}) | DECL_KINDS
ENTRY_WORDS = KEYS | LSYS_KEYS | {"repeat", "define"}
ATOM_WORDS = BOOLS | {"rgb"}                 # words that are keywords where a value starts
VALUE_STARTS = frozenset({"n", "s", "[", "(", "-", "+", "+-"})   # kinds that start a value

# binding strength of the binary operators (higher binds tighter); `not` is a prefix at 4
_PREC = {"or": 2, "and": 3, "==": 5, "!=": 5, "<=": 5, ">=": 5, "<": 5, ">": 5,
         "+-": 6, "±": 6, "+": 7, "-": 7, "*": 8, "/": 8, "%": 8}
_NONASSOC = (5, 6)
_OP_WORDS = frozenset(k for k in _PREC if k.isalpha())
_CONTINUES = frozenset(k for k in _PREC if not k.isalpha()) | {"^", "?"}   # after an atom
_ATOM_STARTS = frozenset({"n", "w", "[", "(", "s"})
_BATCH = 1 << 15                # tokens between two progress reports

# Alternatives in order of frequency, each after those it must not take a prefix of (a number
# before '.', '//' and '/*' before '/', '==' before '='); blanks before a token are skipped.
_TOKEN = re.compile(r"""[ \t\f\r]*(?:
    ([A-Za-z_][A-Za-z0-9_]*)                             # 1 word
  | (\d+(?:\.\d+)?(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)     # 2 number
  | ([(),\[\]{};:?*%^±]|==|!=|<=|>=|->|\.\.|\+-|[-+<>=.])  # 3 punctuation but '/'
  | (\n[ \t\f\r\n]*)                                     # 4 line breaks
  | ("[^"\\\n]*(?:\\.[^"\\\n]*)*")                       # 5 string
  | (//(?<!\S//)[^\n]*)                                  # 6 line comment (after a blank)
  | (/\*[^*]*\*+(?:[^/*][^*]*\*+)*/)                     # 7 block comment
  | (/)                                                  # 8
)""", re.X)


def lex(text: str, pos: int = 0, line: int = 1, line_start: int = 0,
        report: Callable[[int], None] | None = None) -> list[tuple[str, str, int, int]]:
    """Tokens (kind, text, line, column) from offset ``pos`` (on ``line``, which starts at
    ``line_start``), ending with ('$', …) at the end or ('$err', …) where no token matches.
    Kinds: 'n' number, 's' string, 'w' word, else the punctuation itself.  ``report`` gets
    the offset reached every few thousand tokens."""
    out: list[tuple[str, str, int, int]] = []
    append = out.append
    base = line_start - 1
    m = None
    matches = iter(_TOKEN.scanner(text, pos).match, None)
    while True:
        before = m
        for m in itertools.islice(matches, _BATCH):
            g = m.lastindex
            if g == 1:
                append(("w", m[1], line, m.start(1) - base))
            elif g == 3:
                s = m[3]
                append((s, s, line, m.start(3) - base))
            elif g == 2:
                append(("n", m[2], line, m.start(2) - base))
            elif g == 4:
                s = m[4]
                line += s.count("\n")
                base = m.start(4) + s.rfind("\n")
            elif g == 5:
                append(("s", m[5], line, m.start(5) - base))
            elif g == 8:
                append(("/", "/", line, m.start(8) - base))
            elif g == 7:
                s = m[7]
                n = s.count("\n")
                if n:
                    line += n
                    base = m.start(7) + s.rfind("\n")
        if m is before:
            break
        if report is not None:
            report(m.end())
    if m is not None:
        pos = m.end()
    end = len(text)
    # blanks at the very end match no alternative: skip them before deciding
    while pos < end and text[pos] in " \t\f\r":
        pos += 1
    out.append(("$" if pos >= end else "$err", "", line, pos - base))
    return out


def _constructors(plain: tuple[type, ...], spanned: tuple[type, ...]) -> dict[str, Any]:
    """Constructors of frozen, slotted dataclasses that set the fields directly (the same
    objects as ``cls(...)``, for about two thirds less than ``cls(...)`` costs):
    ``Num(value, span)`` for each class of ``plain``, and
    ``NumAt(value, path, line, column, end_line, end_column)`` for each of ``spanned``, which
    makes the node and its span in one call.  Unrolled by the number of fields (2 to 5)."""
    new = object.__new__

    def setters(cls: type) -> tuple[Callable[[Any, Any], None], ...]:
        return tuple(cls.__dict__[f].__set__
                     for f in cls.__dataclass_fields__)  # type: ignore[attr-defined]

    def maker(cls: type) -> Callable[..., Any]:
        put = setters(cls)
        if len(put) == 2:
            a, b = put

            def make2(v0: Any, v1: Any) -> Any:
                o = new(cls); a(o, v0); b(o, v1)                        # noqa: E702
                return o
            return make2
        if len(put) == 3:
            a, b, c = put

            def make3(v0: Any, v1: Any, v2: Any) -> Any:
                o = new(cls); a(o, v0); b(o, v1); c(o, v2)              # noqa: E702
                return o
            return make3
        if len(put) == 4:
            a, b, c, d = put

            def make4(v0: Any, v1: Any, v2: Any, v3: Any) -> Any:
                o = new(cls); a(o, v0); b(o, v1); c(o, v2); d(o, v3)    # noqa: E702
                return o
            return make4
        if len(put) != 5:
            raise TypeError(f"no direct constructor for {cls.__name__} ({len(put)} fields)")
        a, b, c, d, e = put

        def make5(v0: Any, v1: Any, v2: Any, v3: Any, v4: Any) -> Any:
            o = new(cls); a(o, v0); b(o, v1); c(o, v2); d(o, v3); e(o, v4)  # noqa: E702
            return o
        return make5

    out: dict[str, Any] = {cls.__name__: maker(cls) for cls in {SourceSpan, *plain, *spanned}}
    span = out["SourceSpan"]

    def with_span(cls: type) -> Callable[..., Any]:
        make = out[cls.__name__]
        if len(setters(cls)) == 2:
            def at1(v0: Any, p: str, ln: int, col: int, eln: int, ecol: int) -> Any:
                return make(v0, span(p, ln, col, eln, ecol))
            return at1
        if len(setters(cls)) == 3:
            def at2(v0: Any, v1: Any, p: str, ln: int, col: int, eln: int, ecol: int) -> Any:
                return make(v0, v1, span(p, ln, col, eln, ecol))
            return at2
        if len(setters(cls)) != 4:
            raise TypeError(f"no direct constructor for {cls.__name__}At")

        def at3(v0: Any, v1: Any, v2: Any, p: str, ln: int, col: int, eln: int, ecol: int
                ) -> Any:
            return make(v0, v1, v2, span(p, ln, col, eln, ecol))
        return at3
    for cls in spanned:
        out[f"{cls.__name__}At"] = with_span(cls)
    return out


_C = _constructors(
    (SourceSpan, ast.Num, ast.Str, ast.Bool, ast.Name, ast.Rgb, ast.BinOp, ast.Unary, ast.Cond,
     ast.Spread, ast.Arg, ast.Item, ast.Block, ast.ShapeRef, ast.ShapeCall),
    (ast.Num, ast.Name, ast.Vector, ast.Call, ast.BinOp, ast.Modifier, ast.ShapeItem, ast.Place))
_Span, _Num, _Str, _Bool, _Name, _Rgb = (_C[n] for n in ("SourceSpan", "Num", "Str", "Bool",
                                                          "Name", "Rgb"))
_BinOp, _Unary, _Cond, _Spread, _Arg = (_C[n] for n in ("BinOp", "Unary", "Cond", "Spread",
                                                        "Arg"))
_Item, _Block, _ShapeRef, _ShapeCall = (_C[n] for n in ("Item", "Block", "ShapeRef",
                                                        "ShapeCall"))
_NumAt, _NameAt, _VectorAt, _CallAt = (_C[n] for n in ("NumAt", "NameAt", "VectorAt",
                                                       "CallAt"))
_BinOpAt, _ModifierAt, _ShapeItemAt, _PlaceAt = (_C[n] for n in ("BinOpAt", "ModifierAt",
                                                                 "ShapeItemAt", "PlaceAt"))
del _C


def unescape(s: str) -> str:
    """The text of a STRING token (its quotes off, its escapes replaced)."""
    body = s[1:-1]
    if "\\" not in body:
        return body
    return body.replace('\\"', '"').replace("\\\\", "\\").replace("\\n", "\n")


class _Reader:
    """The recursive-descent parser over the token list of one file."""

    def __init__(self, text: str, path: str,
                 report: Callable[[int], None] | None = None) -> None:
        self.text = text
        self.path = path
        self.toks = lex(text, report=report)
        self.i = 0
        self.line_starts: list[int] | None = None    # offsets of the lines, when needed

    # -- helpers --
    def span(self, a: int, b: int) -> SourceSpan:
        """The span from the start of token ``a`` to the end of token ``b``."""
        toks = self.toks
        t, u = toks[a], toks[b]
        return _Span(self.path, t[2], t[3], u[2], u[3] + len(u[1]))

    def expect(self, kind: str) -> tuple[str, str, int, int]:
        t = self.toks[self.i]
        if t[0] != kind:
            raise Fallback
        self.i += 1
        return t

    def word(self) -> tuple[str, str, int, int]:
        """A name where only a name may come (any word, keywords included)."""
        t = self.toks[self.i]
        if t[0] != "w":
            raise Fallback
        self.i += 1
        return t

    def keyword(self, text: str) -> None:
        t = self.toks[self.i]
        if t[0] != "w" or t[1] != text:
            raise Fallback
        self.i += 1

    # -- statements --
    def body(self) -> list[Any]:
        """The statements of a repeat, up to its '}' (left for the caller)."""
        out: list[Any] = []
        toks = self.toks
        while True:
            t = toks[self.i]
            k = t[0]
            if k == "w":
                out.append(self.statement(t[1]))
            elif k == ";":
                self.i += 1
            elif k == "}":
                return out
            else:
                raise Fallback

    def statement(self, w: str) -> Any:
        if w == "place":
            a = self.i
            self.i += 1
            item = self.shape_item()
            t = self.toks[a]
            end = item.span
            return _PlaceAt(item, self.path, t[2], t[3], end.end_line, end.end_column)
        if w == "let" or w == "param":
            a = self.i
            self.i += 1
            name = self.word()[1]
            self.expect("=")
            value = self.expr()
            if w == "let":
                return ast.Param(name, value, False, self.span(a, self.i - 1))
            return self.param_annotations(a, name, value)
        if w == "repeat":
            a = self.i
            self.i += 1
            loops, where = self.loop_head()
            self.expect("{")
            body = self.body()
            self.i += 1
            return ast.Repeat(loops, where, tuple(body), self.span(a, self.i - 1))
        if w in DECL_KINDS:
            return self.decl(w)
        if w == "scene":
            a = self.i
            self.i += 1
            body = self.block()
            return ast.SceneStmt(body, self.span(a, self.i - 1))
        if w == "import":
            return self.import_stmt()
        raise Fallback

    def param_annotations(self, a: int, name: str, value: Any) -> ast.Param:
        """A param's ``in LO..HI``, ``step S`` and ``"description"``, each optional, in this
        order, after its default (the param starts at token ``a``)."""
        toks = self.toks
        rng = step = doc = None
        t = toks[self.i]
        if t[0] == "w" and t[1] == "in":
            r = self.i
            self.i += 1
            lo = self.expr()
            self.expect("..")
            hi = self.expr()
            rng = ast.ParamRange(lo, hi, self.span(r, self.i - 1))
            t = toks[self.i]
        if t[0] == "w" and t[1] == "step":
            self.i += 1
            step = self.expr()
            t = toks[self.i]
        if t[0] == "s":
            self.i += 1
            doc = unescape(t[1])
        return ast.Param(name, value, True, self.span(a, self.i - 1), rng, step, doc)

    def import_stmt(self) -> ast.Import:
        a = self.i
        self.i += 1
        path = unescape(self.expect("s")[1])
        names = None
        toks = self.toks
        if toks[self.i][0] == "{":
            self.i += 1
            got = [self.word()[1]]
            while toks[self.i][0] == ",":
                self.i += 1
                if toks[self.i][0] == "}":
                    break
                got.append(self.word()[1])
            self.expect("}")
            names = tuple(got)
        return ast.Import(path, names, self.span(a, self.i - 1))

    def decl(self, kind: str) -> ast.Decl:
        a = self.i
        self.i += 1
        name_tok = self.word()
        n = self.i - 1
        toks = self.toks
        formals = None
        if toks[self.i][0] == "(":
            self.i += 1
            got: list[ast.Formal] = []
            while toks[self.i][0] != ")":
                f = self.i
                fname = self.word()[1]
                default = None
                if toks[self.i][0] == "=":
                    self.i += 1
                    default = self.expr()
                got.append(ast.Formal(fname, default, self.span(f, self.i - 1)))
                if toks[self.i][0] != ",":
                    break
                self.i += 1
            self.expect(")")
            formals = tuple(got)
        body = self.block()
        return ast.Decl(kind, name_tok[1], formals, body, self.span(a, self.i - 1),
                        self.span(n, n))

    def loop_head(self) -> tuple[tuple[ast.LoopVar, ...], ast.Expr | None]:
        """``NAME in a..b, NAME in c..d`` and an optional ``where`` condition."""
        loops = []
        toks = self.toks
        while True:
            a = self.i
            name = self.word()[1]
            self.keyword("in")
            lo = self.expr()
            self.expect("..")
            hi = self.expr()
            loops.append(ast.LoopVar(name, lo, hi, self.span(a, self.i - 1)))
            if toks[self.i][0] != ",":
                break
            self.i += 1
        where = None
        t = toks[self.i]
        if t[0] == "w" and t[1] == "where":
            self.i += 1
            where = self.expr()
        return tuple(loops), where

    # -- blocks --
    def block(self) -> ast.Block:
        """``{ entries }``."""
        a = self.i
        self.expect("{")
        toks = self.toks
        entries = []
        while True:
            t = toks[self.i]
            k = t[0]
            if k == "}":
                break
            if k == "w":
                w = t[1]
                if w in KEYS:
                    entries.append(self.item())
                elif w in LSYS_KEYS:
                    raise _Lsys
                elif w == "repeat":
                    e = self.i
                    self.i += 1
                    loops, where = self.loop_head()
                    inner = self.block()
                    entries.append(ast.EntryRepeat(loops, where, inner, self.span(e, self.i - 1)))
                elif w == "define":
                    entries.append(self.define())
                else:
                    entries.append(self.bare())
            elif k == ";":
                self.i += 1
            elif k in VALUE_STARTS:
                if k == "+-" and toks[self.i - 1][0] not in ("{", "}", ";"):
                    raise Fallback   # after a value lark reads '+-' as a spread, not '+' '-'
                entries.append(self.bare())
            else:
                raise Fallback
        self.i += 1
        return _Block(tuple(entries), self.span(a, self.i - 1))

    def item(self) -> ast.Item:
        """``key value value … { block }``."""
        a = self.i
        t = self.toks[a]
        self.i += 1
        key_span = _Span(self.path, t[2], t[3], t[2], t[3] + len(t[1]))
        nxt = self.toks[self.i]
        k = nxt[0]
        args: tuple[ast.Arg, ...] = ()
        block = None
        if k in VALUE_STARTS or (k == "w" and nxt[1] not in ENTRY_WORDS):
            args = self.arglist()
            if self.toks[self.i][0] == "{":
                block = self.block()
        elif k == "{":
            block = self.block()
        end = self.i - 1
        span = key_span if end == a else self.span(a, end)
        return _Item(t[1], args, block, span, key_span)

    def bare(self) -> ast.Item:
        a = self.i
        args = self.arglist()
        block = self.block() if self.toks[self.i][0] == "{" else None
        sp = self.span(a, self.i - 1)
        return _Item(None, args, block, sp, sp)

    def arglist(self) -> tuple[ast.Arg, ...]:
        """``arg (sep? arg)*``: values one after the other, `x`, `to`, `p` or ',' between."""
        toks = self.toks
        out = [_Arg(self.expr(), None)]
        while True:
            t = toks[self.i]
            k = t[0]
            if k == "w":
                w = t[1]
                if w in SEPS:
                    self.i += 1
                    out.append(_Arg(self.expr(), w))
                    continue
                if w in ENTRY_WORDS:
                    return tuple(out)
                out.append(_Arg(self.expr(), None))
            elif k == ",":
                self.i += 1
                out.append(_Arg(self.expr(), None))
            elif k in VALUE_STARTS and k != "-" and k != "+" and k != "+-":
                out.append(_Arg(self.expr(), None))
            else:
                return tuple(out)

    def define(self) -> ast.DefineItem:
        a = self.i
        self.i += 1
        self.expect("{")
        toks = self.toks
        got = []
        while True:
            k = toks[self.i][0]
            if k == "}":
                break
            if k == ";":
                self.i += 1
                continue
            b = self.i
            name = self.word()[1]
            self.expect("=")
            value = self.expr()
            got.append((name, value, self.span(b, self.i - 1)))
        self.i += 1
        return ast.DefineItem(tuple(got), self.span(a, self.i - 1))

    # -- shapes --
    def shape_item(self) -> ast.ShapeItem:
        a = self.i
        toks = self.toks
        t = toks[a]
        if t[0] != "w":
            raise Fallback
        if t[1] in CSG_OPS:
            self.i += 1
            self.expect("{")
            kids = self.shape_children()
            self.i += 1
            shape: Any = ast.CsgShape(t[1], kids, self.span(a, self.i - 1))
        else:
            name = self.dotted()
            if toks[self.i][0] == "(":
                call = self.call(a, name)
                shape = _ShapeCall(call, call.span)
            else:
                shape = _ShapeRef(name, name.span)
        mods = []
        path = self.path
        while True:
            t = toks[self.i]
            if t[0] != "w" or t[1] not in MODKEYS:
                break
            self.i += 1
            value = self.expr()
            u = toks[self.i - 1]
            mods.append(_ModifierAt(t[1], value, path, t[2], t[3], u[2], u[3] + len(u[1])))
        t = toks[a]
        u = toks[self.i - 1]
        return _ShapeItemAt(shape, tuple(mods), path, t[2], t[3], u[2], u[3] + len(u[1]))

    def shape_children(self) -> tuple[Any, ...]:
        """The shapes of a CSG block up to its '}' (left for the caller)."""
        toks = self.toks
        kids: list[Any] = []
        while True:
            t = toks[self.i]
            if t[0] == "}":
                return tuple(kids)
            if t[0] != "w":
                raise Fallback
            if t[1] == "repeat":
                a = self.i
                self.i += 1
                loops, where = self.loop_head()
                self.expect("{")
                inner = self.shape_children()
                self.i += 1
                kids.append(ast.ShapeRepeat(loops, where, inner, self.span(a, self.i - 1)))
            else:
                kids.append(self.shape_item())

    # -- expressions --
    def expr(self) -> Any:
        """A whole expression (the `?:` level)."""
        toks = self.toks
        a = self.i
        t = toks[a]
        k = t[0]
        if k == "n":                 # a number alone: the commonest value of all
            u = toks[a + 1]
            k = u[0]
            if k not in _CONTINUES and (k != "w" or u[1] not in _OP_WORDS):
                self.i = a + 1
                s = t[1]
                return _NumAt(float(s), self.path, t[2], t[3], t[2], t[3] + len(s))
        if t[0] in _ATOM_STARTS and t[1] != "not":
            # most values are one atom: read it, and read again through the operator levels
            # only when an operator follows
            left = self.atom()
            t = toks[self.i]
            k = t[0]
            if k not in _CONTINUES and (k != "w" or t[1] not in _OP_WORDS):
                return left
            self.i = a
        left = self.binary(2)
        if toks[self.i][0] == "?":
            self.i += 1
            then = self.expr()
            self.expect(":")
            other = self.expr()
            return _Cond(left, then, other, self.span(a, self.i - 1))
        return left

    def binary(self, minprec: int) -> Any:
        """Operators binding at least as tightly as ``minprec`` (2 `or` … 8 `*`); a `not`
        prefix where a `not` expression may start (``minprec`` at most 4)."""
        toks = self.toks
        a = self.i
        t = toks[a]
        if minprec <= 4 and t[0] == "w" and t[1] == "not":
            self.i += 1
            operand = self.binary(4)
            left = _Unary("not", operand, self.span(a, self.i - 1))
            last = 4
        else:
            left = self.unary()
            last = 9
        prec_of = _PREC
        while True:
            t = toks[self.i]
            k = t[0]
            prec = prec_of.get(t[1] if k == "w" else k)
            # after an operator of level `last` only a looser one, or the same one again when
            # it chains (comparisons and spreads do not), may follow
            if prec is None or prec < minprec or prec > last or (prec == last
                                                                 and prec in _NONASSOC):
                return left
            self.i += 1
            if prec == 8:
                right = self.unary()
            else:
                right = self.binary(4 if prec == 3 else prec + 1)
            if prec == 6:
                left = _Spread(left, right, self.span(a, self.i - 1))
            else:
                f = toks[a]
                u = toks[self.i - 1]
                left = _BinOpAt(t[1], left, right, self.path, f[2], f[3], u[2], u[3] + len(u[1]))
            last = prec

    def unary(self) -> Any:
        toks = self.toks
        a = self.i
        k = toks[a][0]
        if k == "-":
            self.i += 1
            operand = self.unary()
            span = self.span(a, self.i - 1)
            if type(operand) is ast.Num:
                return _Num(-operand.value, span)
            return _Unary("-", operand, span)
        if k == "+":
            self.i += 1
            return self.unary()
        if k == "+-":                # where no spread can be, '+-' is '+' and then '-'
            t = toks[a]
            self.i += 1
            operand = self.unary()
            u = toks[self.i - 1]
            span = _Span(self.path, t[2], t[3] + 1, u[2], u[3] + len(u[1]))
            if type(operand) is ast.Num:
                return _Num(-operand.value, span)
            return _Unary("-", operand, span)
        left = self.atom()
        if toks[self.i][0] == "^":
            self.i += 1
            right = self.unary()
            return _BinOp("^", left, right, self.span(a, self.i - 1))
        return left

    def atom(self) -> Any:
        toks = self.toks
        a = self.i
        t = toks[a]
        k = t[0]
        if k == "n":
            self.i += 1
            return _NumAt(float(t[1]), self.path, t[2], t[3], t[2], t[3] + len(t[1]))
        if k == "w":
            w = t[1]
            if w in ATOM_WORDS:
                self.i += 1
                if w == "rgb":
                    s = self.expect("s")
                    return _Rgb(unescape(s[1]), self.span(a, self.i - 1))
                return _Bool(w in TRUE_WORDS, self.span(a, a))
            name = self.dotted()
            if toks[self.i][0] == "(":
                return self.call(a, name)
            return name
        if k == "[":
            self.i += 1
            items = []
            while toks[self.i][0] != "]":
                items.append(self.expr())
                if toks[self.i][0] != ",":
                    break
                self.i += 1
            u = toks[self.i]
            if u[0] != "]":
                raise Fallback
            self.i += 1
            return _VectorAt(tuple(items), self.path, t[2], t[3], u[2], u[3] + 1)
        if k == "(":
            self.i += 1
            inner = self.expr()
            self.expect(")")
            return inner
        if k == "s":
            self.i += 1
            return _Str(unescape(t[1]), self.span(a, a))
        raise Fallback

    def dotted(self) -> ast.Name:
        """``NAME (. NAME)*``."""
        toks = self.toks
        a = self.i
        t = toks[a]
        if t[0] != "w":
            raise Fallback
        self.i += 1
        if toks[self.i][0] != ".":
            return _NameAt((t[1],), self.path, t[2], t[3], t[2], t[3] + len(t[1]))
        parts = [t[1]]
        while toks[self.i][0] == ".":
            self.i += 1
            parts.append(self.word()[1])
        return _Name(tuple(parts), self.span(a, self.i - 1))

    def call(self, a: int, name: ast.Name) -> ast.Call:
        """The arguments of ``name(…)`` (the '(' is next); ``a`` is the name's first token."""
        toks = self.toks
        self.i += 1
        args = []
        kwargs = []
        while toks[self.i][0] != ")":
            t = toks[self.i]
            if t[0] == "w" and toks[self.i + 1][0] == ":":
                if t[1] in ATOM_WORDS or t[1] == "not":
                    raise Fallback
                self.i += 2
                kwargs.append((t[1], self.expr()))
            else:
                args.append(self.expr())
            if toks[self.i][0] != ",":
                break
            self.i += 1
        u = toks[self.i]
        if u[0] != ")":
            raise Fallback
        self.i += 1
        t = toks[a]
        return _CallAt(name, tuple(args), tuple(kwargs), self.path, t[2], t[3], u[2], u[3] + 1)


def statements(text: str, path: str,
               lark_statement: Callable[[str], Any] | None = None) -> tuple[list[Any], list[int]]:
    """The statements of ``text``, and the indices of those that ``lark_statement`` read (the
    L-system ones, still to be finished by the caller).  ``lark_statement`` gets the text of
    one top-level statement, padded so that lark counts the file's lines and columns, and
    returns its statement, or None (then the whole file falls back).  Raises Fallback when the
    text is not one the fast reader takes.  A file of a megabyte or more shows its progress
    (which also keeps to the run's deadline)."""
    gc_was = gc.isenabled()
    gc.disable()                  # the AST has no cycles; collecting while it grows is wasted
    try:
        if len(text) < PROGRESS_BYTES:
            out = _statements(_Reader(text, path), lark_statement)
        else:
            from procc.progress import Progress
            size = len(text)
            lines = max(text.count("\n"), 1)
            with Progress("parse", 1.0) as bar:       # reading the tokens is the first 30 %
                reader = _Reader(text, path, lambda pos: bar.update(0.3 * pos / size))
                out = _statements(reader, lark_statement,
                                  lambda line: bar.update(0.3 + 0.7 * min(line / lines, 1.0)))
                del reader
        return out
    finally:
        if gc_was:
            gc.enable()


def _statements(r: _Reader, lark_statement: Callable[[str], Any] | None,
                report: Callable[[int], None] | None = None) -> tuple[list[Any], list[int]]:
    out: list[Any] = []
    by_lark: list[int] = []
    while True:
        toks = r.toks
        t = toks[r.i]
        k = t[0]
        if k == "$":
            return out, by_lark
        if k == ";":
            r.i += 1
            continue
        if k != "w":
            raise Fallback
        start = r.i
        try:
            out.append(r.statement(t[1]))
        except _Lsys:
            if lark_statement is None:
                raise Fallback from None
            stmt = _by_lark(r, start, lark_statement)
            by_lark.append(len(out))
            out.append(stmt)
        except (IndexError, RecursionError):
            raise Fallback from None
        if report is not None and len(out) % 2048 == 0:
            report(t[2])


def expression(text: str, path: str) -> Any | None:
    """The AST of ``text`` read as one expression (`procc eval`, ``-D name=value``), or None
    where the fast reader does not take it."""
    r = _Reader(text, path)
    try:
        e = r.expr()
    except (Fallback, IndexError, RecursionError):
        return None
    return e if r.toks[r.i][0] == "$" else None


def _by_lark(r: _Reader, start: int, lark_statement: Callable[[str], Any]) -> Any:
    """Hand the top-level statement starting at token ``start`` to lark: from its first token
    to the '}' closing its first '{'; then go on after it."""
    toks = r.toks
    j = start
    while toks[j][0] != "{":
        if toks[j][0] in ("$", "$err"):
            raise Fallback
        j += 1
    text = r.text
    if r.line_starts is None:
        r.line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
    starts = r.line_starts
    head = toks[start]
    first = starts[head[2] - 1] + head[3] - 1
    opener = starts[toks[j][2] - 1] + toks[j][3] - 1
    close = brace_pairs(text)[0].get(opener)
    # brace_pairs skips strings, and a '"' inside a word of the L-system is no string
    if close is None or '"' in text[first:close + 1]:
        raise Fallback
    padded = "\n" * (head[2] - 1) + " " * (head[3] - 1) + text[first:close + 1]
    stmt = lark_statement(padded)
    if stmt is None:
        raise Fallback
    # go on at the first token after the '}' (lexing again from there when the tokens read so
    # far do not have a token boundary there: the words of the L-system may have misled them)
    line = bisect.bisect_right(starts, close)
    end_col = close - starts[line - 1] + 1
    k = bisect.bisect_left(toks, (line, end_col), key=lambda t: (t[2], t[3]))
    if k < len(toks) and toks[k][0] == "}" and toks[k][2:] == (line, end_col):
        r.i = k + 1
    else:
        r.toks = lex(text, close + 1, line, starts[line - 1])
        r.i = 0
    return stmt
