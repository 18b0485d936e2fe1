"""Parse stage: text -> lark Tree with positions; lark's exceptions become ProcSyntaxError here."""

from __future__ import annotations

import contextlib
import difflib
import functools
import hashlib
import os
import re
import sys
from importlib import resources
from typing import Callable, Iterator

import lark
import numpy as np
from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from procc.errors import LimitExceeded, ProcSyntaxError, SourceSpan

MAX_SOURCE_BYTES = 64 * 1024 * 1024
MAX_NESTING = 256
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_RULE_BLOCK_KEYS = {"RULES", "INTERPRET", "DECOMPOSE", "HOMOMORPHISM"}


class _RulesNewlines:
    """Post-lexer: newlines end productions inside `rules { }` blocks and are blanks elsewhere."""

    always_accept = ("_NL",)
    progress: Callable[[int], None] | None = None   # set while parsing a large file

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        inside = armed = False
        report = self.progress
        for count, tok in enumerate(stream):
            if report is not None and count % 4096 == 0:
                report(tok.start_pos or 0)
            kind = tok.type
            if kind == "_NL":
                if inside:
                    yield tok
                continue
            if kind in _RULE_BLOCK_KEYS:
                armed = True
            elif kind == "LBRACE" and armed:
                inside, armed = True, False
            elif kind == "RBRACE" and inside:
                inside = False
            else:
                armed = False
            yield tok


@functools.lru_cache(maxsize=1)
def grammar_text() -> str:
    return resources.files("procc.dsl").joinpath("grammar.lark").read_text(encoding="utf-8")


_LARK_OPTIONS = dict(parser="lalr", lexer="contextual", propagate_positions=True,
                     start=["start", "word", "lecture_word"], maybe_placeholders=True)


# one expression only (`procc eval`, `-D name=value`): tables a tenth of the language's
_EXPR_OPTIONS = dict(_LARK_OPTIONS, start=["expr"])


def _cache_key(options: dict[str, object]) -> str:
    """The hash of everything the parser tables depend on."""
    key = "\0".join([grammar_text(), repr(sorted(options.items())), lark.__version__,
                     repr(sys.version_info[:2]), _RulesNewlines.__qualname__])
    return hashlib.sha256(key.encode()).hexdigest()


