"""Noise functions, terrains, planets, clouds and rocks through the language: Perlin's reference
values, noise identities that follow from the definitions, terrain statistics, determinism,
erosion, the height/slope sampler, and the geometry each generator emits."""

from __future__ import annotations

import io
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import procc
from procc.backends.pov import pov_assets
from conftest import run_procc
from procc.compiler import ir
from procc.compiler.evaluate import evaluate
from procc.settings import Options
from procc.compiler.expr import Resolver, evaluate_const
from procc.dsl.transform import parse_expression
from procc.errors import CheckError, EvalError, LimitExceeded, ProcErrors

PERLIN_REF = "0.13691995878400012"      # Perlin's Java ImprovedNoise.noise(3.14, 42, 7)


def _eval(text: str) -> float:
    return evaluate_const(parse_expression(text), Resolver())


def _write(tmp_path: Path, text: str, name: str = "t.proc") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _ev(tmp_path: Path, text: str, **kw: object) -> procc.compiler.evaluate.Evaluator:
    return procc.evaluator(_write(tmp_path, text), **kw)


def _unchecked(tmp_path: Path, text: str) -> ir.Scene:
    """Evaluate without the check stage (which does not yet know the runtime names x, z)."""
    return evaluate(procc.load(_write(tmp_path, text)), Options())


# ---- noise functions in expressions ------------------------------------------------------------


def test_procc_eval_perlin_reference_value() -> None:
    out = run_procc("eval", "perlin(3.14, 42, 7)")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == PERLIN_REF


def test_noise_at_lattice_points_is_zero() -> None:
    assert _eval("perlin(1, 2, 3)") == 0.0 and _eval("perlin(-4, 0, 17)") == 0.0
    assert _eval("simplex(0, 0)") == 0.0 and _eval("simplex(0, 0, 0)") == 0.0


def test_fractal_sums_follow_their_definitions() -> None:
    p = _eval("perlin(0.3, 0.7)")
    p2 = _eval("perlin(0.6, 1.4)")
    assert _eval("fbm(perlin, 0.3, 0.7, octaves: 1)") == pytest.approx(p, abs=1e-15)
    assert _eval("fbm(perlin, 0.3, 0.7, octaves: 2, gain: 0.5, lacunarity: 2)") == \
        pytest.approx((p + 0.5 * p2) / 1.5, abs=1e-15)
    assert _eval("ridged(perlin, 0.3, 0.7, octaves: 1)") == pytest.approx((1 - abs(p)) ** 2)
    assert _eval("billow(perlin, 0.3, 0.7, octaves: 1)") == pytest.approx(2 * abs(p) - 1)
    assert _eval("perlin(0.3, 0.7, frequency: 2)") == pytest.approx(p2, abs=1e-15)
    # a nested function's frequency scales the coordinates it is given
    assert _eval("fbm(fbm(perlin, octaves: 1, frequency: 2), 0.3, 0.7, octaves: 1)") == \
        pytest.approx(p2, abs=1e-15)
    assert _eval("perlin(0.3, 0.7, 0.2, seed: 3)") != _eval("perlin(0.3, 0.7, 0.2)")
    assert abs(_eval("warp(simplex, 0.5, 0.3, 0.7)")) <= 1.0


@pytest.mark.parametrize("text,message", [
    ("fbm(3, 0.5, 0.5)", "first argument must be perlin, simplex"),
    ("fbm(perlin, 0.5, 0.5, octave: 3)", "no parameter 'octave'"),
    ("fbm(perlin)", "no points to sample here"),
    ("diamond_square(roughness: 0.5)", "only works in a terrain's height"),
    ("perlin(1)", "takes 2 or 3 coordinates"),
    ("fbm(perlin, 0.5, 0.5, octaves: 2.5)", "octaves must be a whole number"),
])
def test_noise_errors(text: str, message: str) -> None:
    with pytest.raises(EvalError, match=message):
        _eval(text)


# ---- terrain ------------------------------------------------------------------------------------

