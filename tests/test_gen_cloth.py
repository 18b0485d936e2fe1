"""Cloth through the language: LANGUAGE.md §5's flag, pins that never move, no NaN, bounded
stretch (reported in stats), the mesh in the IR, obstacles, axes, dump --stage state, limits
and errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import procc
from conftest import run_procc
from procc.compiler import ir
from procc.errors import EvalError, LimitExceeded, ProcError, ProcErrors

# LANGUAGE.md §5, verbatim.
LANGUAGE_FLAG = """\
cloth flag {
  grid 40 x 30  spacing 0.05  at [0, 2, 0]
  pin corners top                          // or: pin [[0, 0], [39, 0]]
  springs { structural 800  shear 300  bend 50  damping 2 }
  force gravity [0, -9.81, 0]
  force wind [3, 0, 1] 0.5
  collide sphere([1, 1, 0.3], 0.4)
  integrator implicit  dt 1/60  duration 2
}
place flag
"""


def _write(tmp_path: Path, text: str, name: str = "t.proc") -> str:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


def _built(tmp_path: Path, text: str, name: str = "c", **kw: object
           ) -> tuple[object, dict, ir.Mesh]:
    ev = procc.evaluator(_write(tmp_path, text), **kw)
    b = ev.built[name]
    return b.extra["cloth"], b.stats, ev.scene.declarations[name].shape


def _cloth(body: str, name: str = "c") -> str:
    return f"cloth {name} {{\n{body}\n}}\nplace {name}\n"


HANG = _cloth("""
  grid 12 x 8  spacing 0.1  at [0, 1, 0]
  pin top
  force gravity [0, -9.81, 0]
  integrator implicit  dt 1/60  duration 0.5""")


@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")
def test_language_md_flag_builds_and_renders(tmp_path: Path) -> None:
    procc.check(_write(tmp_path, LANGUAGE_FLAG, "verbatim.proc"))
    # as written it runs 120 implicit steps of 1200 vertices (≈4 s); a third keeps this fast
    text = LANGUAGE_FLAG.replace("duration 2", "duration 0.5")
    ev = procc.evaluator(_write(tmp_path, "scene { camera { at [1, 1.3, -4]  look_at [1, 1.3, 0] }"
                                          "  size 96 x 72 }\n" + text))
    res, stats = ev.built["flag"].extra["cloth"], ev.built["flag"].stats
    assert stats["vertices"] == 1200 and stats["triangles"] == 2 * 39 * 29
    assert stats["pinned"] == 2 and stats["steps"] == 30
    x = res.positions
    np.testing.assert_array_equal(x[0, 0], [0, 2, 0])                  # pin corners top
    np.testing.assert_array_equal(x[0, 39], [39 * 0.05, 2, 0])
    assert np.all(np.isfinite(x))
    assert np.abs(x[1:, :, 2]).max() > 0.01                            # it has moved
    # no vertex inside the sphere (up to the collision margin)
    assert np.linalg.norm(x.reshape(-1, 3) - [1, 1, 0.3], axis=1).min() >= 0.4 - 1e-9
    png = tmp_path / "flag.png"
    procc.render(ev.scene, str(png), quiet=True)
    assert png.stat().st_size > 500


def test_pinned_vertices_never_move_and_the_rest_falls(tmp_path: Path) -> None:
    res, stats, mesh = _built(tmp_path, HANG)
    x = res.positions
    np.testing.assert_array_equal(x[0, :, 0], np.arange(12) * 0.1)     # row 0 = the top edge
    np.testing.assert_array_equal(x[0, :, 1:], np.tile([1.0, 0.0], (12, 1)))
    assert np.all(x[1:, :, 1] < 1 - np.arange(1, 8)[:, None] * 0.1 + 1e-9)
    # all forces lie in the x-y plane and the cloth starts flat in it: it stays there exactly
    assert np.all(x[:, :, 2] == 0.0) and np.all(np.isfinite(x))
    # mirror symmetry about the cloth's vertical centre line
    np.testing.assert_allclose(x[:, :, 0] + x[:, ::-1, 0], 1.1, atol=1e-6)
    np.testing.assert_allclose(x[:, :, 1], x[:, ::-1, 1], atol=1e-6)
    assert stats["pinned"] == 12


def test_wind_pushes_along_the_normal(tmp_path: Path) -> None:
    # a triangle gets k A ((w - v) · n) n: a flat cloth facing -z in a wind along +z moves
    # to +z everywhere it is free; a wind along the cloth's plane does not push it off it
    res, _, _ = _built(tmp_path, HANG.replace("pin top", "pin top\n  force wind [0, 0, 2] 1"))
    assert np.all(res.positions[1:, :, 2] > 0) and np.all(res.positions[0, :, 2] == 0)
    res, _, _ = _built(tmp_path, HANG.replace("pin top", "pin top\n  force wind [3, 0, 0] 1"))
    assert np.all(res.positions[:, :, 2] == 0)


def test_stretch_is_bounded_and_reported(tmp_path: Path) -> None:
    soft = HANG.replace("pin top", "pin top\n  springs { structural 20  shear 5  bend 1 }")
    res, stats, _ = _built(tmp_path, soft)
    d = np.linalg.norm(np.diff(res.positions, axis=1), axis=2)          # horizontal springs
    e = np.linalg.norm(np.diff(res.positions, axis=0), axis=2)          # vertical springs
    strain = max(d.max(), e.max()) / 0.1 - 1
    assert stats["max_stretch"] == pytest.approx(strain, abs=1e-9)
    assert 0.05 < strain <= 0.1 + 1e-9 and stats["peak_stretch"] <= 0.1 + 1e-9
    free, stats_free, _ = _built(tmp_path, soft.replace("duration 0.5",
                                                         "duration 0.5  stretch_limit off"))
    assert stats_free["max_stretch"] > 0.2                              # the limiter at work


def test_pin_words_and_pin_points_agree(tmp_path: Path) -> None:
    words = _cloth("""
      grid 10 x 6  spacing 0.1
      pin corners top
      force gravity [0, -9.81, 0]
      duration 0.3""")
    points = words.replace("pin corners top", "pin [[0, 0], [9, 0]]")
    a, _, _ = _built(tmp_path, words)
    b, _, _ = _built(tmp_path, points)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.positions[0, [0, 9]], [[0, 0, 0], [0.9, 0, 0]])


def test_mesh_in_the_ir(tmp_path: Path) -> None:
    text = "material silk { color [0.8, 0.2, 0.3] }\n" + HANG.replace(
        "pin top", "pin top\n  material silk")
    res, _, mesh = _built(tmp_path, text)
    assert isinstance(mesh, ir.Mesh) and not mesh.solid
    assert mesh.vertices.shape == (96, 3) and mesh.faces.shape == (2 * 11 * 7, 3)
    np.testing.assert_array_equal(mesh.vertices, res.positions.reshape(-1, 3))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)
    scene = procc.build(_write(tmp_path, text, "m.proc"))
    assert scene.objects[0].material == "silk"
    pov = procc.emit(scene, "pov")
    assert b"mesh2" in pov and b"normal_vectors" in pov


def test_cloth_drapes_over_a_sphere_and_rests_on_a_plane(tmp_path: Path) -> None:
    text = _cloth("""
      grid 16 x 16  spacing 0.1  at [-0.75, 1.2, -0.75]  axes [1, 0, 0] [0, 0, 1]
      springs { structural 400  shear 100  bend 2  damping 0.5 }
      force gravity [0, -9.81, 0]
      collide sphere([0, 0.5, 0], 0.5) { friction 0.5 }
      collide plane([0, 1, 0], 0)
      integrator implicit  dt 1/60  duration 1""")
    res, stats, _ = _built(tmp_path, text)
    x = res.positions.reshape(-1, 3)
    assert np.all(np.isfinite(x))
    assert np.linalg.norm(x - [0, 0.5, 0], axis=1).min() >= 0.5 - 1e-9
    assert x[:, 1].min() >= -1e-9
    # the centre rests on top of the sphere, the corners hang below it
    centre = res.positions[7:9, 7:9, 1].mean()
    assert centre == pytest.approx(1.0, abs=0.05) and res.positions[0, 0, 1] < 0.6
    assert stats["bbox"][1][1] == pytest.approx(x[:, 1].max())


def test_dump_state_and_determinism(tmp_path: Path) -> None:
    path = _write(tmp_path, HANG)
    out = run_procc("dump", path, "--stage", "state")
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert len(rows) == 96 and rows[13]["i"] == 1 and rows[13]["j"] == 1
    assert rows[0]["position"] == [0.0, 1.0, 0.0]
    assert procc.emit(procc.build(path), "pov") == procc.emit(procc.build(path), "pov")


def test_too_many_vertices_names_the_flag(tmp_path: Path) -> None:
    with pytest.raises(LimitExceeded) as err:
        procc.build(_write(tmp_path, HANG), max_particles=50)
    assert "96 vertices" in err.value.message and "--max-particles" in err.value.hint
    assert err.value.span.line == 3


@pytest.mark.parametrize("body,message,line", [
    ("grid 10 x 6\n  pin [[10, 0]]", "pin [10, 0] is outside the 10 x 6 grid", 3),
    ("grid 10 x 6\n  pin middle", "unknown pin name 'middle'", 3),
    ("grid 10 x 6\n  force turbulence 1", "gravity, drag and wind, not turbulence", 3),
    ("grid 10 x 6\n  integrator implict", "did you mean 'implicit'", 3),
    ("grid 10 x 6\n  collide self { kill on }", "self-collision takes radius only, not kill", 3),
    ("grid 10 x 6\n  collide sphere([0, 0, 0], 1) { restitution 0.5 }", "friction only", 3),
    ("grid 1 x 6", "at least 2 x 2", 2),
    ("spacing 0.1", "needs a grid", 1),
    ("grid 10 x 6\n  axes [1, 0, 0] [2, 0, 0]", "must not be parallel", 3),
])
def test_errors_point_at_the_source(tmp_path: Path, body: str, message: str, line: int) -> None:
    with pytest.raises(ProcError) as err:
        procc.build(_write(tmp_path, _cloth(body)))
    e = err.value
    if isinstance(e, ProcErrors):
        e = e.errors[0]
    assert message in e.message + " " + (e.hint or "") and e.span.line == line


def test_a_diverging_explicit_cloth_is_reported(tmp_path: Path) -> None:
    text = HANG.replace("integrator implicit  dt 1/60", "integrator explicit  dt 0.2")
    with pytest.raises(EvalError, match="diverged"):
        procc.build(_write(tmp_path, text.replace("pin top", "pin top\n  stretch_limit off\n"
                                                             "  springs { structural 5000 }")))


# ---- cloth from a shape (a triangle mesh) --------------------------------------------------------


def test_a_disc_cloth_pinned_at_its_centre_hangs_like_an_umbrella(tmp_path: Path) -> None:
    res, stats, mesh = _built(tmp_path, _cloth("""
      shape disc(radius: 0.5, rings: 8)  at [0, 1, 0]
      pin center
      mass 0.002
      force gravity [0, -9.81, 0]
      integrator implicit  dt 1/60  duration 1"""))
    # 1 + 3 n (n + 1) vertices and 6 n² triangles for n rings
    assert stats["vertices"] == 217 and stats["triangles"] == 384 and stats["pinned"] == 1
    x = res.positions.reshape(-1, 3)
    np.testing.assert_array_equal(x[0], [0.0, 1.0, 0.0])          # the centre never moves
    assert np.all(x[1:, 1] < 1.0) and np.all(np.isfinite(x))
    rim = np.linalg.norm(x[-48:, [0, 2]], axis=1)                 # the outer ring
    assert rim.max() < 0.45 and x[-48:, 1].max() < 0.8            # drawn in and hanging down
    assert stats["peak_stretch"] <= 0.1 * (1 + 1e-6)
    assert mesh.vertices.shape == (217, 3) and mesh.faces.shape == (384, 3)


def test_a_drum_pinned_at_its_boundary_sags_in_the_middle(tmp_path: Path) -> None:
    res, stats, _ = _built(tmp_path, _cloth("""
      shape disc(radius: 0.5, rings: 6)
      pin boundary
      force gravity [0, -9.81, 0]
      integrator implicit  dt 1/60  duration 1"""))
    assert stats["pinned"] == 36                                   # the 6 n rim vertices
    x = res.positions.reshape(-1, 3)
    np.testing.assert_array_equal(x[-36:, 1], 0.0)
    assert x[0, 1] == x[:, 1].min() < -0.005                      # the centre sags most


def test_a_sphere_shell_pinned_at_its_top(tmp_path: Path) -> None:
    res, stats, _ = _built(tmp_path, _cloth("""
      shape sphere(0.2)  at [0, 1, 0]
      pin top
      mass 0.001
      force gravity [0, -9.81, 0]
      integrator implicit  dt 1/60  duration 0.5"""))
    x = res.positions.reshape(-1, 3)
    assert stats["pinned"] == 1 and stats["triangles"] == 2 * stats["vertices"] - 4  # closed
    top = int(np.argmax(x[:, 1]))
    np.testing.assert_allclose(x[top], [0.0, 1.2, 0.0], atol=1e-12)
    assert x[:, 1].min() < 0.8 - 1e-3                              # it sags under its weight


def test_pin_by_vertex_id_and_the_state_dump(tmp_path: Path) -> None:
    path = _write(tmp_path, _cloth("""
      shape disc(radius: 0.3, rings: 2)
      pin [7, 12]
      force gravity [0, -9.81, 0]
      integrator implicit  dt 1/60  duration 0.2"""))
    out = run_procc("dump", path, "--stage", "state", "--object", "c")
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert len(rows) == 19 and [r["id"] for r in rows] == list(range(19))
    assert rows[7]["position"][1] == 0.0 and rows[12]["position"][1] == 0.0
    assert rows[0]["position"][1] < 0.0


@pytest.mark.parametrize("body, message", [
    ("shape disc(radius: 0.5, rings: 4)\n  spacing 0.1", "'spacing' belongs to a grid cloth"),
    ("shape disc(radius: 0.5, rings: 4)\n  pin middle", "unknown pin 'middle'"),
    ("shape disc(radius: 0.5, rings: 2)\n  pin [19]", "the shape has vertices 0..18"),
    ("shape disc(radius: 0.5, rings: 2.5)", "rings must be a whole number"),
    ("shape disc(radius: -1)", "disc radius"),
    ("shape disc(radius: 0.5, ring: 4)", "has no parameter 'ring'"),
])
def test_shape_cloth_errors(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(ProcError) as err:
        procc.build(_write(tmp_path, _cloth(body + "\n  integrator implicit  duration 0.1")))
    e = err.value.errors[0] if isinstance(err.value, ProcErrors) else err.value
    assert message in e.message + " " + (e.hint or "")
    assert e.span is not None


def test_pin_center_of_a_grid(tmp_path: Path) -> None:
    # `center` is a property word elsewhere; after `pin` it is the grid's middle vertex
    res, stats, _ = _built(tmp_path, _cloth("""
      grid 5 x 5  spacing 0.1  axes [1, 0, 0] [0, 0, 1]
      pin center
      force gravity [0, -9.81, 0]
      integrator implicit  dt 1/60  duration 0.3"""))
    x = res.positions.reshape(5, 5, 3)
    assert stats["pinned"] == 1
    np.testing.assert_array_equal(x[2, 2], [0.2, 0.0, 0.2])
    assert x[0, 0, 1] < -0.01


def test_a_cloth_drapes_over_a_terrain(tmp_path: Path) -> None:
    text = """
