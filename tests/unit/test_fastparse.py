"""The fast reader (procc/dsl/fastparse.py) against lark's parser and transform.py: the same AST,
spans included, for every .proc file of the repository, for snippets at the corners of the
grammar (property words as names, `not`, separators, `+-`, comments, line ends) and for mutated
files; lark's result and messages for text the fast reader does not take."""

from __future__ import annotations

import gc
import random
import re
from pathlib import Path

import pytest

from procc.dsl import ast, fastparse, transform
from procc.dsl import parser as P
from procc.errors import ProcError

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted(p for p in ROOT.glob("**/*.proc") if ".venv" not in p.parts)


def _lark(text: str) -> object:
    """What lark makes of ``text``: the module, or the error (kind and message)."""
    try:
        return transform.to_ast(P.parse(text, "t.proc"), "t.proc", text)
    except ProcError as err:
        return (type(err).__name__, str(err))


def _fast(text: str) -> ast.Module:
    """The fast reader's module (raises fastparse.Fallback where it does not take the text)."""
    stmts, by_lark = fastparse.statements(text, "t.proc", transform._lark_statement("t.proc"))
    for i in by_lark:
        stmts[i] = transform._finish(stmts[i], "t.proc")
    return ast.Module("t.proc", tuple(stmts), text)


def _module(text: str) -> object:
    """What parse_module makes of ``text`` (the module, or the error's kind and message)."""
    try:
        return transform.parse_module(text, "t.proc")
    except ProcError as err:
        return (type(err).__name__, str(err))


def _grammar_strings() -> set[str]:
    """The quoted strings of grammar.lark (comments and the terminals' regexes left out)."""
    text = re.sub(r"//[^\n]*", "", P.grammar_text())
    text = re.sub(r"(?m)^([A-Z_][A-Z0-9_]*(?:\.\d+)?:).*/.*$", r"\1", text)
    return set(re.findall(r'"((?:[^"\\]|\\.)+)"', text))


def test_the_reader_knows_every_word_and_symbol_of_the_grammar() -> None:
    """A word or symbol added to the grammar needs its place in fastparse.py: without it the
    reader would take the word for a name (or refuse the symbol)."""
    strings = _grammar_strings()
    words = {s for s in strings if re.fullmatch(r"[A-Za-z_]\w*", s)}
    known = (fastparse.KEYS | fastparse.MODKEYS | fastparse.CSG_OPS | fastparse.DECL_KINDS
             | fastparse.SEPS | fastparse.BOOLS | fastparse.LSYS_KEYS | fastparse.STRUCTURE_WORDS)
    assert words == known
    word_symbols = {"~", "@"}                  # only in L-system words, which lark reads
    for symbol in strings - words - word_symbols:
        assert [t[1] for t in fastparse.lex(symbol)] == [symbol, ""], symbol


