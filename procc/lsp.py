"""``procc lsp``: a Language Server (pygls, over stdio) for .proc files.

Diagnostics are the full check of ``procc check`` (procc.api.diagnose), run on the editor's
buffer as it is typed (after a pause of ``DEBOUNCE`` seconds), with imports resolved from the
file's folder.  Hover, completion, go to definition and document symbols read an *outline* of
the buffer: a tolerant lexical scan (:class:`Outline`) that finds the declarations, params,
lets, imports, loop variables and the block around every position even in a half-typed file
the parser refuses.  Property words and their sub-blocks come from the checker's schemas
(procc/compiler/schema.py), defaults from the generator registry, and the words shown on hover
from docs/language.md (procc/lsp_docs.py).
"""

from __future__ import annotations

import asyncio
import bisect
import os
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

from procc.errors import ProcError, SourceSpan
from procc.lsp_docs import (builtins, decl_schema, first_line, fmt_value, grammar_words,
                            property_hover, scene_schema, statements, symbol_hover, word_hover)

try:
    from lsprotocol import types as T      # comes with pygls: `procc lsp` says when it is missing
except ImportError:                        # pragma: no cover
    T = None  # type: ignore[assignment]

TEXT_PATH = "<string>"     # what a buffer without a file goes by (procc.api.TEXT_PATH)
DEBOUNCE = 0.3            # seconds of quiet after a change before the check runs
CHECK_SECONDS = 20.0      # the time budget of one check (a runaway scene reports it)

DECL_KINDS = grammar_words("decl_kind")
STATEMENTS = statements()
CSG_OPS = grammar_words("csg_op")
MODIFIERS = grammar_words("modkey")
RULE_BLOCKS = grammar_words("rules_key")

_TOKEN = re.compile(r"""
    (?P<nl>\n)
  | (?P<ws>[ \t\r\f]+)
  | (?P<bcomment>/\*(?:[^*]|\*(?!/))*(?:\*/|\Z))
  | (?P<string>"(?:[^"\\\n]|\\.)*"?)
  | (?P<number>(?:\d+(?:\.\d+)?|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op>->|\.\.|==|!=|<=|>=|\+-|[-+*/%^<>=?:;,.\[\](){}~@!'&|$\\±])
  | (?P<other>.)
""", re.X | re.S)
_DOTTED = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*")


# ---- the outline: a tolerant scan of one buffer -----------------------------------------------


@dataclass
class Token:
    kind: str          # name number string op comment word (an L-system word) other
    text: str
    start: int
    end: int
    depth: int = 0     # ( and [ nesting inside its frame


@dataclass
class Symbol:
    """A name the buffer declares: a declaration, param, let, import, formal, loop variable
    or `define` binding; ``scope`` is the frame it is visible in (0: the whole file)."""

    kind: str
    name: str
    start: int                     # the name
    end: int
    full_start: int                # the whole statement
    full_end: int
    scope: int = 0
    children: list["Symbol"] = field(default_factory=list)
    spec: str | None = None        # an import's module name
    names: list["Symbol"] = field(default_factory=list)   # import "x" { a, b }


@dataclass
class Frame:
    """One `{ … }` block (frame 0 is the file).  ``kind``: top, decl, scene, prop, repeat,
    csg, rules, define, names (of an import) or block (not recognised)."""

    kind: str
    word: str
    schema: dict[str, Any] | None
    path: tuple[str, ...]           # the declaration kind and sub-block words, for the docs
    start: int
    end: int
    parent: int = -1
    closed: bool = False
    stmt: bool = False              # statements go here (the file, a top-level repeat)
    shapes: bool = False            # shape items go here (a CSG block)
    decl: Symbol | None = None


def _sub_schema(parent: dict[str, Any] | None, key: str) -> dict[str, Any] | None:
    if parent is None:
        return None
    sub = parent.get(key)
    return sub if isinstance(sub, dict) else {}


