"""The lazy generator registries: MODULES says truly what each module registers, and a scene
imports only the generator modules it uses."""

from __future__ import annotations

import subprocess
import sys

from procc.compiler import generators
from procc.compiler.plugin import GENERATORS, SHAPE_FUNCS
from procc.compiler.expr import EXTERNAL_FUNCS, SYMBOL_FUNCS
from conftest import ROOT

STATIC_SYMBOLS = {"sphere", "box", "cylinder", "cone", "torus", "plane", "mesh", "disc", "point",
                  "heightfield", "spheres", "trails", "blobs", "self", "surface_of"}


def _by_module(table: dict) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for name, fn in table.items():
        out.setdefault(fn.__module__.rsplit(".", 1)[-1], set()).add(name)
    return out


def test_modules_table_matches_what_the_modules_register() -> None:
    generators.load_all()
    for column, table in (("kinds", GENERATORS), ("functions", EXTERNAL_FUNCS),
                          ("shapes", SHAPE_FUNCS)):
        i = generators.COLUMNS.index(column)
        declared = {m: set(cols[i]) for m, cols in generators.MODULES.items() if cols[i]}
        assert _by_module(table) == declared, column
    added = set(SYMBOL_FUNCS) - STATIC_SYMBOLS
    assert added == {s for cols in generators.MODULES.values() for s in cols[3]}


def _imported_after(code: str) -> set[str]:
    run = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sys.modules))"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr
    return set(run.stdout.split())


def test_a_plant_scene_imports_only_the_lsystem_generator() -> None:
    mods = _imported_after("import procc\nprocc.check('examples/tree.proc')")
    gens = {m.rsplit(".", 1)[-1] for m in mods if m.startswith("procc.compiler.generators.")}
    assert gens == {"lsystem"}
    assert "scipy.sparse" not in mods


def test_an_expression_imports_no_generator_until_it_needs_one() -> None:
    plain = _imported_after("from procc.cli import main\nmain(['eval', '1 + 2'])")
    assert not [m for m in plain if m.startswith("procc.compiler.generators.")]
    noise = _imported_after("from procc.cli import main\nmain(['eval', 'perlin(0.5, 0.25, 0.125)'])")
    assert "procc.compiler.generators.terrain" in noise


def test_the_formats_table_lists_the_mesh_backends_formats() -> None:
    from procc import api, formats
    from procc.backends import mesh
    assert {f.ext for f in formats.FORMATS.values() if f.mesh} == set(mesh.FORMATS)
    assert api.FORMATS == tuple(formats.FORMATS)
    assert [f.ext for f in formats.FORMATS.values() if f.assets] == ["pov"]
