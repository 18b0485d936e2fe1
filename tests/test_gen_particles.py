"""Particle systems through the language: LANGUAGE.md §5's example, emitter counts (Poisson
rates, exact bursts), lifetimes and spreads, colliders, sub-emitters, the published ODE and
collision values (two-body Kepler orbit, elastic collision, bounce heights), the renderings
(spheres, trails, blobs, fire and smoke media), `dump --stage state`, limits and errors."""

from __future__ import annotations

import json
import math
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

import procc
from conftest import run_procc
from procc.compiler import ir
from procc.errors import EvalError, LimitExceeded, ProcError, ProcErrors

# LANGUAGE.md §5, verbatim (the particle system; the cloth is in test_gen_cloth.py).
LANGUAGE_FOUNTAIN = """\
particles fountain {
  emitter disc(center: [0, 0, 0], radius: 0.05, normal: [0, 1, 0]) {
    rate 4000                               // particles per second (or: count 20000 at t=0)
    lifetime 2.5 ± 0.5
    velocity cone(axis: [0, 1, 0], angle: 10) * (6 ± 0.4)
    mass 0.01
  }
  force gravity [0, -9.81, 0]
  force drag 0.02                           // F = -k v
  force wind [2, 0, 0] 0.1                  // drag toward a wind velocity
  force turbulence 0.5 scale 2              // curl-noise field
  collide plane([0, 1, 0], 0) { restitution 0.4  friction 0.3 }
  collide sphere([0, 1, 2], 0.5) { restitution 0.8 }
  collide self { restitution 1 }            // particle-particle, elastic
  integrator rk4  dt 1/240  duration 3
  render spheres(radius: 0.015)             // or: trails(length: 0.15), blobs(...)
  material water
}
"""
WATER = "material water { color [0.3, 0.5, 0.9]  specular 0.5 }\nplace fountain\n"
SMALL_SCENE = "scene { camera { at [1, 1.5, -5]  look_at [1, 0.5, 0] }  size 96 x 72 }\n"


def _write(tmp_path: Path, text: str, name: str = "t.proc") -> str:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


def _ev(tmp_path: Path, text: str, **kw: object) -> procc.compiler.evaluate.Evaluator:
    return procc.evaluator(_write(tmp_path, text), **kw)


def _state(tmp_path: Path, text: str, name: str = "p", **kw: object) -> tuple[object, dict]:
    ev = _ev(tmp_path, text, **kw)
    built = ev.built[name]
    return built.extra["state"], built.stats


def _system(body: str, name: str = "p") -> str:
    return f"particles {name} {{\n{body}\n}}\nplace {name}\n"


# ---- LANGUAGE.md ------------------------------------------------------------------------------


def test_language_md_fountain_checks_verbatim(tmp_path: Path) -> None:
    procc.check(_write(tmp_path, LANGUAGE_FOUNTAIN + WATER))


@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")
def test_language_md_fountain_builds_and_renders(tmp_path: Path) -> None:
    # The example as written simulates 10 000 particles for 3 s (≈15 s here); a shorter
    # duration keeps this test fast and exercises every line of it.
    text = LANGUAGE_FOUNTAIN.replace("duration 3", "duration 0.25")
    ev = _ev(tmp_path, SMALL_SCENE + text + WATER)
    res, stats = ev.built["fountain"].extra["state"], ev.built["fountain"].stats
    assert stats["kind"] == "particles" and stats["steps"] == 60 and stats["particles"] > 500
    assert np.all(res.x[:, 1] >= -1e-9)                          # collide plane([0, 1, 0], 0)
    assert np.all(np.linalg.norm(res.x - [0, 1, 2], axis=1) >= 0.5 - 1e-9)   # the sphere
    assert np.all(res.m == 0.01) and np.all((res.life >= 2.0) & (res.life <= 3.0))
    batch = ev.scene.declarations["fountain"].shape.children[0].shape
    assert isinstance(batch, ir.SphereBatch) and np.all(batch.radii == 0.015)
    png = tmp_path / "fountain.png"
    procc.render(ev.scene, str(png), quiet=True)
    assert png.stat().st_size > 500