HILLS = """terrain hills {
  size [100, 20, 80]  resolution 65
  height 0.7 * diamond_square(roughness: 0.55) + 0.3 * fbm(simplex, octaves: 6, gain: 0.5)
  SEED
}
place hills
"""


def _hills(tmp_path: Path, seed: str = "", extra: str = "") -> procc.compiler.evaluate.Built:
    ev = _ev(tmp_path, extra + HILLS.replace("SEED", seed))
    return ev.built["hills"]


def test_terrain_statistics(tmp_path: Path) -> None:
    built = _hills(tmp_path)
    st = built.stats
    assert st["vertices"] == 65 * 65 and st["triangles"] == 2 * 64 * 64
    assert st["height"] == [0.0, 20.0]
    assert st["bbox"] == [[-50.0, 0.0, -40.0], [50.0, 20.0, 40.0]]
    mesh = built.placed.shape.children[0].shape
    assert isinstance(mesh, ir.Mesh) and mesh.normals is not None and mesh.colors is not None
    n = mesh.faces
    v = mesh.vertices
    up = np.cross(v[n[:, 1]] - v[n[:, 0]], v[n[:, 2]] - v[n[:, 0]])[:, 1]
    assert np.all(up > 0)                                    # the IR's outward (+y) winding


def test_terrain_is_deterministic_and_follows_its_seed(tmp_path: Path) -> None:
    a = _hills(tmp_path).extra["heightfield"]
    b = _hills(tmp_path).extra["heightfield"]
    other = _hills(tmp_path, extra="rock pebble { size 1 }\nplace pebble\n").extra["heightfield"]
    seeded = _hills(tmp_path, seed="seed 2").extra["heightfield"]
    assert np.array_equal(a, b) and np.array_equal(a, other)
    assert not np.allclose(a, seeded)


def test_thermal_erosion_lowers_the_slopes(tmp_path: Path) -> None:
    base = "terrain t { size [100, 20, 100]  resolution 65  height diamond_square(roughness: 0.6)\n"
    st0 = _ev(tmp_path, base + "}\nplace t\n").built["t"].stats
    st1 = _ev(tmp_path, base + "  erosion { kind thermal  iterations 200  talus 30 }\n}\n"
                               "place t\n").built["t"].stats
    st2 = _ev(tmp_path, base + "  erosion { kind hydraulic  iterations 100 }\n}\n"
                               "place t\n").built["t"].stats
    assert st1["erosion"] == ["thermal 200"] and st2["erosion"] == ["hydraulic 100"]
    assert st1["max_slope"] < 0.85 * st0["max_slope"] and st1["max_slope"] < 30 + 12
    assert st1["mean_slope"] < st0["mean_slope"]
    assert st2["mean_slope"] < 0.95 * st0["mean_slope"]
    assert st1["height"] == st2["height"] == [0.0, 20.0]


def test_sampler_interpolates_the_heightfield(tmp_path: Path) -> None:
    built = _hills(tmp_path)
    s = built.extra["sampler"]
    mesh = built.placed.shape.children[0].shape
    v = mesh.vertices
    assert np.allclose(s.height(v[:, 0], v[:, 2]), v[:, 1], atol=1e-12)
    grid = v[:, 1].reshape(65, 65)
    cx = (v[0, 0] + v[1, 0]) / 2
    cz = (v[0, 2] + v[65, 2]) / 2
    assert s.height(cx, cz) == pytest.approx(grid[:2, :2].mean())
    xs, zs = np.meshgrid(np.linspace(-60, 60, 7), np.linspace(-50, 50, 5))
    assert s.height(xs, zs).shape == (5, 7)                 # outside: the nearest border value
    assert s.height(-70.0, -45.0) == pytest.approx(grid[0, 0])


def test_slope_of_a_ramp(tmp_path: Path) -> None:
    text = "terrain ramp { size [100, 20, 50]  resolution 33  height x }\nplace ramp\n"
    scene = _unchecked(tmp_path, text)
    (st,) = scene.stats
    expected = math.degrees(math.atan(20 / 100))
    assert st["mean_slope"] == pytest.approx(expected)
    assert st["max_slope"] == pytest.approx(expected)
    mesh = scene.declarations["ramp"].shape.children[0].shape
    assert np.allclose(mesh.vertices[:, 1], (mesh.vertices[:, 0] + 50) * 0.2)


