"""The layers of procc and what each may import (docs/architecture.md): a test that fails when
a module imports across a forbidden edge, at the top of a file or inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "procc"


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = f.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def imports_of(path: Path) -> set[str]:
    """Every procc module ``path`` imports (``from procc.compiler import ir`` gives both
    procc.compiler and procc.compiler.ir)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "procc"}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "procc":
            found.add(node.module)
            found |= {f"{node.module}.{a.name}" for a in node.names}
    return found


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


# (layer, what it must not import, except) — see docs/architecture.md
RULES = [
    ("procc.compiler.kernels", "procc", ("procc.compiler.kernels",)),
    ("procc.dsl", "procc.compiler", ()),
    ("procc.dsl", "procc.backends", ()),
    ("procc.backends", "procc.compiler", ("procc.compiler", "procc.compiler.ir")),
    ("procc.compiler", "procc.backends", ()),
    ("procc.compiler", "procc.api", ()),
    ("procc.compiler", "procc.cli", ()),
    ("procc.compiler", "procc.renderers", ()),
    ("procc.errors", "procc", ("procc.errors",)),
    ("procc.settings", "procc", ("procc.settings", "procc.limits")),
    ("procc.meshing", "procc", ("procc.compiler", "procc.compiler.ir", "procc.errors")),
    ("procc.sandbox", "procc", ("procc.sandbox", "procc.errors", "procc.settings", "procc.dsl",
                                "procc.dsl.imports")),
    ("procc.files", "procc", ("procc.files", "procc.errors")),
]


@pytest.mark.parametrize(("layer", "banned", "allowed"), RULES)
def test_no_module_imports_across_a_forbidden_edge(layer: str, banned: str,
                                                   allowed: tuple[str, ...]) -> None:
    bad = []
    for name, path in _modules().items():
        if not _under(name, layer):
            continue
        for dep in sorted(imports_of(path)):
            if _under(dep, banned) and not any(dep == a or _under(dep, a) and
                                               a != "procc.compiler" for a in allowed):
                bad.append(f"{name} imports {dep}")
    assert bad == []


def test_the_rules_see_imports_inside_functions(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from procc.backends.pov import df3_bytes\n")
    assert "procc.backends.pov" in imports_of(f)