class Outline:
    """The tokens, blocks and declared names of one .proc text, scanned without the parser so
    that an unfinished buffer still has them."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens: list[Token] = []
        self.frames: list[Frame] = [Frame("top", "", None, (), 0, len(text), stmt=True)]
        self.symbols: list[Symbol] = []          # top-level names, in order
        self.locals: list[Symbol] = []           # formals, loop variables, define bindings
        self.imports: list[Symbol] = []
        self._lines = [0] + [m.end() for m in re.finditer(r"\n", text)]
        self._scan()
        self._starts = [t.start for t in self.tokens]

    # -- positions
    def line_col(self, offset: int) -> tuple[int, int]:
        """0-based line and column (in code points) of an offset."""
        line = bisect.bisect_right(self._lines, offset) - 1
        return line, offset - self._lines[line]

    def offset(self, line: int, col: int) -> int:
        if line >= len(self._lines):
            return len(self.text)
        start = self._lines[line]
        end = self._lines[line + 1] - 1 if line + 1 < len(self._lines) else len(self.text)
        return min(start + col, end)

    def line_text(self, line: int) -> str:
        if line + 1 < len(self._lines):
            return self.text[self._lines[line]:self._lines[line + 1] - 1]
        return self.text[self._lines[line]:] if line < len(self._lines) else ""

    # -- the scan
    def _chunk_end(self, pos: int) -> int:
        """The end of an L-system word starting at ``pos``: the end of the line, `;`, `:`
        outside parentheses, an unmatched `}` or a comment (grammar.lark: CHUNK)."""
        text, n = self.text, len(self.text)
        paren = brace = 0
        end = pos
        while pos < n:
            c = text[pos]
            if c == "\n" or c == ";" or (c == ":" and paren == 0):
                break
            if c in " \t" and re.match(r"[ \t]+//", text[pos:pos + 64]):
                break
            if text.startswith("/*", pos) or (text.startswith("//", pos) and pos > 0
                                              and text[pos - 1] in " \t"):
                break
            if c == "(":
                paren += 1
            elif c == ")":
                paren = max(paren - 1, 0)
            elif c == "{":
                brace += 1
            elif c == "}":
                if brace == 0:
                    break
                brace -= 1
            pos += 1
            if c not in " \t":
                end = pos
        return end

    def _scan(self) -> None:
        text, n, pos = self.text, len(self.text), 0
        stack = [0]
        recent: list[Token] = []                 # significant tokens since the last boundary
        depth = 0
        pending: list[Symbol] = []               # loop variables waiting for their `{`
        while pos < n:
            fr = self.frames[stack[-1]]
            if text.startswith("//", pos) and (pos == 0 or text[pos - 1] in " \t\r\n\f"):
                end = text.find("\n", pos)
                end = n if end < 0 else end
                self.tokens.append(Token("comment", text[pos:end], pos, end))
                pos = end
                continue
            m = _TOKEN.match(text, pos)
            assert m is not None
            kind, s, pos = m.lastgroup or "other", m.group(), m.end()
            if kind in ("ws", "nl"):
                continue
            if kind == "bcomment":
                kind = "comment"
            tok = Token(kind, s, m.start(), pos, depth)
            self.tokens.append(tok)
            if kind == "comment":
                continue
            prev = recent[-1] if recent else None
            # L-system words: after `axiom`, `ignore:`/`consider:` and a production's `->`
            word_start = (fr.kind != "top" and not fr.stmt and not fr.shapes and depth == 0
                          and ((s == "axiom" and kind == "name")
                               or (s == ":" and prev is not None
                                   and prev.text in ("ignore", "consider")))
                          or (fr.kind == "rules" and s == "->"))
            if s in ("(", "["):
                depth += 1
            elif s in (")", "]"):
                depth = max(depth - 1, 0)
                tok.depth = depth
            if s == "{":
                self._open(tok, fr, stack, recent, pending)
                recent, depth, pending = [], 0, []
                continue
            if s == "}":
                if len(stack) > 1:
                    closed = self.frames[stack.pop()]
                    closed.end, closed.closed = pos, True
                    if closed.decl is not None and closed.kind == "decl":
                        closed.decl.full_end = pos
                recent, depth = [], 0
                continue
            if s == ";":
                recent, depth = [], 0
                continue
            self._name_events(tok, fr, recent, pending)
            recent.append(tok)
            if word_start:
                end = self._chunk_end(pos)
                if end > pos:
                    body = text[pos:end]
                    lead = len(body) - len(body.lstrip())
                    self.tokens.append(Token("word", body.strip(), pos + lead, end))
                    pos = end
        for i in stack[1:]:
            self.frames[i].end = n
            if self.frames[i].decl is not None and self.frames[i].kind == "decl":
                self.frames[i].decl.full_end = n

    def _name_events(self, tok: Token, fr: Frame, recent: list[Token],
                     pending: list[Symbol]) -> None:
        """Params, lets, imports, loop variables and define bindings as their names pass."""
        prev = recent[-1] if recent else None
        if tok.kind == "name" and prev is not None and prev.depth == 0 and tok.depth == 0:
            if fr.stmt and prev.text in ("param", "let") and prev.kind == "name":
                end = self.text.find("\n", tok.end)
                self.symbols.append(Symbol(prev.text, tok.text, tok.start, tok.end, prev.start,
                                           len(self.text) if end < 0 else end))
            if tok.text == "in" and prev.kind == "name" and len(recent) >= 2 \
                    and recent[-2].text in ("repeat", ","):
                pending.append(Symbol("loop", prev.text, prev.start, prev.end, prev.start,
                                      prev.end))
        if fr.kind == "names" and tok.kind == "name" and self.imports:
            self.imports[-1].names.append(Symbol("imported", tok.text, tok.start, tok.end,
                                                 tok.start, tok.end))
        if tok.kind == "string" and fr.stmt and prev is not None and prev.text == "import":
            spec = tok.text[1:-1] if tok.text.endswith('"') and len(tok.text) > 1 else tok.text[1:]
            from procc.dsl.imports import module_name
            end = self.text.find("\n", tok.end)
            sym = Symbol("import", module_name(spec) if spec else "", tok.start, tok.end,
                         prev.start, len(self.text) if end < 0 else end, spec=spec)
            self.imports.append(sym)
            self.symbols.append(sym)
        if fr.kind == "define" and tok.text == "=" and prev is not None and prev.kind == "name":
            self.locals.append(Symbol("define", prev.text, prev.start, prev.end, prev.start,
                                      prev.end, scope=fr.parent))

    def _open(self, brace: Token, fr: Frame, stack: list[int], recent: list[Token],
              pending: list[Symbol]) -> None:
        """Push the frame a `{` opens, recognised from the tokens before it."""
        top = [t for t in recent if t.depth == 0]
        new: Frame | None = None
        if fr.stmt or fr.shapes:
            for j in range(len(top) - 1, -1, -1):
                t = top[j]
                if fr.stmt and t.text in DECL_KINDS and j + 1 < len(top) \
                        and top[j + 1].kind == "name":
                    name = top[j + 1]
                    sym = Symbol(t.text, name.text, name.start, name.end, t.start, len(self.text))
                    sym.children = self._formals(recent, name, len(self.frames))
                    self.symbols.append(sym)
                    self.locals += sym.children
                    new = Frame("decl", t.text, decl_schema(t.text), (t.text,), brace.start,
                                len(self.text), decl=sym)
                elif fr.stmt and t.text == "scene":
                    sym = Symbol("scene", "scene", t.start, t.end, t.start, len(self.text))
                    self.symbols.append(sym)
                    new = Frame("decl", "scene", scene_schema(), ("scene",), brace.start,
                                len(self.text), decl=sym)
                elif t.text == "repeat":
                    new = Frame("repeat", "repeat", None, fr.path, brace.start, len(self.text),
                                stmt=fr.stmt, shapes=fr.shapes)
                elif t.text in CSG_OPS:
                    new = Frame("csg", t.text, None, (), brace.start, len(self.text),
                                shapes=True)
                elif t.kind == "string" and j > 0 and top[j - 1].text == "import":
                    new = Frame("names", "import", None, (), brace.start, len(self.text))
                if new is not None:
                    break
        else:
            line = self.line_col(brace.start)[0]
            same = [t for t in top if self.line_col(t.start)[0] == line] or top[-1:]
            eff = self.effective(stack[-1])
            for t in reversed(same):
                if t.text == "repeat":
                    new = Frame("repeat", "repeat", None, fr.path, brace.start, len(self.text))
                elif t.text in RULE_BLOCKS:
                    new = Frame("rules", t.text, None, fr.path + (t.text,), brace.start,
                                len(self.text))
                elif t.text == "define":
                    new = Frame("define", t.text, None, fr.path + (t.text,), brace.start,
                                len(self.text))
                elif t.kind == "name" and eff.schema is not None and t.text in eff.schema:
                    new = Frame("prop", t.text, _sub_schema(eff.schema, t.text),
                                eff.path + (t.text,), brace.start, len(self.text))
                if new is not None:
                    break
        if new is None:
            new = Frame("block", "", None, fr.path, brace.start, len(self.text))
        new.parent = stack[-1]
        if new.decl is None:
            new.decl = fr.decl
        self.frames.append(new)
        stack.append(len(self.frames) - 1)
        for p in pending:
            p.scope = stack[-1]
            self.locals.append(p)

    def _formals(self, recent: list[Token], name: Token, scope: int) -> list[Symbol]:
        """The parameters written in parentheses after a declaration's name."""
        after = [t for t in recent if t.start > name.start]
        out: list[Symbol] = []
        if not after or after[0].text != "(":
            return out
        level = after[0].depth + 1
        for i, t in enumerate(after[1:], 1):
            if t.text == ")" and t.depth < level:
                break
            if t.kind == "name" and t.depth == level and after[i - 1].text in ("(", ","):
                out.append(Symbol("formal", t.text, t.start, t.end, t.start, t.end, scope=scope))
        return out

    # -- queries
    def effective(self, fi: int) -> Frame:
        """The frame whose properties apply at ``fi``: repeats are transparent."""
        fr = self.frames[fi]
        while fr.kind == "repeat" and fr.parent >= 0 and not fr.stmt and not fr.shapes:
            fr = self.frames[fr.parent]
        return fr

    def frame_at(self, offset: int) -> int:
        best = 0
        for i, fr in enumerate(self.frames):
            if fr.start < offset < fr.end or (i and not fr.closed and fr.start < offset):
                best = i
        return best

    def chain(self, fi: int) -> Iterator[int]:
        while fi >= 0:
            yield fi
            fi = self.frames[fi].parent

    def token_at(self, offset: int) -> Token | None:
        i = bisect.bisect_right(self._starts, offset) - 1
        if i >= 0 and self.tokens[i].start <= offset <= self.tokens[i].end:
            if offset == self.tokens[i].end and i + 1 < len(self.tokens) \
                    and self.tokens[i + 1].start == offset:
                return self.tokens[i + 1]
            return self.tokens[i]
        return None

    def before(self, offset: int) -> list[Token]:
        """The significant tokens that end at or before ``offset`` on its line."""
        line = self.line_col(offset)[0]
        i = bisect.bisect_left(self._starts, offset)
        out = []
        for t in reversed(self.tokens[:i]):
            if t.end > offset or t.kind == "comment":
                continue
            if self.line_col(t.start)[0] != line:
                break
            out.append(t)
        return out[::-1]

    def word_at(self, offset: int) -> tuple[str, int, int] | None:
        """The dotted name around ``offset`` (``plants.tree``) cut after the part the offset
        is in, and its start and end offsets."""
        line, col = self.line_col(offset)
        lt = self.line_text(line)
        base = self._lines[line]
        for m in _DOTTED.finditer(lt):
            if m.start() <= col <= m.end():
                part_end = m.start() + len(m.group())
                rest = lt[col:m.end()]
                cut = rest.find(".")
                if cut >= 0:
                    part_end = col + cut
                return lt[m.start():part_end], base + m.start(), base + part_end
        return None

    def visible(self, offset: int) -> list[Symbol]:
        """The names visible at ``offset``: its locals (innermost first), then the file's."""
        chain = set(self.chain(self.frame_at(offset)))
        return [s for s in reversed(self.locals) if s.scope in chain] + self.symbols


