"""Param annotations (`param n = 4 in 1..8 step 1 "iterations"`): `procc params` as a table and
as JSON, -D checked against ranges and steps, errors with their carets, and both readers (the
fast one and lark) giving the same AST."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import procc.api
from procc import cli
from procc.dsl import ast, fastparse, transform
from procc.dsl import parser as P
from procc.errors import ProcError, ProcErrors
from conftest import ProcFile, run_procc

Cap = pytest.CaptureFixture[str]
ROOT = Path(__file__).resolve().parents[1]

SCENE = """\
param height = 2 in 0.5..5 "tree height"
param n = 4 in 1..8 step 1 "iterations"
param leaf = "#ff0000" "leaf colour"
param tint = [0.2, 0.5, 1] in 0..1
let k = n * 2
param plain = 3
scene { camera { at [0, 2, -8] look_at [0, 1, 0] } size 40 x 30 }
place sphere(height) at [k, 0, 0]
"""


def main(capsys: Cap, *argv: str) -> tuple[int, str, str]:
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


# ---- procc params ---------------------------------------------------------------------------


def test_params_prints_an_aligned_table(proc_file: ProcFile, capsys: Cap) -> None:
    status, out, err = main(capsys, "params", str(proc_file(SCENE)))
    assert (status, err) == (0, "")
    assert out == (
        'name    value          range   step  description\n'
        'height  2              0.5..5  -     tree height\n'
        'n       4              1..8    1     iterations\n'
        'leaf    "#ff0000"      -       -     leaf colour\n'
        'tint    [0.2, 0.5, 1]  0..1    -     -\n'
        'plain   3              -       -     -\n')


def test_params_json_is_a_list_of_objects(proc_file: ProcFile, capsys: Cap) -> None:
    status, out, _ = main(capsys, "params", str(proc_file(SCENE)), "--json")
    assert status == 0
    assert json.loads(out) == [
        {"name": "height", "value": 2, "range": [0.5, 5], "step": None,
         "description": "tree height"},
        {"name": "n", "value": 4, "range": [1, 8], "step": 1, "description": "iterations"},
        {"name": "leaf", "value": "#ff0000", "range": None, "step": None,
         "description": "leaf colour"},
        {"name": "tint", "value": [0.2, 0.5, 1], "range": [0, 1], "step": None,
         "description": None},
        {"name": "plain", "value": 3, "range": None, "step": None, "description": None},
    ]
    assert '"value": 2,' in out and '"value": 2.0' not in out      # whole numbers as integers


def test_params_shows_the_define_values(proc_file: ProcFile, capsys: Cap) -> None:
    status, out, _ = main(capsys, "params", str(proc_file(SCENE)), "--json", "-D", "height=4.5",
                          "-D", "n=8", "-D", "tint=[1, 1, 0]", "-D", 'leaf="#00ff00"')
    assert status == 0
    assert {r["name"]: r["value"] for r in json.loads(out)} == {
        "height": 4.5, "n": 8, "leaf": "#00ff00", "tint": [1, 1, 0], "plain": 3}


def test_the_api_lists_the_same(proc_file: ProcFile) -> None:
    rows = procc.api.params(str(proc_file(SCENE)), defines={"n": 7.0})
    assert [r["name"] for r in rows] == ["height", "n", "leaf", "tint", "plain"]
    assert rows[1] == {"name": "n", "value": 7, "range": [1, 8], "step": 1,
                       "description": "iterations"}


def test_a_file_without_params(proc_file: ProcFile, capsys: Cap) -> None:
    src = proc_file("let a = 1\nplace sphere(a)\n")
    assert main(capsys, "params", str(src)) == (0, f"{src} declares no params\n", "")
    assert main(capsys, "params", str(src), "--json") == (0, "[]\n", "")


def test_tree_example_and_its_documentation(capsys: Cap) -> None:
    """docs/language.md shows what `procc params examples/tree.proc` really prints."""
    status, table, _ = main(capsys, "params", str(ROOT / "examples" / "tree.proc"))
    assert status == 0
    assert table == ("name         value  range   step  description\n"
                     "grass_tufts  140    0..400  10    grass tufts around the tree\n")
    status, js, _ = main(capsys, "params", str(ROOT / "examples" / "tree.proc"), "--json",
                         "-D", "grass_tufts=60")
    assert status == 0
    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    assert f"$ procc params examples/tree.proc\n{table}" in doc
    assert f"$ procc params examples/tree.proc --json -D grass_tufts=60\n{js}" in doc


def test_the_documented_annotations_read_as_documented(proc_file: ProcFile) -> None:
    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    section = doc[doc.index("### Params"):]
    start = section.index("```proc\n") + 8
    block = section[start:section.index("\n```", start)]
    rows = procc.api.params(str(proc_file(block + "\n")))
    assert [(r["name"], r["value"], r["range"], r["step"], r["description"]) for r in rows] == [
        ("height", 2, [0.5, 5], None, "tree height"),
        ("n", 4, [1, 8], 1, "iterations"),
        ("angle", 45, [0, 180], 15, None),
        ("tint", [0.3, 0.6, 0.2], [0, 1], None, None),
        ("leaf", "#ff0000", None, None, "leaf colour"),
    ]


# ---- -D against the annotations -------------------------------------------------------------


def test_define_in_range_changes_the_output(proc_file: ProcFile, tmp_path: Path,
                                            capsys: Cap) -> None:
    src = proc_file(SCENE)
    a, b = tmp_path / "a.pov", tmp_path / "b.pov"
    assert main(capsys, str(src), "-o", str(a), "-q")[0] == 0
    assert main(capsys, str(src), "-o", str(b), "-q", "-D", "height=4.5", "-D", "n=3")[0] == 0
    pa, pb = a.read_text(), b.read_text()
    assert re.search(r"sphere \{ <0,0,0>, 2 .*translate <8,0,0> \}", pa), pa[-300:]
    assert re.search(r"sphere \{ <0,0,0>, 4\.5 .*translate <6,0,0> \}", pb), pb[-300:]


def test_define_outside_the_range_is_an_error_at_the_range(proc_file: ProcFile) -> None:
    src = proc_file(SCENE)
    r = run_procc(str(src), "-o", str(src.parent / "x.pov"), "-D", "height=9")
    assert r.returncode == 1 and r.stdout == ""
    assert r.stderr == (
        f"{src}:1:18: error: -D height=9 is outside the range of param 'height', 0.5..5\n"
        "     1 | param height = 2 in 0.5..5 \"tree height\"\n"
        "       |                  ^^^^^^^^^\n"
        "  hint: give a value from 0.5 to 5\n")
    assert not (src.parent / "x.pov").exists()


def test_define_off_the_step_grid_is_an_error_at_the_step(proc_file: ProcFile,
                                                          capsys: Cap) -> None:
    status, _, err = main(capsys, "params", str(proc_file(SCENE)), "-D", "n=2.5")
    assert status == 1
    assert err.splitlines() == [
        f"{proc_file(SCENE)}:2:26: error: -D n=2.5 is not on the step grid of param 'n' "
        "(1..8 step 1)",
        "     2 | param n = 4 in 1..8 step 1 \"iterations\"",
        "       |                          ^",
        "  hint: the nearest values are 2 and 3"]


@pytest.mark.parametrize("define, message", [
    ("n=9", "-D n=9 is outside the range of param 'n', 1..8"),
    ("n=0.5", "-D n=0.5 is outside the range of param 'n', 1..8"),
    ("tint=[1, 2, 0]", "-D tint=[1, 2, 0] is outside the range of param 'tint', 0..1"),
    ('height="tall"', "-D height=\"tall\": a range is for numbers and vectors, and this is the "
                      "string 'tall'"),
    ("plain=1e6", None),                             # no range: anything goes
])
def test_defines_are_checked(proc_file: ProcFile, capsys: Cap, define: str,
                             message: str | None) -> None:
    status, out, err = main(capsys, "check", str(proc_file(SCENE)), "-D", define)
    if message is None:
        assert (status, err) == (0, "")
        return
    assert status == 1 and f"error: {message}\n" in err


def test_step_grid_tolerates_rounding(proc_file: ProcFile, capsys: Cap) -> None:
    src = proc_file("param x = 0.3 in 0..1 step 0.1\nparam y = 0.7 in 0.1..0.9 step 0.2\n")
    status, out, _ = main(capsys, "params", str(src), "--json", "-D", "x=0.1*7")
    assert status == 0
    assert [r["value"] for r in json.loads(out)] == [0.7000000000000001, 0.7]


# ---- errors in the file -----------------------------------------------------------------------


BAD = """\
param a = 9 in 0.5..5
param b = 2.5 in 1..8 step 1
param c = 1 in 5..1
param d = 1 in 0..4 step 0
param e = 1 step 2
param f = 1 in 0..a
param g = [0, 3] in 0..2
param h = on in 0..1
"""


def test_every_bad_annotation_is_reported_at_its_place(proc_file: ProcFile, capsys: Cap) -> None:
    src = proc_file(BAD)
    status, _, err = main(capsys, "check", str(src))
    assert status == 1
    found = [line.split(": error: ") for line in err.splitlines() if ": error: " in line]
    assert [(where[len(str(src)) + 1:], msg) for where, msg in found] == [
        ("1:11", "param 'a' is 9, outside its range 0.5..5"),
        ("2:11", "param 'b' is 2.5, not on its step grid 1..8 step 1"),
        ("3:13", "param 'c': the range 5..1 is empty (its low end is above its high end)"),
        ("4:26", "param 'd': the step must be positive, got 0"),
        ("5:18", "param 'e': a step needs a range (the values are LO, LO + step, … up to HI)"),
        ("6:19", "param 'f': its range is a constant and cannot use 'a'"),
        ("7:11", "param 'g' is [0, 3], outside its range 0..2"),
        ("8:11", "param 'h' is true: a range is for numbers and vectors, and this is a boolean"),
    ]
    assert "     1 | param a = 9 in 0.5..5\n       |           ^\n" in err
    assert "     3 | param c = 1 in 5..1\n       |             ^^^^^^^\n" \
           "  hint: write it low to high: in 1..5\n" in err
    assert "  hint: the nearest values are 2 and 3\n" in err
    # procc params reports the same problems, all at once
    status, out, err2 = main(capsys, "params", str(src))
    assert status == 1 and out == ""
    assert [line for line in err2.splitlines() if ": error: " in line] == \
           [line for line in err.splitlines() if ": error: " in line]


def test_a_bad_default_stops_a_build(proc_file: ProcFile) -> None:
    with pytest.raises(ProcError) as info:
        procc.api.build(str(proc_file("param r = 0 in 0.1..1\nplace sphere(r)\n")))
    err = info.value.errors[0] if isinstance(info.value, ProcErrors) else info.value
    assert err.message == "param 'r' is 0, outside its range 0.1..1"
    assert (err.span.line, err.span.column, err.span.end_column) == (1, 11, 12)


@pytest.mark.parametrize("text, message", [
    ('param a = 1 "x" in 0..2\n',
     '1:17: a param takes at most one of each annotation, in this order: in LO..HI, step S, '
     '"description" (found \'in\')'),
    ("param a = 1 step 1 in 0..2\n",
     '1:20: a param takes at most one of each annotation, in this order: in LO..HI, step S, '
     '"description" (found \'in\')'),
    ('param a = 1 "a" "b"\n',
     '1:17: a param takes at most one of each annotation, in this order: in LO..HI, step S, '
     '"description" (found \'"b"\')'),
    ("let a = 1 in 0..2\n", "1:11: a let takes no range, step or description (found 'in')"),
    ("param a = 1 in 0 2\n", "1:18: unexpected '2'; expected '..'"),
])
def test_misplaced_annotations_are_syntax_errors(text: str, message: str) -> None:
    with pytest.raises(ProcError) as info:
        transform.parse_module(text, "t.proc")
    assert str(info.value).split("\n")[0] == f"t.proc:{message}"


# ---- the two readers --------------------------------------------------------------------------


ANNOTATED = [
    SCENE,
    BAD,
    'param a = 1 in -2..-0.5 "neg"\nparam b = (2) in (0)..(5) step (1)\n',
    'param step = 3 in 0..2 * pi step pi / 4\nparam in_ = 1 in 0..1\n',
    'param v = [1, 0, 0] in 0..1 "a \\"quoted\\" word"\n',
    "param m = 2\n  in 1\n  ..\n  3 step\n 1\n  \"over lines\"\nplace sphere(m)\n",
    "repeat i in 0..2 { param q = i in 0..2 \"loop\" }\n",
]


@pytest.mark.parametrize("text", ANNOTATED)
def test_both_readers_give_the_same_ast(text: str) -> None:
    stmts, by_lark = fastparse.statements(text, "t.proc", transform._lark_statement("t.proc"))
    assert by_lark == []                      # read by the fast reader, not handed to lark
    fast = ast.Module("t.proc", tuple(stmts), text)
    slow = transform.to_ast(P.parse(text, "t.proc"), "t.proc", text)
    assert fast == slow


def test_the_ast_holds_the_annotations() -> None:
    mod = transform.parse_module('param n = 4 in 1..8 step 0.5 "it\\"s"\nlet k = 1\n', "t.proc")
    p, k = mod.statements
    assert isinstance(p, ast.Param) and isinstance(p.range, ast.ParamRange)
    assert (p.range.lo.value, p.range.hi.value, p.step.value, p.description) == \
           (1.0, 8.0, 0.5, 'it"s')
    assert (p.range.span.column, p.range.span.end_column) == (13, 20)        # `in 1..8`
    assert (p.span.column, p.span.end_column) == (1, 37)
    assert isinstance(k, ast.Param) and (k.range, k.step, k.description) == (None, None, None)