# ---- emitters: counts, lifetimes, spreads ----------------------------------------------------


def test_rate_emits_poisson_counts_and_burst_is_exact(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 0, 0]) { rate 2000 }
      emitter box(center: [0, 0, 0], size: 1) { count 137 }
      integrator euler  dt 1/100  duration 0.5""")
    res, stats = _state(tmp_path, text)
    rated = int(np.count_nonzero(res.kind == 0))
    assert abs(rated - 1000) <= 5 * math.sqrt(1000)           # Poisson(rate · duration)
    assert int(np.count_nonzero(res.kind == 1)) == 137
    assert stats["emitted"] == rated + 137 and stats["died"] == 0
    assert stats["emitters"] == 2
    boxed = res.x[res.kind == 1]
    assert np.all(np.abs(boxed) <= 0.5)                       # inside the unit box


def test_lifetimes_speeds_masses_within_their_spreads(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 0, 0]) {
        count 2000
        lifetime 0.5 ± 0.1
        velocity cone(axis: [1, 1, 0], angle: 10) * (6 ± 0.4)
        mass 0.02 ± 0.01
      }
      integrator euler  dt 0.05  duration 0.45""")
    res, stats = _state(tmp_path, text)
    # lifetimes are uniform in [0.4, 0.6]: the quarter below 0.45 s have died
    assert np.all((res.life >= 0.45) & (res.life <= 0.6)) and np.all(res.age < res.life)
    assert abs(stats["died"] - 500) < 100 and stats["emitted"] == 2000
    speed = np.linalg.norm(res.v, axis=1)
    assert np.all((speed >= 5.6 - 1e-12) & (speed <= 6.4 + 1e-12))
    assert abs(speed.mean() - 6.0) < 0.05
    axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    angle = np.degrees(np.arccos(np.clip(res.v @ axis / speed, -1, 1)))
    assert angle.max() <= 10 + 1e-9 and angle.max() > 9    # fills the whole cap
    assert np.all((res.m >= 0.01) & (res.m <= 0.03))
    # no forces: straight lines from the origin for 0.45 s
    np.testing.assert_allclose(res.x, res.v * 0.45, atol=1e-12)


def test_emitter_shapes_place_particles_on_them(tmp_path: Path) -> None:
    text = _system("""
      emitter sphere(center: [1, 2, 3], radius: 0.5, surface: on) { count 300 }
      emitter disc(center: [0, 1, 0], radius: 2, normal: [0, 0, 1]) { count 300 speed 1 }
      emitter surface_of(sphere(1)) { count 300  speed 0.5 }
      emitter surface_of(box([2, 4, 6])) { count 300 }
      emitter cone(center: [0, 0, 0], axis: [0, 0, 1], angle: 5) { count 300  speed 2 }
      integrator euler  dt 0.1  duration 0.1""")
    res, _ = _state(tmp_path, text)
    x, v, k = res.x, res.v, res.kind
    np.testing.assert_allclose(np.linalg.norm(x[k == 0] - [1, 2, 3], axis=1), 0.5)
    disc = x[k == 1] - v[k == 1] * 0.1
    assert np.all(np.abs(disc[:, 2]) < 1e-12) and np.all(np.hypot(disc[:, 0], disc[:, 1] - 1) <= 2)
    np.testing.assert_allclose(v[k == 1], np.tile([0, 0, 1.0], (300, 1)))   # along the normal
    # outward normals of the tessellated sphere: radius 1 + 0.5 · 0.1 (to the mesh's chord error)
    r = np.linalg.norm(x[k == 2], axis=1)
    assert np.all((r > 1.0) & (r <= 1.05 + 1e-9)) and r.mean() > 1.04
    b = np.abs(x[k == 3])
    on_face = np.isclose(b, [1, 2, 3]).any(axis=1)
    assert np.all(on_face) and np.all(b <= np.array([1, 2, 3]) + 1e-9)
    cone_dirs = v[k == 4] / 2
    assert np.all(np.degrees(np.arccos(np.clip(cone_dirs[:, 2], -1, 1))) <= 5 + 1e-9)


