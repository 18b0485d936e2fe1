"""IFS and escape-time fractals through the language: published values (shared/reference/VALUES.md)
reproduced from .proc text, error messages with spans, and the shapes each construct emits."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import procc
import procc.compiler.generators  # noqa: F401  (registers the builders before `check`)
from procc.compiler import ir
from procc.compiler.kernels import escape as E
from procc.errors import EvalError, LimitExceeded

LOG = math.log
EXACT_DIM = {
    "cantor": LOG(2) / LOG(3), "koch_curve": LOG(4) / LOG(3),
    "sierpinski_triangle": LOG(3) / LOG(2), "sierpinski_carpet": LOG(8) / LOG(3),
    "sierpinski_pyramid": 2.0, "menger_sponge": LOG(20) / LOG(3),
}
MANDELBROT_AREA = 1.5065918849                     # Förstemann 2012
FERN = """ifs fern {
  maps2d {
    [0, 0, 0, 0.16, 0, 0]               p 0.01
    [0.85, 0.04, -0.04, 0.85, 0, 1.6]   p 0.85
    [0.2, -0.26, 0.23, 0.22, 0, 1.6]    p 0.07
    [-0.15, 0.28, 0.26, 0.24, 0, 0.44]  p 0.07
  }
  points 200000  method chaos  point_radius 0.001
}
place fern
"""


def _write(tmp_path: Path, text: str, name: str = "f.proc") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _stats(tmp_path: Path, text: str, **kw: object) -> dict[str, dict]:
    scene = procc.build(_write(tmp_path, text), **kw)
    return {s["name"]: s for s in scene.stats}


def _stdlib(tmp_path: Path, call: str) -> dict:
    st = _stats(tmp_path, f'import "fractals"\nplace fractals.{call}\n')
    (only,) = st.values()
    return only


# ---- dimensions ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(EXACT_DIM))
def test_stdlib_similarity_dimension(tmp_path: Path, name: str) -> None:
    level = "(level: 2)" if name == "menger_sponge" else ""
    st = _stdlib(tmp_path, name + level)
    assert st["kind"] == "ifs"
    assert st["similarity_dimension"] == pytest.approx(EXACT_DIM[name], abs=1e-6)


def test_fern_is_not_a_similarity(tmp_path: Path) -> None:
    st = _stdlib(tmp_path, "barnsley_fern(n: 2000)")
    assert st["similarity_dimension"] is None and st["points"] == 2000


@pytest.mark.parametrize("name", ["cantor", "koch_curve", "sierpinski_triangle",
                                  "sierpinski_pyramid", "sierpinski_carpet", "menger_sponge"])
def test_stdlib_box_counting_dimension(tmp_path: Path, name: str) -> None:
    st = _stdlib(tmp_path, name)
    assert st["box_dimension"] == pytest.approx(EXACT_DIM[name], abs=0.03)
    lo, hi = st["box_sizes"]
    assert 0 < lo < hi <= 0.2


def test_box_dimension_of_box_constructions_is_counted_on_cells(tmp_path: Path) -> None:
    # a box base and axis-aligned maps: the count runs on the cells of the deepest level with at
    # most 4 M cells (Menger: level 5, boxes from 1/243 to 1/81), whatever depth is drawn
    st = _stdlib(tmp_path, "menger_sponge(level: 1)")
    assert st["box_sizes"] == pytest.approx([1 / 243, 1 / 81])
    assert st["box_dimension"] == pytest.approx(EXACT_DIM["menger_sponge"], abs=0.03)
    # the carpet lies in z = 0: counted in the plane, 8^7 cells, boxes from 3^-7 to 3^-6
    st = _stdlib(tmp_path, "sierpinski_carpet(level: 2)")
    assert st["box_sizes"] == pytest.approx([3.0**-7, 3.0**-6])
    assert st["box_dimension"] == pytest.approx(EXACT_DIM["sierpinski_carpet"], abs=0.01)
    # Cantor dust (4 corner maps of ratio 1/3 in the plane): a sparse lattice, level 9
    dust = ("ifs d { base box([1, 1, 0.1])  depth 2\n  maps { repeat i in -1..1, j in -1..1 "
            "where abs(i) == 1 and abs(j) == 1 {\n    scale 1/3  translate [i/3, j/3, 0] } } }\n"
            "place d\n")
    st = _stats(tmp_path, dust)["d"]
    assert st["box_sizes"] == pytest.approx([3.0**-9, 3.0**-8])
    assert st["box_dimension"] == pytest.approx(LOG(4) / LOG(3), abs=0.01)
    # a turned map makes the cells non-axis-aligned: back to chaos-game points
    text = ("ifs t { base box(1)  depth 2\n  maps {\n    scale 1/2  rotate [0, 0, 30]\n"
            "    scale 1/2  translate [0.5, 0, 0]\n    scale 1/2  translate [0, 0.5, 0] } }\n"
            "place t\n")
    st = _stats(tmp_path, text)["t"]
    assert st["box_dimension"] is not None and st["box_sizes"][0] > 1e-3   # cells: 2^-13


# ---- Menger sponge: copies, POV size, volume and area through manifold ------------------------


def test_menger_level3_is_one_declared_box_instanced(tmp_path: Path) -> None:
    scene = procc.build(_write(tmp_path, 'import "fractals"\nplace fractals.menger_sponge\n'))
    (st,) = scene.stats
    assert st["copies"] == 8000 and st["depth"] == 3
    assert st["bbox"] == [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]]
    decl = scene.declarations["fractals.menger_sponge"].shape
    assert isinstance(decl, ir.InstanceBatch) and decl.transforms.shape == (8000, 4, 4)
    assert isinstance(scene.declarations[decl.ref].shape, ir.Box)
    # every copy is a cube of side 1/27 at the centre of an occupied level-3 cell
    lin = decl.transforms[:, :3, :3]
    assert np.allclose(lin, np.eye(3) / 27)
    cells = np.rint(decl.transforms[:, :3, 3] * 27).astype(int)   # centres in units of 1/27
    assert len(np.unique(cells, axis=0)) == 8000
    pov = procc.emit(scene, "pov").decode()
    assert pov.count("box {") == 1 and pov.count("object { D_") == 8001
    assert len(pov) < 1_500_000


@pytest.mark.parametrize("level", [1, 2])
def test_menger_volume_and_area_meshed_by_manifold(tmp_path: Path, level: int) -> None:
    mesh = pytest.importorskip("procc.backends.mesh", reason="the mesh backend is not available")
    scene = procc.build(_write(tmp_path, f'import "fractals"\n'
                                         f'place fractals.menger_sponge(level: {level})\n'))
    st = mesh.mesh_stats(scene)
    assert st["volume"] == pytest.approx((20 / 27) ** level, rel=1e-9)
    assert st["surface_area"] == pytest.approx(2 * (20 / 9) ** level + 4 * (8 / 9) ** level,
                                               rel=1e-9)


# ---- Koch snowflake area -----------------------------------------------------------------------


def _shoelace(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


@pytest.mark.parametrize("level", [0, 1, 2, 4])
def test_koch_snowflake_area(tmp_path: Path, level: int) -> None:
    ev = procc.evaluator(_write(tmp_path, f'import "fractals"\n'
                                          f'place fractals.koch_snowflake(level: {level})\n'))
    (built,) = ev.built.values()
    turtle = built.extra["turtle"]          # the drawn segments, in drawing order
    assert len(turtle.starts) == 3 * 4 ** level
    assert np.allclose(turtle.ends[-1], 0.0, atol=1e-9)        # the outline closes
    assert np.allclose(np.linalg.norm(turtle.ends - turtle.starts, axis=1), 3.0 ** -level)
    exact = math.sqrt(3) / 4 * (1 + 0.6 * (1 - (4 / 9) ** level))
    assert _shoelace(turtle.starts[:, :2]) == pytest.approx(exact, rel=1e-9)
    assert exact <= 2 * math.sqrt(3) / 5                        # the limit 0.6928203


# ---- chaos game: the Barnsley fern -------------------------------------------------------------


def test_fern_bounds_and_points_in_the_plane(tmp_path: Path) -> None:
    scene = procc.build(_write(tmp_path, FERN))
    (st,) = scene.stats
    (lo, hi) = st["bbox"]
    r = 0.001
    assert lo[0] + r == pytest.approx(-2.182, abs=0.03) and hi[0] - r == pytest.approx(2.656,
                                                                                         abs=0.03)
    assert lo[1] + r == pytest.approx(0.0, abs=0.08) and hi[1] - r == pytest.approx(9.998,
                                                                                     abs=0.03)
    batch = scene.declarations["fern"].shape
    assert isinstance(batch, ir.SphereBatch) and batch.centers.shape == (200_000, 3)
    assert np.all(batch.centers[:, 2] == 0.0) and np.all(batch.radii == r)


def test_chaos_game_is_deterministic_and_follows_the_seed(tmp_path: Path) -> None:
    text = FERN.replace("points 200000", "points 500")
    a = procc.build(_write(tmp_path, text)).declarations["fern"].shape.centers
    b = procc.build(_write(tmp_path, text)).declarations["fern"].shape.centers
    c = procc.build(_write(tmp_path, text), seed=5).declarations["fern"].shape.centers
    assert np.array_equal(a, b) and not np.array_equal(a, c)


# ---- errors ------------------------------------------------------------------------------------


def test_contractivity_error_names_the_map_and_its_norm(tmp_path: Path) -> None:
    text = ("ifs bad {\n  base box(1)\n  maps {\n    scale 0.5\n"
            "    scale 1.25  rotate [0, 0, 30]\n  }\n}\nplace bad\n")
    with pytest.raises(EvalError) as err:
        procc.build(_write(tmp_path, text))
    e = err.value
    assert "map 2 of ifs 'bad' is not a contraction" in e.message and "norm 1.25" in e.message
    assert (e.span.line, e.span.column, e.span.end_column) == (5, 5, 34)


def test_contractivity_error_in_a_repeat_names_the_iteration(tmp_path: Path) -> None:
    text = ("ifs bad {\n  base box(1)\n  maps { repeat i in 0..2 {\n"
            "    scale 0.4 + 0.3 * i  translate [i, 0, 0] } }\n}\nplace bad\n")
    with pytest.raises(EvalError) as err:
        procc.build(_write(tmp_path, text))
    assert "map 3 (i = 2)" in err.value.message and "norm 1" in err.value.message
    assert err.value.span.line == 4


def test_contractivity_error_on_a_coefficient_row(tmp_path: Path) -> None:
    text = ("ifs bad {\n  maps2d {\n    [0.5, 0, 0, 0.5, 0, 0] p 1\n"
            "    [1.5, 0, 0, 0.2, 0, 0] p 1\n  }\n}\nplace bad\n")
    with pytest.raises(EvalError) as err:
        procc.build(_write(tmp_path, text))
    assert "map 2" in err.value.message and "norm 1.5" in err.value.message
    assert (err.value.span.line, err.value.span.column) == (4, 5)


def test_depth_limit_predicts_the_copies(tmp_path: Path) -> None:
    text = 'import "fractals"\nplace fractals.menger_sponge(level: 5)\n'
    with pytest.raises(LimitExceeded) as err:
        procc.build(_write(tmp_path, text))
    assert "3,200,000 copies" in err.value.message and "--max-repeat" in (err.value.hint or "")


def test_probabilities_are_all_or_nothing(tmp_path: Path) -> None:
    text = ("ifs bad {\n  maps2d {\n    [0.5, 0, 0, 0.5, 0, 0] p 0.5\n"
            "    [0.5, 0, 0, 0.5, 0.5, 0]\n  }\n}\nplace bad\n")
    with pytest.raises(EvalError, match="every map a probability"):
        procc.build(_write(tmp_path, text))


def test_segment_base_gives_tubes_of_constant_width(tmp_path: Path) -> None:
    scene = procc.build(_write(tmp_path, 'import "fractals"\n'
                                         'place fractals.koch_curve(level: 3)\n'))
    cones = scene.declarations["fractals.koch_curve(level=3)"].shape
    assert isinstance(cones, ir.ConeBatch) and len(cones.starts) == 64
    assert np.all(cones.r_start == 0.003) and np.all(cones.r_end == 0.003)
    lengths = np.linalg.norm(cones.ends - cones.starts, axis=1)
    assert np.allclose(lengths, 1 / 27)
    # the curve runs from (-1/2, 0) to (1/2, 0) as a chain of segments
    assert np.allclose(cones.starts[0], [-0.5, 0, 0]) and np.allclose(cones.ends[-1], [0.5, 0, 0])
    assert np.allclose(cones.starts[1:], cones.ends[:-1])


# ---- escape-time fractals ----------------------------------------------------------------------


def test_mandelbrot_area_from_the_escape_image(tmp_path: Path) -> None:
    text = ("escape m { kind mandelbrot  center [-0.75, 0]  width 2.5  iterations 1000\n"
            "  resolution 2000 x 2000 }\nplace m\n")
    st = _stats(tmp_path, text)["m"]
    assert st["area"] == pytest.approx(1.5104, abs=5e-4)          # VALUES.md: 2000², 1000 it.
    assert st["area"] == pytest.approx(MANDELBROT_AREA, rel=0.004)


def test_the_lectures_two_julia_sets(tmp_path: Path) -> None:
    ndimage = pytest.importorskip("scipy.ndimage")
    text = ("escape a { kind julia  c [0.353, 0.288]  width 3  iterations 400\n"
            "  resolution 300 x 300 }\n"
            "escape b { kind julia  c [-0.012, 0.74]  width 3  iterations 400\n"
            "  resolution 300 x 300 }\n"
            "place a\nplace b at [4, 0, 0]\n")
    ev = procc.evaluator(_write(tmp_path, text))
    a, b = ev.built["a"], ev.built["b"]
    assert a.stats["connected"] is True and a.stats["critical_escape"] is None
    assert a.stats["connected_by"] == "main cardioid"
    assert b.stats["connected"] is False and b.stats["critical_escape"] == 63
    inside_a = ~(a.extra["values"] >= 0)
    # one filled piece (8-connected: the set is a quasi-disc with narrow necks near c's cusp)
    assert inside_a.mean() > 0.05 and ndimage.label(inside_a, structure=np.ones((3, 3)))[1] == 1
    assert (~(b.extra["values"] >= 0)).mean() < 0.002                    # dust: no interior


def test_escape_texture_on_a_plane_and_as_a_picture(tmp_path: Path) -> None:
    text = ('escape mandel { kind mandelbrot  width 3  iterations 100  resolution 64 x 48\n'
            '  palette "classic" }\n'
            'place plane([0, 0, -1], 0) texture mandel\nplace mandel at [0, 2, 0]\n')
    scene = procc.build(_write(tmp_path, text))
    mat = scene.materials["mandel.texture"]
    assert mat.image == "mandel_texture.png"
    img = Image.open(io.BytesIO(scene.assets[mat.image]))
    assert img.size == (64, 48) and img.mode == "RGB"
    assert scene.objects[0].material == "mandel.texture"
    also = procc.build(_write(tmp_path, text.replace("texture mandel", "material mandel"),
                              "g.proc"))
    assert also.objects[0].material == "mandel.texture"
    (st,) = scene.stats
    assert st["bbox"][0][:2] == [-1.5, -1.125] and st["bbox"][1][:2] == [1.5, 1.125]
    pov = procc.emit(scene, "pov").decode()
    assert 'image_map { png "mandel_texture.png"' in pov


def test_heightfield_of_an_escape_image(tmp_path: Path) -> None:
    text = ('escape mandel { kind mandelbrot  width 3  iterations 100  resolution 80 x 60 }\n'
            'place heightfield(mandel, size: [10, 2, 7.5])\n')
    scene = procc.build(_write(tmp_path, text))
    mesh = scene.objects[0].shape
    assert isinstance(mesh, ir.Mesh) and mesh.vertices.shape == (80 * 60, 3)
    assert np.allclose(mesh.vertices.min(axis=0), [-5, 0, -3.75])
    assert np.allclose(mesh.vertices.max(axis=0), [5, 2, 3.75])
    assert mesh.colors is not None and mesh.colors.shape == (4800, 3)


def test_julia3d_is_povrays_julia_fractal(tmp_path: Path) -> None:
    text = "escape q { kind julia3d  c [-0.083, 0, -0.83, -0.025]  iterations 12 }\nplace q\n"
    scene = procc.build(_write(tmp_path, text))
    shape = scene.declarations["q"].shape
    assert isinstance(shape, ir.JuliaFractal) and shape.iterations == 12
    assert shape.c == (-0.083, 0.0, -0.83, -0.025)
    assert "julia_fractal" in procc.emit(scene, "pov").decode()


def test_escape_work_limit(tmp_path: Path) -> None:
    text = "escape m { iterations 100000  resolution 4000 x 4000 }\nplace m\n"
    with pytest.raises(LimitExceeded, match="too much work") as err:
        procc.build(_write(tmp_path, text))
    assert "1,600,000,000,000 pixel-iterations, limit 20,000,000,000" in err.value.message
    assert "--max-work N" in (err.value.hint or "")
    assert err.value.span is not None and err.value.span.column == text.index("resolution") + 1
    # the limit is --max-work: a small one refuses a small image, a large one lets it through
    small = "escape m { iterations 100  resolution 40 x 30 }\nplace m\n"
    with pytest.raises(LimitExceeded, match="120,000 pixel-iterations, limit 100,000"):
        procc.build(_write(tmp_path, small), max_work=100_000)
    (st,) = procc.build(_write(tmp_path, small), max_work=120_000).stats
    assert st["resolution"] == [40, 30]


def test_escape_image_size_limit(tmp_path: Path) -> None:
    text = "escape m { iterations 1  resolution 20000 x 10 }\nplace m\n"
    with pytest.raises(LimitExceeded, match="20000 x 10 image is larger than 16384") as err:
        procc.build(_write(tmp_path, text))
    assert "--max-image N" in (err.value.hint or "")
    with pytest.raises(LimitExceeded, match="1000 x 10 image is larger than 999 x 999"):
        procc.build(_write(tmp_path, "escape m { iterations 1  resolution 1000 x 10 }\n"
                                     "place m\n"), max_image=999)


# ---- is the Julia set connected? (the critical orbit, not a fixed iteration count) ------------


def _julia(tmp_path: Path, c: str, extra: str = "") -> tuple[dict, list]:
    text = f"escape j {{ kind julia  c {c}  resolution 8 x 8{extra} }}\nplace j\n"
    scene = procc.build(_write(tmp_path, text))
    (st,) = scene.stats
    return st, list(scene.warnings)


def test_julia_connected_does_not_depend_on_the_image_iterations(tmp_path: Path) -> None:
    # With a fixed 50 (or the default 256) iterations both orbits look bounded; they escape
    # at steps 63 and 312.
    st, warned = _julia(tmp_path, "[-0.012, 0.74]", "  iterations 50")
    assert (st["connected"], st["critical_escape"], st["connected_by"]) == (False, 63, "escapes")
    st, warned2 = _julia(tmp_path, "[0.2501, 0]")
    assert st["iterations"] == 256
    assert (st["connected"], st["critical_escape"]) == (False, 312)
    assert warned == warned2 == []


def test_julia_connected_by_a_cycle(tmp_path: Path) -> None:
    st, warned = _julia(tmp_path, "[-0.12, 0.75]", "  iterations 20")     # the rabbit
    assert (st["connected"], st["critical_escape"], st["connected_by"]) == (True, None,
                                                                           "attracting cycle")
    st, _ = _julia(tmp_path, "[0, 1]")                                    # a dendrite
    assert (st["connected"], st["connected_by"]) == (True, "pre-periodic")
    st, _ = _julia(tmp_path, "[0.3, 0.5]", "  power 3")
    assert st["connected"] is E.critical_orbit(0.3 + 0.5j, 3).connected
    assert warned == []


def test_julia_undecided_is_a_warning_at_c(tmp_path: Path) -> None:
    # -0.75 + 1e-9 i lies outside, in the neck between cardioid and bulb, but its orbit needs
    # about pi / 1e-9 steps to escape: no answer within the budget, and none is made up.
    st, warned = _julia(tmp_path, "[-0.75, 0.000000001]", "  iterations 50")
    assert st["connected"] == "undecided" and st["critical_escape"] is None
    (w,) = warned
    assert w.kind == "warning"
    assert w.message == ("escape 'j': cannot tell whether this Julia set is connected: the orbit "
                         "of 0 neither escaped nor settled on a cycle in 1,048,576 steps")
    col = len("escape j { kind julia  ") + 1                              # `c [...]`
    assert (w.span.line, w.span.column, w.span.end_column) == (1, col, col + 22)
    assert "boundary of the Mandelbrot set" in w.hint
