"""Messages at the common mistakes, through `procc check`: the exact message, its line:col, the
column of the caret and the hint."""

from __future__ import annotations

import re

import pytest

from conftest import ProcFile, run_procc
from procc.dsl.transform import parse_module
from procc.errors import LimitExceeded


def _check(proc_file: ProcFile, text: str) -> tuple[str, int, int, int, str | None]:
    """Run `procc check` on ``text``; return (first line of the error after 'file:', the caret's
    column, its width, the hint or None)."""
    path = proc_file(text)
    done = run_procc("check", path.name, cwd=path.parent)
    err = done.stderr
    assert done.returncode == 1, err
    assert "Traceback" not in err and err.count(": error: ") == 1, err
    lines = err.splitlines()
    assert lines[0].startswith("scene.proc:"), err
    head = lines[0][len("scene.proc:"):]
    caret = next(ln for ln in lines[1:] if set(ln.split("|", 1)[-1].strip()) == {"^"})
    marks = caret.split("|", 1)[1]
    column = len(marks) - len(marks.lstrip(" "))        # one space after '|', then the text
    width = marks.count("^")
    hints = [ln.strip()[len("hint: "):] for ln in lines if ln.strip().startswith("hint: ")]
    return head, column, width, hints[0] if hints else None


def _at(head: str) -> tuple[int, int]:
    line, col, _ = head.split(":", 2)
    return int(line), int(col)


# ---- a property-name typo in a value position --------------------------------------------------

@pytest.mark.parametrize("text, head, hint", [
    ("scene { camera { at [0,2,-5] look_at [0, 2, 0] angel 40 } }\n",
     "1:48: error: unknown property 'angel' in camera", "did you mean 'angle'?"),
    ("lsystem t {\n  axiom F\n  angle 25 iteratons 4\n  rules { F -> FF }\n}\nplace t\n",
     "3:12: error: unknown property 'iteratons' in lsystem", "did you mean 'iterations'?"),
    ("terrain t {\n  size 10 resolutoin 64\n}\nplace t\n",
     "2:11: error: unknown property 'resolutoin' in terrain", "did you mean 'resolution'?"),
    ("particles p {\n  emitter point { count 10 }\n  duration 3 dragg 0.1\n}\nplace p\n",
     "3:14: error: unknown property 'dragg' in particles", "did you mean 'drag'?"),
    ("cloth c {\n  grid 10 x 6 spacng 0.1\n}\nplace c\n",
     "2:15: error: unknown property 'spacng' in cloth", "did you mean 'spacing'?"),
    ("scene { size 800 x 600 antialis on }\n",
     "1:24: error: unknown property 'antialis' in scene", "did you mean 'antialias'?"),
    # a name in scope that looks alike is offered too, since a value follows the word
    ("let angl = 2\nscene { camera { at [0,2,-5] look_at [0, 2, 0] angel 40 } }\n",
     "2:48: error: unknown property 'angel' in camera",
     "did you mean 'angle', or the name 'angl'?"),
])
def test_property_typo_after_a_value(proc_file: ProcFile, text: str, head: str,
                                     hint: str) -> None:
    got, column, width, got_hint = _check(proc_file, text)
    assert got == head
    word = re.search(r"'(\w+)'", head).group(1)
    assert (column, width) == (_at(head)[1], len(word))
    assert got_hint == hint


def test_a_name_typo_without_a_value_after_it_stays_a_name(proc_file: ProcFile) -> None:
    got, column, width, hint = _check(
        proc_file, "let angl = 2\nscene { camera { at [0,2,-5] look_at [0, 2, 0] angel } }\n")
    assert got == "2:48: error: unknown name 'angel'"
    assert (column, width, hint) == (48, 5, "did you mean 'angl'?")


# ---- productions without '->' -------------------------------------------------------------------