def test_surface_of_a_declaration(tmp_path: Path) -> None:
    text = ("rock stone { size 1 seed 3 }\n" + _system("""
      emitter surface_of(stone) { count 200 }
      integrator euler  dt 0.1  duration 0.1"""))
    res, _ = _state(tmp_path, text)
    rock = procc.build(_write(tmp_path, "rock stone { size 1 seed 3 }\nplace stone\n", "r.proc"))
    mesh = rock.declarations["stone"].shape
    while not isinstance(mesh, ir.Mesh):
        mesh = mesh.children[0].shape
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert res.x.shape == (200, 3) and np.all((res.x >= lo - 1e-9) & (res.x <= hi + 1e-9))


def test_colour_and_size_keyframes_over_life(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 0, 0]) {
        count 400  lifetime 1 ± 0.5
        color [[0, 1, 0, 0], [1, 0, 0, 1]]      // life fraction, r, g, b
        size [2, 0]
      }
      integrator euler  dt 0.1  duration 0.4
      render spheres(radius: 0.1)""")
    ev = _ev(tmp_path, text)
    res = ev.built["p"].extra["state"]
    batch = ev.scene.declarations["p"].shape.children[0].shape
    frac = res.age / res.life
    np.testing.assert_allclose(batch.colors, np.stack([1 - frac, 0 * frac, frac], axis=1))
    np.testing.assert_allclose(batch.radii, 0.1 * 2 * (1 - frac))


# ---- forces and colliders ---------------------------------------------------------------------


def test_particles_never_go_below_a_ground_plane(tmp_path: Path) -> None:
    text = _system("""
      emitter disc(center: [0, 0.1, 0], radius: 0.1, normal: [0, 1, 0]) {
        rate 3000  lifetime 3
        velocity cone(axis: [0, 1, 0], angle: 30) * (4 ± 1)
      }
      force gravity [0, -9.81, 0]
      force turbulence 2 scale 0.5
      collide plane([0, 1, 0], 0) { restitution 0.6  friction 0.2 }
      integrator midpoint  dt 1/100  duration 1.5""")
    ev = _ev(tmp_path, text)
    dump = ev.built["p"].extra["dump_state"]
    for step in (40, 90, None):
        ys = [json.loads(line)["position"][1] for line in dump(step).splitlines()]
        assert len(ys) > 100 and min(ys) >= -1e-9


def test_kill_collider_removes_particles_and_spawn_on_hit(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 1, 0]) {
        count 100  velocity [0, -2, 0] + sphere_dir() * 0.1
        spawn on hit 3 { speed 0  lifetime 10 }
        spawn on death 5 { speed 0  lifetime 10 }
      }
      collide plane([0, 1, 0], 0) { kill on }
      integrator euler  dt 0.01  duration 1""")
    res, stats = _state(tmp_path, text)
    assert not np.any(res.kind == 0) and stats["died"] == 100     # every parent hit the floor
    assert np.count_nonzero(res.kind == 1) == 300 and np.count_nonzero(res.kind == 2) == 500
    assert np.all(np.abs(res.x[:, 1]) < 1e-9)                     # born where the parents died


