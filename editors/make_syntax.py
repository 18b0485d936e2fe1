"""Write the editors' syntax files from the language itself.

The words each editor highlights (declaration kinds, statements, property words, booleans,
built-in functions …) come from procc/dsl/grammar.lark and the compiler's tables, through
procc/lsp_docs.py, so a word added to the grammar is highlighted everywhere once this runs:

    python editors/make_syntax.py            # rewrite the files
    python editors/make_syntax.py --check    # exit 1 if one of them is out of date

It writes the whole TextMate grammar (editors/vscode/syntaxes/proc.tmLanguage.json) and the
generated region of editors/vim/syntax/proc.vim and editors/emacs/proc-mode.el (between the
``BEGIN GENERATED`` and ``END GENERATED`` lines; the rest of those files is written by hand).
tests/test_textmate.py checks that the files are up to date and tokenizes every example.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

TMLANGUAGE = HERE / "vscode" / "syntaxes" / "proc.tmLanguage.json"
VIM = HERE / "vim" / "syntax" / "proc.vim"
EMACS = HERE / "emacs" / "proc-mode.el"


def vocabulary() -> dict[str, list[str]]:
    """Every class of word an editor highlights, each sorted."""
    from procc.compiler.evaluate import PRIMITIVES
    from procc.compiler.expr import BUILTINS, CONSTANTS, EXTERNAL_FUNCS, SYMBOL_FUNCS
    from procc.lsp_docs import CLOCK_NAMES, grammar_words as g, statements

    lsystem = set(g("chunk_key") + g("ignore_key") + g("rules_key"))
    return {
        "declarations": sorted(g("decl_kind")),
        "statements": sorted(set(statements() + g("loop_var") + g("where") + g("define_item"))),
        "csg": sorted(g("csg_op")),
        "transforms": sorted(set(g("modkey")) - set(g("key"))),
        "properties": sorted(set(g("key")) | lsystem),
        "rule_blocks": sorted(g("rules_key")),
        "booleans": sorted(g("bool_lit")),
        "logical": sorted(g("or_expr") + g("and_expr") + g("not_expr")),
        "separators": ["to"],
        "constants": sorted(CONSTANTS),
        "clock": sorted(CLOCK_NAMES),
        "functions": sorted(set(BUILTINS) | set(EXTERNAL_FUNCS) | set(PRIMITIVES)
                            | set(SYMBOL_FUNCS) | set(g("atom"))),
    }


def _alt(words: list[str]) -> str:
    return r"\b(?:" + "|".join(sorted(words, key=lambda w: (-len(w), w))) + r")\b"


def tmlanguage(v: dict[str, list[str]]) -> dict[str, object]:
    name = r"[A-Za-z_][A-Za-z0-9_]*"
    word_end = r"(?=[;}]|\s//|/\*)|$"
    return {
        "name": "proc",
        "scopeName": "source.proc",
        "fileTypes": ["proc"],
        "comment": "Written by editors/make_syntax.py from procc/dsl/grammar.lark: do not edit.",
        "patterns": [{"include": "#comments"}, {"include": "#declaration"},
                     {"include": "#binding"}, {"include": "#rules"}, {"include": "#axiom"},
                     {"include": "#expression"}],
        "repository": {
            "comments": {"patterns": [
                {"name": "comment.line.double-slash.proc", "match": r"(?<!\S)//.*$"},
                {"name": "comment.block.proc", "begin": r"/\*", "end": r"\*/"}]},
            "declaration": {
                "match": rf"^({_alt(v['declarations'])})\s+({name})",
                "captures": {"1": {"name": "storage.type.proc"},
                             "2": {"name": "entity.name.type.proc"}}},
            "binding": {
                "match": rf"\b(param|let)\s+({name})",
                "captures": {"1": {"name": "keyword.other.proc"},
                             "2": {"name": "variable.other.constant.proc"}}},
            "rules": {
                "begin": rf"\b({'|'.join(v['rule_blocks'])})\s*(\{{)",
                "beginCaptures": {"1": {"name": "support.type.property-name.proc"},
                                  "2": {"name": "punctuation.section.block.begin.proc"}},
                "end": r"\}",
                "endCaptures": {"0": {"name": "punctuation.section.block.end.proc"}},
                "patterns": [
                    {"include": "#comments"},
                    {"begin": "->", "end": r"(?=[;:}]|\s//|/\*)|$",
                     "beginCaptures": {"0": {"name": "keyword.operator.production.proc"}},
                     "name": "meta.successor.proc", "patterns": [{"include": "#word"}]},
                    {"begin": ":", "beginCaptures": {"0": {"name": "keyword.operator.guard.proc"}},
                     "end": r"(?=->|[;}])|$", "patterns": [{"include": "#expression"}]},
                    {"match": "[<>]", "name": "keyword.operator.context.proc"},
                    {"match": ";", "name": "punctuation.terminator.proc"},
                    {"include": "#word"}]},
            "axiom": {
                "begin": r"\b(axiom)\b|\b(ignore|consider)\s*(:)",
                "beginCaptures": {"1": {"name": "support.type.property-name.proc"},
                                  "2": {"name": "support.type.property-name.proc"},
                                  "3": {"name": "punctuation.separator.proc"}},
                "end": word_end, "name": "meta.word.proc", "patterns": [{"include": "#word"}]},
            "word": {"patterns": [
                {"begin": r"\{", "end": r"\}", "name": "meta.polygon.proc",
                 "beginCaptures": {"0": {"name": "keyword.operator.polygon.proc"}},
                 "endCaptures": {"0": {"name": "keyword.operator.polygon.proc"}},
                 "patterns": [{"include": "#word"}]},
                {"include": "#arguments"},
                {"match": rf"(~)\s*({name})", "captures": {
                    "1": {"name": "keyword.operator.turtle.proc"},
                    "2": {"name": "entity.name.function.surface.proc"}}},
                {"match": rf"([?@])({name})", "captures": {
                    "1": {"name": "keyword.operator.turtle.proc"},
                    "2": {"name": "entity.name.function.query.proc"}}},
                {"match": "[A-Za-z0-9_]+", "name": "entity.name.function.module.proc"},
                {"match": r"[\[\]]", "name": "keyword.operator.branch.proc"},
                {"match": r"[+\-&^\\/|$!'.]", "name": "keyword.operator.turtle.proc"},
                {"match": r"\S", "name": "invalid.illegal.word.proc"}]},
            "arguments": {   # a module's parameters: nested parentheses balance
                "begin": r"\(", "end": r"\)",
                "beginCaptures": {"0": {"name": "punctuation.section.parens.begin.proc"}},
                "endCaptures": {"0": {"name": "punctuation.section.parens.end.proc"}},
                "patterns": [{"include": "#arguments"}, {"include": "#expression"}]},
            "expression": {"patterns": [
                {"include": "#comments"},
                {"name": "string.quoted.double.proc", "begin": '"', "end": r'"|$',
                 "patterns": [{"name": "constant.character.escape.proc", "match": r"\\."}]},
                {"match": _alt(v["booleans"]), "name": "constant.language.boolean.proc"},
                {"match": _alt(v["constants"]), "name": "constant.language.proc"},
                {"match": _alt(v["clock"]), "name": "variable.language.clock.proc"},
                {"match": _alt(v["declarations"]), "name": "storage.type.proc"},
                {"match": _alt(v["statements"]), "name": "keyword.control.proc"},
                {"match": _alt(v["csg"]), "name": "keyword.other.csg.proc"},
                {"match": _alt(v["logical"]), "name": "keyword.operator.logical.proc"},
                {"match": _alt(v["separators"]), "name": "keyword.operator.word.proc"},
                {"match": _alt(v["properties"]), "name": "support.type.property-name.proc"},
                {"match": _alt(v["transforms"]), "name": "keyword.other.transform.proc"},
                {"match": _alt(v["functions"]), "name": "support.function.builtin.proc"},
                {"match": rf"{name}(?=\s*\()", "name": "entity.name.function.call.proc"},
                {"match": name, "name": "variable.other.proc"},
                {"match": r"(?:\d+(?:\.\d+)?|\.\d+)(?:[eE][+-]?\d+)?",
                 "name": "constant.numeric.proc"},
                {"match": r"\.\.", "name": "keyword.operator.range.proc"},
                {"match": r"±|\+-", "name": "keyword.operator.spread.proc"},
                {"match": r"==|!=|<=|>=|<|>", "name": "keyword.operator.comparison.proc"},
                {"match": r"[-+*/%^]", "name": "keyword.operator.arithmetic.proc"},
                {"match": r"[?:]", "name": "keyword.operator.ternary.proc"},
                {"match": "=", "name": "keyword.operator.assignment.proc"},
                {"match": r"\.", "name": "punctuation.accessor.proc"},
                {"match": ",", "name": "punctuation.separator.proc"},
                {"match": ";", "name": "punctuation.terminator.proc"},
                {"match": r"[{}]", "name": "punctuation.section.block.proc"},
                {"match": r"[()]", "name": "punctuation.section.parens.proc"},
                {"match": r"[\[\]]", "name": "punctuation.section.brackets.proc"},
                {"match": r"\S", "name": "invalid.illegal.character.proc"}]},
        },
    }


def _region(text: str, body: str, comment: str) -> str:
    begin, end = f"{comment} BEGIN GENERATED", f"{comment} END GENERATED"
    pat = re.compile(rf"^{re.escape(begin)}[^\n]*\n.*?^{re.escape(end)}[^\n]*$", re.M | re.S)
    if not pat.search(text):
        raise SystemExit(f"no generated region ({begin} … {end}) found")
    head = f"{begin} by editors/make_syntax.py from grammar.lark: do not edit by hand\n"
    return pat.sub(lambda m: head + body + end, text, count=1)


def vim_body(v: dict[str, list[str]]) -> str:
    groups = {"procDeclaration": "declarations", "procStatement": "statements",
              "procCsg": "csg", "procTransform": "transforms", "procProperty": "properties",
              "procBoolean": "booleans", "procLogical": "logical",
              "procSeparator": "separators", "procConstant": "constants", "procClock": "clock",
              "procFunction": "functions"}
    out = []
    for group, key in groups.items():
        words = v[key]
        for i in range(0, len(words), 10):
            out.append(f"syn keyword {group} {' '.join(words[i:i + 10])}")
    kinds = "\\|".join(v["declarations"])
    out.append(f'syn match   procDeclName "\\%(^\\%({kinds}\\)\\s\\+\\)\\@<=\\h\\w*"')
    return "\n".join(out) + "\n"


def emacs_body(v: dict[str, list[str]]) -> str:
    out = []
    for key in ("declarations", "statements", "csg", "transforms", "properties", "booleans",
                "logical", "constants", "clock", "functions"):
        words = v[key]
        lines = []
        for i in range(0, len(words), 8):
            lines.append(" ".join(f'"{w}"' for w in words[i:i + 8]))
        out.append(f"(defconst proc-mode-{key}\n  '(" + "\n    ".join(lines) + "))")
    return "\n".join(out) + "\n"


def outputs() -> dict[Path, str]:
    v = vocabulary()
    return {
        TMLANGUAGE: json.dumps(tmlanguage(v), indent=2, ensure_ascii=False) + "\n",
        VIM: _region(VIM.read_text(encoding="utf-8"), vim_body(v), '"'),
        EMACS: _region(EMACS.read_text(encoding="utf-8"), emacs_body(v), ";;"),
    }


def main(argv: list[str]) -> int:
    check = "--check" in argv
    stale = []
    for path, text in outputs().items():
        old = path.read_text(encoding="utf-8") if path.exists() else None
        if old != text:
            stale.append(path)
            if not check:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text, encoding="utf-8")
    for path in stale:
        print(f"{'out of date' if check else 'wrote'}: {path.relative_to(HERE.parent)}")
    return 1 if check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
