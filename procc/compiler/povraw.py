"""Evaluate stage: raw POV-Ray SDL given with ``render pov "…"`` and ``render pov include "…"``,
checked before it reaches the .pov file.

What "safe" means here (docs/language.md, "Raw POV-Ray SDL"): the text cannot break out of the
place it is written in, and it has no side effects outside the render unless the run allows them.

* Structure: strings and ``/* */`` comments are closed; ``{ }``, ``( )`` and ``[ ]`` pair up;
  every ``#if``/``#ifdef``/``#ifndef``/``#while``/``#for``/``#switch``/``#macro`` has its
  ``#end`` and ``#else``/``#elseif``/``#case``/``#range``/``#break`` stand inside one.  Line
  comments (``//``) are removed from text given inline, so they cannot swallow what procc writes
  after it on the same line.
* Side effects: ``#fopen``, ``#fclose``, ``#read`` and ``#write`` (POV-Ray's file I/O; POV-Ray
  3.7 has no shell directive) are refused, and so is an ``#include`` of anything but a literal
  file name that is a standard include without file I/O (:data:`STANDARD_INCLUDES`) or a file
  the scene includes itself (copied beside the .pov).  ``allow_io`` (``--allow-pov-io``) lifts
  these refusals, never the structural ones.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Callable

from procc.compiler.expr import describe
from procc.compiler.props import Props
from procc.dsl import ast
from procc.errors import EvalError, SourceSpan

#: POV-Ray 3.7's standard include files that do no file I/O, also through what they include
#: (arrays, makegrass, meshmaker, shapes and strings write files in some macros, and logo,
#: shapes3, stage1 and stdinc include shapes.inc).  Referred to by name: POV-Ray finds them in
#: its library path; they are not copied.
STANDARD_INCLUDES = frozenset(f"{n}.inc" for n in (
    "chars", "colors", "consts", "debug", "finish", "functions", "glass", "glass_old", "golds",
    "ior", "math", "metals", "rad_def", "rand", "screen", "shapes2", "shapes_old", "shapesq",
    "skies", "stars", "stdcam", "stoneold", "stones", "stones1", "stones2", "sunpos",
    "textures", "transforms", "woodmaps", "woods"))

IO_DIRECTIVES = frozenset({"fopen", "fclose", "read", "write"})
_OPENERS = frozenset({"if", "ifdef", "ifndef", "while", "for", "switch", "macro"})
_INSIDE = frozenset({"else", "elseif", "case", "range", "break"})
_PAIRS = {"}": "{", ")": "(", "]": "["}
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_FLAG_HINT = "POV-Ray would run it: pass --allow-pov-io (Options(allow_pov_io=True)) if you " \
             "trust this scene"

Locate = Callable[[int, int], SourceSpan | None]


def check_sdl(text: str, locate: Locate, *, allow_io: bool, includes: frozenset[str],
              inline: bool) -> str:
    """Check raw SDL ``text`` and return it as it is written: for ``inline`` text with its
    comments removed and its ends stripped, else unchanged.

    ``locate(offset, width)`` gives the span of a character range of ``text`` for errors;
    ``includes`` are the file names the scene's own ``render pov include`` puts beside the .pov
    (an ``#include`` of one of them is allowed).  Raises EvalError at the offending place."""
    out: list[str] = []
    stack: list[tuple[str, int]] = []            # open brackets and where they opened
    blocks: list[tuple[str, int]] = []           # open #if/#while/#macro … and where
    i, n, keep = 0, len(text), 0

    def fail(msg: str, at: int, width: int = 1, hint: str | None = None) -> EvalError:
        return EvalError(msg, locate(at, width), hint=hint)

    while i < n:
        c = text[i]
        if c == '"':
            j = _string_end(text, i)
            if j < 0:
                raise fail("raw SDL: this string is not closed", i)
            i = j
            continue
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            if inline:
                out.append(text[keep:i] + " ")
                keep = j
            i = j
            continue
        if text.startswith("/*", i):
            j = _comment_end(text, i)
            if j < 0:
                raise fail("raw SDL: this comment is not closed (it would hide the rest of the "
                           "scene)", i, 2)
            if inline:
                out.append(text[keep:i] + " ")
                keep = j
            i = j
            continue
        if c in "{([":
            stack.append((c, i))
        elif c in "})]":
            if not stack or stack[-1][0] != _PAIRS[c]:
                raise fail(f"raw SDL: '{c}' closes nothing opened in this text", i,
                           hint="the text may not close what procc opened around it")
            stack.pop()
        elif c == "#":
            i = _directive(text, i, blocks, fail, allow_io, includes)
            continue
        i += 1
    if stack:
        ch, at = stack[-1]
        raise fail(f"raw SDL: this '{ch}' is never closed", at)
    if blocks:
        word, at = blocks[-1]
        raise fail(f"raw SDL: this #{word} has no #end", at, len(word) + 1)
    if not inline:
        return text
    out.append(text[keep:])
    return "".join(out).strip()


def _string_end(text: str, i: int) -> int:
    """The index after the SDL string literal opening at ``i`` (``\\`` escapes), or -1."""
    j = i + 1
    while j < len(text):
        if text[j] == "\\":
            j += 2
            continue
        if text[j] == '"':
            return j + 1
        if text[j] == "\n":
            return -1
        j += 1
    return -1


def _comment_end(text: str, i: int) -> int:
    """The index after the ``/* */`` comment opening at ``i`` (POV-Ray nests them), or -1."""
    depth, j = 0, i
    while j < len(text):
        if text.startswith("/*", j):
            depth += 1
            j += 2
        elif text.startswith("*/", j):
            depth -= 1
            j += 2
            if depth == 0:
                return j
        else:
            j += 1
    return -1


def _directive(text: str, i: int, blocks: list[tuple[str, int]],
               fail: Callable[..., EvalError], allow_io: bool, includes: frozenset[str]) -> int:
    """Check the directive at ``text[i] == '#'``; the index after its word."""
    j = i + 1
    while j < len(text) and text[j] in " \t":
        j += 1
    m = _WORD.match(text, j)
    if m is None:
        return i + 1
    word, end = m.group(0), m.end()
    if word in IO_DIRECTIVES and not allow_io:
        raise fail(f"raw SDL: #{word} reads or writes files outside the render", i, end - i,
                   hint=_FLAG_HINT)
    if word == "include":
        _include(text, i, end, fail, allow_io, includes)
    elif word in _OPENERS:
        blocks.append((word, i))
    elif word == "end":
        if not blocks:
            raise fail("raw SDL: this #end closes nothing opened in this text", i, end - i)
        blocks.pop()
    elif word in _INSIDE and not blocks:
        raise fail(f"raw SDL: #{word} outside an #if, #switch or #while of this text", i,
                   end - i)
    return end


def _include(text: str, i: int, end: int, fail: Callable[..., EvalError], allow_io: bool,
             includes: frozenset[str]) -> None:
    """An ``#include`` must name a literal file: a standard include or one of the scene's."""
    if allow_io:
        return
    k = end
    while k < len(text) and text[k] in " \t\r\n":
        k += 1
    stop = _string_end(text, k) if k < len(text) and text[k] == '"' else -1
    if stop < 0:
        raise fail("raw SDL: #include needs a literal file name here", i, end - i,
                   hint="computed names could read any file; " + _FLAG_HINT)
    name = text[k + 1:stop - 1]
    if name in STANDARD_INCLUDES or name in includes:
        return
    if name.startswith(("/", "\\")) or re.match(r"^[A-Za-z]:", name) or ".." in \
            re.split(r"[\\/]", name):
        why = "reads a file outside the scene's folder"
    else:
        why = "is not a file this scene includes"
    raise fail(f"raw SDL: #include \"{name}\" {why}", k, stop - k,
               hint='include a file of the scene with render pov include "file.inc" (it is '
                    'checked and copied beside the .pov), or a standard include such as '
                    '"colors.inc"; or ' + _FLAG_HINT.replace("POV-Ray would run it: ", ""))


def string_locator(span: SourceSpan | None, value: str) -> Locate:
    """Spans inside the one-line string literal at ``span`` whose text is ``value`` (its
    escapes ``\\"``, ``\\\\`` and ``\\n`` take two columns each); the literal's span when
    the columns do not add up (the value was computed)."""
    cols = [0]
    for ch in value:
        cols.append(cols[-1] + (2 if ch in '"\\\n' else 1))
    exact = span is not None and span.line == span.end_line and \
        span.end_column - span.column == cols[-1] + 2

    def locate(offset: int, width: int) -> SourceSpan | None:
        if not exact or span is None:
            return span
        a = span.column + 1 + cols[offset]
        b = span.column + 1 + cols[min(offset + max(width, 1), len(value))]
        return SourceSpan(span.path, span.line, a, span.line, b)
    return locate


def file_locator(path: str, text: str) -> Locate:
    """Spans of a character range of a file's ``text`` at ``path``."""
    def locate(offset: int, width: int) -> SourceSpan:
        line = text.count("\n", 0, offset) + 1
        col = offset - (text.rfind("\n", 0, offset) + 1) + 1
        return SourceSpan(path, line, col, line, col + max(width, 1))
    return locate


# ---- reading `render pov …` ------------------------------------------------------------------


@dataclass(frozen=True)
class Raw:
    """What the ``render`` items of one block say: texts and include files, with spans."""

    texts: tuple[tuple[tuple[str, SourceSpan | None], ...], ...] = ()   # per item: its strings
    includes: tuple[tuple[str, SourceSpan | None], ...] = ()
    span: SourceSpan | None = None


def _word(a: ast.Arg) -> str | None:
    v = a.value
    return v.parts[0] if isinstance(v, ast.Name) and len(v.parts) == 1 else None


def _strings(p: Props, args: tuple[ast.Arg, ...], what: str) -> list[tuple[str, SourceSpan]]:
    """Juxtaposed string values, or ``[…]`` lists of string literals, with their spans."""
    out: list[tuple[str, SourceSpan]] = []
    for a in args:
        items = a.value.items if isinstance(a.value, ast.Vector) else (a.value,)
        for e in items:
            v = e.value if isinstance(e, ast.Str) else p.value(e)
            if not isinstance(v, str):
                raise EvalError(f"{what} takes strings, got {describe(v)}", e.span)
            out.append((v, e.span))
    if not out:
        raise EvalError(f"{what} needs a string", args[0].value.span if args else None)
    return out


def read_render(p: Props, where: str, sandboxed: bool) -> Raw:
    """The ``render pov "SDL"`` and (in the scene) ``render pov include "file"`` items of a
    block, not yet checked."""
    texts: list[tuple[tuple[str, SourceSpan | None], ...]] = []
    includes: list[tuple[str, SourceSpan | None]] = []
    first = None
    for it in p.items("render"):
        first = first or it.span
        if sandboxed:
            raise EvalError("raw POV-Ray SDL (render pov) is refused under --sandbox", it.span,
                            hint="POV-Ray reads any file it can from raw SDL (image_map, "
                                 "#include, fonts); leave out --sandbox for a scene you trust")
        if not it.args or _word(it.args[0]) != "pov":
            raise EvalError("render takes the renderer and raw text: render pov \"SDL\"",
                            it.args[0].value.span if it.args else it.span,
                            hint="only POV-Ray SDL is passed through (render pov …)")
        rest = it.args[1:]
        if rest and _word(rest[0]) == "include":
            if where != "scene":
                raise EvalError("render pov include belongs to the scene block",
                                rest[0].value.span, hint="a material's render pov text may "
                                "use what the scene's included files declare")
            includes += _strings(p, rest[1:], "render pov include")
        else:
            texts.append(tuple(_strings(p, rest, "render pov")))
    return Raw(tuple(texts), tuple(includes), first)


def checked_texts(raw: Raw, allow_io: bool, includes: frozenset[str] = frozenset()
                  ) -> tuple[str, ...]:
    """The inline texts of ``raw``, checked and cleaned (:func:`check_sdl`): the strings of one
    ``render pov`` item joined by line breaks, so that one text may span several lines."""
    out = []
    for parts in raw.texts:
        text = "\n".join(v for v, _ in parts)
        t = check_sdl(text, _joined_locator(parts), allow_io=allow_io, includes=includes,
                      inline=True)
        if t:
            out.append(t)
    return tuple(out)


def _joined_locator(parts: tuple[tuple[str, SourceSpan | None], ...]) -> Locate:
    """Spans in the strings ``parts`` joined by line breaks."""
    starts, at = [], 0
    for v, _ in parts:
        starts.append(at)
        at += len(v) + 1

    def locate(offset: int, width: int) -> SourceSpan | None:
        k = max(i for i, a in enumerate(starts) if a <= offset)
        v, sp = parts[k]
        inner = min(offset - starts[k], len(v))
        return string_locator(sp, v)(inner, min(width, max(len(v) - inner, 1)))
    return locate


def include_files(raw: Raw, base: str, allow_io: bool, assets: dict[str, bytes]
                  ) -> tuple[str, ...]:
    """The names to ``#include``: each file read beside the .proc (``base`` is its folder),
    checked, and put into ``assets`` under its own file name; a standard include not found
    there is referred to by name."""
    names: list[str] = []
    found: list[tuple[str, str, str]] = []            # name, path, text
    for v, sp in raw.includes:
        path = v if os.path.isabs(v) else os.path.join(base, v)
        name = os.path.basename(v)
        if not name or not re.fullmatch(r"[A-Za-z0-9_.+-]+", name) or name.startswith("."):
            raise EvalError(f"render pov include: \"{v}\" is not a plain file name", sp,
                            hint="letters, digits, '_', '-', '+' and '.'")
        if not os.path.isfile(path) and name == v and v in STANDARD_INCLUDES:
            names.append(v)
            continue
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError as err:
            some = ", ".join(sorted(STANDARD_INCLUDES)[:6])
            hint = None if v in STANDARD_INCLUDES or not v.endswith(".inc") else \
                f"POV-Ray's own include files need no copy: {some} …"
            raise EvalError(f"cannot read the include file \"{v}\": {err.strerror or err}", sp,
                            hint=hint) from None
        if name in assets and assets[name] != data:
            raise EvalError(f"render pov include: two different files are named {name}", sp)
        assets[name] = data
        names.append(name)
        found.append((name, path, data.decode("utf-8", errors="replace")))
    local = frozenset(n for n, _, _ in found)
    for _, path, text in found:
        check_sdl(text, file_locator(path, text), allow_io=allow_io, includes=local,
                  inline=False)
    return tuple(names)
