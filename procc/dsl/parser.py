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


def _cache_key() -> str:
    """The hash of everything the parser tables depend on."""
    key = "\0".join([grammar_text(), repr(sorted(_LARK_OPTIONS.items())), lark.__version__,
                     repr(sys.version_info[:2]), _RulesNewlines.__qualname__])
    return hashlib.sha256(key.encode()).hexdigest()


def _cache_file() -> str | None:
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
    return os.path.join(folder, f"grammar-{_cache_key()[:24]}.lark")


def _load_cached(path: str) -> Lark | None:
    """The parser saved at ``path`` if it is ours and for this exact grammar, else None."""
    try:
        with open(path, "rb") as f:
            if os.fstat(f.fileno()).st_uid != os.getuid():
                return None
            if f.readline().rstrip(b"\n") != _cache_key().encode():
                return None
            return Lark.load(f)
    except Exception:  # a missing, truncated or foreign file only means building afresh
        return None


def _save_cached(parser: Lark, path: str) -> None:
    """Write the parser to ``path`` atomically (a temporary file, then a rename); silent on
    failure."""
    tmp = f"{path}.{os.getpid()}.tmp"
    try:
        with open(tmp, "wb") as f:
            f.write(_cache_key().encode() + b"\n")
            parser.save(f)
        os.replace(tmp, path)
    except Exception:
        with contextlib.suppress(OSError):
            os.remove(tmp)


@functools.lru_cache(maxsize=1)
def get_parser() -> Lark:
    """The LALR parser with positions for the whole language and for L-system words, loaded
    from the per-user cache when it is there (building the tables takes about a second)."""
    path = _cache_file()
    parser = _load_cached(path) if path is not None else None
    if parser is None:
        parser = Lark(grammar_text(), postlex=_RulesNewlines(), **_LARK_OPTIONS)
        if path is not None:
            _save_cached(parser, path)
    return parser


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


def tokens(text: str, path: str) -> list[Token]:
    """The tokens the parser reads from ``text`` (the contextual lexer, guided by the parser)."""
    check_text(text, path)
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
        parse(text, path)   # raises the same error, translated, with its label
        raise
    return out


def check_text(text: str, path: str) -> None:
    """Reject inputs that are not text, too large, or nested too deeply, before parsing."""
    if len(text) > MAX_SOURCE_BYTES:
        raise LimitExceeded(f"file is {len(text)} characters, more than the limit of "
                            f"{MAX_SOURCE_BYTES}", SourceSpan(path, 1, 1, 1, 2))
    nul = text.find("\x00")
    if nul >= 0:
        line = text.count("\n", 0, nul) + 1
        col = nul - (text.rfind("\n", 0, nul) + 1) + 1
        raise ProcSyntaxError("this is not a text file (it contains a NUL byte)",
                              SourceSpan.point(path, line, col))
    if not text:
        return
    codes = np.frombuffer(text.encode("utf-32-le"), dtype=np.uint32)
    opens = np.isin(codes, (ord("("), ord("["), ord("{"))).astype(np.int32)
    closes = np.isin(codes, (ord(")"), ord("]"), ord("}"))).astype(np.int32)
    depth = np.cumsum(opens - closes)
    over = np.flatnonzero(depth > MAX_NESTING)
    if over.size:
        pos = int(over[0])
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise LimitExceeded(f"brackets nested more than {MAX_NESTING} deep",
                            SourceSpan.point(path, line, col),
                            hint="nothing in a scene needs this; check for a runaway generator")


def parse(text: str, path: str, start: str = "start") -> Tree:
    """Parse ``text`` (from ``path``) into a lark Tree, raising ProcSyntaxError on bad input."""
    check_text(text, path)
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
    "unclosed '{': a block is missing its closing '}'": [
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
    "expected a loop 'NAME in START..STOP' after 'repeat'": [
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
    "SPREAD": "'±'",
}
_STATEMENT_WORDS = {"PLACE", "PARAM", "LET", "IMPORT", "SCENE", "REPEAT"}
_DECL_WORDS = {"LSYSTEM", "MATERIAL", "IFS", "ESCAPE", "TERRAIN", "PLANET", "CLOUD", "ROCK",
               "PARTICLES", "CLOTH", "ECOSYSTEM", "SURFACE"}
_LABEL_OPEN = {
    "(": "unclosed '(': a parenthesis is missing its closing ')'",
    "[": "unclosed '[': a vector is missing its closing ']'",
    "{": "unclosed '{': a block is missing its closing '}'",
}
_LABEL_UNMATCHED = "unmatched closing bracket: nothing is open here for it to close"
_LABEL_STRING = "unterminated string: a '\"' is missing its closing quote"
_LABEL_COMMENT = "unterminated comment: a '/*' is missing its closing '*/'"
_SCANNED = {"unclosed '[': a vector is missing its closing ']'", _LABEL_UNMATCHED, _LABEL_STRING,
            _LABEL_COMMENT}
_FIRST_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d+)?|\S")
_CLOSE = {")": "(", "]": "[", "}": "{"}
_STRING = re.compile(r'"(\\.|[^"\\\n])*"')


@functools.lru_cache(maxsize=1)
def _terminal_texts() -> dict[str, str]:
    """Terminal name -> how to show it (``'{'``, ``'->'``, ``'place'``)."""
    out = {t.name: repr(t.pattern.value) for t in get_parser().terminals
           if t.pattern.type == "str"}
    out.update(_PRETTY)
    return out