# ---- documents and modules -------------------------------------------------------------------


def stdlib_file(name: str) -> Path:
    import procc.stdlib
    return Path(procc.stdlib.__file__).resolve().parent / f"{name}.proc"


@dataclass
class Module:
    """A module an import names: its file (the stdlib's own file for a stdlib module) and
    outline."""

    path: str
    text: str
    outline: Outline


class Documents:
    """Outlines of the open buffers and of the files they import (read when needed, cached by
    modification time)."""

    def __init__(self, buffer_text: Any) -> None:
        self._buffer_text = buffer_text           # path -> text of an open buffer, or None
        self._files: dict[str, tuple[float, Module]] = {}
        self._outlines: dict[str, tuple[str, Outline]] = {}

    def outline(self, key: str, text: str) -> Outline:
        hit = self._outlines.get(key)
        if hit is not None and hit[0] == text:
            return hit[1]
        ol = Outline(text)
        self._outlines[key] = (text, ol)
        return ol

    def module(self, spec: str, importer: str | None) -> Module | None:
        from procc.dsl.imports import STDLIB_PREFIX, resolve
        where = importer or "<string>"
        try:
            target = resolve(spec, where, [], SourceSpan.point(where, 1, 1))
        except ProcError:
            return None
        if target.startswith(STDLIB_PREFIX):
            target = str(stdlib_file(target[len(STDLIB_PREFIX):-5]))
        text = self._buffer_text(target)
        if text is not None:
            return Module(target, text, self.outline(target, text))
        try:
            mtime = os.stat(target).st_mtime
            hit = self._files.get(target)
            if hit is not None and hit[0] == mtime:
                return hit[1]
            text = Path(target).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return None
        mod = Module(target, text, Outline(text))
        self._files[target] = (mtime, mod)
        return mod