def _cache_file(options: dict[str, object]) -> str | None:
    """Where the built parser is kept between runs: a per-user file named by the cache key, or
    None when the folder cannot be made or written."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = os.path.join(base, "procc")
    try:
        os.makedirs(folder, mode=0o700, exist_ok=True)
    except OSError:
        return None
    if not os.access(folder, os.W_OK | os.X_OK):
        return None
    return os.path.join(folder, f"grammar-{_cache_key(options)[:24]}.lark")


def _load_cached(path: str, options: dict[str, object]) -> Lark | None:
    """The parser saved at ``path`` if it is ours and for this exact grammar, else None."""
    try:
        with open(path, "rb") as f:
            if os.fstat(f.fileno()).st_uid != os.getuid():
                return None
            if f.readline().rstrip(b"\n") != _cache_key(options).encode():
                return None
            return Lark.load(f)
    except Exception:  # a missing, truncated or foreign file only means building afresh
        return None


def _save_cached(parser: Lark, path: str, options: dict[str, object]) -> None:
    """Write the parser to ``path`` atomically (a temporary file, then a rename); silent on
    failure."""
    tmp = f"{path}.{os.getpid()}.tmp"
    try:
        with open(tmp, "wb") as f:
            f.write(_cache_key(options).encode() + b"\n")
            parser.save(f)
        os.replace(tmp, path)
    except Exception:
        with contextlib.suppress(OSError):
            os.remove(tmp)


def _cached_parser(options: dict[str, object]) -> Lark:
    path = _cache_file(options)
    parser = _load_cached(path, options) if path is not None else None
    if parser is None:
        parser = Lark(grammar_text(), postlex=_RulesNewlines(), **options)
        if path is not None:
            _save_cached(parser, path, options)
    return parser


@functools.lru_cache(maxsize=1)
def get_parser() -> Lark:
    """The LALR parser with positions for the whole language and for L-system words, loaded
    from the per-user cache when it is there (building the tables takes about a second)."""
    return _cached_parser(_LARK_OPTIONS)


@functools.lru_cache(maxsize=1)
def get_expression_parser() -> Lark:
    """A parser of one expression only, also cached: loading it takes a tenth of the whole
    language's time, which is most of `procc eval`'s start-up."""
    return _cached_parser(_EXPR_OPTIONS)


def parse_expression_tree(text: str) -> Tree | None:
    """The tree of one expression, or None when the expression-only parser refuses it (the
    whole-language parser then says why, with its messages)."""
    try:
        return get_expression_parser().parse(text, on_error=_keyword_as_name)
    except (UnexpectedInput, ValueError):
        return None


def _keyword_as_name(err: UnexpectedInput) -> bool:
    """Where a property keyword stands in a place only a name fits, read it as that name."""
    if not isinstance(err, UnexpectedToken):
        return False
    tok = err.token
    if tok.type != "NAME" and _NAME.match(str(tok)) and "NAME" in err.expected:
        err.interactive_parser.feed_token(Token.new_borrow_pos("NAME", str(tok), tok))
        return True
    return False


PROGRESS_BYTES = 1 << 20     # files larger than this show a parse progress bar


def raw_parse(text: str, start: str = "start") -> Tree:
    """Parse without error translation (used by the syntax-error example matcher)."""
    parser = get_parser()
    if len(text) < PROGRESS_BYTES:
        return parser.parse(text, start=start, on_error=_keyword_as_name)
    from procc.progress import Progress
    post = parser.options.postlex
    with Progress("parse", len(text)) as bar:
        post.progress = bar.update
        try:
            return parser.parse(text, start=start, on_error=_keyword_as_name)
        finally:
            post.progress = None


def tokens(text: str, path: str, *, max_nesting: int = MAX_NESTING,
           max_source: int = MAX_SOURCE_BYTES) -> list[Token]:
    """The tokens the parser reads from ``text`` (the contextual lexer, guided by the parser)."""
    check_text(text, path, max_nesting=max_nesting, max_source=max_source)
    ip = get_parser().parse_interactive(text, start="start")
    out: list[Token] = []
    try:
        for tok in ip.lexer_thread.lex(ip.parser_state):
            try:
                ip.feed_token(tok)
            except UnexpectedToken as err:
                if not _NAME.match(str(tok)) or "NAME" not in err.expected:
                    raise
                tok = Token.new_borrow_pos("NAME", str(tok), tok)
                ip.feed_token(tok)
            out.append(tok)
        ip.feed_eof(out[-1] if out else None)
    except UnexpectedInput:
        parse(text, path, max_nesting=max_nesting, max_source=max_source)   # raises it, named
        raise
    return out


def check_text(text: str, path: str, *, max_nesting: int = MAX_NESTING,
               max_source: int = MAX_SOURCE_BYTES) -> None:
    """Reject inputs that are not text, longer than ``max_source`` characters, or with brackets
    nested more than ``max_nesting`` deep, before parsing."""
    if len(text) > max_source:
        raise LimitExceeded(f"file is {len(text):,} characters, more than the limit of "
                            f"{max_source:,}", SourceSpan(path, 1, 1, 1, 2),
                            hint="raise the limit with --max-source N (MiB)")
    nul = text.find("\x00")
    if nul >= 0:
        line = text.count("\n", 0, nul) + 1
        col = nul - (text.rfind("\n", 0, nul) + 1) + 1
        raise ProcSyntaxError("this is not a text file (it contains a NUL byte)",
                              SourceSpan.point(path, line, col))
    if not text:
        return
    pos = _too_deep(text, max_nesting)
    if pos is not None and ('"' in text or "/" in text):
        # brackets in strings and comments do not count: look again with those blanked out
        pos = _too_deep(_QUIET.sub(lambda m: " " * len(m.group()), text), max_nesting)
    if pos is not None:
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise LimitExceeded(f"brackets nested more than {max_nesting} deep",
                            SourceSpan.point(path, line, col),
                            hint="nothing in a scene needs this; check for a runaway "
                                 "generator, or raise the limit with --max-nesting N")


_QUIET = re.compile(r'"[^"\\\n]*(?:\\.[^"\\\n]*)*"|/\*.*?(?:\*/|\Z)|(?<!\S)//[^\n]*', re.S)


def _too_deep(text: str, max_nesting: int) -> int | None:
    """The offset where brackets first nest more than ``max_nesting`` deep, or None."""
    codes = np.frombuffer(text.encode("utf-32-le"), dtype=np.uint32)
    opens = np.isin(codes, (ord("("), ord("["), ord("{"))).astype(np.int32)
    closes = np.isin(codes, (ord(")"), ord("]"), ord("}"))).astype(np.int32)
    over = np.flatnonzero(np.cumsum(opens - closes) > max_nesting)
    return int(over[0]) if over.size else None


def parse(text: str, path: str, start: str = "start", *, max_nesting: int = MAX_NESTING,
          max_source: int = MAX_SOURCE_BYTES) -> Tree:
    """Parse ``text`` (from ``path``) into a lark Tree, raising ProcSyntaxError on bad input
    and LimitExceeded past ``max_source`` characters or ``max_nesting`` nested brackets."""
    check_text(text, path, max_nesting=max_nesting, max_source=max_source)
    return parse_checked(text, path, start)


def parse_statement_text(padded: str) -> Tree | None:
    """The tree of one top-level statement given alone (padded with line breaks and spaces to
    its place in its file, so positions are the file's), or None when lark refuses it."""
    try:
        return get_parser().parse(padded, start="start", on_error=_keyword_as_name)
    except (UnexpectedInput, RecursionError):
        return None


def parse_checked(text: str, path: str, start: str = "start") -> Tree:
    """:func:`parse` of a text that passed :func:`check_text`."""
    try:
        return raw_parse(text, start)
    except UnexpectedInput as err:
        raise translate_error(err, text, path) from None
    except RecursionError:
        raise LimitExceeded("the file is nested too deeply to parse",
                            SourceSpan(path, 1, 1, 1, 2)) from None


# ---- syntax error messages ---------------------------------------------------------------------

# Labelled bad snippets: lark's match_examples finds the one whose parser state matches.
SYNTAX_EXAMPLES: dict[str, list[str]] = {
    "unclosed '{'": [
        "scene { camera { at [0, 0, 0] }",
        "material m { color [1, 0, 0]",
        "lsystem a { axiom F\n",
        "place union { sphere(1) ",
    ],
    "missing value after '='": [
        "param n =",
        "let a =",
        "param n = \nlet b = 2",
        "lsystem a { define { r = } }",
    ],
    "missing operand: an expression ends with an operator": [
        "let a = 1 +",
        "let a = 2 *",
        "let a = 1 + * 2",
        "let a = (1 -)",
    ],
    "unclosed '(': a parenthesis is missing its closing ')'": [
        "let a = (1 + 2",
        "let a = sin(1",
        "place sphere(1 at [0, 0, 0]",
        "let v = [1, (2 + 3]",
    ],
    "bad vector: write components separated by commas, like [1, 2, 3]": [
        "let v = [1, 2,, 3]",
        "let v = [1 2 3]",
        "place sphere(1) at [1, , 2]",
    ],
    "unclosed '[': a vector is missing its closing ']'": [
        "let v = [1, 2",
        "material m { color [1, 0, 0 }",
        "place sphere(1) at [0, 0, 0",
    ],
    "unmatched closing bracket: nothing is open here for it to close": [
        "place sphere(1))",
        "place sphere(1) at [0, 0, 0] }",
        "let a = 1 + 2)",
        "scene { camera { at [0, 0, -5] } }}",
    ],
    "unterminated string: a '\"' is missing its closing quote": [
        'let a = "abc',
        'import "materials',
        'place mesh("model.stl) at [0, 0, 0]',
    ],
    "unterminated comment: a '/*' is missing its closing '*/'": [
        "place sphere(1) /* a comment",
        "/* header\nplace sphere(1)",
    ],
    "unknown word after a shape: expected a modifier (at, translate, rotate, scale, matrix, "
    "material, texture) or a new statement": [
        "place sphere(1) matrial m",
        "place sphere(1) at [0, 0, 0] sclae 2",
        "place box(1) rotate [0, 45, 0] at [1, 0, 0] colour [1, 0, 0]",
    ],
    "unknown keyword at the top level: expected a declaration (lsystem, material, terrain, "
    "ifs, escape, particles, cloth, ecosystem, ...), 'scene', 'place', 'param', 'let', "
    "'import' or 'repeat'": [
        "lsystm tree { }",
        "sphere(1)",
        "foo = 3",
        "plcae sphere(1)",
    ],
    "a declaration needs a name and a '{ … }' body": [
        "lsystem { }",
        "material { color [1, 0, 0] }",
        "lsystem tree",
    ],
    "a production needs '->' between predecessor and successor": [
        "lsystem a { rules {\n  X F\n} }",
        "lsystem a { rules {\n  X = F\n} }",
    ],
    "expected a shape after 'place' (a name, a primitive such as sphere(1), or a CSG block)": [
        "place",
        "place 3",
        "place at [0, 0, 0]",
    ],
    "expected a loop such as 'i in 0..10' after 'repeat'": [
        "repeat { }",
        "repeat i 0..3 { }",
        "repeat i in 0 3 { }",
    ],
}


@functools.lru_cache(maxsize=1)
def _example_matcher() -> Callable[[UnexpectedInput], str | None]:
    # Labels found by scanning the text are left out: their snippets would match unrelated
    # errors that happen to stop in the same parser state.
    table = {k: v for k, v in SYNTAX_EXAMPLES.items() if k not in _SCANNED}

    def match(err: UnexpectedInput) -> str | None:
        try:
            return err.match_examples(raw_parse, table, use_accepts=True)
        except Exception:  # the matcher is a best-effort nicety, never a new failure
            return None
    return match


_PRETTY = {
    "NAME": "a name", "NUMBER": "a number", "STRING": "a string", "$END": "end of file",
    "_NL": "end of line", "CHUNK": "an L-system word", "PRED_CHUNK": "a predecessor",
    "SPREAD": "'±'", "MODRUN": "a module name", "TSYM": "a turtle symbol",
}
_STATEMENT_WORDS = frozenset({"PLACE", "PARAM", "LET", "IMPORT", "SCENE", "REPEAT"})
_VALUE_STARTS = frozenset({"NUMBER", "NAME", "STRING", "LSQB", "LPAR", "MINUS", "PLUS", "NOT",
                           "RGB", "ON", "OFF", "TRUE", "FALSE"})
_OPERATOR_TEXTS = frozenset({"+", "-", "*", "/", "%", "^", "±", "+-", "?", "or", "and", "==",
                             "!=", "<=", ">=", "<", ">"})
_ENTRY_EXTRA = frozenset({"DEFINE", "REPEAT"})
_LABEL_OPEN = {
    "(": "unclosed '(': a parenthesis is missing its closing ')'",
    "[": "unclosed '[': a vector is missing its closing ']'",
    "{": "unclosed '{'",
}
_LABEL_UNMATCHED = "unmatched closing bracket: nothing is open here for it to close"
_LABEL_STRING = "unterminated string: a '\"' is missing its closing quote"
_LABEL_COMMENT = "unterminated comment: a '/*' is missing its closing '*/'"
_LABEL_ARROW = "a production needs '->' between predecessor and successor"
_SCANNED = {"unclosed '[': a vector is missing its closing ']'", _LABEL_UNMATCHED, _LABEL_STRING,
            _LABEL_COMMENT}
_FIRST_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d+)?|\S")
_CLOSE = {")": "(", "]": "[", "}": "{"}
_STRING = re.compile(r'"[^"\\\n]*(?:\\.[^"\\\n]*)*"')
_WRONG_ARROW = re.compile(r"=>|:=|→|⇒|=|—>|–>")
_RULES_OPENER = re.compile(r"\b(rules|interpret|decompose|homomorphism)\s*\Z")