def test_check_knows_the_noise_functions_in_a_fresh_process(tmp_path: Path) -> None:
    out = run_procc("check", _write(tmp_path, "terrain t { height fbm(simplex, octaves: 4) }\n"
                                              "place t\n"))
    assert out.returncode == 0, out.stderr


def test_check_accepts_x_and_z_in_a_height(tmp_path: Path) -> None:
    procc.check(_write(tmp_path, "terrain ramp { height x * 2 + perlin(x * 8, z * 8) }\n"
                                 "place ramp\n"))


def test_by_height_bands_colour_the_vertices(tmp_path: Path) -> None:
    text = ("material sea_sand { color [0.9, 0.8, 0.6] }\n"
            "terrain t { size [100, 10, 100]  resolution 65\n"
            "  height diamond_square(roughness: 0.5)\n"
            "  material by_height { 0.0 sea_sand  0.5 [0.1, 0.5, 0.1]  0.9 snow } }\nplace t\n")
    built = _ev(tmp_path, text).built["t"]
    mesh = built.placed.shape.children[0].shape
    h = built.extra["heightfield"].reshape(-1)
    low, high = h < 0.3, h > 0.95
    assert low.any() and high.any()
    # colours vary by ±12 % (a faint noise) and turn to rock on steep faces: compare medians
    assert np.allclose(np.median(mesh.colors[low], axis=0), [0.9, 0.8, 0.6], atol=0.06)
    assert np.allclose(np.median(mesh.colors[high], axis=0), [0.95, 0.96, 1.0], atol=0.08)


@pytest.mark.parametrize("bands,message", [
    ("0.0 sand  0.5 lava", "unknown material 'lava'"),
    ("0.5 sand  0.2 snow", "band heights must increase"),
    ("0.0 sand  0.5", "takes pairs"),
])
def test_band_errors(tmp_path: Path, bands: str, message: str) -> None:
    text = f"terrain t {{ resolution 9  material by_height {{ {bands} }} }}\nplace t\n"
    with pytest.raises(EvalError, match=message):
        procc.build(_write(tmp_path, text))


def test_water_and_heightmap_export(tmp_path: Path) -> None:
    text = ("terrain lake { size [100, 20, 100]  resolution 33  water 0.3  export on }\n"
            "place lake\n")
    scene = procc.build(_write(tmp_path, text))
    (st,) = scene.stats
    assert st["water"] == pytest.approx(6.0)
    water = scene.declarations["lake"].shape.children[1]
    assert isinstance(water.shape, ir.Box)
    top = water.transform[1, 3] + water.shape.size[1] / 2
    assert top == pytest.approx(6.0) and water.shape.size[0] == 100
    assert scene.materials[water.material].transmit > 0
    img = Image.open(io.BytesIO(scene.assets["lake_height.png"]))
    assert img.size == (33, 33) and img.mode == "I;16"
    a = np.asarray(img)
    assert a.min() == 0 and a.max() == 65535


def test_resolution_limit(tmp_path: Path) -> None:
    text = "terrain t { resolution 2049 }\nplace t\n"
    with pytest.raises(LimitExceeded, match="triangles"):
        procc.build(_write(tmp_path, text), max_triangles=1_000_000)


# ---- planet, cloud, rock ----------------------------------------------------------------------


def _closed(faces: np.ndarray) -> bool:
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    fwd = {tuple(x) for x in e.tolist()}
    return len(fwd) == len(e) and all((b, a) in fwd for a, b in fwd)


def _volume(v: np.ndarray, f: np.ndarray) -> float:
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6)