def _top(outline: Outline, name: str) -> Symbol | None:
    for s in outline.symbols:
        if s.name == name and s.kind != "import":
            return s
    return None


def resolve_name(docs: Documents, path: str | None, ol: Outline, offset: int, dotted: str
                 ) -> tuple[Symbol, Module | None] | Module | None:
    """What the name at ``offset`` refers to: a symbol of this buffer (module None), a symbol
    of an imported module, or (for a namespace) the module itself."""
    parts = dotted.split(".")
    if len(parts) == 1:
        for s in ol.visible(offset):
            if s.name == parts[0] and s.kind not in ("import", "scene"):
                return s, None
        for imp in ol.imports:
            for n in imp.names:
                if n.name == parts[0] and imp.spec:
                    mod = docs.module(imp.spec, path)
                    sym = _top(mod.outline, parts[0]) if mod else None
                    return (sym, mod) if sym is not None else (n, None)
    for imp in ol.imports:
        if imp.names == [] and imp.name == parts[0] and imp.spec:
            mod = docs.module(imp.spec, path)
            if mod is None:
                return None
            if len(parts) == 1:
                return mod
            sym = _top(mod.outline, parts[1])
            return (sym, mod) if sym is not None else None
    return None


# ---- diagnostics -----------------------------------------------------------------------------


