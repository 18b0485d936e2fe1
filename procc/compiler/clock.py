"""Which declarations change from one frame of an animation to the next.

A declaration depends on the clock when its body, its formals' defaults, or anything they name
(params, lets, other declarations, members of imported modules, followed to the end) uses the
name ``frame`` or ``time`` — unless a param or declaration of that name hides it.  The frames of
an animation reuse the build of a declaration that does not (with the same arguments), so a
terrain under a flying camera is built once, not once per frame.
"""

from __future__ import annotations

import dataclasses
import hashlib
from typing import Any, Iterator

from procc.compiler.expr import CLOCK_NAMES
from procc.compiler.scope import ModuleScope
from procc.dsl import ast


def _names(node: Any) -> Iterator[ast.Name]:
    """Every Name under an AST node (any field, tuples of them included)."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, ast.Name):
            yield n
        elif isinstance(n, (tuple, list)):
            stack.extend(n)
        elif dataclasses.is_dataclass(n) and not isinstance(n, type):
            stack.extend(getattr(n, f.name) for f in dataclasses.fields(n)
                         if f.name != "span" and not f.name.endswith("_span"))


class ClockUse:
    """Answers, once per declaration, whether it depends on ``frame`` or ``time``."""

    def __init__(self) -> None:
        self._known: dict[tuple[str, str], bool] = {}

    def declaration(self, decl: ast.Decl, scope: ModuleScope) -> bool:
        return self._item(("decl", decl.name), decl, scope)

    def _item(self, key: tuple[str, str], node: Any, scope: ModuleScope) -> bool:
        full = (scope.path, f"{key[0]}:{key[1]}")
        if full in self._known:
            return self._known[full]
        self._known[full] = False            # a cycle adds nothing: assume not, settle below
        found = any(self._name(n, scope) for n in _names(node))
        self._known[full] = found
        return found

    def _name(self, n: ast.Name, scope: ModuleScope) -> bool:
        hit = resolve(n, scope)
        if hit is None:
            return n.parts[0] in CLOCK_NAMES
        key, node, where = hit
        return self._item(key, node, where)


def resolve(n: ast.Name, scope: ModuleScope
            ) -> tuple[tuple[str, str], Any, ModuleScope] | None:
    """The module-level item a name refers to: its kind and name (``("param", "n")``,
    ``("decl", "tree")``), its node and the scope it is in, members of imported modules
    followed to the end; None for anything else (a builtin, a local, ``frame`` or ``time``)."""
    head = n.parts[0]
    if head in scope.params:
        return ("param", head), scope.params[head].value, scope
    if head in scope.decls:
        return ("decl", head), scope.decls[head], scope
    if head in scope.namespaces and len(n.parts) > 1:
        return resolve(ast.Name(n.parts[1:], n.span), scope.scope_of(scope.namespaces[head]))
    if head in scope.imported:
        path, member = scope.imported[head]
        return resolve(ast.Name((member, *n.parts[1:]), n.span), scope.scope_of(path))
    return None


def fingerprint(decl: ast.Decl, scope: ModuleScope, *extra: Any) -> str:
    """A digest of a declaration and of everything it names, followed to the end (params,
    lets, declarations, members of imported modules), spans included, and of ``extra``: two
    builds of one instance whose digests are equal build the same (the files it reads aside:
    procc watch forgets every build when one of those changes)."""
    seen: dict[tuple[str, ...], str] = {}
    todo: list[tuple[tuple[str, str], Any, ModuleScope]] = [(("decl", decl.name), decl, scope)]
    while todo:
        key, node, where = todo.pop()
        full = (where.path, *key)
        if full in seen:
            continue
        seen[full] = repr(node)
        todo += [hit for n in _names(node) if (hit := resolve(n, where)) is not None]
    text = repr((sorted(seen.items()), extra))
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()