def test_planet_radius_amplitude_and_sea(tmp_path: Path) -> None:
    text = "planet world { radius 10  faults 500  amplitude 0.4  subdivisions 4  water on }\n" \
           "place world\n"
    scene = procc.build(_write(tmp_path, text))
    (st,) = scene.stats
    parts = scene.declarations["world"].shape.children
    mesh, sea = parts[0].shape, parts[1].shape
    r = np.linalg.norm(mesh.vertices, axis=1)
    assert np.abs(r - 10).max() == pytest.approx(0.4)        # the largest fault offset
    assert len(mesh.vertices) == 10 * 4 ** 4 + 2 and _closed(mesh.faces)
    assert _volume(mesh.vertices, mesh.faces) == pytest.approx(4 / 3 * math.pi * 1000, rel=0.03)
    assert isinstance(sea, ir.Sphere) and sea.radius == pytest.approx(10.0)
    assert 0 < st["land_fraction"] < 1


def test_cloud_is_a_medium_with_a_df3_density(tmp_path: Path) -> None:
    text = ("cloud puff { size [20, 8, 20]  density fbm(perlin, octaves: 5)  resolution 24 }\n"
            "place puff\n")
    scene = procc.build(_write(tmp_path, text))
    medium = scene.declarations["puff"].shape
    assert isinstance(medium, ir.Medium) and medium.size == (20.0, 8.0, 20.0)
    d = medium.density
    assert d.shape == (24, 10, 24) and d.max() == 1.0 and d.min() == 0.0
    assert np.all(d[[0, -1]][:, [0, -1]][:, :, [0, -1]] == 0)   # faded out at the corners
    assert medium.asset not in scene.assets         # the POV backend encodes the density
    data = pov_assets(scene)[medium.asset]
    assert struct.unpack(">HHH", data[:6]) == (24, 10, 24) and len(data) == 6 + d.size
    pov = procc.emit(scene, "pov").decode()
    assert f'density_file df3 "{medium.asset}"' in pov


def test_rock_is_a_closed_mesh_of_its_size(tmp_path: Path) -> None:
    text = "rock stone { size [2, 1, 1.5]  roughness 0.5  depth 3 }\nplace stone\n"
    scene = procc.build(_write(tmp_path, text))
    (st,) = scene.stats
    mesh = scene.declarations["stone"].shape
    assert st["closed"] and _closed(mesh.faces) and st["triangles"] == 12 * 4 ** 3
    assert np.allclose(np.ptp(mesh.vertices, axis=0), [2, 1, 1.5])
    assert 0 < st["volume"] < 3.0 and st["volume"] == pytest.approx(_volume(mesh.vertices,
                                                                            mesh.faces))


def test_amplitude_must_be_below_the_radius(tmp_path: Path) -> None:
    with pytest.raises(EvalError, match="smaller than the radius"):
        procc.build(_write(tmp_path, "planet p { radius 1  amplitude 2 }\nplace p\n"))


def test_misspelt_erosion_words(tmp_path: Path) -> None:
    # `kind thermal  talsu 30` reads as one property with three values: the stray word is named
    with pytest.raises(EvalError, match="'talsu' is not a property of erosion") as err:
        procc.build(_write(tmp_path, "terrain t { erosion { kind thermal  talsu 30 } }\n"
                                     "place t\n"))
    assert "talus" in (err.value.hint or "")
    with pytest.raises((ProcErrors, CheckError), match="unknown property 'talsu'") as err2:
        procc.build(_write(tmp_path, "terrain t { erosion { talsu 30 } }\nplace t\n"))
    assert "talus" in (err2.value.hint or "")


@pytest.mark.parametrize("name", ["alps", "hills", "dunes", "archipelago"])
def test_stdlib_landscapes(tmp_path: Path, name: str) -> None:
    st = _ev(tmp_path, f'import "landscapes"\nplace landscapes.{name}(detail: 33)\n').built
    (built,) = st.values()
    assert built.stats["height"][1] > 0 and built.stats["vertices"] == 33 * 33


# ---- 1D midpoint displacement: midpoint1d(x, …) -------------------------------------------------