@pytest.mark.parametrize("text, head, width, hint", [
    ("lsystem t {\n  axiom F\n  rules { F => FF }\n}\n",
     "3:13: error: a production needs '->' between predecessor and successor (found '=>')", 2,
     "did you mean '->'?"),
    ("lsystem t {\n  axiom F\n  rules {\n    F => FF\n  }\n}\n",
     "4:7: error: a production needs '->' between predecessor and successor (found '=>')", 2,
     "did you mean '->'?"),
    ("lsystem t { rules {\n  X = F\n} }\n",
     "2:5: error: a production needs '->' between predecessor and successor (found '=')", 1,
     "did you mean '->'?"),
    ("lsystem t { rules {\n  F \u2192 FF\n} }\n",
     "2:5: error: a production needs '->' between predecessor and successor (found '\u2192')",
     1, "did you mean '->'?"),
    ("lsystem t { rules {\n  X F\n} }\n",
     "2:3: error: a production needs '->' between predecessor and successor (found 'X F')", 3,
     "did you mean 'X -> F'?"),
    ("lsystem t {\n  rules {\n    F -> FF\n    angle 20\n  }\n}\n",
     "4:5: error: a production needs '->' between predecessor and successor; 'angle' at line 4, "
     "column 5 is not a production", 5, "move 'angle' out of the rules { } block"),
    ("lsystem t {\n  axiom F\n  rules {\n    F(x -> F\n  }\n}\n",
     "4:6: error: unclosed '(': a parenthesis is missing its closing ')' (found end of line)", 1,
     None),
])
def test_production_mistakes(proc_file: ProcFile, text: str, head: str, width: int,
                             hint: str | None) -> None:
    got, column, got_width, got_hint = _check(proc_file, text)
    assert got == head
    assert (column, got_width) == (_at(head)[1], width)
    assert got_hint == hint


# ---- an inner '{' left open ---------------------------------------------------------------------

UNCLOSED_RULES = """\
lsystem t {
  axiom F
  rules {
    F -> FF
  angle 25
}
material m { color [1, 0, 0] }
scene { camera { at [0, 0, -5] }
"""

UNCLOSED_RULES_AT_END = """\
lsystem t {
  axiom F
  rules {
    F -> FF
}
material m { color [1, 0, 0] }
place t
"""

UNCLOSED_CAMERA = """\
scene {
  camera { at [0, 0, -5]
  light { at [1, 1, 1] }
}
place sphere(1)
"""

UNCLOSED_CAMERA_THEN_STATEMENT = """\
scene {
  camera { at [0, 0, -5]
}
param n = 3
place sphere(n)
"""

UNCLOSED_LSYSTEM = """\
lsystem t {
  axiom F
  rules {
    F -> FF
  }
  angle 25
material m { color [1, 0, 0] }
place sphere(1)
"""


@pytest.mark.parametrize("text, head, hint", [
    (UNCLOSED_RULES,
     "3:9: error: unclosed '{': the '{' opened at line 3, column 9 is never closed",
     "'angle' at line 5, column 3 is not a production: close the rules block with '}' before "
     "it"),
    (UNCLOSED_RULES_AT_END,
     "3:9: error: unclosed '{': the '{' opened at line 3, column 9 is never closed",
     "going by indentation, the '}' at line 5, column 1 closes an outer block; add this "
     "block's '}' before it"),
    (UNCLOSED_CAMERA,
     "2:10: error: unclosed '{': the '{' opened at line 2, column 10 is never closed",
     "going by indentation, the '}' at line 4, column 1 closes an outer block; add this "
     "block's '}' before it"),
    (UNCLOSED_CAMERA_THEN_STATEMENT,
     "2:10: error: unclosed '{': the '{' opened at line 2, column 10 is never closed (found "
     "'param' at line 4, column 1 inside it)",
     "going by indentation, the '}' at line 3, column 1 closes an outer block; add this "
     "block's '}' before it"),
    (UNCLOSED_LSYSTEM,
     "1:11: error: unclosed '{': the '{' opened at line 1, column 11 is never closed",
     "line 7 is not indented inside this block; its '}' seems to belong before that line"),
    ("scene { camera { at [0, 0, 0] }\n",
     "1:7: error: unclosed '{': the '{' opened at line 1, column 7 is never closed", None),
])
def test_unclosed_inner_brace_names_the_open_brace(proc_file: ProcFile, text: str, head: str,
                                                   hint: str | None) -> None:
    got, column, width, got_hint = _check(proc_file, text)
    assert got == head
    line, col = _at(head)
    assert text.splitlines()[line - 1][col - 1] == "{"
    assert (column, width) == (col, 1)
    assert got_hint == hint


# ---- expected-token lists in words ---------------------------------------------------------------

