"""The editors' syntax files: up to date with the grammar (editors/make_syntax.py), and the
TextMate grammar tokenizing every example and stdlib module as VS Code does (vscode-textmate
and vscode-oniguruma in editors/vscode/test-tokenize), every character scoped and none invalid;
the vim syntax file loads in vim and colours what it should."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
EDITORS = ROOT / "editors"
TOKENIZE = EDITORS / "vscode" / "test-tokenize"
GRAMMAR = EDITORS / "vscode" / "syntaxes" / "proc.tmLanguage.json"
FILES = sorted(ROOT.glob("examples/*.proc")) + sorted(ROOT.glob("procc/stdlib/*.proc"))

SAMPLE = '''import "plants" { tree }
param n = 5   // the count
lsystem weed(age = 4) {
  axiom F(1)X
  ignore: + -
  rules {
    X : age > 2 -> F[+X]{.-F.}~leaf(min(0.5, age))   // grow
    A < B > C -> B//  ; D -> : 0.5
  }
  tropism [0, -1, 0] 0.22
}
place union { sphere(1) at [0, 1 ± 0.5, 0]  box(2) } material gold
/* a block
   comment */ let k = rgb "#88aa33"
'''


def _make_syntax() -> Any:
    spec = importlib.util.spec_from_file_location("make_syntax", EDITORS / "make_syntax.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# the TextMate grammar is tokenized with vscode-textmate, which runs on Node.js
needs_node = pytest.mark.skipif(shutil.which("node") is None, reason="node is not installed")
needs_vim = pytest.mark.skipif(shutil.which("vim") is None, reason="vim is not installed")


def test_syntax_files_are_up_to_date() -> None:
    """`python editors/make_syntax.py` has been run since the grammar last changed."""
    ms = _make_syntax()
    for path, text in ms.outputs().items():
        assert path.read_text(encoding="utf-8") == text, (
            f"{path.relative_to(ROOT)} is out of date: run python editors/make_syntax.py")
    words = ms.vocabulary()
    assert "angle" in words["properties"] and "lsystem" in words["declarations"]
    assert "fbm" in words["functions"] and "place" in words["statements"]


def test_package_json_contributes_the_language() -> None:
    pkg = json.loads((EDITORS / "vscode" / "package.json").read_text())
    (lang,) = pkg["contributes"]["languages"]
    assert lang["id"] == "proc" and lang["extensions"] == [".proc"]
    (grammar,) = pkg["contributes"]["grammars"]
    assert grammar["scopeName"] == json.loads(GRAMMAR.read_text())["scopeName"] == "source.proc"
    assert (EDITORS / "vscode" / grammar["path"]).resolve() == GRAMMAR
    assert "vscode-languageclient" in pkg["dependencies"]
    assert pkg["contributes"]["configuration"]["properties"]["procc.server.args"]["default"] \
        == ["lsp"]
    conf = json.loads((EDITORS / "vscode" / "language-configuration.json").read_text())
    assert conf["comments"] == {"lineComment": "//", "blockComment": ["/*", "*/"]}


@needs_node
def test_extension_js_is_valid_javascript() -> None:
    node = _node()
    out = subprocess.run([node, "--check", str(EDITORS / "vscode" / "extension.js")],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    js = (EDITORS / "vscode" / "extension.js").read_text()
    assert 'require("vscode-languageclient/node")' in js and '["lsp"]' in js




def _node() -> str:
    node = shutil.which("node")
    assert node is not None
    return node


def _tokenize(paths: list[Path]) -> dict[str, list[list[list[Any]]]]:
    node = _node()
    if not (TOKENIZE / "node_modules" / "vscode-textmate").is_dir():
        npm = shutil.which("npm")
        assert npm is not None, "node without npm: cannot install vscode-textmate"
        subprocess.run([npm, "ci", "--no-audit", "--no-fund", "--loglevel=error"],
                       cwd=TOKENIZE, check=True, timeout=300)
    out = subprocess.run([node, str(TOKENIZE / "tokenize.js"), str(GRAMMAR),
                          *map(str, paths)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def _problems(path: Path, lines: list[list[list[Any]]]) -> list[str]:
    text = path.read_text(encoding="utf-8").split("\n")
    bad = []
    for n, (tokens, line) in enumerate(zip(lines, text), 1):
        covered = 0
        for start, end, scopes in tokens:
            assert start == covered, (path, n)       # the tokens tile the line
            covered = end
            piece = line[start:end]
            if piece.strip() and (scopes == ["source.proc"]
                                  or any(s.startswith("invalid") for s in scopes)):
                bad.append(f"{path.name}:{n}:{start + 1}: {piece!r} {scopes[1:]}")
        assert covered == len(line), (path, n)
    return bad


@needs_node
def test_every_example_tokenizes_with_every_character_scoped() -> None:
    assert len(FILES) > 30
    result = _tokenize(FILES)
    problems = [p for f in FILES for p in _problems(f, result[str(f)])]
    assert problems == [], "\n".join(problems[:30])


def _scopes_of(tokens: list[list[Any]], line: str, piece: str, nth: int = 0) -> list[str]:
    found = [sc for s, e, sc in tokens if line[s:e] == piece]
    assert len(found) > nth, (piece, line)
    return found[nth][1:]


@needs_node
def test_sample_scopes(tmp_path: Path) -> None:
    f = tmp_path / "sample.proc"
    f.write_text(SAMPLE)
    lines = _tokenize([f])[str(f)]
    assert _problems(f, lines) == []
    src = SAMPLE.split("\n")

    def scope(row: int, piece: str, nth: int = 0) -> str:
        return _scopes_of(lines[row], src[row], piece, nth)[-1]

    assert scope(0, "import") == "keyword.control.proc"
    assert scope(0, '"') == "string.quoted.double.proc"
    assert scope(1, "n") == "variable.other.constant.proc"
    assert scope(1, "// the count") == "comment.line.double-slash.proc"
    assert scope(2, "lsystem") == "storage.type.proc"
    assert scope(2, "weed") == "entity.name.type.proc"
    assert scope(3, "axiom") == "support.type.property-name.proc"
    assert scope(3, "X") == "entity.name.function.module.proc"
    assert scope(4, "+") == "keyword.operator.turtle.proc"
    assert scope(6, "->") == "keyword.operator.production.proc"
    assert scope(6, "age") == "variable.other.proc"                 # the guard is an expression
    assert scope(6, "{") == "keyword.operator.polygon.proc"
    assert scope(6, "leaf") == "entity.name.function.surface.proc"
    assert scope(6, "0.5") == "constant.numeric.proc"
    assert scope(6, "// grow") == "comment.line.double-slash.proc"
    assert scope(7, "<") == "keyword.operator.context.proc"
    assert scope(7, "/", 0) == "keyword.operator.turtle.proc"       # B// is two rolls
    assert scope(7, "/", 1) == "keyword.operator.turtle.proc"
    assert scope(8, "}") == "punctuation.section.block.end.proc"    # the rules block ends
    assert scope(9, "tropism") == "support.type.property-name.proc"
    assert scope(11, "union") == "keyword.other.csg.proc"
    assert scope(11, "sphere") == "support.function.builtin.proc"
    assert scope(11, "±") == "keyword.operator.spread.proc"
    assert scope(11, "gold") == "variable.other.proc"
    assert scope(12, "/*") == "comment.block.proc"
    assert scope(13, "let") == "keyword.other.proc"
    assert scope(13, "rgb") == "support.function.builtin.proc"


@needs_vim
def test_vim_syntax_loads_and_colours(tmp_path: Path) -> None:
    vim = shutil.which("vim")
    assert vim is not None
    f = tmp_path / "sample.proc"
    f.write_text(SAMPLE)
    out = tmp_path / "groups.txt"
    rows = SAMPLE.split("\n")
    probes = {  # (row, piece) -> the syntax group vim gives the piece's first character
        (2, "lsystem"): "procDeclaration", (2, "weed"): "procDeclName",
        (1, "param"): "procStatement", (1, "n ="): "procBindingName",
        (1, "// the"): "procComment", (9, "tropism"): "procProperty",
        (11, "union"): "procCsg", (11, "sphere"): "procFunction", (3, "F(1)"): "procWord",
        (6, "->"): "procArrow", (6, "F[+X]"): "procWord", (6, "~leaf"): "procSurface",
        (6, "0.5"): "procNumber", (6, "// grow"): "procComment", (7, "B//"): "procWord",
        (12, "a block"): "procBlockComment", (13, '"#88'): "procString",
    }
    expr = ", ".join(f"synIDattr(synID({r + 1}, {rows[r].index(piece) + 1}, 1), 'name')"
                     for r, piece in probes)
    script = tmp_path / "probe.vim"
    script.write_text(
        f"set nocompatible\nset encoding=utf-8\nset runtimepath^={EDITORS / 'vim'}\n"
        f"filetype on\nsyntax on\nedit {f}\n"
        f"call writefile([&filetype, v:errmsg, {expr}], '{out}')\nqa!\n")
    subprocess.run([vim, "-N", "-u", "NONE", "-i", "NONE", "-n", "-Es", "-S", str(script)],
                   capture_output=True, timeout=60, stdin=subprocess.DEVNULL)
    got = out.read_text().split("\n")
    assert got[:2] == ["proc", ""]                    # detected, and no error message
    assert dict(zip(probes, got[2:])) == probes


def test_emacs_mode_is_balanced_lisp() -> None:
    """The mode file's parentheses balance outside strings and comments, and it provides
    proc-mode for .proc files."""
    text = (EDITORS / "emacs" / "proc-mode.el").read_text()
    depth, i, in_str = 0, 0, False
    while i < len(text):
        c = text[i]
        if in_str:
            if c == "\\":
                i += 1
            elif c == '"':
                in_str = False
        elif c == ";":
            i = text.find("\n", i)
            i = len(text) if i < 0 else i
        elif c == "?":
            i += 2 if text[i + 1] == "\\" else 1
        elif c == '"':
            in_str = True
        elif c == "(":
            depth += 1
        elif c == ")":
            depth -= 1
            assert depth >= 0, text[:i].count("\n") + 1
        i += 1
    assert depth == 0 and not in_str
    assert "(define-derived-mode proc-mode prog-mode" in text
    assert '("\\\\.proc\\\\\'" . proc-mode)' in text
    assert "(provide 'proc-mode)" in text
    assert '"lsystem"' in text and '"angle"' in text
