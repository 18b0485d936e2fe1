"""Ecosystems through the language: self-thinning, Poisson-disk seeding, density images, instancing,
growth toward the light, LOD, ground, dumps and a still."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import procc
from procc.compiler import ir
from procc.compiler.plugin import GENERATORS, Built
from procc.compiler.generators.ecosystem import (LEAN_LIGHT, MAX_TILT, SCALE_CLAMP, plant_transforms,
                                          terrain_from_built)
from procc.compiler.kernels import ecosystem as K
from procc.compiler.kernels.terrain import export_png16
from procc.errors import CheckError, EvalError, ProcError, ProcErrors

sys.path.insert(0, str(Path(__file__).resolve().parent))   # tests/ (imagediff lives there)
from imagediff import assert_matches_golden  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PROCC = str(ROOT / ".venv" / "bin" / "procc")


def _write(tmp_path: Path, text: str, name: str = "e.proc") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _built(tmp_path: Path, text: str, name: str = "eco", **kw: object) -> Built:
    ev = procc.evaluator(_write(tmp_path, text), **kw)
    return ev.built[name]


def _eco(body: str, head: str = "ecosystem eco", scene: str = "") -> str:
    return f'import "plants"\n{scene}\n{head} {{\n{body}\n}}\nplace eco\n'


GRASS = "species grass { model plants.grass  seedlings %s  radius %s  growth %s  max_radius %s %s }"


def _grass(seedlings: float = 60, radius: str = "0.1 ± 0.05", growth: str = "0.02",
           max_radius: float = 0.6, extra: str = "") -> str:
    return GRASS % (seedlings, radius, growth, max_radius, extra)


# ---- the simulation, seen through the built object ----------------------------------------------


def test_survivors_never_overlap(tmp_path: Path) -> None:
    b = _built(tmp_path, _eco(f"area [-6, -6] to [6, 6]\n{_grass()}\nsteps 15"))
    res = b.extra["result"]
    n = len(res.x)
    assert n > 20 and b.stats["plants"] == n
    d = np.hypot(res.x[:, None] - res.x[None], res.z[:, None] - res.z[None])
    gap = d - (res.radius[:, None] + res.radius[None])
    gap[np.arange(n), np.arange(n)] = np.inf
    assert gap.min() >= 0.0
    # every survivor lies in the area and is within its species' radius limits
    assert (np.abs(res.x) <= 6).all() and (np.abs(res.z) <= 6).all()
    assert (res.radius >= 0.05 - 1e-12).all() and (res.radius <= 0.6 + 1e-12).all()


def test_self_thinning_single_cohort(tmp_path: Path) -> None:
    """One cohort (seed_steps 1): plants only die, so the count never rises; the survivors grow."""
    text = _eco("area [-5, -5] to [5, 5]\n"
                + _grass(400, "0.05 ± 0.02", "0.03 ± 0.01", 1.0, "seed_steps 1") + "\nsteps 30")
    res = _built(tmp_path, text).extra["result"]
    counts = res.count_per_step[:, 0]
    means = res.mean_radius_per_step[:, 0]
    assert (np.diff(counts) <= 0).all()
    assert counts[-1] < counts[0] / 3
    assert means[-1] > 3 * means[0]
    assert (res.birth_step == 0).all() and (res.age == 30).all()


def test_seed_steps_range_is_inclusive_and_one_based(tmp_path: Path) -> None:
    text = _eco("area [-20, -20] to [20, 20]\n"
                + _grass(30, "0.05", "0", 0.05, "seed_steps 3 to 4") + "\nsteps 6")
    res = _built(tmp_path, text).extra["result"]
    assert set(res.birth_step.tolist()) == {2, 3}        # kernel steps are 0-based
    assert (res.count_per_step[:2, 0] == 0).all() and res.count_per_step[3, 0] > 0


def test_density_map_over_x_and_z(tmp_path: Path) -> None:
    text = _eco("area [-5, -5] to [5, 5]\n"
                + _grass(80, "0.05", "0", 0.05, "density x > 1 ? 1 : 0") + "\nsteps 2")
    res = _built(tmp_path, text).extra["result"]
    assert len(res.x) > 10 and (res.x > 1).all()
    # an ecosystem-wide map multiplies into every species' map
    text = _eco("area [-5, -5] to [5, 5]\ndensity z < 0 ? 1 : 0\n"
                + _grass(80, "0.05", "0", 0.05, "density x > 1 ? 1 : 0") + "\nsteps 2")
    res = _built(tmp_path, text).extra["result"]
    assert len(res.x) > 3 and (res.x > 1).all() and (res.z < 0).all()


def test_parameter_named_like_a_property(tmp_path: Path) -> None:
    """`steps steps` reads the declaration's parameter `steps` (LANGUAGE.md §6)."""
    text = ('import "plants"\necosystem eco(steps = 3) {\n  area [-3, -3] to [3, 3]\n  '
            + _grass(20) + "\n  steps steps\n}\nplace eco(steps: 4)\n")
    ev = procc.evaluator(_write(tmp_path, text))
    (b,) = [v for k, v in ev.built.items() if k.startswith("eco")]
    assert b.stats["steps"] == 4 and b.extra["result"].count_per_step.shape == (4, 1)


