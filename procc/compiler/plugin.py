"""The plug-in API of the evaluator: what a generator module uses to register itself and
what its builder sees.

A generator module declares each kind it builds (``declare(...)``, compiler/generators/) and
registers its builder with ``@generator("kind")``; the evaluator calls the builder with a
:class:`GenContext` once per distinct set of arguments and gets a :class:`Built` back.  The
context's ``props`` reads the declaration's block with the kind's declared defaults.
Shape functions (``heightfield(...)`` in a place) register in ``SHAPE_FUNCS``.  The tables are
lazy (see compiler/generators/__init__.py): a lookup imports the module that registers the name.
"""

from __future__ import annotations

import contextvars
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from procc.compiler import ir
from procc.compiler.expr import Value
from procc.compiler.generators import KINDS, LazyTable
from procc.compiler.props import Props
from procc.compiler.schema import SYMBOLIC
from procc.compiler.scope import ChainResolver, DeclInstance
from procc.dsl import ast
from procc.errors import SourceSpan, check_memory
from procc.settings import Options, decl_rng, derive_rng

if TYPE_CHECKING:
    from procc.compiler.evaluate import Evaluator


@dataclass
class Built:
    """What a generator builder returns: geometry plus statistics for `procc stats`."""

    placed: ir.Placed
    stats: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)   # e.g. the derived word, for `dump`


#: The evaluator of the scene being built (set by Evaluator.run): what an expression function
#: that needs a built object, such as height(terrain, x, z), builds it with.
EVALUATING: contextvars.ContextVar["Evaluator | None"] = contextvars.ContextVar(
    "procc_evaluating", default=None)

Builder = Callable[["GenContext"], Built]
GENERATORS: dict[str, Builder] = LazyTable("kinds")     # filled by the gen_* modules


def generator(kind: str) -> Callable[[Builder], Builder]:
    """Register the builder of ``kind`` (a kind its module has declared)."""
    if not dict.__contains__(KINDS, kind):
        raise ValueError(f"generator '{kind}' is not declared: declare it first (declare(...))")

    def deco(fn: Builder) -> Builder:
        GENERATORS[kind] = fn
        return fn
    return deco


@dataclass
class GenContext:
    """What a builder sees: its declaration, resolver with formals bound, rng and options."""

    ev: Evaluator
    inst: DeclInstance
    resolver: ChainResolver
    rng: np.random.Generator
    props: Props

    def __post_init__(self) -> None:
        self.reads_clock = False        # the builder asked for the frame: rebuilt every frame
        kind = KINDS[self.decl.kind]
        self.props.symbolic = SYMBOLIC | kind.symbolic
        self.props.defaults = kind.defaults

    @property
    def decl(self) -> ast.Decl:
        return self.inst.ref.decl

    @property
    def name(self) -> str:
        return self.inst.key()

    @property
    def options(self) -> Options:
        return self.ev.options

    def material(self, value: Value, span: SourceSpan) -> str:
        return self.ev.material_name(value, span)

    def new_asset(self, suffix: str) -> str:
        """A file name for one of this object's assets (``tree_texture.png``, ``fog.df3``): the
        object's name made safe for a file, plus ``suffix``, numbered when already taken.
        Encoding a medium's density is the POV backend's work: the IR keeps the array."""
        stem = self.inst.file_stem()
        taken = self.ev.asset_names
        name, n = stem + suffix, 2
        while name in taken:
            name, n = f"{stem}_{n}{suffix}", n + 1
        taken.add(name)
        return name

    def stream(self, *names: str) -> np.random.Generator:
        """A stream of this declaration's own, apart from ``rng`` (``ctx.stream("box")``)."""
        return derive_rng(self.ev.options.seed, self.inst.ref.qualified, *names)

    def fresh_rng(self) -> np.random.Generator:
        """A new generator in the state ``rng`` started in (its `seed N` included)."""
        member = self.inst.member if self.inst.member is not None else (
            self.props.int("seed") if self.props.has("seed") else None)
        return decl_rng(self.ev.options.seed, self.inst.ref.qualified, member)

    def budget(self, nbytes: float, span: SourceSpan | None = None, lower: str | None = None,
               what: str | None = None) -> None:
        """Refuse, before allocating, work estimated at ``nbytes`` bytes when that passes the
        ``--max-memory`` limit: "terrain 't' would need about N MiB, more than the limit of
        M MiB" at ``span`` (the declaration's name when None), with "lower ``lower``" as the
        hint.  Runs in check mode too, so `procc check` refuses what a build would."""
        check_memory(nbytes, what or f"{self.decl.kind} '{self.decl.name}'",
                     self.ev.options.max_memory, span or self.decl.name_span, lower)

    @property
    def frame(self) -> int:
        """The frame this build shows (0 in a still)."""
        self.reads_clock = True
        return int(self.ev.timeline["frame"])

    @property
    def frames(self) -> int:
        """The animation's frame count (1: a still)."""
        self.reads_clock = True
        return int(self.ev.timeline["frames"])

    @property
    def time(self) -> float:
        """The time this build shows, in seconds (frame / fps)."""
        return self.frame / float(self.ev.timeline["fps"])

    @property
    def length(self) -> float:
        """The animation's length in seconds, last frame / fps (0 in a still): what a
        simulation runs for when its block does not say `duration`."""
        return (self.frames - 1) / float(self.ev.timeline["fps"])

    def session(self, key: tuple[Any, ...], make: Callable[[], Any],
                fresh: Callable[[Any], bool] | None = None) -> Any:
        """State this object keeps from one frame of an animation to the next (a simulation
        run on to the frame's time): made by ``make()`` at the first frame, or again when
        ``fresh(state)`` says it cannot serve this frame; a still has no session."""
        store = self.ev.options.session
        if store is None:
            return make()
        full = (self.inst.ref.qualified, self.name, *key)
        state = store.get(full)
        if state is None or (fresh is not None and not fresh(state)):
            state = store[full] = make()
        return state

    @property
    def checking(self) -> bool:
        """Check mode: read and validate every property, then return :meth:`stand_in`."""
        return self.ev.options.check_only

    def stand_in(self, material: str | None = None) -> Built:
        """What a builder returns in check mode instead of running its kernel: no geometry,
        no statistics, ``extra["checked"]`` set (consumers needing the real result stop)."""
        return Built(ir.Placed(ir.Group(()), material=material, name=self.name,
                               origin=self.decl.span), {}, {"checked": True})


class Unbuilt(Exception):
    """Raised in check mode by a builder that needs the real result of a generator that was
    only checked (a stand-in): the builder stops there, having checked what it read."""


SHAPE_FUNCS: dict[str, Callable[[Evaluator, ast.Call, Any], ir.Placed]] = LazyTable("shapes")
