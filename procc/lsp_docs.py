"""What the language server knows of the language: its keywords (read from grammar.lark),
the index of docs/language.md (read once into sections, tables, code lines and paragraphs,
so hover shows the words of the reference page itself: one place for each fact), and the hover
texts made from them and from the schemas and generator defaults.

A property's documentation is looked up in the section of its declaration kind (a table row
whose first cell starts with the word, else a line of the section's example that uses it,
else the first paragraph that shows it in code); a function's in the whole page (a table row
or paragraph with a code span ``name(…``); a statement keyword's in the paragraph that shows
it first.  Generator defaults come from the registry (procc/compiler/generators), not the page.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

DOC_PATH = Path(__file__).resolve().parent.parent / "docs" / "language.md"

#: The section of docs/language.md that documents each declaration kind (and the scene).
KIND_SECTIONS: dict[str, str] = {
    "scene": "The scene", "material": "Materials", "lsystem": "L-systems",
    "surface": "L-systems", "ifs": "Iterated function systems",
    "escape": "Escape-time fractals", "terrain": "Terrain", "planet": "Planets, clouds and rocks",
    "cloud": "Planets, clouds and rocks", "rock": "Planets, clouds and rocks",
    "lightning": "Lightning", "ecosystem": "Ecosystems", "particles": "Particle systems",
    "cloth": "Cloth",
}

CLOCK_NAMES = ("frame", "time")


@functools.lru_cache(maxsize=None)
def grammar_words(rule: str) -> tuple[str, ...]:
    """The quoted words of a rule of grammar.lark, in order (``decl_kind`` -> lsystem,
    material …; ``place_stmt`` -> place)."""
    from procc.dsl.parser import grammar_text
    m = re.search(rf"^[!?]?{rule}(?:\.\d+)?:(.*?)(?=^\S|\Z)", grammar_text(), re.M | re.S)
    if m is None:
        raise KeyError(rule)
    body = re.sub(r"//[^\n]*", "", m.group(1))
    return tuple(dict.fromkeys(re.findall(r'"([A-Za-z_][A-Za-z0-9_]*)"', body)))


def statements() -> tuple[str, ...]:
    """The keywords that start a statement: import, param, let, scene, place, repeat."""
    return tuple(grammar_words(r)[0] for r in ("import_stmt", "param_stmt", "let_stmt",
                                               "scene_stmt", "place_stmt", "repeat_stmt"))


_CODE_SPAN = re.compile(r"`([^`]+)`")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_MAX_PARAGRAPH = 700


@dataclass
class Row:
    cells: list[str]

    def markdown(self) -> str:
        return " — ".join(c for c in self.cells if c)


@dataclass
class Section:
    title: str
    level: int
    rows: list[Row] = field(default_factory=list)
    code: list[list[str]] = field(default_factory=list)          # proc code blocks, by line
    paragraphs: list[str] = field(default_factory=list)
    first: str = ""                  # the first prose paragraph or code block, as markdown


def _split_row(line: str) -> list[str]:
    cells = re.split(r"(?<!\\)\|", line.strip().strip("|"))
    return [c.strip().replace("\\|", "|") for c in cells]


def _first_word(span: str) -> str | None:
    m = _WORD.match(span.strip())
    return m.group(0) if m else None


def _short(text: str, limit: int = _MAX_PARAGRAPH) -> str:
    text = " ".join(text.split())
    if len(text) <= limit:
        return text
    cut = text.rfind(". ", 0, limit)
    return text[:cut + 1] if cut > limit // 3 else text[:limit].rstrip() + " …"


def parse(text: str) -> list[Section]:
    """The sections of the reference page, each with its tables, code blocks and paragraphs."""
    sections: list[Section] = [Section("", 0)]
    lines = text.splitlines()
    i = 0
    para: list[str] = []

    def flush() -> None:
        if para:
            p = " ".join(s.strip() for s in para)
            sections[-1].paragraphs.append(p)
            if not sections[-1].first:
                sections[-1].first = _short(p)
            para.clear()

    while i < len(lines):
        line = lines[i]
        heading = re.match(r"(#{1,6})\s+(.*)", line)
        stripped = line.strip()
        if heading:
            flush()
            sections.append(Section(heading.group(2).strip(), len(heading.group(1))))
        elif stripped.startswith("```"):
            flush()
            lang = stripped[3:].strip()
            block: list[str] = []
            i += 1
            while i < len(lines) and not lines[i].strip().startswith("```"):
                block.append(lines[i])
                i += 1
            if lang in ("proc", ""):
                sections[-1].code.append(block)
                if not sections[-1].first:
                    sections[-1].first = "```proc\n" + "\n".join(block[:24]) + "\n```"
        elif stripped.startswith("|"):
            flush()
            cells = _split_row(stripped)
            if not all(re.fullmatch(r":?-+:?", c) for c in cells if c):
                sections[-1].rows.append(Row(cells))
        elif not stripped or stripped.startswith("<!--"):
            flush()
        elif re.match(r"\s*(- |\d+\. )", line):
            flush()
            para.append(re.sub(r"^\s*(- |\d+\. )", "", line))
        else:
            para.append(line)
        i += 1
    flush()
    for s in sections:                 # the header row of each table is no entry
        s.rows = [r for r in s.rows if not (r.cells and r.cells[0] in
                                            ("property", "function", "primitive", "symbol",
                                             "base", "limit", "output", "what"))]
    return sections


class DocIndex:
    """Lookups in the parsed reference page."""

    def __init__(self, text: str) -> None:
        self.sections = parse(text)
        self.by_title = {s.title: s for s in self.sections}

    def section(self, kind: str) -> Section | None:
        title = KIND_SECTIONS.get(kind)
        return self.by_title.get(title) if title else None

    # ---- properties ---------------------------------------------------------------------

    def property_doc(self, path: tuple[str, ...], word: str) -> str | None:
        """The page's words on property ``word`` of the block ``path`` (the declaration kind,
        then the words of the enclosing sub-blocks: ``("scene", "camera")``)."""
        if not path:
            return None
        sec = self.section(path[0])
        if sec is None:
            return None
        out: list[str] = []
        rows = [r for r in sec.rows if any(_first_word(c) == word
                                          for c in _CODE_SPAN.findall(r.cells[0]))]
        if not rows and len(path) > 1:           # a word of a sub-block: its parent's row
            rows = [r for r in sec.rows
                    if any(_first_word(c) == path[-1] and re.search(rf"\b{word}\b", c)
                           for c in _CODE_SPAN.findall(r.cells[0]))]
        out += [r.markdown() for r in rows[:2]]
        if not out:
            lines = self._code_lines(sec, word)
            if lines:
                out.append("```proc\n" + "\n".join(lines[:3]) + "\n```")
        para = self._paragraph(sec.paragraphs, word)
        if para and not rows:
            out.append(para)
        return "\n\n".join(out) or None

    @staticmethod
    def _code_lines(sec: Section, word: str) -> list[str]:
        pat = re.compile(rf"(?:^|[\s{{]){re.escape(word)}(?=[\s({{\[]|$)")
        found = []
        for block in sec.code:
            for line in block:
                code = re.split(r"\s//", line, maxsplit=1)[0]
                if pat.search(code):
                    found.append(line.strip())
        return found

    @staticmethod
    def _paragraph(paragraphs: list[str], word: str) -> str | None:
        """The first paragraph with a code span that starts with ``word``; failing that, one
        that names it in code."""
        for strict in (True, False):
            for p in paragraphs:
                for span in _CODE_SPAN.findall(p):
                    hit = (_first_word(span) == word if strict
                           else re.search(rf"\b{re.escape(word)}\b", span) is not None)
                    if hit:
                        return _short(p)
        return None

    # ---- kinds, keywords, functions -----------------------------------------------------

    def kind_doc(self, kind: str) -> str | None:
        """The opening example or paragraph of the kind's section."""
        sec = self.section(kind)
        if sec is None:
            return None
        return f"**{kind}** — *{sec.title}* (docs/language.md)\n\n{sec.first}"

    def keyword_doc(self, word: str) -> str | None:
        """A statement keyword (place, param, let, import, repeat, scene, union …): the line
        of the top-level example that starts with it, and the first paragraph showing it."""
        out = []
        top = self.by_title.get("Top level")
        if top is not None:
            lines = [ln.strip() for block in top.code for ln in block
                     if _first_word(ln) == word]
            if lines:
                out.append("```proc\n" + "\n".join(lines[:2]) + "\n```")
        top_paras = top.paragraphs if top is not None else []
        paras = [p for sec in self.sections for p in sec.paragraphs]
        first = [p for p in paras if _first_word(next(iter(_CODE_SPAN.findall(p)), "")) == word]
        anywhere = [p for p in paras if any(_first_word(c) == word for c in _CODE_SPAN.findall(p))]
        for group in ([p for p in first if p in top_paras], [p for p in first if p[:2] == "**"],
                      first, [p for p in anywhere if p[:2] == "**"], anywhere):
            if group:                          # the Top level first, then **Labelled.** ones
                out.append(_short(group[0]))
                break
        return "\n\n".join(out) or None

    def function_doc(self, name: str) -> str | None:
        """A table row or paragraph that shows ``name(…)``, or the list of built-ins that
        names it."""
        for sec in self.sections:
            for r in sec.rows:
                if any(c.strip().startswith(name + "(") for c in _CODE_SPAN.findall(r.cells[0])):
                    return r.markdown()
        paras = [p for sec in self.sections for p in sec.paragraphs]
        for p in paras:                    # a list of built-ins: `sin cos tan …`
            if any(re.fullmatch(r"\w+( \w+)+", s) and name in s.split()
                   for s in _CODE_SPAN.findall(p)):
                return _short(p)
        for p in paras:
            if any(s.strip().startswith(name + "(") for s in _CODE_SPAN.findall(p)):
                return _short(p)
        return None