@functools.lru_cache(maxsize=1)
def _terminal_texts() -> dict[str, str]:
    """Terminal name -> how to show it (``'{'``, ``'->'``, ``'place'``)."""
    out = {t.name: repr(t.pattern.value) for t in get_parser().terminals
           if t.pattern.type == "str"}
    out.update(_PRETTY)
    return out


@functools.lru_cache(maxsize=None)
def _rule_words(rule: str) -> frozenset[str]:
    """The keyword terminals a one-keyword rule of the grammar (``decl_kind``, ``key``, …)
    chooses between."""
    return frozenset(r.expansion[0].name for r in get_parser().rules
                     if r.origin.name == rule and len(r.expansion) == 1
                     and r.expansion[0].is_term)


def _words_of(*rules: str) -> frozenset[str]:
    return frozenset().union(*(_rule_words(r) for r in rules))


def _entry_words() -> frozenset[str]:
    """Every keyword that may start an entry of a block."""
    return _words_of("key", "chunk_key", "ignore_key", "rules_key") | _ENTRY_EXTRA


def _keyword_texts(names: frozenset[str]) -> set[str]:
    texts = _terminal_texts()
    return {texts[n][1:-1] for n in names if n in texts}


def _token_text(err: UnexpectedInput) -> str:
    """The text of the failing token; a word chunk where no word was expected is cut to its
    first word (the contextual lexer falls back to chunks for text it cannot place)."""
    tok = getattr(err, "token", None)
    text = str(tok) if tok is not None else ""
    if tok is not None and tok.type in ("CHUNK", "PRED_CHUNK") and not (
            {"CHUNK", "PRED_CHUNK"} & _accepted(err)):
        m = _FIRST_WORD.search(text)
        text = m.group(0) if m else text
    return text.split("\n")[0]