def _token_text(err: UnexpectedInput) -> str:
    """The text of the failing token; a word chunk where no word was expected is cut to its
    first word (the contextual lexer falls back to chunks for text it cannot place)."""
    tok = getattr(err, "token", None)
    text = str(tok) if tok is not None else ""
    if tok is not None and tok.type in ("CHUNK", "PRED_CHUNK") and not (
            {"CHUNK", "PRED_CHUNK"} & set(getattr(err, "expected", ()))):
        m = _FIRST_WORD.search(text)
        text = m.group(0) if m else text
    return text.split("\n")[0]


def _pretty_token(tok: Token, text: str | None = None) -> str:
    if tok.type == "$END":
        return "end of file"
    if tok.type == "_NL":
        return "end of line"
    text = str(tok) if text is None else text
    return repr(text if len(text) <= 30 else text[:27] + "...")


def _expected(err: UnexpectedInput) -> str:
    expected = set(getattr(err, "expected", ()))
    texts = _terminal_texts()
    head: list[str] = []
    if _STATEMENT_WORDS <= expected:
        expected -= _STATEMENT_WORDS | _DECL_WORDS
        head = ["a new statement (place, scene, param, let, import, repeat or a declaration)"]
    names = sorted({texts[t] for t in expected if t in texts})
    if len(names) > 8:
        names = names[:8] + ["…"]
    names = head + names
    return "expected " + ", ".join(names) if names else ""


def _keyword_hint(err: UnexpectedInput) -> str | None:
    """'did you mean' for a misspelled keyword, among the keywords the parser expected here."""
    tok = getattr(err, "token", None)
    word = _token_text(err) if tok is not None else ""
    if not _NAME.match(word):
        return None
    texts = _terminal_texts()
    words = [texts[t][1:-1] for t in getattr(err, "expected", ()) if t in texts
             and _NAME.match(texts[t][1:-1])]
    close = difflib.get_close_matches(word, words, n=1, cutoff=0.7)
    return f"did you mean '{close[0]}'?" if close and close[0] != word else None


def _open_brackets(text: str, end: int) -> list[tuple[str, int]]:
    """The brackets still open at offset ``end`` (skipping strings and comments), innermost last.

    A closer with nothing open is returned as the only entry; a closer that does not match the
    innermost opener stops the scan there (that opener is the unclosed one)."""
    stack: list[tuple[str, int]] = []
    i = 0
    while i < end:
        ch = text[i]
        if ch == '"':
            m = _STRING.match(text, i)
            if m is None:
                return stack
            i = m.end()
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = end if j < 0 else j + 2
            continue
        if text.startswith("//", i) and (i == 0 or text[i - 1].isspace()):
            j = text.find("\n", i)
            i = end if j < 0 else j
            continue
        if ch in "([{":
            stack.append((ch, i))
        elif ch in _CLOSE:
            if not stack:
                return [(ch, i)]
            if stack[-1][0] != _CLOSE[ch]:
                return stack
            stack.pop()
        i += 1
    return stack


def _line_col(text: str, pos: int) -> tuple[int, int]:
    return text.count("\n", 0, pos) + 1, pos - (text.rfind("\n", 0, pos) + 1) + 1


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
        return ProcSyntaxError(f"{_LABEL_OPEN[ch]} (found end of file)",
                               SourceSpan.point(path, line, col))
    if _CLOSE[first] != ch:
        eline, ecol = _line_col(text, pos)
        return ProcSyntaxError(f"{_LABEL_OPEN[ch]} (found {first!r}; the {ch!r} opened at line "
                               f"{line}, column {col})", SourceSpan.point(path, eline, ecol))
    return None


_CLOSER_TERMINALS = {"(": "RPAR", "[": "RSQB", "{": "RBRACE"}


def _unclosed_before_statement(err: UnexpectedInput, tok: Token, text: str, path: str
                               ) -> ProcSyntaxError | None:
    """A statement keyword where the innermost open bracket could still be closed: that
    bracket was left open (`at [0, 1, 0` and then `place …` on the next line)."""
    if tok.type not in _STATEMENT_WORDS | _DECL_WORDS or tok.start_pos is None:
        return None
    opened = _open_brackets(text, tok.start_pos)
    if not opened or opened[-1][0] in _CLOSE:
        return None
    ch, where = opened[-1]
    if _CLOSER_TERMINALS[ch] not in getattr(err, "expected", ()):
        return None
    line, col = _line_col(text, where)
    tline, tcol = _line_col(text, tok.start_pos)
    return ProcSyntaxError(f"{_LABEL_OPEN[ch]} (found {str(tok)!r} at line {tline}, column "
                           f"{tcol})", SourceSpan.point(path, line, col))


def _string_problem(text: str, path: str, pos: int) -> ProcSyntaxError | None:
    """A named error when the failure is at a '"' that starts an unterminated string."""
    if 0 <= pos < len(text) and text[pos] == '"' and _STRING.match(text, pos) is None:
        line, col = _line_col(text, pos)
        end = text.find("\n", pos)
        width = (len(text) if end < 0 else end) - pos
        return ProcSyntaxError(_LABEL_STRING, SourceSpan.point(path, line, col, width))
    return None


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
    bad = _bracket_problem(err, text, path)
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
    if label:
        return ProcSyntaxError(f"{label} (found {found})", span, hint=hint)
    expected = _expected(err)
    return ProcSyntaxError(f"unexpected {found}" + (f"; {expected}" if expected else ""), span,
                           hint=hint)
