"""`place X on TERRAIN count N …`: exact counts, spacing, limits, alignment and variants; and
`place X on OBJECT …` on any declared object's surface."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

import procc
from procc.compiler import ir
from conftest import ProcFile, run_procc

BASE = """\
terrain hills {
  size [40, 6, 40]  resolution 65
  height 0.5 + 0.5 * sin(x * 360) * cos(z * 180)
}
lsystem bush {
  axiom F
  iterations 3
  angle 25
  rules {
    F -> F[+F]F[-F]F : 0.5
    F -> F[+F]F : 0.5
  }
  step 0.15
}
place hills
"""


def _points(scene: ir.Scene) -> np.ndarray:
    """The positions of every scattered copy (the translation of each instance)."""
    out = []
    for o in scene.objects:
        if isinstance(o.shape, ir.Group):
            for c in o.shape.children:
                if isinstance(c.shape, ir.InstanceBatch):
                    out.extend(c.shape.transforms[:, :3, 3])
                elif isinstance(c.shape, ir.Sphere):
                    out.append(c.transform[:3, 3])
    return np.array(out)


def test_exact_count_spacing_and_slope(proc_file: ProcFile, tmp_path: Path) -> None:
    path = proc_file(BASE + "place bush on hills count 30 spacing 3 slope [0, 35]\n")
    scene = procc.build(str(path))
    pts = _points(scene)
    assert pts.shape == (30, 3)
    d = min(math.dist(a[[0, 2]], b[[0, 2]]) for a, b in itertools.combinations(pts, 2))
    assert d >= 3.0
    terrain = next(s for s in scene.stats if s.get("kind") == "terrain")
    assert terrain["name"] == "hills"
    stats = next(s for s in scene.stats if s.get("kind") == "scatter")
    assert (stats["name"], stats["count"]) == ("bush on hills", 30)
    done = run_procc("stats", "scene.proc", "--json", cwd=tmp_path)
    entry = next(o for o in json.loads(done.stdout)["objects"] if o["kind"] == "scatter")
    assert entry["count"] == 30


def test_copies_stand_on_the_ground_within_the_height_band(proc_file: ProcFile,
                                                           tmp_path: Path) -> None:
    path = proc_file(BASE + "place sphere(0.3) on hills count 12 height [0.8, 1]\n"
                     "place box([1, 1, 1]) at [0, height(hills, 3, 4), 0]\n")
    scene = procc.build(str(path))
    pts = _points(scene)
    assert len(pts) == 12
    from procc.compiler.plugin import EVALUATING  # noqa: F401  (the sampler is on the build)
    ev = procc.api.evaluator(str(path))
    ev.run()
    sampler = ev.built["hills"].extra["sampler"]
    ys = sampler.height(pts[:, 0], pts[:, 2])
    assert np.allclose(pts[:, 1], ys)
    lo, hi = sampler.heights.min(), sampler.heights.max()
    assert np.all((ys - lo) / (hi - lo) >= 0.8 - 1e-12)


def test_variants_are_different_members(proc_file: ProcFile, tmp_path: Path) -> None:
    path = proc_file(BASE + "place bush on hills count 20 variants 3\n")
    scene = procc.build(str(path))
    refs = {c.shape.ref for o in scene.objects if isinstance(o.shape, ir.Group)
            for c in o.shape.children if isinstance(c.shape, ir.InstanceBatch)}
    assert refs == {"bush(seed=0)", "bush(seed=1)", "bush(seed=2)"}
    shapes = {scene.declarations[r].shape.__repr__()[:4000] for r in refs}
    assert len(shapes) == 3                       # three different bushes
    assert len(_points(scene)) == 20


def test_align_tilts_copies_to_the_normal(proc_file: ProcFile, tmp_path: Path) -> None:
    path = proc_file(BASE.replace("sin(x * 360) * cos(z * 180)", "x") +
                     "place bush on hills count 5 align on\n")
    scene = procc.build(str(path))
    batch = next(c.shape for o in scene.objects if isinstance(o.shape, ir.Group)
                 for c in o.shape.children if isinstance(c.shape, ir.InstanceBatch))
    up = batch.transforms[:, :3, 1]                 # where each copy's y axis points
    want = np.array([-6 / 40, 1.0, 0.0]) / math.hypot(6 / 40, 1.0)   # the ramp's normal
    assert np.allclose(up, want, atol=1e-6)


@pytest.mark.parametrize("line, message", [
    ("place bush count 5\n", "'count' scatters copies: it needs `on TERRAIN`"),
    ("place bush on 3 count 5\n", "`on` takes a terrain or a declared object, not "),
    ("place bush on hills\n", "`on` needs the number of copies: count N"),
    ("place bush on hills count 500 spacing 5\n", "cannot scatter 500 copies on 'hills': only"),
    ("place sphere(1) on hills count 3 variants 2\n", "variants makes members of a stochastic"),
    ("place bush on hills count 3 slope [40, 10]\n", "'slope' takes [low, high]"),
])
def test_scatter_errors(proc_file: ProcFile, tmp_path: Path, line: str, message: str) -> None:
    proc_file(BASE + line)
    done = run_procc("scene.proc", "-o", "s.pov", cwd=tmp_path, timeout=120)
    assert done.returncode == 1 and message in done.stderr, done.stderr
    assert "scene.proc:16:" in done.stderr and "^" in done.stderr


SLAB = """ifs slab { base box(4)  depth 1  maps { scale [0.5, 0.125, 0.5] } }
place slab
"""


def _on_slab(points: np.ndarray) -> np.ndarray:
    """How far each point is from the surface of the box 2 x 0.5 x 2 around the origin."""
    half = np.array([1.0, 0.25, 1.0])
    q = np.abs(points) - half
    return np.abs(np.where(np.all(q <= 0, axis=1), q.max(axis=1),
                           np.linalg.norm(np.maximum(q, 0), axis=1)))


def test_copies_on_a_declared_object_lie_on_its_surface(proc_file: ProcFile,
                                                        tmp_path: Path) -> None:
    path = proc_file(SLAB + "place sphere(0.01) on slab count 200 spacing 0.1\n")
    scene = procc.build(str(path))
    pts = _points(scene)
    assert pts.shape == (200, 3)
    assert _on_slab(pts).max() < 1e-9
    d = min(math.dist(a, b) for a, b in itertools.combinations(pts, 2))
    assert d >= 0.1
    # uniform by area: the top and bottom are 8 of the 12 square units of surface
    flat = np.isclose(np.abs(pts[:, 1]), 0.25)
    assert 0.55 < flat.mean() < 0.8
    stats = next(s for s in scene.stats if s.get("kind") == "scatter")
    assert (stats["name"], stats["count"]) == ("sphere on slab", 200)


def test_slope_and_height_pick_parts_of_an_object(proc_file: ProcFile, tmp_path: Path) -> None:
    top = procc.build(str(proc_file(SLAB + "place sphere(0.01) on slab count 50 slope [0, 10]\n")))
    assert np.allclose(_points(top)[:, 1], 0.25)
    under = procc.build(str(proc_file(SLAB + "place sphere(0.01) on slab count 50 "
                                             "slope [170, 180]\n")))
    assert np.allclose(_points(under)[:, 1], -0.25)
    sides = procc.build(str(proc_file(SLAB + "place sphere(0.01) on slab count 50 "
                                             "slope [80, 100] height [0.5, 1]\n")))
    p = _points(sides)
    assert np.all((np.isclose(np.abs(p[:, 0]), 1) | np.isclose(np.abs(p[:, 2]), 1)))
    assert np.all(p[:, 1] >= 0.0)


def test_align_on_an_object_follows_its_faces(proc_file: ProcFile, tmp_path: Path) -> None:
    path = proc_file(SLAB + "place cone(0.1, 0.02, 0) on slab count 40 align on\n")
    scene = procc.build(str(path))
    copies = [c for o in scene.objects if isinstance(o.shape, ir.Group)
              for c in o.shape.children if isinstance(c.shape, ir.Cone)]
    assert len(copies) == 40
    for c in copies:
        at, up = c.transform[:3, 3], c.transform[:3, 1]
        q = np.abs(at) - np.array([1.0, 0.25, 1.0])
        face = np.argmax(q)                          # the face the copy stands on
        want = np.zeros(3)
        want[face] = np.sign(at[face])
        assert np.allclose(up, want, atol=1e-9)


def test_a_group_moves_an_object_and_its_cover_together(proc_file: ProcFile,
                                                        tmp_path: Path) -> None:
    path = proc_file("ifs slab { base box(4)  depth 1  maps { scale [0.5, 0.125, 0.5] } }\n"
                     "place group {\n  slab\n  sphere(0.01) on slab count 30\n} at [5, 1, 0]\n")
    scene = procc.build(str(path))
    (g,) = scene.objects
    cover = next(c for c in g.shape.children if isinstance(c.shape, ir.Group))
    pts = np.array([(g.transform @ c.transform)[:3, 3] for c in cover.shape.children])
    assert pts.shape == (30, 3)
    assert _on_slab(pts - np.array([5.0, 1.0, 0.0])).max() < 1e-9


def test_too_many_copies_on_an_object_is_a_located_error(proc_file: ProcFile,
                                                         tmp_path: Path) -> None:
    proc_file(SLAB + "place sphere(0.01) on slab count 500 spacing 0.5\n")
    done = run_procc("scene.proc", "-o", "s.pov", cwd=tmp_path, timeout=120)
    assert done.returncode == 1
    assert "scene.proc:3:34: error: cannot scatter 500 copies on 'slab': only" in done.stderr
