"""Colliders of every shape through the language: boxes, cylinders, cones and tori placed like
`place` (`collide box(1.2) at [0, 0.6, 0] rotate [0, 0, 30]`), declared objects and CSG by
name, mesh files, and cloth settling over sharp edges and steep terrains."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import procc
from procc.errors import ProcError, ProcErrors

from conftest import ProcFile, run_procc

G = 9.81


def _states(path: Path, name: str, *extra: str) -> list[dict]:
    out = run_procc("dump", str(path), "--stage", "state", "--object", name, *extra)
    assert out.returncode == 0, out.stderr
    return [json.loads(line) for line in out.stdout.splitlines()]


def _bounce_height(h0: float, t: float) -> float:
    """Height above a floor at time t of a ball dropped from rest h0 above it (elastic)."""
    fall = math.sqrt(2.0 * h0 / G)
    phase = (t + fall) % (2.0 * fall) - fall        # time from the last highest point
    return h0 - 0.5 * G * phase * phase


# ---- particles ---------------------------------------------------------------------------------

BALL = """particles ball {
  emitter point(center: [0.1, 2, 0.05]) { count 1 }
  force gravity [0, -9.81, 0]
  collide box(1.2) at [0, 0.6, 0]
  dt 1/240  duration 2
}
place ball
"""


def test_a_ball_bounces_on_a_box_top_at_the_exact_time_of_impact(proc_file: ProcFile) -> None:
    path = proc_file(BALL)
    top = 1.2                                       # box(1.2) at [0, 0.6, 0]: y in 0..1.2
    for step in (100, 333, 480):                    # before the first impact, after 1 and 3
        (p,) = _states(path, "ball", "--step", str(step))
        t = step / 240.0
        assert p["position"][1] == pytest.approx(top + _bounce_height(0.8, t), abs=1e-9)
        assert p["position"][0] == 0.1 and p["position"][2] == 0.05
    (p,) = _states(path, "ball")                    # restitution 1: no energy lost
    speed = p["velocity"][1]
    assert 0.5 * speed * speed + G * (p["position"][1] - top) == pytest.approx(G * 0.8, rel=1e-9)


def test_particles_slide_off_a_rotated_scaled_box(proc_file: ProcFile) -> None:
    path = proc_file("""particles p {
  emitter box(center: [0, 1.6, 0], size: [0.4, 0, 0.4]) { count 40 }
  force gravity [0, -9.81, 0]
  collide box(1) scale [2, 0.5, 1] rotate [0, 0, 30] at [0, 1, 0] { restitution 0  friction 0 }
  dt 1/240  duration 2
}
place p
""")
    ps = _states(path, "p")
    x = np.array([p["position"] for p in ps])
    assert len(ps) == 40
    # the box in its own frame: rotated 30° about z, its top tilted down towards -x
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    rel = x - [0, 1, 0]
    local = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1], rel[:, 2]], 1)
    outside = np.any(np.abs(local) > [1.0, 0.25, 0.5], axis=1)
    assert outside.all()                            # nobody inside the box
    # they landed on the top, slid down it towards -x and fell off its low end
    assert np.all(x[:, 0] < -2 * c * 0.5 - 0.1) and np.all(x[:, 1] < 1.0)


def test_a_particle_hits_a_cylinder_side_and_reflects_about_its_normal(
        proc_file: ProcFile) -> None:
    path = proc_file("""particles p {
  emitter point(center: [-2, 1, 0.25]) { count 1  velocity [1, 0, 0] }
  collide cylinder(2, 0.5)
  dt 1/100  duration 3
}
place p
""")
    (p,) = _states(path, "p")
    # it meets the side where x² + z² = 0.25 at z = 0.25, after travelling to that x
    xi = -math.sqrt(0.25 - 0.25**2)
    ti = xi + 2.0
    n = np.array([xi, 0.0, 0.25]) / 0.5
    v = np.array([1.0, 0.0, 0.0])
    v_out = v - 2.0 * (v @ n) * n
    want = np.array([xi, 1.0, 0.25]) + v_out * (3.0 - ti)
    np.testing.assert_allclose(p["position"], want, atol=1e-9)
    np.testing.assert_allclose(p["velocity"], v_out, atol=1e-12)


def test_cones_and_tori_keep_particles_out(proc_file: ProcFile) -> None:
    path = proc_file("""particles rain {
  emitter disc(center: [0, 3, 0], radius: 1.2, normal: [0, 1, 0]) { count 300 }
  force gravity [0, -9.81, 0]
  collide cone(1, 0.8, 0.1) at [-0.8, 0, 0] { restitution 0.3  friction 0.2 }
  collide torus(0.6, 0.25) rotate [90, 0, 0] at [0.7, 0.9, 0] { restitution 0.3 }
  collide plane([0, 1, 0], 0) { restitution 0.2  friction 0.5 }
  dt 1/240  duration 1.5
}
place rain
""")
    x = np.array([p["position"] for p in _states(path, "rain")])
    start = np.array([p["position"] for p in _states(path, "rain", "--step", "1")])
    assert x.shape == start.shape == (300, 3)
    # the cone: radius 0.8 at y = 0 to 0.1 at y = 1, around x = -0.8
    rho = np.hypot(x[:, 0] + 0.8, x[:, 2])
    in_cone = (x[:, 1] > 1e-9) & (x[:, 1] < 1 - 1e-9) & (rho < 0.8 - 0.7 * x[:, 1] - 1e-9)
    # the torus, turned upright (rotate [90, 0, 0]), then moved to [0.7, 0.9, 0]
    q = x - [0.7, 0.9, 0]
    ring = np.hypot(q[:, 0], q[:, 1])               # in the torus's own x–z plane
    in_torus = np.hypot(ring - 0.6, q[:, 2]) < 0.25 - 1e-9
    assert not in_cone.any() and not in_torus.any()
    assert np.all(x[:, 1] >= -1e-9)
    # falling straight down, only a collision moves a particle sideways: the cone and the
    # torus turned many of them aside
    moved = np.hypot(*(x - start)[:, [0, 2]].T)
    assert np.sum(moved > 0.01) > 50


TABLE = """ifs table {
  base box(1)  depth 1
  maps {
    scale [0.96, 0.04, 0.64]  translate [0, 0.7, 0]
    scale [0.05, 0.68, 0.05]  translate [-0.42, 0.34, -0.26]
    scale [0.05, 0.68, 0.05]  translate [0.42, 0.34, -0.26]
    scale [0.05, 0.68, 0.05]  translate [-0.42, 0.34, 0.26]
    scale [0.05, 0.68, 0.05]  translate [0.42, 0.34, 0.26]
  }
}
"""
PARTS = [((0, 0.7, 0), (0.96, 0.04, 0.64))] + [
    ((sx * 0.42, 0.34, sz * 0.26), (0.05, 0.68, 0.05)) for sx in (-1, 1) for sz in (-1, 1)]


def _inside_table(x: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    inside = np.zeros(len(x), dtype=bool)
    for c, size in PARTS:
        inside |= np.all(np.abs(x - c) < np.asarray(size) / 2 - tol, axis=1)
    return inside


def test_particles_collide_with_a_declared_csg_object_by_name(proc_file: ProcFile) -> None:
    path = proc_file(TABLE + """particles rain {
  emitter box(center: [0, 1.5, 0], size: [1.2, 0.2, 0.9]) { count 400  velocity [0, -3, 0] }
  force gravity [0, -9.81, 0]
  collide table { restitution 0.2  friction 0.4 }
  collide plane([0, 1, 0], 0) { restitution 0.2 }
  dt 1/240  duration 1.2
}
place table
place rain
""")
    x = np.array([p["position"] for p in _states(path, "rain")])
    assert x.shape == (400, 3)
    assert not _inside_table(x).any()               # nobody in the top or a leg
    on_top = (np.abs(x[:, 0]) < 0.46) & (np.abs(x[:, 2]) < 0.3)
    assert on_top.sum() > 100                       # the top caught those above it …
    np.testing.assert_allclose(x[on_top, 1], 0.72, atol=0.02)   # … and they rest on it
    assert np.all(x[:, 1] >= -1e-9)


def test_a_mesh_file_is_a_collider(proc_file: ProcFile, tmp_path: Path) -> None:
    corners = [(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    lines = [f"v {x} {y} {z}" for x, y, z in corners]
    lines += [f"f {a + 1} {b + 1} {c + 1}\nf {a + 1} {c + 1} {d + 1}" for a, b, c, d in quads]
    (tmp_path / "cube.obj").write_text("\n".join(lines) + "\n", encoding="utf-8")
    path = proc_file("""particles rain {
  emitter box(center: [0, 2, 0], size: [0.8, 0, 0.8]) { count 100 }
  force gravity [0, -9.81, 0]
  collide mesh("cube.obj") at [0, 0.5, 0] { restitution 0  friction 1 }
  dt 1/240  duration 1
}
place rain
""")
    x = np.array([p["position"] for p in _states(path, "rain")])
    # a unit cube standing on the ground: everyone lands on its top and stays there
    np.testing.assert_allclose(x[:, 1], 1.0, atol=1e-6)
    assert np.all(np.abs(x[:, [0, 2]]) <= 0.4 + 1e-9)


def test_a_thin_box_is_not_passed_through_in_one_step(proc_file: ProcFile) -> None:
    path = proc_file("""particles p {
  emitter point(center: [0, 2, 0]) { count 1  velocity [0, -100, 0] }
  collide box([1, 0.01, 1]) at [0, 1, 0] { restitution 0.5 }
  dt 1/100  duration 0.02
}
place p
""")
    (p,) = _states(path, "p")
    # it moves a metre a step; it meets the slab's top (y = 1.005) at t = 0.00995 s
    t_hit = (2.0 - 1.005) / 100.0
    assert p["velocity"] == [0.0, 50.0, 0.0]
    assert p["position"][1] == pytest.approx(1.005 + 50.0 * (0.02 - t_hit), abs=1e-9)


# ---- cloth -------------------------------------------------------------------------------------

def _cloth_run(tmp_path: Path, text: str, name: str = "c"
               ) -> tuple[np.ndarray, dict, tuple]:
    p = tmp_path / "c.proc"
    p.write_text(text, encoding="utf-8")
    scene = procc.build(str(p))
    ev = procc.evaluator(str(p))
    (st,) = [s for s in scene.stats if s.get("name") == name]
    return ev.built[name].extra["cloth"].positions.reshape(-1, 3), st, scene.warnings


DRAPE = """cloth c {
  grid 26 x 26  spacing 0.05  at [-0.625, 1.3, -0.625]  axes [1, 0, 0] [0, 0, 1]
  mass 0.005
  springs { structural 300  shear 100  bend 1  damping 0.3 }
  force gravity [0, -9.81, 0]
  collide box(0.8) at [0, 0.6, 0] { friction 0.6 }
  integrator implicit  dt 1/120  duration 1.5
}
place c
"""


def test_a_cloth_draped_over_a_box_settles_on_its_top(tmp_path: Path) -> None:
    x, st, warnings = _cloth_run(tmp_path, DRAPE)
    assert warnings == ()
    assert st["peak_stretch"] < 0.3
    inside = np.all(np.abs(x - [0, 0.6, 0]) < 0.4, axis=1)
    assert not inside.any()                         # no vertex inside the box
    over = np.all(np.abs(x[:, [0, 2]]) < 0.3, axis=1)
    assert over.sum() > 100
    assert np.all(x[over, 1] >= 1.0) and np.all(x[over, 1] < 1.01)   # resting on the top
    hang = np.any(np.abs(x[:, [0, 2]]) > 0.41, axis=1)
    assert np.all(x[hang, 1] < 1.0) and x[hang, 1].min() < 0.8       # and hanging down


def test_a_cloth_settles_over_a_box_shaped_terrain(tmp_path: Path) -> None:
    # a plateau with one-cell cliffs: pushed straight up, the cloth crumpled (peak 5-15)
    x, st, warnings = _cloth_run(tmp_path, """