def test_sub_emitters_start_where_their_parent_died(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 0, 0]) {
        count 10  velocity [1, 0, 0]  lifetime 0.1
        spawn on death 7 {
          velocity sphere_dir() * 0  inherit 0.5  lifetime 5
          spawn on death 2 { lifetime 1 }
        }
      }
      integrator euler  dt 0.01  duration 0.2""")
    res, stats = _state(tmp_path, text)
    assert stats["emitted"] == 10 + 70 and res.x.shape[0] == 70
    # parents die after 10 steps at x = 0.1; children move at half their parent's velocity
    np.testing.assert_allclose(res.v, np.tile([0.5, 0, 0], (70, 1)))
    np.testing.assert_allclose(res.x[:, 0], 0.1 + 0.5 * 0.1, atol=1e-12)


def test_two_body_kepler_orbit(tmp_path: Path) -> None:
    # VALUES.md: GM = 1, a = 1: period 2π and energy -0.125 (two bodies of 0.5, e = 0.5,
    # started at periapsis r = a(1 - e) = 0.5 with relative speed sqrt(GM (1 + e) / r) = √3).
    text = _system("""
      emitter point(center: [0.25, 0, 0]) { count 1  velocity [0, sqrt(3) / 2, 0]  mass 0.5 }
      emitter point(center: [-0.25, 0, 0]) { count 1  velocity [0, -sqrt(3) / 2, 0]  mass 0.5 }
      force nbody 1
      integrator rk4  dt tau / 2000  duration tau""")
    res, stats = _state(tmp_path, text)
    assert stats["steps"] == 2000
    np.testing.assert_allclose(res.x, [[0.25, 0, 0], [-0.25, 0, 0]], atol=1e-8)
    r = np.linalg.norm(res.x[0] - res.x[1])
    energy = 0.5 * np.sum(res.m * np.sum(res.v ** 2, axis=1)) - 0.5 * 0.5 / r
    assert energy == pytest.approx(-0.125, abs=1e-9)


def test_elastic_particle_collision(tmp_path: Path) -> None:
    # VALUES.md: masses 1 and 3 at 4 and 0 m/s leave at -2 and +2
    text = _system("""
      emitter point(center: [-0.5, 0, 0]) { count 1  velocity [4, 0, 0]  mass 1 }
      emitter point(center: [0, 0, 0]) { count 1  mass 3 }
      collide self { restitution 1  radius 0.05 }
      integrator euler  dt 1/1000  duration 0.2""")
    res, _ = _state(tmp_path, text)
    np.testing.assert_allclose(res.v[:, 0], [-2.0, 2.0], atol=1e-12)
    p = np.sum(res.m * res.v[:, 0])
    e = 0.5 * np.sum(res.m * res.v[:, 0] ** 2)
    assert p == pytest.approx(4.0, abs=1e-12) and e == pytest.approx(8.0, abs=1e-12)


def test_bounce_height_scales_by_restitution_squared(tmp_path: Path) -> None:
    # VALUES.md: successive bounce heights scale by c²; here the first apex after a drop from
    # 1 m with c = 0.5, at t = 1.5 · sqrt(2 h / g)
    text = _system("""
      emitter point(center: [0, 1, 0]) { count 1 }
      force gravity [0, -9.81, 0]
      collide plane([0, 1, 0], 0) { restitution 0.5 }
      integrator rk4  dt 1/1000  duration 1.5 * sqrt(2 / 9.81)""")
    res, _ = _state(tmp_path, text)
    assert res.x[0, 1] == pytest.approx(0.25, abs=1e-9)
    assert res.v[0, 1] == pytest.approx(0.0, abs=1e-9)


def test_gravity_and_drag_match_the_closed_form(tmp_path: Path) -> None:
    # v' = g - (k/m) v: v(t) = v∞ + (v0 - v∞) e^{-kt/m} with v∞ = g m / k
    text = _system("""
      emitter point(center: [0, 0, 0]) { count 1  velocity [3, 0, 0]  mass 2 }
      force gravity [0, -9.81, 0]
      force drag 0.5
      integrator rk4  dt 1/200  duration 1""")
    res, _ = _state(tmp_path, text)
    decay = math.exp(-0.25)
    vinf = -9.81 * 2 / 0.5
    np.testing.assert_allclose(res.v[0], [3 * decay, vinf * (1 - decay), 0], atol=1e-9)


# ---- rendering --------------------------------------------------------------------------------


def test_trails_follow_the_last_positions(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 0, 0]) { count 20  velocity [2, 0, 0] + [0, rand(0, 1), 0] }
      integrator euler  dt 0.01  duration 1
      render trails(length: 0.2, radius: 0.01, tail: 0.002, segments: 5)""")
    ev = _ev(tmp_path, text)
    res = ev.built["p"].extra["state"]
    cones = ev.scene.declarations["p"].shape.children[0].shape
    assert isinstance(cones, ir.ConeBatch) and len(cones.starts) == 20 * 5
    length = np.linalg.norm(cones.ends - cones.starts, axis=1).reshape(-1)
    speed = np.linalg.norm(res.v, axis=1)
    # every trail is straight and 0.2 s long: total length = 0.2 · speed
    assert length.sum() == pytest.approx(0.2 * speed.sum(), rel=1e-9)
    assert cones.r_end.max() == pytest.approx(0.01) and cones.r_start.min() == pytest.approx(0.002)
    assert ev.built["p"].stats["trail_segments"] == 100