def check_buffer(path: str, text: str) -> list[Any]:
    """Every error and warning of the full check of ``text`` as the file ``path`` (imports
    resolved from its folder): ProcError objects, as procc.api.diagnose gives them."""
    from procc import api
    from procc.errors import ProcErrors, collect_warnings
    from procc.settings import Options
    opts = Options(max_seconds=CHECK_SECONDS)
    with collect_warnings() as found:
        try:
            prog = api.load(path, text=text, options=opts)
        except ProcErrors as err:
            return list(err.errors) + list(found)
        except ProcError as err:
            return [err, *found]
    try:
        return list(found) + api.diagnose(prog, opts)
    except ProcError as err:                 # the time budget ran out
        return [err]


def _units(s: str, encoding: str) -> int:
    if encoding == "utf-8":
        return len(s.encode("utf-8"))
    if encoding == "utf-32":
        return len(s)
    return len(s.encode("utf-16-le")) // 2


def _chars(line: str, units: int, encoding: str) -> int:
    """The code-point column of ``units`` code units into ``line``."""
    if encoding == "utf-32":
        return min(units, len(line))
    n = 0
    for i, c in enumerate(line):
        if n >= units:
            return i
        n += _units(c, encoding)
    return len(line)


class Positions:
    """Conversions between offsets / 1-based spans and LSP positions of one text."""

    def __init__(self, text: str, encoding: str) -> None:
        self.lines = text.split("\n")
        self.encoding = encoding

    def position(self, line: int, col: int) -> Any:
        """LSP position of 0-based ``line`` and code-point ``col``."""
        if line >= len(self.lines):
            return T.Position(max(len(self.lines) - 1, 0), _units(self.lines[-1], self.encoding))
        lt = self.lines[max(line, 0)]
        return T.Position(max(line, 0), _units(lt[:max(col, 0)], self.encoding))

    def span(self, span: SourceSpan) -> Any:
        start = self.position(span.line - 1, span.column - 1)
        end = self.position(span.end_line - 1, span.end_column - 1)
        if (end.line, end.character) < (start.line, start.character):
            end = start
        return T.Range(start, end)

    def offsets(self, ol: Outline, start: int, end: int) -> Any:
        return T.Range(self.position(*ol.line_col(start)), self.position(*ol.line_col(end)))

    def to_offset(self, ol: Outline, pos: Any) -> int:
        lt = self.lines[pos.line] if pos.line < len(self.lines) else ""
        return ol.offset(pos.line, _chars(lt, pos.character, self.encoding))


def to_diagnostic(err: Any, pos: Positions) -> Any:
    """The LSP diagnostic of a ProcError (its notes with a place as related information)."""
    from procc.errors import ProcWarning
    rng = pos.span(err.span) if err.span is not None else T.Range(T.Position(0, 0),
                                                                   T.Position(0, 0))
    message = err.message + (f"\nhint: {err.hint}" if err.hint else "")
    related = []
    for note in getattr(err, "notes", ()) or ():
        text = _file_text(note.span.path) if note.span is not None else None
        if text is not None:
            related.append(T.DiagnosticRelatedInformation(
                T.Location(_uri(note.span.path), Positions(text, pos.encoding).span(note.span)),
                note.message))
    severity = (T.DiagnosticSeverity.Warning if isinstance(err, ProcWarning)
                else T.DiagnosticSeverity.Error)
    return T.Diagnostic(rng, message, severity=severity, source="procc",
                        code=type(err).__name__, related_information=related or None)


def _file_text(path: str) -> str | None:
    from procc.dsl.imports import read_source
    try:
        return read_source(path)
    except (OSError, ProcError):
        return None


# ---- hover, completion, definition, symbols --------------------------------------------------


def _item(label: str, kind: Any, detail: str, rank: str = "1", **kw: Any) -> Any:
    return T.CompletionItem(label, kind=kind, detail=detail, sort_text=rank + label, **kw)


def _markdown(text: str) -> Any:
    return T.MarkupContent(T.MarkupKind.Markdown, text)


def _uri(path: str) -> str:
    """The file URI of a path (a stdlib module's: of its file in procc/stdlib)."""
    from pygls.uris import from_fs_path
    from procc.dsl.imports import STDLIB_PREFIX
    if path.startswith(STDLIB_PREFIX):
        path = str(stdlib_file(path[len(STDLIB_PREFIX):-5]))
    return from_fs_path(path) or path


def _fs_path(uri: str) -> str | None:
    from pygls.uris import to_fs_path
    return to_fs_path(uri) if uri.startswith("file:") else None