# ---- instancing ---------------------------------------------------------------------------------


def _without_light(ref: str) -> str:
    """A variant's declared name without the `light` argument of a leaning variant."""
    return re.sub(r", light=\([^)]*\)", "", ref)


def _pov_parts(pov: str, eco: str = "D_eco") -> tuple[str, str]:
    """(the variant declarations, the ecosystem's declaration) of an emitted scene."""
    start = pov.index("#declare D_")
    mid = pov.index(f"#declare {eco} =")
    end = pov.index("\n};\n", mid) + 4
    return pov[start:mid], pov[mid:end]


def _instancing_scene(reps: int) -> str:
    return ('import "plants"\nparam n = 200\necosystem eco {\n  area [-60, -60] to [60, 60]\n'
            "  species herb { model plants.grass(n: radius < 0.1 ? 2 : 3)  seedlings n\n"
            "                 radius 0.1 ± 0.06 }\n"
            f"  steps 1\n  representatives {reps}\n}}\nplace eco\n")


def test_pov_grows_with_representatives_not_with_plants(tmp_path: Path) -> None:
    path = _write(tmp_path, _instancing_scene(4))
    scenes = {n: procc.build(path, defines={"n": float(n)}) for n in (200, 2000)}
    povs = {n: procc.emit(s, "pov").decode() for n, s in scenes.items()}
    plants = {n: s.stats[-1]["plants"] for n, s in scenes.items()}
    assert 180 <= plants[200] <= 210 and 1800 <= plants[2000] <= 2100
    (decl_a, eco_a), (decl_b, eco_b) = _pov_parts(povs[200]), _pov_parts(povs[2000])
    assert len(decl_a) == len(decl_b) and decl_a == decl_b      # 2 grass variants, both runs
    assert decl_a.count("#declare D_plants_grass") == 2
    # the ecosystem is one instance line per plant; nothing else in the file changes size
    assert eco_a.count("object { D_plants_grass") == plants[200]
    assert eco_b.count("object { D_plants_grass") == plants[2000]
    assert len(povs[2000]) - len(povs[200]) == len(eco_b) - len(eco_a)
    # fewer representatives, fewer declared variants (all plants cluster at radius ≈ 0.1)
    one = procc.emit(procc.build(_write(tmp_path, _instancing_scene(1), "one.proc")), "pov")
    decl_one, _ = _pov_parts(one.decode())
    assert decl_one.count("#declare D_plants_grass") == 1 and len(decl_one) < len(decl_a)


def test_same_seed_same_pov_other_seed_other_pov(tmp_path: Path) -> None:
    path = _write(tmp_path, _eco(f"area [-4, -4] to [4, 4]\n{_grass(30)}\nsteps 5"))
    a, b, c = (procc.emit(procc.build(path, seed=s), "pov") for s in (1, 1, 2))
    assert a == b and a != c


def test_seed_property_picks_another_ecosystem(tmp_path: Path) -> None:
    body = f"area [-4, -4] to [4, 4]\n{_grass(30)}\nsteps 5"
    r1 = _built(tmp_path, _eco(body + "\nseed 1")).extra["result"]
    r2 = _built(tmp_path, _eco(body + "\nseed 2")).extra["result"]
    r1b = _built(tmp_path, _eco(body + "\nseed 1")).extra["result"]
    assert np.array_equal(r1.x, r1b.x) and not np.array_equal(r1.x[:5], r2.x[:5])