def test_the_repository_has_proc_files_to_compare() -> None:
    assert len(FILES) >= 40


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_proc_file_reads_as_lark_reads_it(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert _fast(text) == _lark(text)


SNIPPETS = [
    # property words, separators and statement words where only a name fits
    "let on = 1\n",
    "let angle = 3\nplace sphere(angle) at [angle, 0, 0]\n",
    "scene { size 800 x 600 }\n",
    "scene { size 800x600 }\n",
    "scene { size x 2 p 3 to 4, 5 }\n",
    "lsystem a { modules A place B matrix C }\n",
    "place union { a at [0, 0, 0] angle box(1) repeat i in 0..2 { sphere(i) } }\n",
    "place at\nplace union { at }\n",
    "scene { camera { } place }\n",
    "scene { camera angle 40 light { at [1, 2, 3] } }\n",
    "material angle { color [1, 0, 0] }\n",
    "scene { kind not 1 }\n",
    "let a = b + not\nlet c = [or, and.x]\n",
    "let a = f(x: 1, to: 2, 3,)\n",
    "let a = materials.glass\n",
    # operators, precedence and the spans of bracketed parts
    "let a = 1 +-2\nlet b = 1 * +-2\nlet c = [1 +(b)]\n",
    "scene { size +-1 }\n",
    "scene { +- 1 }\nscene { size 1 < 2 +- 3 ; +- 3 camera { } +- 4 }\n",
    "let a = -(1)\nlet b = - -1\nlet c = -2^2\nlet d = 2^-1^2\n",
    "let a = not a < b and c or d\nlet b = not not a\n",
    "let a = a ? b : c ? d : e\nlet b = (a ? b : c) ? d : e\n",
    "let a = (a + b) * c\nlet b = ((a)) - (b)\nlet c = +(b)\n",
    "let a = 1 ± 2 < 3 ± 4\nlet b = a - b - c * d / e % f\n",
    "let a = [1, 2,]\nlet b = []\nlet c = [[1, 2], [3, 4]]\n",
    'let a = rgb "#fff"\nlet b = "q\\"x\\\\y\\n"\nlet c = on\nlet d = false\n',
    "let a = 1e3 + .5 + 2.5e-2 + 1E+2\n",
    "repeat i in 0..3, j in 1 .. i where i != j and j > 0 { place sphere(1) at [i, j, 0] }\n",
    # statements and blocks
    'import "stdlib/materials"\nimport "m" { a, b, }\n;\n;\n',
    "ifs f(a, b = 2,) { maps { [1, 0, 0] [0, 1, 0] } define { r = 2; s = r * 2 } }\n",
    "scene { repeat i in 0..2 where i > 0 { light { at [i, 1, 0] } } ; }\n",
    "place sphere(1) at [0, 1, 0] rotate [0, 45, 0] scale 2 material m texture t\n",
    # layout: comments, CR LF, tabs, form feeds
    "// a comment\nlet a = 1 // trailing\n/* a block\n over lines */ let b = /* inline */ 2\n",
    "let a = 4 / /* c */ 2\nlet b = 4 /2\n",
    "let a = 1\r\nlet b =\t2\r\n\r\n\flet c = 3",
    "\n\n   place sphere(1)    at [1, 2, 3]   \n\n",
    "",
    "   \n// nothing\n",
    # L-system statements go to lark, the rest stays fast
    "let a = 1\nlsystem t {\n  axiom F&F\n  rules { F -> F^F[+F] }\n}\nplace t at [a, 0, 0]\n",
    "lsystem t { axiom F\n rules { F -> FF } }\nplace t\nlsystem u { axiom G }\nplace u\n",
    "repeat i in 0..1 { lsystem t { axiom F } }\nplace sphere(1)\n",
    'let s = "{"\nlsystem t { axiom F // }\n  rules { F -> F/F } /* } */ }\nplace t\n',
]


@pytest.mark.parametrize("text", SNIPPETS)
def test_snippets_read_as_lark_reads_them(text: str) -> None:
    assert _fast(text) == _lark(text)


@pytest.mark.parametrize("text", [
    "1", "-2^2", "1 + 2 * sin(3)", "[1, 2, 3] * 2", "fbm(perlin, 0.5, octaves: 3)", "1 +- 0.5",
    "x > 1 ? [1, 0, 0] : [0, 0, 1]", "angle + size", "not a and b.x", "+-1", 'rgb "#abc"',
])
def test_expressions_read_as_the_expression_parser_reads_them(text: str) -> None:
    """`procc eval` and -D: the fast reader first, lark's expression-only parser after."""
    tree = P.parse_expression_tree(text)
    assert tree is not None
    assert fastparse.expression(text, "<e>") == transform._ToAst("<e>").transform(tree)


@pytest.mark.parametrize("text", ["1 2", "a orb", "f(", "size 1", "1 < 2 < 3", ""])
def test_an_expression_it_does_not_take_is_none(text: str) -> None:
    assert fastparse.expression(text, "<e>") is None


def test_spans_of_a_bracketed_operand_cover_the_brackets() -> None:
    (stmt,) = _fast("let a = (b + 1) * 2\n").statements
    mul = stmt.value
    assert isinstance(mul, ast.BinOp) and mul.op == "*"
    assert (mul.span.column, mul.span.end_column) == (9, 20)          # from '(' to the 2
    assert (mul.left.span.column, mul.left.span.end_column) == (10, 15)   # b + 1 alone


@pytest.mark.parametrize("text", [
    "place sphere(1) at [0, 0\n",
    "let a = \n",
    "placesphere(1)\n",            # lark's lexer reads `place` and `sphere` here
    "let a = 1 < 2 < 3\n",
    "let a = f(on: 1)\n",
    "repeat i inside 0..2 { }\n",
    "scene { size 800 x }\n",
    "scene { size 1 +- 2 +- 3 }\n",       # a spread after a spread, not a value '+ -3'
    'let a = "unterminated\n',
    "let a = 1 /* unterminated\n",
    "let a = 2 ° 3\n",
    'lsystem t { axiom A"{"} place a }\n',   # a '"' in a word: not a string to brace_pairs
])
def test_text_it_does_not_take_gets_lark_result_and_messages(text: str) -> None:
    with pytest.raises(fastparse.Fallback):
        _fast(text)
    assert _module(text) == _lark(text)


def test_a_long_scene_is_read_fast_and_collection_is_restored() -> None:
    text = "".join(f"place sphere(1) at [{i}, 0, 0]\n" for i in range(3000))
    assert gc.isenabled()
    stmts, by_lark = fastparse.statements(text, "t.proc")
    assert len(stmts) == 3000 and by_lark == []
    assert gc.isenabled()
    last = stmts[-1]
    assert isinstance(last, ast.Place)
    assert (last.span.line, last.span.column, last.span.end_column) == (3000, 1, 32)
    gc.disable()
    try:
        fastparse.statements(text, "t.proc")
        assert not gc.isenabled()
    finally:
        gc.enable()


def _mutations(count: int, seed: int) -> list[str]:
    """Texts made from the repository's files by deleting, inserting and swapping tokens."""
    rng = random.Random(seed)
    words = sorted(fastparse.ENTRY_WORDS | fastparse.MODKEYS | fastparse.CSG_OPS
                   | fastparse.STMT_WORDS | fastparse.SEPS | fastparse.ATOM_WORDS
                   | {"in", "where", "not", "or", "and", "a"})
    puncts = list("()[]{},;=:?+-*/%^<>.") + ["==", "..", "+-", "->", "1", '"s"', "\n", "//c\n"]
    small = [p.read_text(encoding="utf-8") for p in FILES]
    small = [t for t in small if len(t) < 3000]
    out = []
    for _ in range(count):
        toks = re.findall(r'\s+|"[^"\n]*"|[A-Za-z_]\w*|\d+(?:\.\d+)?|\.\.|==|\+-|->|.',
                          rng.choice(small))
        for _ in range(rng.randint(1, 3)):
            i = rng.randrange(len(toks))
            r = rng.random()
            if r < 0.3:
                del toks[i]
            elif r < 0.6:
                toks.insert(i, rng.choice(words) + " ")
            elif r < 0.85:
                toks.insert(i, rng.choice(puncts))
            else:
                j = rng.randrange(len(toks))
                toks[i], toks[j] = toks[j], toks[i]
        out.append("".join(toks))
    return out


def test_mutated_files_read_as_lark_reads_them() -> None:
    taken = 0
    for text in _mutations(120, seed=7):
        try:
            fast: object = _fast(text)
        except fastparse.Fallback:
            continue
        except ProcError as err:               # an L-system word's own error, after reading
            fast = (type(err).__name__, str(err))
        taken += 1
        assert fast == _lark(text), text
    assert taken >= 20