def test_grass_trails_start_at_the_ground(tmp_path: Path) -> None:
    text = _system("""
      emitter box(center: [0, 0, 0], size: [1, 0, 1]) { count 50  velocity [0, 2, 0] }
      force gravity [0, -9.81, 0]
      integrator rk4  dt 1/100  duration 0.3
      render trails(length: 0.3, segments: 6)""")
    ev = _ev(tmp_path, text)
    cones = ev.scene.declarations["p"].shape.children[0].shape
    # the birth point is part of the trail: each blade starts at y = 0
    assert np.count_nonzero(np.abs(cones.starts[:, 1]) < 1e-12) == 50
    # samples every 0.05 s (6 segments over 0.3 s) on the parabola y = 2t - g t²/2; the
    # highest is the one at t = 0.2, just before the apex at t = 2/g; the head is the particle
    res = ev.built["p"].extra["state"]
    assert cones.ends[:, 1].max() == pytest.approx(2 * 0.2 - 0.5 * 9.81 * 0.2 ** 2, abs=1e-9)
    np.testing.assert_allclose(res.x[:, 1], 2 * 0.3 - 0.5 * 9.81 * 0.3 ** 2, atol=1e-9)
    heads = np.isclose(cones.ends[:, 1], res.x[0, 1], atol=1e-12)
    assert np.count_nonzero(heads) == 50 and np.all(cones.r_end[heads] == 0.01)


def test_blobs_make_a_closed_surface_of_the_right_radius(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 1, 0]) { count 1 }
      integrator euler  dt 0.1  duration 0.1
      render blobs(radius: 0.2, resolution: 40)""")
    ev = _ev(tmp_path, text)
    mesh = ev.scene.declarations["p"].shape.children[0].shape
    assert isinstance(mesh, ir.Mesh) and mesh.normals is not None
    r = np.linalg.norm(mesh.vertices - [0, 1, 0], axis=1)
    assert abs(r.mean() - 0.2) < 0.01
    # outward winding and normals
    v = mesh.vertices[mesh.faces]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert np.all(np.einsum("ij,ij->i", n, v.mean(axis=1) - [0, 1, 0]) > 0)
    assert np.all(np.einsum("ij,ij->i", mesh.normals, mesh.vertices - [0, 1, 0]) > 0)


@pytest.mark.parametrize("style,field", [("fire(resolution: 24, intensity: 5)", "emission"),
                                         ("smoke(resolution: 24, density: 3)", "scattering")])
def test_media_are_splatted_into_df3_assets(tmp_path: Path, style: str, field: str) -> None:
    text = _system(f"""
      emitter disc(center: [0, 0, 0], radius: 0.2, normal: [0, 1, 0]) {{
        count 500  velocity [0, 1, 0] + sphere_dir() * 0.2  color [1, 0.5, 0.1]
      }}
      integrator euler  dt 0.05  duration 0.5
      render {style}""")
    ev = _ev(tmp_path, text)
    media = [c.shape for c in ev.scene.declarations["p"].shape.children]
    assert media and all(isinstance(m, ir.Medium) for m in media)
    from procc.backends.pov import pov_assets
    files = pov_assets(ev.scene)
    for m in media:
        assert m.asset not in ev.scene.assets          # encoded by the POV backend
        data = files[m.asset]
        nx, ny, nz = struct.unpack(">HHH", data[:6])
        assert (nx, ny, nz) == m.density.shape and len(data) == 6 + nx * ny * nz
        assert 0 < m.density.max() <= 1 and any(getattr(m, field))
    res = ev.built["p"].extra["state"]
    lo = min(c.transform[:3, 3] - np.array(m.size) / 2 for c, m in
             zip(ev.scene.declarations["p"].shape.children, media))[1]
    assert lo <= np.percentile(res.x[:, 1], 1)


@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")
def test_fire_and_smoke_render(tmp_path: Path) -> None:
    text = SMALL_SCENE.replace("size", "sky [0.5, 0.5, 0.5]  size") + _system("""
      emitter disc(center: [1, 0, 0], radius: 0.2, normal: [0, 1, 0]) {
        count 400  velocity [0, 1, 0] + sphere_dir() * 0.2
        color [[1, 0.9, 0.5], [1, 0.3, 0.05]]
      }
      integrator euler  dt 0.05  duration 0.5
      render fire(resolution: 16, intensity: 20)""", "fire") + _system("""
      emitter disc(center: [1, 1.2, 0], radius: 0.2, normal: [0, 1, 0]) {
        count 200  velocity [0, 0.5, 0]  color [0.2, 0.2, 0.2]
      }
      integrator euler  dt 0.05  duration 0.5
      render smoke(resolution: 16, density: 8)""", "smoke")
    scene = procc.build(_write(tmp_path, text))
    png = tmp_path / "media.png"
    procc.render(scene, str(png), size=(48, 36), quiet=True)
    from PIL import Image
    img = np.asarray(Image.open(png).convert("RGB"), dtype=float)
    sky = img[30, 2]
    fire = img[17:21, 21:27].reshape(-1, 3).mean(axis=0)
    smoke = img[5:7, 21:26].reshape(-1, 3).mean(axis=0)
    assert np.all(fire > sky + 25) and fire[0] >= fire[2]      # the emitting medium glows
    assert np.all(smoke < sky - 15)                            # the smoke absorbs the sky


# ---- determinism, dump, stats -----------------------------------------------------------------

DET = _system("""
  emitter sphere(center: [0, 1, 0], radius: 0.1) {
    rate 500  lifetime 0.5 ± 0.2  velocity sphere_dir() * (1 ± 0.5)
    spawn on death 2 { speed 0.3 ± 0.1  lifetime 0.1 }
  }
  force gravity [0, -9.81, 0]
  force turbulence 1 scale 0.5
  integrator rk4  dt 1/100  duration 0.6