def test_transforms_match_radius_ground_and_tilt(tmp_path: Path) -> None:
    """Each instance stands at (x, 0, z), is scaled so the model's crown half-width is the
    plant's radius (within the clamp) and leans at most MAX_TILT degrees."""
    b = _built(tmp_path, _eco(f"area [-5, -5] to [5, 5]\n{_grass(80)}\nsteps 12\n"
                              "representatives 3"))
    res, pl = b.extra["result"], b.extra["placement"]
    m = pl.transforms
    np.testing.assert_allclose(m[:, :3, 3], np.column_stack([res.x, np.zeros(len(res.x)), res.z]))
    lin = m[:, :3, :3]
    s = np.cbrt(np.linalg.det(lin))
    np.testing.assert_allclose(np.einsum("nji,njk->nik", lin, lin) / (s ** 2)[:, None, None],
                               np.broadcast_to(np.eye(3), lin.shape), atol=1e-12)
    tilt = np.degrees(np.arccos(np.clip(lin[:, 1, 1] / s, -1, 1)))
    assert tilt.max() <= MAX_TILT + 1e-9 and (tilt > 1.0).any()
    half = np.array([v.half_width for v in pl.variants])[pl.variant]
    centre = np.array([res.radius[(pl.cluster == c)].mean() for c in range(3)])[pl.cluster]
    ratio = res.radius / centre
    inside = (ratio > SCALE_CLAMP[0]) & (ratio < SCALE_CLAMP[1])
    assert inside.mean() > 0.8
    np.testing.assert_allclose((s * half)[inside], res.radius[inside], rtol=1e-9)
    clamped = np.clip(ratio, *SCALE_CLAMP) * centre
    np.testing.assert_allclose(s * half, clamped, rtol=1e-9)