def test_midpoint1d_samples_one_curve() -> None:
    from procc.compiler.generators.terrain import midpoint_profile
    from procc.compiler.kernels import terrain as T
    curve = midpoint_profile(7, 6, 0.6)
    kernel = T.midpoint_displacement_1d(6, 0.6, np.random.default_rng(7))
    assert np.allclose(curve, T.normalise(kernel) * 2 - 1)       # rescaled to [-1, 1]
    assert curve.min() == -1.0 and curve.max() == 1.0
    # both ends are the undisplaced end points, so they are equal
    assert _eval("midpoint1d(0, seed: 7, levels: 6, roughness: 0.6)") == pytest.approx(curve[0])
    assert _eval("midpoint1d(1, seed: 7, levels: 6, roughness: 0.6)") == pytest.approx(curve[0])
    k = 21
    at = _eval(f"midpoint1d({k} / 64, seed: 7, levels: 6, roughness: 0.6)")
    assert at == pytest.approx(curve[k])
    # linear between samples, clipped outside [0, 1]
    half = _eval(f"midpoint1d({k + 0.5} / 64, seed: 7, levels: 6, roughness: 0.6)")
    assert half == pytest.approx((curve[k] + curve[k + 1]) / 2)
    assert _eval("midpoint1d(1.5, seed: 7, levels: 6, roughness: 0.6)") == pytest.approx(curve[-1])
    # roughness by position, or as a Hurst exponent (r = 2^-H)
    assert _eval("midpoint1d(0.3, 0.5, seed: 2)") == _eval("midpoint1d(0.3, hurst: 1, seed: 2)")


def test_midpoint1d_increments_scale_with_the_hurst_exponent() -> None:
    from procc.compiler.generators.terrain import midpoint_profile
    # roughness r = 2^-H per level: Var[h(x + d) - h(x)] ~ d^(2H)
    lags = 2 ** np.arange(7)
    for hurst in (0.3, 0.5, 0.8):
        var = np.zeros(len(lags))
        for seed in range(30):
            c = midpoint_profile(seed, 14, 2.0**-hurst)
            var += [np.mean((c[k:] - c[:-k]) ** 2) for k in lags]
        slope = np.polyfit(np.log(lags), np.log(var), 1)[0]
        assert slope / 2 == pytest.approx(hurst, abs=0.05)


def test_midpoint1d_makes_a_ridge_line_terrain(tmp_path: Path) -> None:
    text = "terrain ridge { resolution 65  height midpoint1d(x, roughness: 0.6)  SEED }\n" \
           "place ridge\n"
    h = _ev(tmp_path, text.replace("SEED", "")).built["ridge"].extra["heightfield"]
    assert np.allclose(h, h[0][None, :])                 # one profile, constant along z
    assert h.min() == 0.0 and h.max() == 1.0
    again = _ev(tmp_path, text.replace("SEED", "")).built["ridge"].extra["heightfield"]
    seeded = _ev(tmp_path, text.replace("SEED", "seed 3")).built["ridge"].extra["heightfield"]
    assert np.array_equal(h, again) and not np.allclose(h, seeded)


@pytest.mark.parametrize(("text", "message"), [
    ("midpoint1d()", "takes a position x"),
    ("midpoint1d(0.5, roughness: 1.5)", "roughness must be between 0 and 1"),
    ("midpoint1d(0.5, levels: 30)", "levels must be a whole number from 1 to 20"),
    ("midpoint1d(0.5, roughness: 0.5, hurst: 1)", "roughness or hurst, not both"),
    ("midpoint1d(0.5, octaves: 3)", "has no parameter 'octaves'"),
])
def test_midpoint1d_errors(text: str, message: str) -> None:
    with pytest.raises(EvalError, match=message):
        _eval(text)


# ---- terrain by triangle subdivision ------------------------------------------------------------