class Features:
    """Hover, definition, symbols and completion on one buffer (``uri`` and its text),
    independent of the transport."""

    def __init__(self, docs: Documents, encoding: str = "utf-16") -> None:
        self.docs = docs
        self.encoding = encoding

    def _ctx(self, uri: str, text: str, pos: Any) -> tuple[str | None, Outline, Positions, int]:
        path = _fs_path(uri)
        ol = self.docs.outline(uri, text)
        p = Positions(text, self.encoding)
        return path, ol, p, p.to_offset(ol, pos)

    def hover(self, uri: str, text: str, pos: Any) -> Any:
        path, ol, p, off = self._ctx(uri, text, pos)
        tok = ol.token_at(off)
        found = ol.word_at(off)
        if found is None or (tok is not None and tok.kind in ("comment", "string", "number")):
            return None
        dotted, start, end = found
        plain = "." not in dotted and not (tok is not None and tok.kind == "word")
        fr = ol.effective(ol.frame_at(off))
        value: str | None = None
        if plain and fr.schema is not None and dotted in fr.schema:
            value = property_hover(fr.path, dotted)
        if value is None:
            hit = resolve_name(self.docs, path, ol, off, dotted)
            if isinstance(hit, Module):
                value = f"**module** `{dotted}`\n\n`{hit.path}`"
            elif hit is not None:
                sym, mod = hit
                value = symbol_hover(sym, mod.text if mod else text,
                                     Path(mod.path).stem if mod else None)
        if value is None and plain:
            value = word_hover(dotted)
        return None if value is None else T.Hover(_markdown(value), p.offsets(ol, start, end))

    def definition(self, uri: str, text: str, pos: Any) -> Any:
        path, ol, p, off = self._ctx(uri, text, pos)
        tok = ol.token_at(off)
        top = T.Range(T.Position(0, 0), T.Position(0, 0))
        if tok is not None and tok.kind == "string":          # an import's module name
            imp = next((s for s in ol.imports if s.start == tok.start and s.spec), None)
            mod = self.docs.module(imp.spec, path) if imp and imp.spec else None
            return T.Location(_uri(mod.path), top) if mod else None
        found = ol.word_at(off)
        if found is None or (tok is not None and tok.kind in ("comment", "number")):
            return None
        hit = resolve_name(self.docs, path, ol, off, found[0])
        if hit is None or isinstance(hit, Module):
            return T.Location(_uri(hit.path), top) if hit else None
        sym, mod = hit
        if mod is None:
            return T.Location(uri, p.offsets(ol, sym.start, sym.end))
        mp = Positions(mod.text, self.encoding)
        return T.Location(_uri(mod.path), mp.offsets(mod.outline, sym.start, sym.end))

    def symbols(self, uri: str, text: str) -> list[Any]:
        ol = self.docs.outline(uri, text)
        p = Positions(text, self.encoding)
        SK = T.SymbolKind
        kinds = {"param": SK.Variable, "let": SK.Constant, "import": SK.Module,
                 "scene": SK.Namespace, "material": SK.Constant, "surface": SK.Struct,
                 "formal": SK.TypeParameter, "define": SK.Constant}

        def sym(s: Symbol, name: str, children: list[Any] | None = None) -> Any:
            return T.DocumentSymbol(name, kinds.get(s.kind, SK.Class),
                                    p.offsets(ol, s.full_start, max(s.full_end, s.end)),
                                    p.offsets(ol, s.start, s.end), detail=s.kind,
                                    children=children or None)
        out = []
        for s in ol.symbols:
            inner = s.children + [d for d in ol.locals if d.kind == "define" and s.kind !=
                                  "import" and s.full_start <= d.start <= s.full_end]
            out.append(sym(s, f'import "{s.spec}"' if s.kind == "import" else s.name,
                           [sym(c, c.name) for c in inner]))
        return out

    def completion(self, uri: str, text: str, pos: Any) -> list[Any]:
        path, ol, p, off = self._ctx(uri, text, pos)
        tok = ol.token_at(max(off - 1, 0))
        if tok is not None and tok.start < off and (
                tok.kind == "comment" or (tok.kind == "string" and (
                    off < tok.end or not tok.text.endswith('"') or len(tok.text) == 1))):
            return self._module_items(path, ol, tok) if tok.kind == "string" else []
        line, col = ol.line_col(off)
        m = re.search(r"([A-Za-z_][A-Za-z0-9_]*)\.[A-Za-z0-9_]*$", ol.line_text(line)[:col])
        if m:
            return self._member_items(path, ol, m.group(1))
        fi = ol.frame_at(off)
        fr, eff = ol.frames[fi], ol.effective(fi)
        before = ol.before(off)
        if before and off <= before[-1].end and before[-1].kind == "name":
            before = before[:-1]                              # the word being typed
        prev = before[-1].text if before else None
        start = prev is None or prev in ("{", "}", ";")      # where an entry may start
        CK = T.CompletionItemKind
        items: list[Any] = []
        if prev in ("material", "texture"):
            items += self._material_items(path, ol) + [
                _item(s.name, CK.Variable, s.kind, "2") for s in ol.visible(off)
                if s.kind in ("param", "let", "formal", "loop")]
        elif fr.stmt and start:
            items += [_item(k, CK.Keyword, "declaration", "0") for k in DECL_KINDS]
            items += [_item(k, CK.Keyword, "statement", "0") for k in STATEMENTS]
        elif (fr.stmt or fr.shapes) and (prev == "place" or start):
            items += self._shape_items(ol)
        elif fr.stmt or fr.shapes:
            items += [_item(k, CK.Keyword, "transform", "0") for k in MODIFIERS]
            items += self._value_items(ol, off)
        elif eff.schema is not None:
            items += self._property_items(eff, "0" if start else "2")
            items += [] if start else self._value_items(ol, off)
        elif fr.kind == "define":
            items += self._value_items(ol, off)
        seen: set[str] = set()
        return [i for i in items if not (i.label in seen or seen.add(i.label))]

    def _property_items(self, fr: Frame, rank: str) -> list[Any]:
        from procc.compiler.generators import KINDS
        kind = fr.path[0] if len(fr.path) == 1 else ""
        defaults = KINDS[kind].properties if kind in KINDS else {}
        return [_item(w, T.CompletionItemKind.Property,
                      ("block" if isinstance(sub, dict) else "property")
                      + (f" · default {fmt_value(defaults[w])}"
                         if defaults.get(w) is not None else ""),
                      rank, documentation=_markdown(property_hover(fr.path, w)))
                for w, sub in (fr.schema or {}).items()]

    def _value_items(self, ol: Outline, off: int) -> list[Any]:
        CK = T.CompletionItemKind
        kinds = {"function": CK.Function, "constant": CK.Constant, "clock": CK.Variable,
                 "shape": CK.Function, "option": CK.EnumMember}
        return ([_item(s.name, CK.Variable, s.kind) for s in ol.visible(off)
                 if s.kind != "scene" and s.name]
                + [_item(n, kinds[k], f"built-in {k}", "3") for n, k in builtins().items()])

    def _shape_items(self, ol: Outline) -> list[Any]:
        from procc.compiler.evaluate import PRIMITIVES
        CK = T.CompletionItemKind
        return ([_item(s.name, CK.Class, s.kind, "0") for s in ol.symbols
                 if s.kind in DECL_KINDS and s.kind != "material"]
                + [_item(s.name, CK.Module, "module") for s in ol.imports if s.name]
                + [_item(n, CK.Function, "primitive", "2") for n in PRIMITIVES]
                + [_item(n, CK.Keyword, "CSG", "3") for n in CSG_OPS + ("repeat",)])

    def _material_items(self, path: str | None, ol: Outline) -> list[Any]:
        """The materials declared here and in the imported modules (and escape-time images,
        which paint as materials too)."""
        CK = T.CompletionItemKind
        out = [_item(s.name, CK.Color, s.kind, "0") for s in ol.symbols
               if s.kind in ("material", "escape")]
        for imp in ol.imports:
            mod = self.docs.module(imp.spec, path) if imp.spec else None
            direct = [n.name for n in imp.names]
            for s in mod.outline.symbols if mod else ():
                if s.kind == "material" and (not direct or s.name in direct):
                    label = s.name if direct else f"{imp.name}.{s.name}"
                    out.append(_item(label, CK.Color, f"material from {imp.spec}"))
        return out

    def _member_items(self, path: str | None, ol: Outline, ns: str) -> list[Any]:
        """The top-level names of the module ``ns.`` names; a stdlib module not imported yet
        is offered with the import as an extra edit."""
        from procc.dsl.imports import stdlib_names
        imp = next((s for s in ol.imports if s.name == ns and not s.names and s.spec), None)
        spec = imp.spec if imp else (ns if ns in stdlib_names() else None)
        mod = self.docs.module(spec, path) if spec else None
        if mod is None:
            return []
        edit = None if imp else [T.TextEdit(T.Range(T.Position(0, 0), T.Position(0, 0)),
                                            f'import "{ns}"\n')]
        CK = T.CompletionItemKind
        kinds = {"material": CK.Color, "param": CK.Variable, "let": CK.Constant}
        return [_item(s.name, kinds.get(s.kind, CK.Class),
                      f"{s.kind} in {ns}" + ("" if imp else " (adds the import)"),
                      documentation=_markdown(first_line(mod.text, s)),
                      additional_text_edits=edit)
                for s in mod.outline.symbols if s.kind not in ("import", "scene")]

    def _module_items(self, path: str | None, ol: Outline, tok: Token) -> list[Any]:
        """In an import's string: the stdlib modules and the .proc files beside the file."""
        from procc.dsl.imports import stdlib_names
        if not any(s.start == tok.start for s in ol.imports):
            return []
        out = [_item(n, T.CompletionItemKind.Module, "stdlib module") for n in stdlib_names()]
        here = Path(path).resolve() if path else None
        for f in sorted(here.parent.glob("*.proc"))[:200] if here else ():
            if f.resolve() != here:
                out.append(_item(f.name, T.CompletionItemKind.File, "file", "2"))
        return out