def _pretty_token(tok: Token, text: str | None = None) -> str:
    if tok.type == "$END":
        return "end of file"
    if tok.type == "_NL":
        return "end of line"
    return _shorten(str(tok) if text is None else text)


def _shorten(text: str) -> str:
    """``text`` quoted for a message, cut to 30 characters."""
    return repr(text if len(text) <= 30 else text[:27] + "...")


def _accepted(err: UnexpectedInput) -> set[str]:
    """The terminals the parser would take where it failed.  Asked of the parser itself: the
    LALR tables list tokens merged in from similar states that would fail one step later."""
    cached = getattr(err, "_procc_accepted", None)
    if cached is not None:
        return cached
    found = set(getattr(err, "expected", None) or getattr(err, "allowed", None) or ())
    ip = getattr(err, "interactive_parser", None)
    if ip is not None:
        with contextlib.suppress(Exception):   # fall back to lark's own list
            found = set(ip.accepts())
    err._procc_accepted = found    # type: ignore[attr-defined]
    return found


def _expected_words(accepted: set[str]) -> list[str]:
    """What the parser would take, in words: groups ("a property name", "a value") for the
    big families, the token itself ('}', '->') for the rest; never a grammar-internal name."""
    left = set(accepted)
    texts = _terminal_texts()
    groups: list[str] = []
    mods = _rule_words("modkey")
    if mods and mods <= left:
        groups.append("a modifier (" + ", ".join(texts[m][1:-1] for m in sorted(mods)) + ")")
        left -= mods
    if {"MODRUN", "TSYM"} <= left:
        groups.append("a module or symbol (like F, +, [ or ])")
        left -= {n for n in left if n in ("MODRUN", "TSYM") or texts.get(n, "")[1:-1]
                 in ("[", "]", "{", "}", "~", "?", "@")}
    decls = _rule_words("decl_kind")
    if _STATEMENT_WORDS <= left:
        groups.append("a statement (place, scene, let, param, import, repeat or a declaration "
                      "such as lsystem or material)")
        left -= _STATEMENT_WORDS | decls | {"SEMICOLON"}
    keys = _rule_words("key")
    if len(keys & left) * 2 > len(keys):
        groups.append("a property name")
        left -= _entry_words() | {"SEMICOLON"}
    if {"NUMBER", "NAME", "LSQB", "LPAR"} <= left:
        groups.append("a value")
        left -= _VALUE_STARTS | (_rule_words("sep") - {"COMMA"})
    operators = {n for n in left if texts.get(n, "")[1:-1] in _OPERATOR_TEXTS}
    if "STAR" in operators:
        groups.append("an operator")
        left -= operators
    if _rule_words("csg_op") <= left and "NAME" in left:
        groups.append("a shape (a name, a primitive such as sphere(1), or union { … })")
        left -= _rule_words("csg_op") | {"NAME"}
    end = ["end of file"] if "$END" in left else []
    single = sorted({texts[t] for t in left - {"$END"} if t in texts})
    if len(single) > 8:
        single = single[:8] + ["…"]
    return groups + single + end