terrain stand { size [2, 1, 2]  resolution 65
                height (abs(x - 0.5) < 0.2 and abs(z - 0.5) < 0.2) ? 1 : 0 }
cloth c {
  grid 20 x 20  spacing 0.05  at [-0.475, 1.3, -0.475]  axes [1, 0, 0] [0, 0, 1]
  mass 0.005
  springs { structural 300  shear 100  bend 1  damping 0.3 }
  force gravity [0, -9.81, 0]
  collide stand { friction 0.5 }
  integrator implicit  dt 1/120  duration 1.5
}
place c
""")
    assert warnings == ()
    assert st["peak_stretch"] < 0.3 and st["max_stretch"] < 0.15
    plateau = np.all(np.abs(x[:, [0, 2]]) < 0.35, axis=1)
    np.testing.assert_allclose(x[plateau, 1], 1.0, atol=0.03)        # lying on the top
    assert x[:, 1].min() < 0.9                                        # hanging over its sides


def test_a_cloth_drapes_a_declared_object_with_a_margin(tmp_path: Path) -> None:
    x, st, warnings = _cloth_run(tmp_path, TABLE + """cloth c {
  grid 28 x 28  spacing 0.04  at [-0.54, 1.0, -0.54]  axes [1, 0, 0] [0, 0, 1]
  mass 0.003
  springs { structural 300  shear 100  bend 1  damping 0.3 }
  force gravity [0, -9.81, 0]
  collide table { friction 0.6  margin 0.01 }
  integrator implicit  dt 1/120  duration 1
}
place table
place c
""")
    assert warnings == ()
    assert not _inside_table(x, -0.009).any()       # the margin is kept (less a mm)
    over = np.all(np.abs(x[:, [0, 2]]) < [0.42, 0.26], axis=1)
    np.testing.assert_allclose(x[over, 1], 0.72 + 0.011, atol=0.005)  # on top, 1 cm off


# ---- errors ------------------------------------------------------------------------------------

@pytest.mark.parametrize("entry,message,column", [
    ("collide torus(-1, 0.2)", "torus() major must be > 0", 11),
    ("collide torus(1)", "torus", 11),
    ("collide nothing", "cannot collide with nothing", 11),
    ("collide box(1) at [0, 1]", "at", 21),
    ("collide box(1) { frictoin 0.5 }", "unknown property 'frictoin' in collide", 20),
    ("collide box(1) at [0, 1, 0] { frictoin 0.5 }", "unknown property 'frictoin'", 33),
    ("collide box(1) { radius 0.1 }", "'radius' belongs to collide self", 20),
    ("collide self at [0, 1, 0]", "collide self has no placement", 16),
    ("collide box(1)\n  rotate [0, 30, 0]", "'rotate' places a collider", 3),
])
def test_bad_colliders_are_errors_at_the_source(proc_file: ProcFile, entry: str, message: str,
                                                column: int) -> None:
    path = proc_file("particles p {\n  emitter point { count 5 }\n  " + entry + "\n}\nplace p\n")
    with pytest.raises(ProcError) as err:
        procc.build(str(path))
    e = err.value
    if isinstance(e, ProcErrors):
        e = e.errors[0]
    assert message in e.message + " " + (e.hint or "")
    assert e.span is not None and e.span.line >= 3
    if "\n" not in entry:
        assert (e.span.line, e.span.column) == (3, column)
    out = run_procc("check", str(path))
    assert out.returncode == 1 and "error:" in out.stderr and "^" in out.stderr
    assert "Traceback" not in out.stderr


def test_an_unknown_collider_suggests_a_name(proc_file: ProcFile) -> None:
    path = proc_file(TABLE + "particles p {\n  emitter point { count 5 }\n  collide tabel\n}\n"
                     "place p\n")
    with pytest.raises(ProcError) as err:
        procc.build(str(path))
    assert "cannot collide with tabel" in err.value.message
    assert "did you mean 'table'" in (err.value.hint or "")


def test_an_open_mesh_is_not_a_collider(proc_file: ProcFile, tmp_path: Path) -> None:
    (tmp_path / "sheet.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 0 1\nv 1 0 1\nv 0 1 0\n"
                                        "f 1 2 3\nf 2 4 3\nf 1 5 2\nf 2 5 4\n", encoding="utf-8")
    path = proc_file('particles p {\n  emitter point { count 5 }\n  collide mesh("sheet.obj")\n}'
                     "\nplace p\n")
    with pytest.raises(ProcError) as err:
        procc.build(str(path))
    assert "cannot collide with the mesh" in err.value.message and err.value.span.line == 3


def test_a_terrain_collider_may_be_moved_but_not_turned(proc_file: ProcFile) -> None:
    base = ("terrain hills { size [4, 1, 4]  resolution 9 }\nparticles p {\n"
            "  emitter point(center: [0.3, 3, -0.2]) { count 1 }\n  force gravity [0, -9.81, 0]\n"
            "  collide hills {mods} { restitution 0  friction 5 }\n  duration 1.5\n}\n"
            "place p\n")
    with pytest.raises(ProcError, match="may be moved with at, not rotated"):
        procc.build(base.replace("{mods}", "rotate [0, 10, 0]"))
    ev = procc.evaluator(base.replace("{mods}", "at [0.5, 0.5, 0]"))
    (x,) = ev.built["p"].extra["state"].x
    ground = ev.built["hills"].extra["sampler"].height(np.array([x[0] - 0.5]), np.array([x[2]]))
    assert x[1] == pytest.approx(float(ground[0]) + 0.5, abs=1e-6)   # on the moved ground


def test_box_colliders_are_exact_solids_and_sheared_ones_meshes(tmp_path: Path) -> None:
    from procc.compiler.kernels.collide import MeshCollider, SolidCollider
    text = ("particles p {{\n  emitter point {{ count 1 }}\n  collide box(1) {mods}\n}}\n"
            "place p\n")
    solid = procc.evaluator(text.format(mods="scale [2, 1, 3] rotate [0, 45, 0]"))
    (col,) = solid.built["p"].extra["spec"].colliders.static
    assert isinstance(col, SolidCollider) and col.solid.params == (2.0, 1.0, 3.0)
    sheared = procc.evaluator(text.format(mods="rotate [0, 45, 0] scale [2, 1, 1]"))
    (col,) = sheared.built["p"].extra["spec"].colliders.static
    assert isinstance(col, MeshCollider)


def test_a_cloth_pinned_inside_a_box_still_blows_up_and_says_so(tmp_path: Path) -> None:
    _, st, warnings = _cloth_run(tmp_path, """cloth c {
  grid 16 x 16  spacing 0.05  at [0, 1, 0]
  pin [[0, 0]]
  springs { structural 300  shear 100  bend 1  damping 0.3 }
  force gravity [0, -9.81, 0]
  collide box(0.6) at [0, 1, 0]
  integrator implicit  dt 1/60  duration 0.5
}
place c
""")
    # the pin cannot leave the box and its neighbours are pushed out of it
    assert st["peak_stretch"] > 2.0
    (w,) = warnings
    assert w.message.startswith("cloth 'c' blew up") and w.span.line == 1