# ---- the server ------------------------------------------------------------------------------


def build_server() -> Any:
    """The pygls LanguageServer with every feature registered."""
    from pygls.lsp.server import LanguageServer

    from procc import __version__
    from procc.compiler.generators import load_all

    load_all()      # every generator module now, before a check thread could race to import one
    server = LanguageServer("procc", __version__,
                            text_document_sync_kind=T.TextDocumentSyncKind.Incremental)
    executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="procc-check")
    tasks: dict[str, asyncio.Task[None]] = {}
    extra: dict[str, set[str]] = {}          # buffer uri -> other files it published for

    def buffer_text(path: str) -> str | None:
        doc = server.workspace.text_documents.get(_uri(path))
        return doc.source if doc is not None else None

    features = Features(Documents(buffer_text))

    def source(uri: str) -> str:
        enc = server.server_capabilities.position_encoding
        features.encoding = str(getattr(enc, "value", enc) or "utf-16")
        return server.workspace.get_text_document(uri).source

    def publish(uri: str, diags: list[Any], version: int | None = None) -> None:
        server.text_document_publish_diagnostics(
            T.PublishDiagnosticsParams(uri=uri, diagnostics=diags, version=version))

    async def check(uri: str, delay: float) -> None:
        await asyncio.sleep(delay)
        text, version = source(uri), server.workspace.get_text_document(uri).version
        path = _fs_path(uri) or TEXT_PATH
        try:
            errors = await asyncio.get_running_loop().run_in_executor(
                executor, check_buffer, path, text)
        except Exception as err:              # a bug of the compiler: say so, do not go silent
            errors = [ProcError(f"procc lsp: internal error: {type(err).__name__}: {err}")]
        by_uri: dict[str, list[Any]] = {uri: []}
        for err in errors:
            where = err.span.path if err.span is not None else path
            if where == path or (not where.startswith("<") and not path.startswith("<")
                                 and os.path.realpath(where) == os.path.realpath(path)):
                by_uri[uri].append(to_diagnostic(err, Positions(text, features.encoding)))
            elif not where.startswith("<"):           # in an imported file not open here
                other, ftext = _uri(os.path.realpath(where)), _file_text(where)
                if other not in server.workspace.text_documents and ftext is not None:
                    by_uri.setdefault(other, []).append(
                        to_diagnostic(err, Positions(ftext, features.encoding)))
        for gone in extra.get(uri, set()) - set(by_uri):
            publish(gone, [])
        extra[uri] = set(by_uri) - {uri}
        for u, diags in by_uri.items():
            publish(u, diags, version if u == uri else None)

    def schedule(uri: str, delay: float) -> None:
        old = tasks.pop(uri, None)
        if old is not None:
            old.cancel()
        tasks[uri] = asyncio.get_running_loop().create_task(check(uri, delay))

    @server.feature(T.TEXT_DOCUMENT_DID_OPEN)
    async def did_open(ls: Any, params: T.DidOpenTextDocumentParams) -> None:
        schedule(params.text_document.uri, 0.0)

    @server.feature(T.TEXT_DOCUMENT_DID_CHANGE)
    async def did_change(ls: Any, params: T.DidChangeTextDocumentParams) -> None:
        schedule(params.text_document.uri, DEBOUNCE)

    @server.feature(T.TEXT_DOCUMENT_DID_SAVE)
    async def did_save(ls: Any, params: T.DidSaveTextDocumentParams) -> None:
        for uri in list(server.workspace.text_documents):    # an import may have changed
            schedule(uri, 0.0 if uri == params.text_document.uri else DEBOUNCE)

    @server.feature(T.TEXT_DOCUMENT_DID_CLOSE)
    async def did_close(ls: Any, params: T.DidCloseTextDocumentParams) -> None:
        uri = params.text_document.uri
        task = tasks.pop(uri, None)
        if task is not None:
            task.cancel()
        for u in extra.pop(uri, set()) | {uri}:
            publish(u, [])

    @server.feature(T.TEXT_DOCUMENT_HOVER)
    def hover(ls: Any, params: T.HoverParams) -> Any:
        uri = params.text_document.uri
        return features.hover(uri, source(uri), params.position)

    @server.feature(T.TEXT_DOCUMENT_COMPLETION, T.CompletionOptions(trigger_characters=[".", '"']))
    def completion(ls: Any, params: T.CompletionParams) -> Any:
        uri = params.text_document.uri
        return T.CompletionList(is_incomplete=False,
                                items=features.completion(uri, source(uri), params.position))

    @server.feature(T.TEXT_DOCUMENT_DEFINITION)
    def definition(ls: Any, params: T.DefinitionParams) -> Any:
        uri = params.text_document.uri
        return features.definition(uri, source(uri), params.position)

    @server.feature(T.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    def symbols(ls: Any, params: T.DocumentSymbolParams) -> Any:
        uri = params.text_document.uri
        return features.symbols(uri, source(uri))

    @server.feature(T.SHUTDOWN)
    def shutdown(ls: Any, params: Any) -> None:
        for task in tasks.values():
            task.cancel()
        executor.shutdown(wait=False, cancel_futures=True)

    return server


def main() -> int:
    """Serve the language server over stdio until the client says exit."""
    if T is None:
        import sys
        print("procc lsp: the language server needs pygls: pip install pygls", file=sys.stderr)
        return 1
    build_server().start_io()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