terrain hills { size [4, 1, 4]  resolution 33  height 0.5 + 0.5 * sin(360 * x) * sin(360 * z) }
cloth c {
  grid 16 x 16  spacing 0.2  at [-1.5, 1.5, -1.5]  axes [1, 0, 0] [0, 0, 1]
  mass 0.005
  springs { structural 300  shear 100  bend 1  damping 0.3 }
  force gravity [0, -9.81, 0]
  collide hills { friction 0.5 }
  integrator implicit  dt 1/120  duration 2
}
place c
"""
    ev = procc.evaluator(_write(tmp_path, text))
    x = ev.built["c"].extra["cloth"].positions.reshape(-1, 3)
    ground = ev.built["hills"].extra["sampler"].height(x[:, 0], x[:, 2])
    assert np.all(x[:, 1] >= ground - 1e-9)                        # never inside the terrain
    assert np.median(x[:, 1] - ground) < 0.03                      # lying on it
    # the clearance over the bumps is small: kept only where the ground is convex
    spec = ev.built["c"].extra["spec"]
    from procc.compiler.kernels import cloth as C
    clear = C.ClothModel(spec)._clearance(spec.obstacles[0], x)
    assert 0.0 <= clear.min() and clear.max() < 0.03


BALLOON = _cloth("""
  shape sphere(0.3)  at [0, 0.6, 0]
  mass 0.0005
  {pressure}
  springs { structural 200  bend 0.5  damping 0.05 }
  force gravity [0, -9.81, 0]
  collide plane([0, 1, 0], 0) { friction 0.5 }
  integrator implicit  dt 1/240  duration 0.8""")


def test_pressure_keeps_a_balloon_round_where_an_empty_shell_collapses(tmp_path: Path) -> None:
    full, _, _ = _built(tmp_path, BALLOON.replace("{pressure}", "pressure 40"))
    empty, _, _ = _built(tmp_path, BALLOON.replace("{pressure}", ""))
    hf = np.ptp(full.positions.reshape(-1, 3)[:, 1])
    he = np.ptp(empty.positions.reshape(-1, 3)[:, 1])
    assert 0.45 < hf < 0.65 and he < 0.5 * hf


def test_gas_pressure_forces_sum_to_zero_and_grow_the_volume() -> None:
    from procc.compiler.kernels import cloth as C
    import manifold3d as M
    m = M.Manifold.sphere(0.3, 24).to_mesh()
    v, f = np.asarray(m.vert_properties)[:, :3], np.asarray(m.tri_verts)
    volumes = []
    for p in (5.0, 20.0):
        spec = C.ClothSpec(mesh_vertices=v, mesh_faces=f, pressure=p, gravity=(0, 0, 0),
                           structural=200, bend=0.5, damping=0.5, stretch_limit=None, dt=1 / 120,
                           duration=1.0)
        model = C.ClothModel(spec)
        # a closed surface: the area normals, and so the pressure forces, cancel
        np.testing.assert_allclose(model._pressure(model.rest_positions()).sum(axis=0), 0.0,
                                   atol=1e-12)
        res = C.simulate_cloth(spec, np.random.default_rng(0))
        x = res.positions.reshape(-1, 3)
        volumes.append(model.volume(x))
        r = np.linalg.norm(x - x.mean(axis=0), axis=1)
        assert np.ptp(r) < 0.05 * r.mean()                       # it stays round
    assert model.rest_volume < volumes[0] < volumes[1]


@pytest.mark.parametrize("body, message", [
    ("grid 4 x 4\n  pressure 10", "pressure needs a closed shape"),
    ("shape disc(radius: 0.3, rings: 3)\n  pressure 10", "pressure needs a closed shape"),
])
def test_pressure_errors(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(ProcError, match=message):
        procc.build(_write(tmp_path, _cloth(body + "\n  integrator implicit  duration 0.1")))


FOLD = _cloth("""
  grid 14 x 14  spacing 0.05  at [-0.325, 0.7, 0]
  force gravity [0, -9.81, 0]
  SELF
  integrator implicit  dt 1/120  duration 1.2""")


def _two_sheets(self_collision: float | None) -> np.ndarray:
    """Two round sheets, one 0.1 above the other, dropped on the floor: final heights (2, V)."""
    from procc.compiler.kernels import cloth as C
    v, f = C.disc_mesh(0.3, 6)
    verts = np.concatenate([v + [0, 0.05, 0], v + [0.02, 0.15, 0.01]])
    faces = np.concatenate([f, f + len(v)])
    spec = C.ClothSpec(mesh_vertices=verts, mesh_faces=faces, mass=0.002, structural=200,
                       bend=0.5, damping=0.2, obstacles=(C.PlaneObstacle(friction=0.3),),
                       self_collision=self_collision, dt=1 / 120, duration=0.8)
    x = C.simulate_cloth(spec, np.random.default_rng(0)).positions.reshape(2, -1, 3)
    return x[..., 1]


def test_self_collision_keeps_a_sheet_from_falling_through_another() -> None:
    free = _two_sheets(None)                     # without it the upper sheet passes through
    np.testing.assert_allclose(free[1], free[0], atol=2e-3)
    y = _two_sheets(0.03)
    assert np.all(y[0] < 0.005)                  # the lower sheet lies on the floor
    assert np.median(y[1]) > 0.027 and y[1].min() > 0.02   # the upper one on top of it


def test_self_collision_radius_defaults_to_most_of_an_edge(tmp_path: Path) -> None:
    ev = procc.evaluator(_write(tmp_path, FOLD.replace("SELF", "collide self")
                                .replace("duration 1.2", "duration 0.05")))
    assert ev.built["c"].extra["spec"].self_collision == pytest.approx(0.6 * 0.05)
    with pytest.raises(ProcError, match="self-collision takes radius only, not friction"):
        procc.build(_write(tmp_path, FOLD.replace("SELF", "collide self { friction 1 }")))


@pytest.mark.parametrize("body, message", [
    ("grid 4 x 4\n  center [0, 1, 0]", "'center' is not a cloth property"),
    ("shape plane([0, 1, 0], 0)", "a cloth's shape takes a shape such as sphere(1)"),
])
def test_cloth_shape_and_stray_words_errors(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(ProcError) as err:
        procc.build(_write(tmp_path, _cloth(body + "\n  integrator implicit  duration 0.1")))
    e = err.value.errors[0] if isinstance(err.value, ProcErrors) else err.value
    assert message in e.message and e.span is not None


def test_a_colour_expression_of_u_and_v_colours_each_vertex(tmp_path: Path) -> None:
    _, _, mesh = _built(tmp_path, _cloth("""
      grid 5 x 3  spacing 0.1
      color u < 0.5 ? [1, 0, 0] : [0, 0, v]
      integrator implicit  duration 0.02"""))
    u = np.tile(np.arange(5) / 4, 3)                  # vertex k = j * 5 + i: u = i / 4, v = j / 2
    v = np.repeat(np.arange(3) / 2, 5)
    expected = np.where((u < 0.5)[:, None], [1.0, 0.0, 0.0], np.stack([0 * v, 0 * v, v], 1))
    np.testing.assert_allclose(mesh.colors, expected)
    _, _, plain = _built(tmp_path, _cloth("grid 5 x 3\n  color [0.2, 0.4, 0.6]\n"
                                          "  integrator implicit  duration 0.02"))
    assert plain.colors is None


def test_a_colour_that_is_not_a_colour_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(EvalError, match="a cloth's color is a colour"):
        procc.build(_write(tmp_path, _cloth("grid 5 x 3\n  color u\n"
                                            "  integrator implicit  duration 0.02")))