def _expected(err: UnexpectedInput) -> str:
    words = _expected_words(_accepted(err))
    if not words:
        return ""
    if len(words) == 1:
        return "expected " + words[0]
    return "expected " + ", ".join(words[:-1]) + " or " + words[-1]


def _keyword_hint(err: UnexpectedInput) -> str | None:
    """'did you mean' for a misspelled keyword, among the keywords the parser expected here."""
    tok = getattr(err, "token", None)
    word = _token_text(err) if tok is not None else ""
    if not _NAME.match(word):
        return None
    texts = _terminal_texts()
    words = [texts[t][1:-1] for t in _accepted(err) if t in texts
             and _NAME.match(texts[t][1:-1])]
    if _STATEMENT_WORDS <= _accepted(err) and word in _keyword_texts(_entry_words()):
        return (f"'{word}' is a property, not a statement: it goes inside a block such as "
                f"scene {{ … }} or a declaration's {{ … }}")
    close = difflib.get_close_matches(word, words, n=1, cutoff=0.7)
    return f"did you mean '{close[0]}'?" if close and close[0] != word else None


_MARKS = re.compile(r'"[^"\\\n]*(?:\\.[^"\\\n]*)*"|(")|/\*.*?(?:\*/|\Z)|(?<!\S)//[^\n]*'
                    r'|([()\[\]{}])', re.S)


def _bracket_marks(text: str, end: int) -> Iterator[tuple[str, int]]:
    """The brackets of ``text[:end]`` in order as (character, offset), skipping strings and
    comments; a '"' that starts a string never closed on its line comes as ('"', offset)."""
    for m in _MARKS.finditer(text, 0, end):
        if m.group(2) is not None:
            yield m.group(2), m.start()
        elif m.group(1) is not None:
            yield '"', m.start()


def _open_brackets(text: str, end: int) -> list[tuple[str, int]]:
    """The brackets still open at offset ``end`` (skipping strings and comments), innermost last.

    A closer with nothing open is returned as the only entry; a closer that does not match the
    innermost opener stops the scan there (that opener is the unclosed one), and so does a
    string that is never closed."""
    stack: list[tuple[str, int]] = []
    for ch, i in _bracket_marks(text, end):
        if ch == '"':
            return stack
        if ch in "([{":
            stack.append((ch, i))
        elif not stack:
            return [(ch, i)]
        elif stack[-1][0] != _CLOSE[ch]:
            return stack
        else:
            stack.pop()
    return stack


@functools.lru_cache(maxsize=2)
def brace_pairs(text: str) -> tuple[dict[int, int], tuple[int, ...]]:
    """Every '{' matched to its '}' (offsets, strings and comments skipped), and the '{'
    left open at the end of the text."""
    pairs: dict[int, int] = {}
    stack: list[int] = []
    for ch, i in _bracket_marks(text, len(text)):
        if ch == '"':
            break
        if ch == "{":
            stack.append(i)
        elif ch == "}" and stack:
            pairs[stack.pop()] = i
    return pairs, tuple(stack)


def _line_col(text: str, pos: int) -> tuple[int, int]:
    return text.count("\n", 0, pos) + 1, pos - (text.rfind("\n", 0, pos) + 1) + 1