@pytest.mark.parametrize("text, head, column, width", [
    ("scene { camera { at [0,0,0] = 3 } }\n",
     "1:29: error: unexpected '='; expected a property name, a value, an operator, ',', '{' or "
     "'}'", 29, 1),
    ("let a = 3 3\n",
     "1:11: error: unexpected '3'; expected a statement (place, scene, let, param, import, "
     "repeat or a declaration such as lsystem or material) or end of file", 11, 1),
    ("place sphere(1) at\n", "1:19: error: unexpected end of file; expected a value", 19, 1),
    ("param = 3\n", "1:7: error: unexpected '='; expected a name", 7, 1),
    ("import \"x\" {a b}\n", "1:15: error: unexpected 'b'; expected ',' or '}'", 15, 1),
    ("lsystem t { define { x 3 } }\n", "1:24: error: unexpected '3'; expected '='", 24, 1),
    ("place sphere(1) , 3\n",
     "1:17: error: unexpected ','; expected a modifier (align, at, count, density, height, "
     "material, matrix, on, rotate, scale, slope, spacing, texture, translate, variants), a "
     "statement (place, scene, let, param, import, repeat or a "
     "declaration such as lsystem or material) or end of file", 17, 1),
    ("lsystem t {\n  axiom F,F\n}\n",
     "2:10: error: in this L-system word: unexpected ','; expected a module or symbol (like F, "
     "+, [ or ]), '(' or end of the word", 10, 1),
    ("lsystem t {\n  axiom F\n  rules {\n    F -> F~\n  }\n}\n",
     "4:12: error: in this L-system word: unexpected end of the word; expected a name", 12, 1),
])
def test_expected_lists_are_in_words(proc_file: ProcFile, text: str, head: str, column: int,
                                     width: int) -> None:
    got, got_column, got_width, _ = _check(proc_file, text)
    assert got == head
    assert (got_column, got_width) == (column, width)


def test_a_misspelled_declaration_is_a_hint_not_a_list_entry(proc_file: ProcFile) -> None:
    got, column, width, hint = _check(proc_file, "lightning l { }\nlightnin x { }\n")
    assert "'lightning'" not in got
    assert got == ("2:1: error: unexpected 'lightnin'; expected a statement (place, scene, let, "
                   "param, import, repeat or a declaration such as lsystem or material) or end "
                   "of file")
    assert (column, width, hint) == (1, 8, "did you mean 'lightning'?")


def test_a_property_at_the_top_level(proc_file: ProcFile) -> None:
    got, column, width, hint = _check(proc_file, "light { at [1, 1, 1] }\n")
    assert got.startswith("1:1: error: unknown keyword at the top level")
    assert (column, width) == (1, 5)
    assert hint == ("'light' is a property, not a statement: it goes inside a block such as "
                    "scene { … } or a declaration's { … }")


_LEAK = re.compile(r"\b[A-Z][A-Z0-9]*_[A-Z0-9_]*\b|\b(?:NAME|NUMBER|STRING|CHUNK|LBRACE|RBRACE|"
                   r"LSQB|RSQB|LPAR|RPAR|COMMA|MODRUN|TSYM)\b|__ANON|_NL|\$END")


@pytest.mark.parametrize("text", [
    "place\n", "let a = (1 +\n", "repeat i 0..3 { }\n", "scene { camera { at } = }\n",
    "lsystem t { rules { F -> F : } }\n", "lsystem t { ignore F }\n", "place union { , }\n",
    "material m { color [1, 0, 0] ) }\n", "lsystem t { axiom F(1,)x }\n",
    "let v = [1, 2,, 3]\n", "scene { size 100 x }\n", "repeat i in 0..3 where { }\n",
])
def test_no_grammar_names_in_messages(proc_file: ProcFile, text: str) -> None:
    path = proc_file(text)
    done = run_procc("check", path.name, cwd=path.parent)
    first = done.stderr.splitlines()[0]
    assert done.returncode == 1 and ": error: " in first, done.stderr
    assert _LEAK.search(done.stderr) is None, done.stderr
    assert "'lightning'" not in done.stderr


# ---- the limits are parameters -------------------------------------------------------------------

def test_nesting_and_size_limits_are_parameters() -> None:
    text = "let a = [[[1]]]\n"
    assert len(parse_module(text, "t.proc").statements) == 1
    with pytest.raises(LimitExceeded) as info:
        parse_module(text, "t.proc", max_nesting=2)
    assert info.value.message == "brackets nested more than 2 deep"
    assert (info.value.span.line, info.value.span.column) == (1, 11)
    parse_module(text, "t.proc", max_nesting=3)
    with pytest.raises(LimitExceeded) as info:
        parse_module(text, "t.proc", max_source=10)
    assert info.value.message == "file is 16 characters, more than the limit of 10"


def test_brackets_in_comments_and_strings_do_not_count_toward_nesting(
        proc_file: ProcFile) -> None:
    path = proc_file("// ( [ {\n" * 300 + 'let s = "((((((((((((((("\nplace sphere(1)\n')
    done = run_procc("check", path.name, cwd=path.parent)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    with pytest.raises(LimitExceeded):
        parse_module("// (\n" * 3 + "let a = [[[[1]]]]\n", "t.proc", max_nesting=3)
