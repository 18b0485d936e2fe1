"""Random streams are named by structure: layout, file names and unrelated statements never
change a value; seeds, distinct statements and repeat iterations do."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

import procc
from procc.compiler import ir
from conftest import ProcFile, run_procc

SPHERES = "repeat i in 1..3 { place sphere(1 +- 0.5) at [i * 3, 0, 0] }\n"


def _spheres(scene: ir.Scene) -> list[float]:
    return [o.shape.radius for o in scene.objects if isinstance(o.shape, ir.Sphere)]


def _boxes(scene: ir.Scene) -> list[tuple[float, ...]]:
    return [o.shape.size for o in scene.objects if isinstance(o.shape, ir.Box)]


def _offsets(scene: ir.Scene) -> list[list[float]]:
    return [o.transform[:3, 3].tolist() for o in scene.objects]


def radii(path: Path, **kw: object) -> list[float]:
    return _spheres(procc.build(str(path), **kw))


def test_the_streams_draw_real_spreads(proc_file: ProcFile) -> None:
    r = radii(proc_file(SPHERES))
    assert len(r) == 3
    assert all(0.5 <= x <= 1.5 for x in r)
    assert len(set(r)) == 3                      # each iteration draws its own value


def test_blank_lines_and_comments_change_nothing(proc_file: ProcFile) -> None:
    plain = radii(proc_file(SPHERES, "a.proc"))
    padded = radii(proc_file("// spheres\n\n\n/* a block\n comment */  " + SPHERES.replace(
        "{ place", "{\n\n   // one per i\n   place"), "b.proc"))
    assert padded == plain


def test_an_unrelated_place_before_or_after_changes_nothing(proc_file: ProcFile) -> None:
    plain = radii(proc_file(SPHERES, "a.proc"))
    before = proc_file("place box(1 +- 0.5) at [0, 5, 0]\n" + SPHERES, "b.proc")
    after = proc_file(SPHERES + "place box(1 +- 0.5) at [0, 5, 0]\n", "c.proc")
    assert radii(before) == plain
    assert radii(after) == plain
    # the box draws from its own stream, wherever it stands
    assert _boxes(procc.build(str(before))) == _boxes(procc.build(str(after)))
    # so does a different repeat, and a declaration, added before
    other = proc_file("material m { color [0.5 +- 0.2, 0.5, 0.5] }\n"
                      "repeat j in 0..4 { place cone(1, 0.5 +- 0.1) at [j, 0, 4] }\n"
                      + SPHERES, "d.proc")
    assert radii(other) == plain


def test_moving_or_resizing_a_statement_keeps_its_draws(proc_file: ProcFile) -> None:
    one = radii(proc_file("place sphere(1 +- 0.5) at [0, 0, 0]\n", "a.proc"))
    moved = radii(proc_file("place sphere(1 +- 0.5) at [4, 1, 2] rotate [0, 30, 0]\n", "b.proc"))
    assert moved == one
    longer = radii(proc_file(SPHERES.replace("1..3", "1..5"), "c.proc"))
    assert longer[:3] == radii(proc_file(SPHERES, "d.proc"))   # iterations named by i


def test_renaming_or_moving_the_file_changes_nothing(tmp_path: Path) -> None:
    text = ("param lift = 2 +- 1\n" + SPHERES +
            "place box(1 +- 0.5) at [0, lift, 0]\n")
    first = tmp_path / "scene.proc"
    first.write_text(text)
    other = tmp_path / "deep" / "folder" / "renamed.proc"
    other.parent.mkdir(parents=True)
    other.write_text(text)
    a, b = procc.build(str(first)), procc.build(str(other))
    assert _spheres(a) == _spheres(b) and _boxes(a) == _boxes(b)
    assert _offsets(a) == _offsets(b)
    # spelled relative or absolute, the same file draws the same values
    rel = procc.build(os.path.relpath(other))
    assert _offsets(rel) == _offsets(b)


def test_another_seed_draws_other_values(proc_file: ProcFile) -> None:
    path = proc_file(SPHERES)
    zero, one = radii(path), radii(path, seed=1)
    assert all(0.5 <= x <= 1.5 for x in one)
    assert zero != one and not set(zero) & set(one)
    assert radii(path, seed=1) == one


def test_two_identical_statements_draw_independently(proc_file: ProcFile) -> None:
    line = "place sphere(1 +- 0.5) at [0, 0, 0]\n"
    r = radii(proc_file(line * 2 + SPHERES * 2))
    assert len(r) == 8 and len(set(r)) == 8
    # identical CSG children, and a repeat inside a CSG, are told apart too
    csg = proc_file("place union { sphere(1 +- 0.5) sphere(1 +- 0.5)\n"
                    "  repeat k in 1..2 { sphere(1 +- 0.5) at [k, 0, 0] } }\n", "csg.proc")
    kids = procc.build(str(csg)).objects[0].shape.children
    rs = [k.shape.radius for k in kids]
    assert len(rs) == 4 and len(set(rs)) == 4


def test_csg_children_keep_their_draws(proc_file: ProcFile) -> None:
    body = "place difference { box(2) sphere(1 +- 0.5) repeat k in 1..2 { sphere(0.5 +- 0.2) } }\n"
    kids = lambda p: [k.shape.radius for k in procc.build(str(p)).objects[-1].shape.children
                      if isinstance(k.shape, ir.Sphere)]
    plain = kids(proc_file(body, "a.proc"))
    edited = kids(proc_file("place sphere(3 +- 1)\n// note\n" +
                            body.replace("box(2)", "box(2) cylinder(1, 0.2 +- 0.1)"), "b.proc"))
    assert edited == plain


def test_where_conditions_draw_per_iteration(proc_file: ProcFile) -> None:
    scene = "repeat i in 0..{n} where rand(0, 1) < 0.5 {{ place sphere(0.2) at [i, 0, 0] }}\n"
    kept = lambda n: [x[0] for x in _offsets(procc.build(str(proc_file(scene.format(n=n),
                                                                          f"w{n}.proc"))))]
    short, long = kept(39), kept(79)
    assert 5 < len(short) < 35                  # a real coin per iteration
    assert [x for x in long if x <= 39] == short


def test_a_module_imported_under_two_paths_draws_the_same(tmp_path: Path) -> None:
    lib = "param size = 1 +- 0.5\nmaterial paint { color [0.5 +- 0.3, 0.5 +- 0.3, 0.5] }\n"
    for folder in ("lib", "vendor/deep"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "parts.proc").write_text(lib)
    main = 'import "{path}"\nplace sphere(parts.size) material parts.paint\n'
    a = tmp_path / "a.proc"
    a.write_text(main.format(path="lib/parts.proc"))
    b = tmp_path / "b.proc"
    b.write_text(main.format(path="vendor/deep/parts.proc"))
    c = tmp_path / "c.proc"
    c.write_text(main.format(path="parts"))
    sa, sb = procc.build(str(a)), procc.build(str(b))
    sc = procc.build(str(c), search=[str(tmp_path / "vendor" / "deep")])
    assert _spheres(sa) == _spheres(sb) == _spheres(sc)
    assert 0.5 <= _spheres(sa)[0] <= 1.5
    colours = [s.materials["parts.paint"].color for s in (sa, sb, sc)]
    assert colours[0] == colours[1] == colours[2] and colours[0][0] != 0.5


def test_declaration_arguments_draw_from_the_statement(proc_file: ProcFile) -> None:
    decl = ("lsystem sprig(a = 20) { axiom F iterations 1 angle a step 1 width 0.1\n"
            "  rules { F -> F[+F]F } }\n")
    place = "place sprig(a: 25 +- 10) at [0, 0, 0]\n"
    names = lambda text, n: [s["name"] for s in procc.build(
        str(proc_file(text, n))).stats]
    plain = names(decl + place, "a.proc")
    assert len(plain) == 1 and re.fullmatch(r"sprig\(a=\d+\.\d+\)", plain[0])
    assert names("place box(1)\n\n" + decl + "// sprig\n" + place, "b.proc") == plain
    assert names(decl + place * 2, "c.proc")[0] == plain[0]
    assert len(set(names(decl + place * 2, "d.proc"))) == 2


def _pov_body(path: Path) -> str:
    return path.read_text().split("\n", 1)[1]    # past the header naming the source


def test_runs_agree_across_processes_and_hash_seeds(tmp_path: Path) -> None:
    src = tmp_path / "scene.proc"
    src.write_text("scene { size 40 x 30 }\nparam k = 3 +- 1\n" + SPHERES +
                   "place union { box(1 +- 0.3) sphere(0.5 +- 0.2) } at [0, k, 0]\n")
    outs = []
    for n, hs in enumerate(("0", "1", "12345")):
        out = tmp_path / f"out{n}.pov"
        r = run_procc(str(src), "-o", str(out), env={"PYTHONHASHSEED": hs})
        assert r.returncode == 0, r.stderr
        outs.append(_pov_body(out))
    assert outs[0] == outs[1] == outs[2]
    radii_in = [float(x) for x in re.findall(r"sphere \{ <0,0,0>, ([0-9.]+)", outs[0])]
    assert len(radii_in) == 4 and all(0.3 <= x <= 1.5 for x in radii_in)
    seeded = tmp_path / "seeded.pov"
    assert run_procc(str(src), "--seed", "1", "-o", str(seeded)).returncode == 0
    assert _pov_body(seeded) != outs[0]


def test_the_cli_agrees_for_a_moved_copy(tmp_path: Path) -> None:
    text = "// a comment\n" + SPHERES
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "one.proc").write_text(text)
    (tmp_path / "two.proc").write_text("\n\n" + text.replace("// a comment", "/* other */"))
    r1 = run_procc("x/one.proc", "-o", "one.pov", cwd=tmp_path)
    r2 = run_procc(str(tmp_path / "two.proc"), "-o", str(tmp_path / "two.pov"))
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    assert _pov_body(tmp_path / "one.pov") == _pov_body(tmp_path / "two.pov")
    assert np.isfinite([float(x) for x in re.findall(
        r"sphere \{ <0,0,0>, ([0-9.]+)", _pov_body(tmp_path / "one.pov"))]).all()