def _indent(text: str, pos: int) -> int:
    """The indentation of the line holding offset ``pos``."""
    start = text.rfind("\n", 0, pos) + 1
    line = text[start:pos + 1]
    return len(line) - len(line.lstrip(" \t"))


def _starts_line(text: str, pos: int) -> bool:
    return not text[text.rfind("\n", 0, pos) + 1:pos].strip()


def _misread_closer(text: str, before: int, inside: int) -> tuple[int, int] | None:
    """A '{' whose '}' seems to belong to an outer block: the first '}' before ``before`` that
    starts its line left of the line its '{' is on, for a '{' after offset ``inside``.
    Returns (opener, closer) offsets."""
    pairs, _ = brace_pairs(text)
    for close, opener in sorted((c, o) for o, c in pairs.items()):
        if close >= before:
            break
        if (opener > inside and _starts_line(text, close)
                and text.count("\n", opener, close) > 0
                and _indent(text, close) < _indent(text, opener)):
            return opener, close
    return None


def _never_closed(text: str, path: str, opener: int, found: str = "",
                  hint: str | None = None) -> ProcSyntaxError:
    line, col = _line_col(text, opener)
    return ProcSyntaxError(f"unclosed '{{': the '{{' opened at line {line}, column {col} is "
                           f"never closed" + (f" (found {found})" if found else ""),
                           SourceSpan.point(path, line, col), hint=hint)


def _unclosed_brace(text: str, path: str, pos: int, outermost: int, found: str
                    ) -> ProcSyntaxError:
    """The '{' to blame for a block still open at ``pos``: one whose '}' (by indentation)
    closes an outer block, or else the innermost one open."""
    misread = _misread_closer(text, pos, outermost)
    if misread is not None:
        opener, close = misread
        cline, ccol = _line_col(text, close)
        return _never_closed(text, path, opener, found,
                             hint=f"going by indentation, the '}}' at line {cline}, column "
                                  f"{ccol} closes an outer block; add this block's '}}' "
                                  f"before it")
    opened = _open_brackets(text, pos)
    inner = next(w for ch, w in reversed(opened) if ch == "{")
    return _never_closed(text, path, inner, found, hint=_outdented_line(text, inner, pos))


def _outdented_line(text: str, opener: int, end: int) -> str | None:
    """Where a block left open seems to end: the first line after its '{' (before ``end``)
    indented no deeper than the '{' line, as a hint."""
    depth = _indent(text, opener)
    at = text.find("\n", opener)
    while 0 <= at < end:
        nxt = text.find("\n", at + 1)
        line = text[at + 1:nxt if nxt >= 0 else len(text)]
        body = line.lstrip(" \t")
        if body and not body.startswith(("}", "//", "/*")) and len(line) - len(body) <= depth:
            number = text.count("\n", 0, at + 1) + 1
            return (f"line {number} is not indented inside this block; its '}}' seems to "
                    f"belong before that line")
        at = nxt
    return None


def _bracket_problem(err: UnexpectedInput, text: str, path: str) -> ProcSyntaxError | None:
    """A named error for an unclosed or unmatched bracket at the failing token, if that is it."""
    tok = getattr(err, "token", None)
    if tok is None:
        return None
    at_end = tok.type == "$END"
    first = "" if at_end else str(tok)[:1]
    if not at_end and first not in _CLOSE:
        return _unclosed_before_statement(err, tok, text, path)
    pos = len(text) if at_end else (tok.start_pos if tok.start_pos is not None else -1)
    if pos < 0:
        return None
    opened = _open_brackets(text, pos + (0 if at_end else 1))
    if not opened:
        return None
    ch, where = opened[-1]
    line, col = _line_col(text, where)
    if ch in _CLOSE:
        return ProcSyntaxError(f"{_LABEL_UNMATCHED} (found {ch!r})", SourceSpan.point(path, line,
                                                                                       col))
    if at_end:
        if ch == "{":
            return _unclosed_brace(text, path, pos, opened[0][1], "")
        return ProcSyntaxError(f"{_LABEL_OPEN[ch]} (found end of file)",
                               SourceSpan.point(path, line, col))
    if _CLOSE[first] != ch:
        eline, ecol = _line_col(text, pos)
        if ch == "{":
            return ProcSyntaxError(f"unclosed '{{': the '{{' opened at line {line}, column {col} "
                                   f"is never closed (found {first!r})",
                                   SourceSpan.point(path, eline, ecol))
        return ProcSyntaxError(f"{_LABEL_OPEN[ch]} (found {first!r}; the {ch!r} opened at line "
                               f"{line}, column {col})", SourceSpan.point(path, eline, ecol))
    return None


_CLOSER_TERMINALS = {"(": "RPAR", "[": "RSQB", "{": "RBRACE"}


