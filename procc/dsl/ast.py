"""AST stage: frozen dataclasses for every construct of a .proc file, each with its source span."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from procc.errors import SourceSpan

_NOSPAN = SourceSpan("<none>", 0, 0, 0, 0)


def _node(cls):  # type: ignore[no-untyped-def]
    return dataclass(frozen=True, slots=True)(cls)


# ---- expressions ------------------------------------------------------------------------------


@_node
class Num:
    value: float
    span: SourceSpan = _NOSPAN


@_node
class Str:
    value: str
    span: SourceSpan = _NOSPAN


@_node
class Bool:
    value: bool
    span: SourceSpan = _NOSPAN


@_node
class Name:
    parts: tuple[str, ...]
    span: SourceSpan = _NOSPAN

    @property
    def dotted(self) -> str:
        return ".".join(self.parts)


@_node
class Vector:
    items: tuple["Expr", ...]
    span: SourceSpan = _NOSPAN


@_node
class Rgb:
    hex: str
    span: SourceSpan = _NOSPAN


@_node
class Call:
    name: Name
    args: tuple["Expr", ...]
    kwargs: tuple[tuple[str, "Expr"], ...]
    span: SourceSpan = _NOSPAN


@_node
class BinOp:
    op: str                      # + - * / % ^ == != < <= > >= and or
    left: "Expr"
    right: "Expr"
    span: SourceSpan = _NOSPAN


@_node
class Unary:
    op: str                      # - + not
    operand: "Expr"
    span: SourceSpan = _NOSPAN


@_node
class Cond:
    test: "Expr"
    then: "Expr"
    other: "Expr"
    span: SourceSpan = _NOSPAN


@_node
class Spread:
    """``a ± b``: uniform in [a - b, a + b] per instance."""

    center: "Expr"
    half_width: "Expr"
    span: SourceSpan = _NOSPAN


Expr = Union[Num, Str, Bool, Name, Vector, Rgb, Call, BinOp, Unary, Cond, Spread]


# ---- L-system words ---------------------------------------------------------------------------


@_node
class WModule:
    """A run of module characters (split into modules by the compiler) with optional arguments
    that belong to the last module of the run."""

    text: str
    args: tuple[Expr, ...] | None
    span: SourceSpan = _NOSPAN
    kind: str = "module"         # module | symbol | push | pop | poly_start | poly_end |
    #                              surface | query | at


@_node
class Word:
    items: tuple[WModule, ...]
    span: SourceSpan = _NOSPAN


@_node
class Production:
    pred: Word
    left: Word | None
    right: Word | None
    guard: Expr | None
    successor: Word
    prob: Expr | None
    span: SourceSpan = _NOSPAN


@_node
class RulesBlock:
    kind: str                    # rules | interpret | decompose
    productions: tuple[Production, ...]
    span: SourceSpan = _NOSPAN


@_node
class ChunkItem:
    """``axiom WORD``, ``ignore: WORD``, ``consider: WORD``."""

    key: str
    word: Word
    span: SourceSpan = _NOSPAN


@_node
class DefineItem:
    bindings: tuple[tuple[str, Expr, SourceSpan], ...]
    span: SourceSpan = _NOSPAN


# ---- generic blocks ---------------------------------------------------------------------------


@_node
class Arg:
    """One value of a property, with the separator word written before it (``x``, ``to``...)."""

    value: Expr
    sep: str | None = None


@_node
class Item:
    """``key value value … { block }``; ``key`` is None for a bare value list."""

    key: str | None
    args: tuple[Arg, ...]
    block: "Block | None"
    span: SourceSpan = _NOSPAN
    key_span: SourceSpan = _NOSPAN


@_node
class LoopVar:
    name: str
    start: Expr
    stop: Expr
    span: SourceSpan = _NOSPAN


@_node
class EntryRepeat:
    vars: tuple[LoopVar, ...]
    where: Expr | None
    block: "Block"
    span: SourceSpan = _NOSPAN


Entry = Union[Item, ChunkItem, DefineItem, RulesBlock, EntryRepeat]


@_node
class Block:
    entries: tuple[Entry, ...]
    span: SourceSpan = _NOSPAN


# ---- shapes and statements --------------------------------------------------------------------


@_node
class Modifier:
    key: str                     # at translate rotate scale matrix material texture
    value: Expr
    span: SourceSpan = _NOSPAN


@_node
class ShapeRef:
    name: Name
    span: SourceSpan = _NOSPAN


@_node
class ShapeCall:
    call: Call
    span: SourceSpan = _NOSPAN


@_node
class CsgShape:
    op: str                      # union difference intersection group
    children: tuple["ShapeItem | ShapeRepeat", ...]
    span: SourceSpan = _NOSPAN


Shape = Union[ShapeRef, ShapeCall, CsgShape]


@_node
class ShapeItem:
    shape: Shape
    modifiers: tuple[Modifier, ...]
    span: SourceSpan = _NOSPAN


@_node
class ShapeRepeat:
    vars: tuple[LoopVar, ...]
    where: Expr | None
    children: tuple["ShapeItem | ShapeRepeat", ...]
    span: SourceSpan = _NOSPAN


@_node
class Import:
    path: str
    names: tuple[str, ...] | None
    span: SourceSpan = _NOSPAN


@_node
class ParamRange:
    """``in LO..HI`` after a param's default; the span runs from ``in`` to the end of HI."""

    lo: Expr
    hi: Expr
    span: SourceSpan = _NOSPAN


@_node
class Param:
    name: str
    value: Expr
    overridable: bool            # param (True) or let (False)
    span: SourceSpan = _NOSPAN
    # a param's annotations (docs/language.md, "Params"): `in LO..HI`, `step S`, "description"
    range: ParamRange | None = None
    step: Expr | None = None
    description: str | None = None


@_node
class Formal:
    name: str
    default: Expr | None
    span: SourceSpan = _NOSPAN


@_node
class Decl:
    kind: str                    # lsystem material ifs escape terrain planet cloud rock particles
    #                              cloth ecosystem surface object
    name: str
    formals: tuple[Formal, ...] | None
    body: Block
    span: SourceSpan = _NOSPAN
    name_span: SourceSpan = _NOSPAN


@_node
class SceneStmt:
    body: Block
    span: SourceSpan = _NOSPAN


@_node
class Place:
    item: ShapeItem
    span: SourceSpan = _NOSPAN


@_node
class Repeat:
    vars: tuple[LoopVar, ...]
    where: Expr | None
    body: tuple["Stmt", ...]
    span: SourceSpan = _NOSPAN


Stmt = Union[Import, Param, SceneStmt, Decl, Place, Repeat]


@_node
class Module:
    """One parsed .proc file."""

    path: str
    statements: tuple[Stmt, ...]
    source: str = field(repr=False, default="")
