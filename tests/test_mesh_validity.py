"""Meshes that slicers and mesh tools accept: the IFS Menger sponge and every example that is a
solid are exported to STL, OBJ and PLY through the CLI and read back by trimesh, which must find
them watertight, consistently wound, without zero-area faces or duplicate vertices, with the
volume and area that `procc stats --json` reports."""

from __future__ import annotations

import json
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import ROOT, run_procc

trimesh = pytest.importorskip("trimesh")

# The sponge: a cube of side 2 and 20 maps of ratio 1/3 at the non-centre cells.
SPONGE = """\
ifs sponge {
  base box(2)  depth 3
  maps { repeat i in -1..1, j in -1..1, k in -1..1 where abs(i) + abs(j) + abs(k) >= 2 {
    scale 1/3  translate [2 * i / 3, 2 * j / 3, 2 * k / 3] } }
}
place sponge
"""
SPONGE_VOLUME = 8 * (20 / 27) ** 3
SPONGE_AREA = 4 * (2 * (20 / 9) ** 3 + 4 * (8 / 9) ** 3)     # side 2: four times the unit one


@dataclass(frozen=True)
class Case:
    path: Path
    volume: float | None = None     # exact volume, where known
    area: float | None = None       # exact area, where known
    summed: bool = True             # the stats entries are disjoint solids placed as declared
    timeout: float = 120.0


# Every example whose mesh export is a closed solid.  Left out, with the reason:
#   flowering, drape, flag, tablecloth, jelly, balloons: open surfaces (petals, cloth) beside
#     or instead of solids, so the file is not meant to be one solid;
#   bush_family, tree, meadow, fountain, two_body: closed, but each export takes 20 s to 2 min
#     (hundreds of thousands of tubes unioned), and abop_panel, hose, self_thinning, sparkler
#     take longer: the slow tier (SLOW below) checks them;
#   campfire, landscape, mandelbrot, lightning: POV-Ray-only media, clouds, textures or planes;
#   fern, forest, grass_trails, runoff: over the 20 000 000 triangle limit;
#   sponge: its Menger sponge is the case above, and its export and stats take 15 s (its
#     Sierpinski pyramid's corner contacts are covered by tests/unit/test_backend_mesh.py).
EXAMPLES = ("csg", "primitives", "swatch", "lattice", "planet", "pattern", "rock_garden")
# Stats are per placed solid and per generator declaration; their sum is the file's only when
# the solids are disjoint and placed as declared: pattern's boxes overlap its cylinders and
# rock_garden places its declared rocks scaled.
NOT_SUMMED = {"pattern", "rock_garden"}
# The slow tier (PROCC_SLOW=1 scripts/test tests/test_mesh_validity.py): the closed examples
# whose export takes minutes.  Their solids are instanced and scaled: not summed.
SLOW = ("bush_family", "tree", "meadow", "fountain", "two_body", "abop_panel", "hose",
        "self_thinning", "sparkler")


def _cases() -> dict[str, Case]:
    cases = {"ifs_sponge": Case(Path("sponge.proc"), SPONGE_VOLUME, SPONGE_AREA)}
    for name in EXAMPLES:
        cases[name] = Case(ROOT / "examples" / f"{name}.proc", summed=name not in NOT_SUMMED)
    if os.environ.get("PROCC_SLOW"):
        for name in SLOW:
            cases[name] = Case(ROOT / "examples" / f"{name}.proc", summed=False, timeout=1800)
    return cases


CASES = _cases()


def _run(case: Case, tmp: Path) -> tuple[dict[str, Path], dict[str, Any]]:
    """Export STL, OBJ and PLY in one run and take the stats in another, side by side."""
    src = case.path
    if not src.is_absolute():
        src = tmp / src
        src.write_text(SPONGE, encoding="utf-8")
    outs = {fmt: tmp / f"out.{fmt}" for fmt in ("stl", "obj", "ply")}
    args = [str(src)] + [a for p in outs.values() for a in ("-o", str(p))]
    with ThreadPoolExecutor(2) as pool:
        export = pool.submit(run_procc, *args, timeout=case.timeout)
        stats = pool.submit(run_procc, "stats", "--json", str(src), timeout=case.timeout)
        done, report = export.result(), stats.result()
    assert done.returncode == 0, done.stderr
    assert report.returncode == 0, report.stderr
    return outs, json.loads(report.stdout)


def _entries(report: dict[str, Any]) -> list[dict[str, Any]]:
    """The stats entries of solids: placed solids and meshed generator declarations."""
    gens = [o for o in report["objects"] if "watertight" in o]
    return gens + [s for s in report["solids"] if s.get("meshed")]


def _check_file(path: Path, fmt: str) -> Any:
    """The mesh as a slicer sees it (vertices merged by position) after the format's checks."""
    raw = trimesh.load(str(path), force="mesh", process=False)
    if fmt != "stl":                      # STL has no shared vertices to weld
        assert len(np.unique(raw.vertices, axis=0)) == len(raw.vertices), "duplicate vertices"
        assert raw.is_watertight and raw.is_winding_consistent
    m = trimesh.load(str(path), force="mesh")
    assert m.is_watertight, f"{fmt}: not watertight"
    assert m.is_winding_consistent, f"{fmt}: winding not consistent"
    assert len(m.faces) == len(raw.faces), f"{fmt}: loading dropped faces"
    assert np.all(m.area_faces > 0), f"{fmt}: {int(np.sum(m.area_faces == 0))} zero-area faces"
    assert m.volume > 0
    return m


@pytest.mark.parametrize("name", list(CASES))
def test_exported_solid_is_valid_for_mesh_tools(name: str, tmp_path: Path) -> None:
    case = CASES[name]
    outs, report = _run(case, tmp_path)
    entries = _entries(report)
    assert entries, "stats report no solid"
    assert all(e["watertight"] is True for e in entries), [e["name"] for e in entries
                                                           if not e["watertight"]]
    total_volume = sum(e["volume"] for e in entries)
    total_area = sum(e["area"] for e in entries)
    for fmt, path in outs.items():
        m = _check_file(path, fmt)
        if case.volume is not None:
            assert m.volume == pytest.approx(case.volume, rel=1e-6)
            assert total_volume == pytest.approx(case.volume, rel=1e-9)
        if case.area is not None:
            assert m.area == pytest.approx(case.area, rel=1e-6)
            assert total_area == pytest.approx(case.area, rel=1e-9)
        if case.summed:
            assert m.volume == pytest.approx(total_volume, rel=1e-6)
            assert m.area == pytest.approx(total_area, rel=1e-6)