@functools.lru_cache(maxsize=1)
def index() -> DocIndex:
    """The index of docs/language.md (empty when the page is not installed beside the code)."""
    try:
        text = DOC_PATH.read_text(encoding="utf-8")
    except OSError:
        text = ""
    return DocIndex(text)


def fmt_value(value: object) -> str:
    """A default as it would be written in a .proc file: 90, 0.7, [0, -1, 0], on."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt_value(v) for v in value) + "]"
    if isinstance(value, str):
        return value
    try:
        import numpy as np
        if isinstance(value, np.ndarray):
            return fmt_value(value.tolist())
    except ImportError:        # pragma: no cover
        pass
    return str(value)


# ---- hover texts -----------------------------------------------------------------------------


def decl_schema(kind: str) -> dict[str, Any] | None:
    from procc.compiler import schema
    try:
        return schema.block(kind).schema
    except (KeyError, ValueError):
        return None


def scene_schema() -> dict[str, Any]:
    from procc.compiler import schema
    return schema.SCENE


def first_line(text: str, sym: Any) -> str:
    """The declaration's first line, and the comment lines just above it."""
    start = text.rfind("\n", 0, sym.full_start) + 1
    end = text.find("\n", sym.full_start)
    line = text[start:len(text) if end < 0 else end].rstrip()
    above: list[str] = []
    pos = start - 1
    while pos > 0 and len(above) < 6:
        prev = text.rfind("\n", 0, pos) + 1
        ln = text[prev:pos].strip()
        if not ln.startswith("//") or ln.startswith("// ----"):
            break
        above.insert(0, ln[2:].strip())
        pos = prev - 1
    doc = "```proc\n" + line + "\n```"
    return doc + ("\n\n" + " ".join(above) if above else "")


