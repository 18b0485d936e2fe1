"""The generator modules, imported only when something they register is first looked up.

Each ``gen_*`` module registers its builders (``@generator("kind")``), its expression
functions (``EXTERNAL_FUNCS``), shape functions (``SHAPE_FUNCS``) and bare symbols
(``SYMBOL_FUNCS``) when it is imported.  Importing all of them costs most of a second (SciPy),
so the registries are :class:`LazyTable` / :class:`LazySet`: looking up a name that is not
there yet imports the module that :data:`MODULES` says registers it, and listing a registry
imports them all.  ``tests/unit/test_generators_registry.py`` checks MODULES against what the
modules really register.
"""

from __future__ import annotations

import importlib
from typing import Any, Iterator

#: module -> (generator kinds, expression functions, shape functions, bare symbols)
MODULES: dict[str, tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...], tuple[str, ...]]] = {
    "gen_lsystem": (("lsystem", "surface"), (), (), ()),
    "gen_fractal": (("ifs", "escape"), (), ("heightfield",), ()),
    "gen_terrain": (("terrain", "planet", "cloud", "rock"),
                    ("perlin", "simplex", "fbm", "billow", "ridged", "warp", "diamond_square",
                     "midpoint_displacement", "midpoint1d"), (), ("perlin", "simplex")),
    "gen_particles": (("particles",), ("sphere_dir",), (), ()),
    "gen_cloth": (("cloth",), (), (), ()),
    "gen_ecosystem": (("ecosystem",), ("image",), (), ()),
    "gen_lightning": (("lightning",), (), (), ()),
}
COLUMNS = ("kinds", "functions", "shapes", "symbols")

_loaded: set[str] = set()


def load(module: str) -> None:
    """Import one generator module (once)."""
    if module not in _loaded:
        _loaded.add(module)
        importlib.import_module(f"procc.compiler.{module}")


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