def _unclosed_before_statement(err: UnexpectedInput, tok: Token, text: str, path: str
                               ) -> ProcSyntaxError | None:
    """A statement keyword where the innermost open bracket could still be closed: that
    bracket was left open (`at [0, 1, 0` and then `place …` on the next line)."""
    if tok.type not in _STATEMENT_WORDS | _rule_words("decl_kind") or tok.start_pos is None:
        return None
    opened = _open_brackets(text, tok.start_pos)
    if not opened or opened[-1][0] in _CLOSE:
        return None
    ch, where = opened[-1]
    if _CLOSER_TERMINALS[ch] not in _accepted(err):
        return None
    tline, tcol = _line_col(text, tok.start_pos)
    found = f"{str(tok)!r} at line {tline}, column {tcol}"
    if ch == "{":
        return _unclosed_brace(text, path, tok.start_pos, opened[0][1], found)
    line, col = _line_col(text, where)
    return ProcSyntaxError(f"{_LABEL_OPEN[ch]} (found {found})", SourceSpan.point(path, line, col))


def _statement_inside_block(err: UnexpectedInput, text: str, path: str
                            ) -> ProcSyntaxError | None:
    """A failure on a line that starts, unindented, with a top-level word (`place`, `lsystem`,
    …) while a '{' is open that is never properly closed: that block is the mistake."""
    tok = getattr(err, "token", None)
    if tok is None or tok.type == "$END" or tok.start_pos is None:
        return None
    start = text.rfind("\n", 0, tok.start_pos) + 1
    m = _FIRST_WORD.match(text, start)
    words = _keyword_texts(_STATEMENT_WORDS | _rule_words("decl_kind"))
    if m is None or m.group(0) not in words or m.start() > tok.start_pos:
        return None
    opened = [w for ch, w in _open_brackets(text, start) if ch == "{"]
    if not opened:
        return None
    pairs, _ = brace_pairs(text)
    inner = opened[-1]
    close = pairs.get(inner)
    if close is not None and not (_starts_line(text, close)
                                  and _indent(text, close) < _indent(text, inner)):
        return None
    line, col = _line_col(text, start)
    return _unclosed_brace(text, path, start, opened[0],
                           f"'{m.group(0)}' at line {line}, column {col} inside it")


def _production_problem(err: UnexpectedInput, text: str, path: str) -> ProcSyntaxError | None:
    """In a `rules { }` block, a line without '->': a wrong arrow (`F => FF`), or a property
    or statement where the block was meant to be closed already."""
    tok = getattr(err, "token", None)
    if tok is None:
        return None
    pos = len(text) if tok.type == "$END" else tok.start_pos
    if pos is None:
        return None
    opened = _open_brackets(text, pos)
    if not opened or opened[-1][0] != "{":
        return None
    brace = opened[-1][1]
    kind = _RULES_OPENER.search(text, 0, brace)
    if kind is None:
        return None
    start = max(text.rfind("\n", 0, pos) + 1, brace + 1, text.rfind(";", 0, pos) + 1)
    segment = text[start:pos]
    stop = text.find("\n", pos)
    whole = text[start:stop if stop >= 0 else len(text)]
    opens = _unmatched_parens(whole)
    if opens and start + opens[0] <= pos:
        line, col = _line_col(text, start + opens[0])
        return ProcSyntaxError(f"{_LABEL_OPEN['(']} (found end of line)",
                               SourceSpan.point(path, line, col))
    if "->" in whole or not segment.strip():
        return None
    arrow = _WRONG_ARROW.search(segment)
    if arrow is not None:
        line, col = _line_col(text, start + arrow.start())
        return ProcSyntaxError(f"{_LABEL_ARROW} (found {arrow.group(0)!r})",
                               SourceSpan.point(path, line, col, len(arrow.group(0))),
                               hint="did you mean '->'?")
    lead = len(segment) - len(segment.lstrip())
    word = _FIRST_WORD.match(segment, lead)
    known = _keyword_texts(_entry_words() | _STATEMENT_WORDS | _rule_words("decl_kind"))
    if word is None or word.group(0) not in known:
        shown = segment.strip()
        line, col = _line_col(text, start + lead)
        parts = shown.split()
        return ProcSyntaxError(f"{_LABEL_ARROW} (found {_shorten(shown)})",
                               SourceSpan.point(path, line, col, len(shown)),
                               hint=f"did you mean '{parts[0]} -> {parts[1]}'?"
                               if len(parts) == 2 else None)
    wline, wcol = _line_col(text, start + lead)
    what = f"'{word.group(0)}' at line {wline}, column {wcol}"
    pairs, _ = brace_pairs(text)
    close = pairs.get(brace)
    if close is None or (_starts_line(text, close) and _indent(text, close) < _indent(text, brace)):
        return _never_closed(text, path, brace,
                             hint=f"{what} is not a production: close the {kind.group(1)} "
                                  f"block with '}}' before it")
    return ProcSyntaxError(f"{_LABEL_ARROW}; {what} is not a production",
                           SourceSpan.point(path, wline, wcol, len(word.group(0))),
                           hint=f"move '{word.group(0)}' out of the {kind.group(1)} {{ }} block")


