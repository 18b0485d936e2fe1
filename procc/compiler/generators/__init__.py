"""The generator kinds: each one declared once, next to its builder, and imported on demand.

A generator module (``generators/lsystem.py``, ``generators/terrain.py`` …) declares each kind it
builds with :func:`declare` — its property words with their defaults, the schemas of its
``{ }`` sub-blocks, the properties whose first value is an option word, and the names a
property binds while it is evaluated — and registers the builder with
``@generator("kind")`` (procc/compiler/plugin.py).  The checker's schemas
(compiler/schema.py), the typed property reader's defaults and option words
(compiler/props.py) and the checker's runtime names all come from these declarations.

Importing a module costs little (SciPy is imported by the kernels only when called), but the
registries are still lazy: :data:`KINDS`, ``GENERATORS``, ``EXTERNAL_FUNCS``, ``SHAPE_FUNCS`` and
``SYMBOL_FUNCS`` are :class:`LazyTable` / :class:`LazySet`, and looking up a name that is not
there yet imports the module that :data:`MODULES` says registers it, so `procc check` of a
plant imports only the L-system module; listing a registry imports them all.
``tests/unit/test_generators_registry.py`` checks MODULES against what the modules register.
"""

from __future__ import annotations

import importlib
import threading
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping, Union

#: module -> (generator kinds, expression functions, shape functions, bare symbols)
MODULES: dict[str, tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...], tuple[str, ...]]] = {
    "lsystem": (("lsystem", "surface"), (), (), ()),
    "fractal": (("ifs", "escape"), (), ("heightfield",), ()),
    "terrain": (("terrain", "planet", "cloud", "rock"),
                    ("perlin", "simplex", "fbm", "billow", "ridged", "warp", "diamond_square",
                     "midpoint_displacement", "midpoint1d", "height", "normal"), (),
                    ("perlin", "simplex")),
    "particles": (("particles",), ("sphere_dir",), (), ()),
    "cloth": (("cloth",), (), (), ()),
    "ecosystem": (("ecosystem",), ("image",), (), ()),
    "lightning": (("lightning",), (), (), ()),
}
COLUMNS = ("kinds", "functions", "shapes", "symbols")

_loaded: set[str] = set()
_lock = threading.RLock()     # a language server looks names up from two threads


def load(module: str) -> None:
    """Import one generator module (once; a lookup made while it imports, by the same
    thread, finds the names registered so far; another thread waits for the whole)."""
    if module in _loaded:
        return
    with _lock:
        if module not in _loaded:
            importlib.import_module(f"procc.compiler.generators.{module}")
            _loaded.add(module)


def load_all() -> None:
    """Import every generator module."""
    for module in MODULES:
        load(module)


def _load_owner(column: int, name: object) -> None:
    for module, columns in MODULES.items():
        if name in columns[column] and module not in _loaded:
            load(module)


class LazyTable(dict):  # type: ignore[type-arg]
    """A registry (name -> function) that imports a name's module when it is looked up."""

    def __init__(self, column: str) -> None:
        super().__init__()
        self._column = COLUMNS.index(column)

    def _has(self, key: object) -> bool:
        if not dict.__contains__(self, key):
            _load_owner(self._column, key)
        return dict.__contains__(self, key)

    def __contains__(self, key: object) -> bool:
        return self._has(key)

    def __getitem__(self, key: Any) -> Any:
        self._has(key)
        return dict.__getitem__(self, key)

    def get(self, key: Any, default: Any = None) -> Any:
        return dict.__getitem__(self, key) if self._has(key) else default

    def __iter__(self) -> Iterator[Any]:
        load_all()
        return dict.__iter__(self)

    def __len__(self) -> int:
        load_all()
        return dict.__len__(self)

    def keys(self) -> Any:
        load_all()
        return dict.keys(self)

    def values(self) -> Any:
        load_all()
        return dict.values(self)

    def items(self) -> Any:
        load_all()
        return dict.items(self)


class LazySet(set):  # type: ignore[type-arg]
    """A set of names, some of them added by generator modules (imported on a lookup)."""

    def __contains__(self, key: object) -> bool:
        if not set.__contains__(self, key):
            _load_owner(COLUMNS.index("symbols"), key)
        return set.__contains__(self, key)

    def __iter__(self) -> Iterator[Any]:
        load_all()
        return set.__iter__(self)


# ---- declarations --------------------------------------------------------------------------

#: A block's schema: property word -> None (a plain property) or the schema of its ``{ }`` block.
Schema = dict[str, Union["Schema", None]]


@dataclass(frozen=True)
class Kind:
    """One generator kind as the language sees it.

    ``properties`` maps every property word of the declaration's own block to its default
    (``None``: no fixed default — required, optional, or computed from other properties, as
    the builder says); ``blocks`` gives the schema of the properties that take a ``{ }`` block
    (``erosion { … }``, ``emitter { … }``); ``symbolic`` the properties, in the block or its
    sub-blocks, whose first value is an option word or a reference (``method triangles``,
    ``model tree``) rather than a variable; ``runtime`` the names a property binds while it is
    evaluated, keyed by (block word, property): ``("terrain", "height"): {"x", "z"}``."""

    name: str
    properties: Mapping[str, Any]
    blocks: Mapping[str, Schema] = field(default_factory=dict)
    symbolic: frozenset[str] = frozenset()
    runtime: Mapping[tuple[str, str], frozenset[str]] = field(default_factory=dict)

    @property
    def schema(self) -> Schema:
        return {k: self.blocks.get(k) for k in self.properties}

    @property
    def defaults(self) -> dict[str, Any]:
        return {k: v for k, v in self.properties.items() if v is not None}


def declare(name: str, properties: Mapping[str, Any], *, blocks: Mapping[str, Schema] | None = None,
            symbolic: set[str] | frozenset[str] = frozenset(),
            runtime: Mapping[tuple[str, str], set[str] | frozenset[str]] | None = None) -> Kind:
    """Declare (and register) a generator kind; see :class:`Kind`."""
    blocks = dict(blocks or {})
    unknown = set(blocks) - set(properties)
    if unknown:
        raise ValueError(f"{name}: blocks of undeclared properties {sorted(unknown)}")
    kind = Kind(name, dict(properties), blocks, frozenset(symbolic),
                {k: frozenset(v) for k, v in (runtime or {}).items()})
    KINDS[name] = kind
    return kind


KINDS: dict[str, Kind] = LazyTable("kinds")