def test_triangle_subdivision_is_the_heightfield_mesh() -> None:
    from procc.compiler.kernels import terrain as T
    # two triangles split along the anti-diagonal, subdivided 1-to-4 three times: every triangle
    # keeps that diagonal's direction, so the faces are the heightfield grid's (81 vertices)
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 0, 1], [1, 0, 1]])
    verts, faces = T.triangle_subdivision(v, np.array([[0, 2, 1], [1, 2, 3]]), 3,
                                          np.random.default_rng(0), direction=[0, 1, 0])
    assert len(verts) == 9 * 9 and len(faces) == 2 * 4**3
    grid = np.rint(verts[:, 2] * 8).astype(int) * 9 + np.rint(verts[:, 0] * 8).astype(int)
    assert sorted(grid.tolist()) == list(range(81))
    _, _, hf = T.heightfield_mesh(np.zeros((9, 9)), [1, 1, 1])
    as_grid = {tuple(sorted(f)) for f in grid[faces].tolist()}
    assert as_grid == {tuple(sorted(f)) for f in hf.tolist()}


def test_triangle_heights_displace_midpoints_by_the_roughness() -> None:
    from procc.compiler.generators.terrain import triangle_heights
    # level 1: the centre is the midpoint of the anti-diagonal from (x=1, z=0) to (x=0, z=1),
    # moved by N(0, r^2); the edge midpoints likewise between their corners
    r = 0.6
    rows = np.array([triangle_heights(1, r, np.random.default_rng(s)) for s in range(3000)])
    centre = rows[:, 1, 1] - (rows[:, 0, 2] + rows[:, 2, 0]) / 2
    edge = rows[:, 0, 1] - (rows[:, 0, 0] + rows[:, 0, 2]) / 2
    assert np.std(centre) == pytest.approx(r, rel=0.05) and np.std(edge) == pytest.approx(r,
                                                                                          rel=0.05)
    assert np.std(rows[:, 0, 0]) == pytest.approx(1.0, rel=0.05)          # corners: N(0, 1)
    two = triangle_heights(2, r, np.random.default_rng(1))
    assert two.shape == (5, 5) and np.isfinite(two).all()


TRI = "terrain t { method triangles  levels 5  roughness 0.55  size [10, 2, 8]  SEED }\nplace t\n"


def test_triangle_terrain_counts_range_and_determinism(tmp_path: Path) -> None:
    built = _ev(tmp_path, TRI.replace("SEED", "")).built["t"]
    st = built.stats
    assert st["method"] == "triangles" and st["levels"] == 5 and st["resolution"] == 33
    assert st["vertices"] == 33 * 33 and st["triangles"] == 2 * 4**5
    assert st["height"] == [0.0, 2.0] and st["bbox"] == [[-5.0, 0.0, -4.0], [5.0, 2.0, 4.0]]
    again = _ev(tmp_path, TRI.replace("SEED", "")).built["t"].extra["heightfield"]
    seeded = _ev(tmp_path, TRI.replace("SEED", "seed 4")).built["t"].extra["heightfield"]
    h = built.extra["heightfield"]
    assert np.array_equal(h, again) and not np.allclose(h, seeded)
    # rougher terrains are steeper at the same size
    rough = _ev(tmp_path, TRI.replace("SEED", "").replace("0.55", "0.8")).built["t"].stats
    assert rough["mean_slope"] > st["mean_slope"]
    # erosion and water work on it as on any terrain
    wet = _ev(tmp_path, TRI.replace("SEED", "erosion { kind thermal  iterations 20 }  water 0.3"))
    assert wet.built["t"].stats["erosion"] == ["thermal 20"]
    assert wet.built["t"].stats["water"] == pytest.approx(0.6)


@pytest.mark.parametrize(("body", "message"), [
    ("method triangles  resolution 65", "takes no 'resolution'"),
    ("method triangles  height x", "takes no 'height'"),
    ("method triangles  levels 13", "'levels' must be ≤ 12"),
    ("method triangles  roughness 1", "roughness must be below 1"),
    ("levels 5", "belongs to a terrain with method triangles"),
    ("method hexagons", "unknown method 'hexagons'"),
])
def test_triangle_terrain_errors(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(EvalError, match=message):
        procc.build(_write(tmp_path, f"terrain t {{ {body} }}\nplace t\n"))