def _unmatched_parens(line: str) -> list[int]:
    """Offsets of the '(' of ``line`` left without a ')'."""
    stack: list[int] = []
    for i, ch in enumerate(line):
        if ch == "(":
            stack.append(i)
        elif ch == ")" and stack:
            stack.pop()
    return stack


def _string_problem(text: str, path: str, pos: int) -> ProcSyntaxError | None:
    """A named error when the failure is at a '"' that starts an unterminated string."""
    if 0 <= pos < len(text) and text[pos] == '"' and _STRING.match(text, pos) is None:
        line, col = _line_col(text, pos)
        end = text.find("\n", pos)
        width = (len(text) if end < 0 else end) - pos
        return ProcSyntaxError(_LABEL_STRING, SourceSpan.point(path, line, col, width))
    return None


_PARAM_HEAD = re.compile(r"[ \t]*(param|let)[ \t]+[A-Za-z_][A-Za-z0-9_]*[ \t]*=")
_ANNOTATION_ORDER = ("a param takes at most one of each annotation, in this order: "
                     "in LO..HI, step S, \"description\"")


def _annotation_problem(err: UnexpectedInput, text: str, path: str) -> ProcSyntaxError | None:
    """`in`, `step` or a string where a param's (or a let's) value has ended: annotations
    out of order or twice, or on a let."""
    tok = getattr(err, "token", None)
    if tok is None or tok.type == "$END" or tok.start_pos is None:
        return None
    string = _STRING.match(text, tok.start_pos)
    word = string.group(0) if string else _token_text(err)
    if word not in ("in", "step") and string is None:
        return None
    head = _PARAM_HEAD.match(text, text.rfind("\n", 0, tok.start_pos) + 1)
    if head is None or head.end() > tok.start_pos or _open_brackets(text, tok.start_pos):
        return None
    line, col = _line_col(text, tok.start_pos)
    span = SourceSpan.point(path, line, col, len(word))
    if head.group(1) == "let":
        return ProcSyntaxError(f"a let takes no range, step or description (found "
                               f"{_shorten(word)})", span,
                               hint="annotations are for params, which -D can change: write "
                                    "'param' instead of 'let'")
    return ProcSyntaxError(f"{_ANNOTATION_ORDER} (found {_shorten(word)})", span)


def translate_error(err: UnexpectedInput, text: str, path: str) -> ProcSyntaxError:
    """Turn a lark error into a located ProcSyntaxError with a named message where one matches."""
    line = getattr(err, "line", 1) or 1
    col = getattr(err, "column", 1) or 1
    if isinstance(err, UnexpectedCharacters):
        bad = _string_problem(text, path, err.pos_in_stream)
        if bad is not None:
            return bad
        ch = text[err.pos_in_stream] if 0 <= err.pos_in_stream < len(text) else "?"
        return ProcSyntaxError(f"unexpected character {ch!r}", SourceSpan.point(path, line, col))
    tok = getattr(err, "token", None)
    if tok is not None and tok.type != "$END" and str(tok).startswith('"'):
        bad = _string_problem(text, path, tok.start_pos if tok.start_pos is not None else -1)
        if bad is not None:
            return bad
    start = tok.start_pos if tok is not None and tok.start_pos is not None else -1
    if tok is not None and tok.type != "$END" and text.startswith("/*", start):
        line, col = _line_col(text, start)
        return ProcSyntaxError(_LABEL_COMMENT, SourceSpan.point(path, line, col, 2))
    for named in (_production_problem, _bracket_problem, _statement_inside_block,
                  _annotation_problem):
        bad = named(err, text, path)
        if bad is not None:
            return bad
    if tok is not None and tok.type == "$END":
        lines = text.splitlines() or [""]
        line, col = len(lines), len(lines[-1]) + 1
    shown = _token_text(err)
    width = len(shown) if tok is not None and tok.type not in ("$END", "_NL") else 1
    span = SourceSpan(path, line, col, line, col + max(width, 1))
    label = _example_matcher()(err)
    found = _pretty_token(tok, shown) if tok is not None else "this"
    hint = _keyword_hint(err)
    if label == _LABEL_OPEN["{"] and start >= 0:
        braces = [w for ch, w in _open_brackets(text, start) if ch == "{"]
        if braces:
            return _unclosed_brace(text, path, start, braces[0], f"{found} at line {line}, "
                                                                 f"column {col}")
    if label:
        return ProcSyntaxError(f"{label} (found {found})", span, hint=hint)
    expected = _expected(err)
    return ProcSyntaxError(f"unexpected {found}" + (f"; {expected}" if expected else ""), span,
                           hint=hint)