def test_plant_transforms_tilt_maps_y_onto_up() -> None:
    up = np.array([[0.0, 1.0, 0.0], [0.6, 0.8, 0.0], [0.0, 0.8, -0.6], [0.36, 0.8, 0.48]])
    m = plant_transforms(np.zeros((4, 3)), np.full(4, 2.0), np.zeros(4), up)
    np.testing.assert_allclose(m[:, :3, 1], 2 * up, atol=1e-15)
    # a turn about y by 90 degrees sends +x to -z (POV-Ray's rotate <0, 90, 0>)
    m = plant_transforms(np.zeros((1, 3)), np.ones(1), np.array([90.0]), up[:1])
    np.testing.assert_allclose(m[0, :3, :3] @ [1, 0, 0], [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(m[0, :3, :3], ir.rotate((0, 90, 0))[:3, :3], atol=1e-15)


def test_model_arguments_see_the_representative(tmp_path: Path) -> None:
    """`model plants.tree(age: 1 + radius * 10)`: each variant's age comes from its cluster's
    mean radius (rounded to a whole number)."""
    text = _eco("area [-30, -30] to [30, 30]\n"
                "species tree { model plants.tree(age: 1 + radius * 10)  seedlings 40\n"
                "               radius 0.2 ± 0.15 }\nsteps 1\nrepresentatives 3")
    b = _built(tmp_path, text)
    res, pl = b.extra["result"], b.extra["placement"]
    for c in range(3):
        sel = pl.cluster == c
        want = int(np.floor(1 + res.radius[sel].mean() * 10 + 0.5))
        upright = sel & ~pl.leaning           # leaning plants add `light` to the same call
        refs = {pl.variants[v].ref for v in pl.variant[sel]}
        assert {pl.variants[v].ref for v in pl.variant[upright]} <= {f"plants.tree(age={want})"}
        assert {_without_light(r) for r in refs} == {f"plants.tree(age={want})"}


def test_lod_uses_cheaper_variants_far_from_the_camera(tmp_path: Path) -> None:
    scene = "scene { camera { at [0, 2, -40]  look_at [0, 0, 0] } }"
    text = _eco("area [-30, -30] to [30, 30]\n"
                "species tree { model plants.tree(age: 3)  seedlings 60  radius 0.5 }\n"
                "steps 1\nrepresentatives 1\nlod [30, 50]", scene=scene)
    ev = procc.evaluator(_write(tmp_path, text))
    b = ev.built["eco"]
    res, pl = b.extra["result"], b.extra["placement"]
    d = np.linalg.norm(np.column_stack([res.x, res.y, res.z]) - [0, 2, -40], axis=1)
    want = np.where(d < 30, 0, np.where(d < 50, 1, 2))
    assert set(want.tolist()) == {0, 1, 2}
    assert np.array_equal(pl.level, want)
    refs = np.array([_without_light(pl.variants[v].ref) for v in pl.variant])
    for level, age in ((0, 3), (1, 2), (2, 1)):
        assert set(refs[want == level].tolist()) == {f"plants.tree(age={age})"}
    seg = [ev.built[f"plants.tree(age={a})"].stats["segments"] for a in (3, 2, 1)]
    assert seg[0] > seg[1] > seg[2]


def test_species_material_paints_its_plants(tmp_path: Path) -> None:
    text = ('material red { color [0.8, 0.1, 0.1] }\n'
            + _eco(f"area [-4, -4] to [4, 4]\n{_grass(20, extra='material red')}\nsteps 2"))
    pov = procc.emit(procc.build(_write(tmp_path, text)), "pov").decode()
    _, eco = _pov_parts(pov)
    assert "texture { T_red }" in eco


def test_primitive_models_are_declared_once(tmp_path: Path) -> None:
    text = _eco("area [-10, -10] to [10, 10]\n"
                "species bush { model sphere(0.5)  seedlings 30  radius 0.5 }\n"
                "steps 1\nrepresentatives 4")
    scene = procc.build(_write(tmp_path, text))
    assert "sphere(0.5)" in scene.declarations
    pov = procc.emit(scene, "pov").decode()
    assert pov.count("= sphere {") == 1
    st = scene.stats[-1]
    assert st["variants"] == 1 and pov.count("object { D_sphere_0_5_") == st["plants"]


# ---- Poisson-disk seeding and density images ---------------------------------------------------

RSA_JAMMING = 0.5472   # random sequential adsorption of disks (Hinrichsen, Feder & Jossang 1986)


def test_spacing_keeps_seedlings_apart(tmp_path: Path) -> None:
    """`spacing 0.8`: no two plants of the species closer than 0.8, and three steps of 300
    darts fill the 10 x 10 area to about the jamming count of disks of diameter 0.8."""
    text = _eco("area [-5, -5] to [5, 5]\n" + _grass(300, "0.02", "0", 0.02, "spacing 0.8")
                + "\nsteps 3")
    res = _built(tmp_path, text).extra["result"]
    pts = np.column_stack([res.x, res.z])
    d = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    d[np.arange(len(pts)), np.arange(len(pts))] = np.inf
    assert d.min() >= 0.8
    disk = np.pi * 0.8 ** 2 / 4
    assert 0.9 * RSA_JAMMING * 10 * 10 / disk <= len(pts) <= RSA_JAMMING * 10.8 ** 2 / disk
    # without spacing the same candidates crowd: survivors only keep their radii apart
    crowd = _built(tmp_path, _eco("area [-5, -5] to [5, 5]\n" + _grass(300, "0.02", "0", 0.02)
                                  + "\nsteps 3")).extra["result"]
    assert len(crowd.x) > 3 * len(pts)


def _half_png(path: Path) -> None:
    """64 x 32 pixels, 8-bit grey: the left 32 columns white, the right 32 black."""
    from PIL import Image
    a = np.zeros((32, 64), dtype=np.uint8)
    a[:, :32] = 255
    Image.fromarray(a).save(path)


# With 64 columns over x in [-5, 5], column c is at x = -5 + 10 c / 63: the map is 1 up to
# column 31 and 0 from column 32 on.
WHITE_UNTIL, BLACK_FROM = -5 + 10 * 31 / 63, -5 + 10 * 32 / 63


def test_density_image_left_half_white(tmp_path: Path) -> None:
    _half_png(tmp_path / "half.png")
    grass = _grass(300, "0.02", "0", 0.02, 'density image("half.png")')
    res = _built(tmp_path, _eco("area [-5, -5] to [5, 5]\n" + grass + "\nsteps 1")
                 ).extra["result"]
    assert len(res.x) > 100 and (res.x < BLACK_FROM).all()
    assert np.mean(res.x < WHITE_UNTIL) > 0.95
    # the negative map, written with image() inside an expression
    grass = _grass(300, "0.02", "0", 0.02, 'density 1 - image("half.png")')
    res = _built(tmp_path, _eco("area [-5, -5] to [5, 5]\n" + grass + "\nsteps 1")
                 ).extra["result"]
    assert len(res.x) > 100 and (res.x > WHITE_UNTIL).all()
    # `density image(…) * 0.25` at the ecosystem level multiplies into the species' map
    half = _grass(600, "0.02", "0", 0.02, 'density image("half.png")')
    full = _built(tmp_path, _eco("area [-5, -5] to [5, 5]\n" + half + "\nsteps 1"))
    quarter = _built(tmp_path, _eco("area [-5, -5] to [5, 5]\ndensity image(\"half.png\") * 0.25"
                                    "\n" + half + "\nsteps 1"))
    n_full, n_quarter = full.stats["plants"], quarter.stats["plants"]
    assert 250 < n_full < 350                                 # Poisson(600) / 2
    assert 0.15 < n_quarter / n_full < 0.35
    assert (quarter.extra["result"].x < BLACK_FROM).all()


def test_density_image_rows_follow_the_heightfield_export(tmp_path: Path) -> None:
    """A 16-bit PNG from export_png16 (row 0 is z = 0 of the heightfield): white in rows 0-15
    of 33 puts the plants at the smaller z, in the first 15/32 to 16/32 of the depth."""
    h = np.zeros((33, 9))
    h[:16] = 1.0
    (tmp_path / "rows.png").write_bytes(export_png16(h))
    grass = _grass(300, "0.02", "0", 0.02, 'density image("rows.png")')
    res = _built(tmp_path, _eco("area [0, 10] to [4, 42]\n" + grass + "\nsteps 1")
                 ).extra["result"]
    assert len(res.x) > 100 and (res.z < 10 + 32 * 16 / 32).all()
    assert np.mean(res.z < 10 + 32 * 15 / 32) > 0.95


@pytest.mark.parametrize("body, scene, message, line", [
    ('density image("missing.png")', "", "cannot read image 'missing.png'", 5),
    ('image "half.png"', "", "write density image(\"map.png\")", 5),
    ('density image(3)', "", "file name in quotes", 5),
    ("", 'terrain t { height (image("half.png")) }\nplace t', "is a density map", 2),
])
def test_density_image_errors(tmp_path: Path, body: str, scene: str, message: str,
                              line: int) -> None:
    _half_png(tmp_path / "half.png")
    text = _eco("area [-3, -3] to [3, 3]\n" + _grass(10, extra=body) + "\nsteps 1", scene=scene)
    with pytest.raises(ProcError, match=re.escape(message)) as err:
        procc.build(_write(tmp_path, text))
    assert err.value.span is not None and err.value.span.line == line


# ---- growing toward the light -------------------------------------------------------------------


def _two_plants(big_at: tuple[float, float]) -> object:
    """A stand-in for the simulation: a big plant (radius 2) at ``big_at`` and a small one
    (radius 0.6) at the origin."""
    def fake(spec: K.EcosystemSpec, rng: np.random.Generator, **kw: object) -> K.EcosystemResult:
        return K.EcosystemResult(
            x=np.array([big_at[0], 0.0]), z=np.array([big_at[1], 0.0]), y=np.zeros(2),
            radius=np.array([2.0, 0.6]), species=np.array([0, 1]), age=np.array([9, 9]),
            vigor=np.ones(2), birth_step=np.zeros(2, dtype=np.int64),
            species_names=("big", "small"), count_per_step=np.array([[1, 1]]),
            mean_radius_per_step=np.array([[2.0, 0.6]]))
    return fake


TWO_TREES = _eco("area [-5, -5] to [5, 5]\n"
                 "species big { model plants.tree(age: 3)  seedlings 1  radius 2 }\n"
                 "species small { model plants.tree(age: 2)  seedlings 1  radius 0.6 }\nsteps 1")


@pytest.mark.parametrize("big_at, away", [((-1.5, 0.0), (1.0, 0.0)), ((0.0, 1.2), (0.0, -1.0))])
def test_a_taller_neighbour_makes_a_tree_grow_away_from_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, big_at: tuple[float, float],
        away: tuple[float, float]) -> None:
    """The small tree's representative is built with light toward +x and turned so that +x
    points away from the big tree (right when the big tree stands on its left)."""
    monkeypatch.setattr(K, "simulate", _two_plants(big_at))
    ev = procc.evaluator(_write(tmp_path, TWO_TREES))
    b = ev.built["eco"]
    pl = b.extra["placement"]
    lean_ref = "plants.tree(age=2, light=(0.5, 0.866025404, 0.0))"
    assert pl.leaning.tolist() == [False, True] and b.stats["leaning"] == 1
    assert [pl.variants[v].ref for v in pl.variant] == ["plants.tree(age=3)", lean_ref]
    m = pl.transforms[1]
    s = np.cbrt(np.linalg.det(m[:3, :3]))
    np.testing.assert_allclose(m[:3, 1] / s, [0, 1, 0], atol=1e-12)     # grown, not tilted
    light = m[:3, :3] @ LEAN_LIGHT / s                                   # the light in the scene
    np.testing.assert_allclose(light, [0.5 * away[0], np.sqrt(0.75), 0.5 * away[1]],
                               atol=1e-12)
    # the upright variant of the small tree was built to measure it, then withdrawn
    assert "plants.tree(age=2)" not in ev.scene.declarations  # type: ignore[attr-defined]
    assert lean_ref in ev.scene.declarations  # type: ignore[attr-defined]


def test_the_leaning_tree_s_geometry_shifts_toward_the_light(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The model built with light toward +x reaches farther right than the upright one, and in
    the scene the small tree's crown lies right of its trunk, away from the big tree."""
    upright = procc.evaluator(_write(tmp_path, 'import "plants"\nplace plants.tree(age: 2)\n',
                                     "up.proc")).built["plants.tree(age=2)"].stats["bbox"]
    monkeypatch.setattr(K, "simulate", _two_plants((-1.5, 0.0)))
    ev = procc.evaluator(_write(tmp_path, TWO_TREES))
    lean = ev.built["plants.tree(age=2, light=(0.5, 0.866025404, 0.0))"].stats["bbox"]
    (ux0, _, uz0), (ux1, uy1, uz1) = upright
    (lx0, _, lz0), (lx1, ly1, lz1) = lean
    # upright: x from 0 (the trunk) to 0.227; grown toward +x it reaches twice as far
    assert abs(lx0 - ux0) < 1e-9 and lx1 > ux1 + 0.15 and lx1 > 1.8 * ux1
    assert ly1 < uy1                                             # bent, so a little lower
    pl = ev.built["eco"].extra["placement"]
    corners = np.array([[x, y, z] for x in (lx0, lx1) for y in (0.0, ly1) for z in (lz0, lz1)])
    world = corners @ pl.transforms[1, :3, :3].T + pl.transforms[1, :3, 3]
    scale = pl.transforms[1, 1, 1]
    assert world[:, 0].min() > -1e-9                             # nothing reaches left of
    np.testing.assert_allclose(world[:, 0].max(), scale * lx1)   # the trunk at x = 0


def test_tree_default_light_is_the_tree_as_it_was(tmp_path: Path) -> None:
    """plants.tree with its default light = [0, 1, 0] draws exactly the tree written with the
    plain tropism [0, -1, 0] 0.12 (its definition before `light`)."""
    old = ("lsystem old(age = 7) {\n  define { d = 137.5; a = 32 }\n"
           "  axiom !(0.35)F(2.2)/(30)A(1)\n  iterations age  width 0.35  width_decay 0.72\n"
           "  tropism [0, -1, 0] 0.12\n"
           "  palette [[0.33, 0.22, 0.13], [0.24, 0.48, 0.12], [0.3, 0.56, 0.15]]\n"
           "  rules { A(s) -> !F(1.1*s)[&(a)/(d)A(s*0.78)]/(d)[&(a)A(s*0.72)]/(d)A(s*0.86) }\n"
           "  interpret {\n    A(s) : s < 0.5 -> ['~leaf(0.55)]/(90)['~leaf(0.5)]/(90)"
           "['~leaf(0.45)]\n  }\n}\n")
    ev = procc.evaluator(_write(tmp_path, 'import "plants"\n' + old + "place old(age: 4)\n"
                                "place plants.tree(age: 4)\n"))
    a, b = ev.built["old(age=4)"].extra["turtle"], ev.built["plants.tree(age=4)"].extra["turtle"]
    for field in ("starts", "ends", "widths", "surfaces"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert len(a.starts) == 41


def test_a_forest_grows_toward_the_light(tmp_path: Path) -> None:
    """In a real run the plants with a taller neighbour use light variants, grown upright and
    turned; the others keep the model as declared and tilt at most MAX_TILT degrees."""
    text = _eco("area [-6, -6] to [6, 6]\n"
                "species tree { model plants.tree(age: 2 + radius)  seedlings 6\n"
                "  radius 0.3 ± 0.1  growth 0.12 ± 0.04  max_radius 1.5 }\nsteps 10\n"
                "representatives 2")
    b = _built(tmp_path, text)
    pl = b.extra["placement"]
    refs = np.array([pl.variants[v].ref for v in pl.variant])
    has_light = np.array(["light=" in r for r in refs])
    assert pl.leaning.sum() > 0 and (~pl.leaning).sum() > 0
    assert np.array_equal(has_light, pl.leaning) and b.stats["leaning"] == pl.leaning.sum()
    lin = pl.transforms[:, :3, :3]
    s = np.cbrt(np.linalg.det(lin))
    up = lin[pl.leaning, :, 1] / s[pl.leaning, None]
    np.testing.assert_allclose(up, np.broadcast_to([0.0, 1.0, 0.0], up.shape), atol=1e-12)
    tilt = np.degrees(np.arccos(np.clip(lin[:, 1, 1] / s, -1, 1)))
    assert tilt.max() <= MAX_TILT + 1e-9


# ---- the ground ---------------------------------------------------------------------------------


class _Hills:
    """A stub terrain sampler: a tilted plane y = 0.5 x + 2, slope atan(0.5) everywhere."""

    def height(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        return 0.5 * x + 2.0

    def slope(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        return np.where(z > 0, 40.0, 10.0)


def test_terrain_from_built_takes_the_sampler() -> None:
    placed = ir.Placed(ir.Group(()))
    t = terrain_from_built(Built(placed, {}, {"sampler": _Hills()}), "hills", None)
    x = np.array([0.0, 2.0])
    np.testing.assert_allclose(t.height(x, x), [2.0, 3.0])
    np.testing.assert_allclose(t.slope(x, x), [10.0, 40.0])
    assert t.moisture is None
    with pytest.raises(EvalError, match="no ground height"):
        terrain_from_built(Built(placed, {}, {}), "rock", None)
    with pytest.raises(EvalError, match="no ground height"):
        terrain_from_built(Built(placed, {}, {"sampler": object()}), "rock", None)


def test_on_a_ground_with_a_sampler(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`on NAME` through the language: the named object's sampler gives the plants' heights and
    the slope preference; here an L-system carries the stub sampler for this one test."""
    real = GENERATORS["lsystem"]

    def with_sampler(ctx):  # type: ignore[no-untyped-def]
        built = real(ctx)
        if ctx.decl.name == "hills":
            built.extra["sampler"] = _Hills()
        return built
    monkeypatch.setitem(GENERATORS, "lsystem", with_sampler)
    text = _eco("area [-5, -5] to [5, 5] on hills\n"
                + _grass(60, "0.05", "0", 0.05, "prefer_slope 30") + "\nsteps 2",
                scene="lsystem hills { axiom F  iterations 0 }")
    b = _built(tmp_path, text)
    res, pl = b.extra["result"], b.extra["placement"]
    assert len(res.x) > 10 and (res.z <= 0).all()            # slope 40° where z > 0
    np.testing.assert_allclose(res.y, 0.5 * res.x + 2.0)
    np.testing.assert_allclose(pl.transforms[:, 1, 3], 0.5 * res.x + 2.0)
    assert b.stats["ground"] == "hills"


def test_on_an_object_without_a_sampler_is_an_error(tmp_path: Path) -> None:
    text = _eco(f"area [-5, -5] to [5, 5] on plants.grass\n{_grass(10)}\nsteps 1")
    with pytest.raises(EvalError, match="cannot carry plants") as err:
        procc.build(_write(tmp_path, text))
    assert err.value.span is not None and err.value.span.line == 4


@pytest.mark.skipif(not (ROOT / "procc" / "compiler" / "generators" / "terrain.py").exists(),
                    reason="no terrain generator yet")
def test_on_a_real_terrain(tmp_path: Path) -> None:
    """Plants stand on the terrain's surface, and only where it is no steeper than preferred."""
    text = _eco("area [-9, -9] to [9, 9] on hills\n"
                + _grass(60, "0.1", "0", 0.1, "prefer_slope 30") + "\nsteps 3",
                scene="terrain hills { size [20, 5, 20]  resolution 33 }\nplace hills")
    ev = procc.evaluator(_write(tmp_path, text))
    b = ev.built["eco"]
    sampler = ev.built["hills"].extra["sampler"]
    res, pl = b.extra["result"], b.extra["placement"]
    assert len(res.x) > 20 and b.stats["ground"] == "hills"
    np.testing.assert_allclose(res.y, sampler.height(res.x, res.z))
    np.testing.assert_allclose(pl.transforms[:, 1, 3], sampler.height(res.x, res.z))
    assert (sampler.slope(res.x, res.z) <= 30).all()
    assert b.stats["bbox"][0][1] < b.stats["bbox"][1][1] - 1.0


def test_flat_ground_height_preference(tmp_path: Path) -> None:
    """On flat ground every plant stands at height 0: a preference that excludes 0 kills all."""
    keep = _built(tmp_path, _eco("area [-3, -3] to [3, 3]\n"
                                 + _grass(20, extra="prefer_height [-1, 1]") + "\nsteps 2"))
    none = _built(tmp_path, _eco("area [-3, -3] to [3, 3]\n"
                                 + _grass(20, extra="prefer_height [1, 2]") + "\nsteps 2"))
    assert keep.stats["plants"] > 5 and none.stats["plants"] == 0
    assert (keep.extra["result"].y == 0).all()


# ---- errors -------------------------------------------------------------------------------------


@pytest.mark.parametrize("body,message,line", [
    (f"{_grass()}", "needs an area", 3),
    ("area [-3, -3] to [3, 3]\nspecies g { seedlings 3 radius 0.1 }", "needs a model", 5),
    ("area [3, -3] to [-3, 3]\n" + _grass(), "is empty", 4),
    ("area [-3, -3] to [3, 3] on nowhere\n" + _grass(), "unknown terrain 'nowhere'", 4),
    ("area [-3, -3] to [3, 3]\n" + _grass(extra="density x"), "between 0 and 1", 5),
    ("area [-3, -3] to [3, 3]\n" + _grass(radius="0.1 ± 0.2"), "must stay > 0", 5),
    ("area [-3, -3] to [3, 3]\n" + _grass(extra="seed_steps 3 to 2"), "empty range", 5),
    ("area [-3, -3] to [3, 3]\n" + _grass(extra="old_age 2.5"), "whole number", 5),
    ("area [-3, -3] to [3, 3]\nspecies g { model plants.grass  seedlings 3  radius 0.1 "
     "growth 0.1 }", "needs max_radius", 5),
    ("area [-3, -3] to [3, 3]\nspecies g { model nothing  seedlings 3  radius 0.1 }",
     "unknown model 'nothing'", 5),
    ("area [-3, -3] to [3, 3]\n" + _grass() + "\n" + _grass(), "already defined", 6),
    ("area [-3, -3] to [3, 3]\nlod [50, 20]\n" + _grass(), "distances that grow", 5),
])
def test_errors_point_at_the_source(tmp_path: Path, body: str, message: str, line: int) -> None:
    text = _eco(body)
    with pytest.raises(ProcError, match=re.escape(message)) as err:
        procc.build(_write(tmp_path, text))
    assert err.value.span is not None and err.value.span.line == line


def test_plant_limit_names_the_flag(tmp_path: Path) -> None:
    text = _eco("area [-3, -3] to [3, 3]\n" + _grass(5000) + "\nsteps 2")
    with pytest.raises(ProcError, match="more than the limit") as err:
        procc.build(_write(tmp_path, text), max_particles=1000)
    assert "--max-particles" in (err.value.hint or "")


def test_checker_binds_model_and_density_names(tmp_path: Path) -> None:
    ok = _eco("area [-3, -3] to [3, 3]\nspecies t { model plants.tree(age: 1 + radius + age * 0"
              " + vigor * 0)  seedlings 3  radius 0.1  density clamp(x * z, 0, 1) }\nsteps 1")
    procc.check(_write(tmp_path, ok))
    bad = _eco("area [-3, -3] to [3, 3]\nspecies t { model plants.tree(age: height)  "
               "seedlings 3  radius 0.1  density y }\nsteps 1")
    with pytest.raises(ProcErrors) as err:
        procc.check(_write(tmp_path, bad, "bad.proc"))
    found = {e.message for e in err.value.errors}
    assert found == {"unknown name 'height'", "unknown name 'y'"}
    assert all(isinstance(e, CheckError) for e in err.value.errors)


# ---- stats, dumps and the still -----------------------------------------------------------------


def test_stats_and_dump_state(tmp_path: Path) -> None:
    path = _write(tmp_path, _eco("area [-4, -4] to [4, 4]\n"
                                 + _grass(100, "0.08", "0.04", 0.8, "seed_steps 1")
                                 + "\nsteps 10"))
    out = subprocess.run([PROCC, "stats", path, "--json"], capture_output=True, text=True,
                         check=True).stdout
    st = {o["name"]: o for o in json.loads(out)["objects"]}["eco"]
    assert st["kind"] == "ecosystem" and st["steps"] == 10 and st["species"] == {
        "grass": st["plants"]}
    (x0, y0, z0), (x1, y1, z1) = st["bbox"]
    assert -4.9 < x0 < -3 and 3 < x1 < 4.9 and y1 > 0.1
    dump = subprocess.run([PROCC, "dump", path, "--stage", "state", "--object", "eco"],
                          capture_output=True, text=True, check=True).stdout
    rows = [json.loads(line) for line in dump.splitlines()]
    assert len(rows) == st["plants"]
    assert set(rows[0]) == {"x", "y", "z", "radius", "species", "age"}
    assert all(r["species"] == "grass" and r["age"] == 10 and r["y"] == 0 for r in rows)
    early = subprocess.run([PROCC, "dump", path, "--stage", "state", "--object", "eco",
                            "--step", "2"], capture_output=True, text=True, check=True).stdout
    early_rows = [json.loads(line) for line in early.splitlines()]
    assert len(early_rows) > len(rows) and all(r["age"] == 2 for r in early_rows)
    # the plants that survive to the end were alive at step 2, at the same places
    final = {(r["x"], r["z"]) for r in rows}
    assert final <= {(r["x"], r["z"]) for r in early_rows}


@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")
def test_meadow_golden_still(tmp_path: Path, update_golden: bool) -> None:
    case = ROOT / "tests" / "cases" / "render" / "meadow_small.proc"
    scene = procc.build(str(case))
    assert scene.stats[-1]["plants"] > 50
    actual = tmp_path / "meadow_small.png"
    procc.render(scene, str(actual), size=(240, 180), quiet=True)
    assert_matches_golden(str(actual), str(case.with_suffix(".png")), update_golden)