def builtins() -> dict[str, str]:
    """Every built-in function and constant name -> what it is."""
    from procc.compiler.evaluate import PRIMITIVES
    from procc.compiler.expr import BUILTINS, CONSTANTS, EXTERNAL_FUNCS, SYMBOL_FUNCS
    out = {n: "function" for n in BUILTINS}
    out.update({n: "function" for n in EXTERNAL_FUNCS})
    out.update({n: "constant" for n in CONSTANTS})
    out.update({n: "clock" for n in CLOCK_NAMES})
    out.update({n: "shape" for n in PRIMITIVES})
    out.update({n: "option" for n in SYMBOL_FUNCS if n not in out})   # spheres(…), self …
    return out


def kind_properties(kind: str) -> str:
    from procc.compiler.generators import KINDS
    sch = scene_schema() if kind == "scene" else decl_schema(kind)
    if not sch:
        return ""
    props = KINDS[kind].properties if kind in KINDS else {}
    words = [f"`{w}`" + (f" ({fmt_value(props[w])})" if props.get(w) is not None else "")
             for w in sch]
    return "Properties: " + ", ".join(words)


def property_hover(path: tuple[str, ...], word: str) -> str:
    from procc.compiler.generators import KINDS
    where = " › ".join(path)
    head = f"**{word}** — property of `{where}`"
    if len(path) == 1 and path[0] in KINDS:
        default = KINDS[path[0]].properties.get(word)
        if default is not None:
            head += f" · default `{fmt_value(default)}`"
    doc = index().property_doc(path, word)
    return head + ("\n\n" + doc if doc else "")


def symbol_hover(sym: Any, text: str, module: str | None) -> str:
    where = f" (from `{module}`)" if module else ""
    what = {"param": "param", "let": "let", "formal": "parameter", "loop": "loop variable",
            "define": "constant (define)", "imported": "imported name"}.get(sym.kind, sym.kind)
    return f"**{what}** `{sym.name}`{where}\n\n" + first_line(text, sym)


def word_hover(word: str) -> str | None:
    docs = index()
    if word in grammar_words("decl_kind"):
        doc = docs.kind_doc(word) or f"**{word}**"
        props = kind_properties(word)
        return doc + ("\n\n" + props if props else "")
    if word == "scene":
        return (docs.keyword_doc(word) or "") + "\n\n" + (docs.kind_doc("scene") or "") \
            + "\n\n" + kind_properties("scene")
    if word in statements() or word in grammar_words("csg_op") \
            or word in grammar_words("modkey"):
        doc = docs.keyword_doc(word)
        return f"**{word}**\n\n{doc}" if doc else None
    kind = builtins().get(word)
    if kind is not None:
        doc = docs.function_doc(word)
        return f"**{word}** — built-in {kind}" + ("\n\n" + doc if doc else "")
    return None