""")


def test_same_seed_gives_byte_identical_pov(tmp_path: Path) -> None:
    path = _write(tmp_path, DET)
    a = procc.emit(procc.build(path), "pov")
    b = procc.emit(procc.build(path), "pov")
    assert a == b
    assert procc.emit(procc.build(path, seed=1), "pov") != a
    seeded = _write(tmp_path, DET.replace("duration 0.6", "duration 0.6  seed 4"), "s.proc")
    assert procc.emit(procc.build(seeded), "pov") != a


def test_dump_state_json_lines_match_the_count(tmp_path: Path) -> None:
    path = _write(tmp_path, DET)
    out = run_procc("dump", path, "--stage", "state", "--object", "p")
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    stats = run_procc("stats", path, "--json")
    obj = json.loads(stats.stdout)["objects"][0]
    assert len(rows) == obj["particles"] > 0 and obj["kind"] == "particles"
    assert {"id", "position", "velocity", "age"} <= set(rows[0])
    ids = [r["id"] for r in rows]
    assert ids == sorted(set(ids))
    pos = np.array([r["position"] for r in rows])
    np.testing.assert_allclose(pos.min(axis=0), obj["bbox"][0])
    early = run_procc("dump", path, "--stage", "state", "--step", "10")
    first = [json.loads(line) for line in early.stdout.splitlines()]
    assert first and all(r["age"] <= 0.1 + 1e-9 for r in first)


def test_dump_step_replays_the_same_run(tmp_path: Path) -> None:
    # the state after step 30 of a 0.6 s run is the end state of the same system run for
    # 0.3 s: the same draws in the same order (rates are drawn for every step up front)
    long = procc.evaluator(_write(tmp_path, DET, "long.proc")).built["p"]
    short_text = DET.replace("duration 0.6", "duration 0.3")
    short = procc.evaluator(_write(tmp_path, short_text, "short.proc")).built["p"]
    assert long.extra["dump_state"](30) == short.extra["dump_state"](None) != ""


def test_stdlib_effects_build(tmp_path: Path) -> None:
    text = ('import "effects"\n'
            "place effects.firework(origin: [0, 3, 0], stars: 50, age: 0.3)\n"
            "place effects.sparks(per_second: 300, burn: 0.1)\n"
            "place effects.rain(side: 1, per_second: 200)\n"
            "place effects.banner(columns: 6, rows: 4)\n")
    scene = procc.build(_write(tmp_path, text))
    kinds = {s["name"].split("(")[0]: s for s in scene.stats}
    assert kinds["effects.firework"]["particles"] == 50
    assert kinds["effects.banner"]["vertices"] == 24 and kinds["effects.banner"]["pinned"] == 6
    assert kinds["effects.rain"]["bbox"][0][1] >= -1e-9          # the rain dies on the ground
    assert "effects.spark" in scene.materials


# ---- limits and errors ------------------------------------------------------------------------


def test_max_particles_is_checked_before_simulating(tmp_path: Path) -> None:
    text = _system("""
      emitter point(center: [0, 0, 0]) { rate 1e6  spawn on death 10 { lifetime 1 } }
      integrator euler  dt 0.01  duration 100""")
    with pytest.raises(LimitExceeded) as err:
        procc.build(_write(tmp_path, text))
    assert "more than the limit of 5,000,000" in err.value.message
    assert "--max-particles" in (err.value.hint or "") and err.value.span.line == 1
    out = run_procc(_write(tmp_path, text, "cli.proc"), "-o", str(tmp_path / "x.pov"),
                    "--max-particles", "1000")
    assert out.returncode == 1 and "limit of 1,000" in out.stderr
    assert not (tmp_path / "x.pov").exists()


def test_too_many_steps_is_an_error(tmp_path: Path) -> None:
    text = _system("emitter point(center: [0, 0, 0]) { count 1 }\n  dt 1e-9  duration 100")
    with pytest.raises(LimitExceeded, match="steps, more than 10,000,000"):
        procc.build(_write(tmp_path, text))


@pytest.mark.parametrize("body,message,line", [
    ("emitter dics(center: [0, 0, 0]) { count 1 }", "did you mean 'disc'", 2),
    ("emitter point { count 1 }\n  force gravty", "did you mean 'gravity'", 3),
    ("emitter point { }", "emits nothing", 2),
    ("emitter point { count 5  velocity 3 }", "'velocity' must be a 3-vector per particle", 2),
    ("emitter point { count 5  lifetime 1 ± 2 }", "'lifetime' must be > 0", 2),
    ("emitter point { count 5  spawn on death { } }", "spawn needs a count", 2),
    ("emitter point { count 5  spawn on birth 2 { } }", "unknown spawn event 'birth'", 2),
    ("emitter point { count 5 }\n  drag 0.1", "drag is a force", 3),
    ("emitter point { count 5 }\n  collide blob(1)", "cannot collide with blob", 3),
    ("emitter point { count 5 }\n  render glitter", "unknown particle rendering 'glitter'", 3),
    ("emitter point { count 5 }\n  force vortex(center: [0, 0, 0], spin: 2)",
     "has no parameter 'spin'", 3),
    ("emitter point { count 5  color [[1, 0], [0, 1]] }", "rows must have 3 values", 2),
    ("emitter point { count 5 }\n  collide plane([0, 1, 0], 0) { restitution 2 }",
     "'restitution' must be ≤ 1", 3),
    ("emitter point { count 5 }\n  integrator rk_4", "did you mean 'rk4'", 3),
])
def test_errors_point_at_the_source(tmp_path: Path, body: str, message: str, line: int) -> None:
    with pytest.raises(ProcError) as err:
        procc.build(_write(tmp_path, _system(body)))
    e = err.value
    if isinstance(e, ProcErrors):
        e = e.errors[0]
    text = e.message + " " + (e.hint or "")
    assert message in text and e.span is not None and e.span.line == line


def test_an_emitterless_system_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(EvalError, match="has no emitter"):
        procc.build(_write(tmp_path, _system("force gravity [0, -9.81, 0]")))


def test_cone_is_still_a_primitive_outside_velocities(tmp_path: Path) -> None:
    scene = procc.build(_write(tmp_path, "place cone(2, 1, 0)\n" + _system(
        "emitter point { count 3  velocity cone(axis: [0, 1, 0], angle: 0) * 2 }")))
    assert isinstance(scene.objects[0].shape, ir.Cone)
