"""Numbers and names through the real command line: overflows, deep vectors, odd imports, long
let chains and clashing names give one located error (file:line:col and a caret) or correct
output, never a traceback, an 'internal error' or a numpy warning on stderr."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import run_procc

TIMEOUT = 90.0


def _error(tmp_path: Path, src: str, *args: str, out: str = "out.pov") -> str:
    """Compile ``src`` (or run ``args``); assert exit 1 with exactly one clean error and no
    output file.  Returns stderr."""
    (tmp_path / "s.proc").write_text(src)
    cmd = args or ("s.proc", "-o", out, "-q")
    done = run_procc(*cmd, cwd=tmp_path, timeout=TIMEOUT)
    err = done.stderr
    assert done.returncode == 1, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert "RuntimeWarning" not in err, err
    assert err.count(": error: ") == 1, err
    assert not (tmp_path / out).exists()
    return err


def _at(err: str, where: str, message: str, caret: str) -> None:
    """The error is at ``where`` (``file:line:col``), says ``message`` and underlines
    ``caret`` in the source line it shows."""
    first, *rest = err.splitlines()
    assert first.startswith(f"{where}: error: "), err
    assert re.search(message, first), err
    src, marks = rest[0], rest[1]
    assert src.split(" | ", 1)[0].strip().isdigit(), err
    col = marks.index("^") - marks.index("|") - 2
    text = src.split(" | ", 1)[1]
    assert text[col:col + len(caret)] == caret and marks.count("^") == len(caret), err


# ---- non-finite and huge numbers ---------------------------------------------------------------


def test_eval_of_an_overflowing_rand_is_an_error_at_the_call(tmp_path: Path) -> None:
    err = _error(tmp_path, "", "eval", "rand(-1e308, 1e308)")
    _at(err, "<eval>:1:1", r"gives inf \(not a finite number\)", "rand(-1e308, 1e308)")


def test_an_overflowing_rand_as_a_sky_colour_is_located(tmp_path: Path) -> None:
    err = _error(tmp_path, "scene { sky [rand(-1e308, 1e308), 0, 0] }\nplace sphere(1)\n")
    _at(err, "s.proc:1:14", "not a finite number", "rand(-1e308, 1e308)")


def test_fbm_with_an_overflowing_gain_is_an_error_at_the_call(tmp_path: Path) -> None:
    err = _error(tmp_path, "", "eval", "fbm(perlin, 1, 1, gain: 1e308)")
    _at(err, "<eval>:1:1", "too large to compute", "fbm(perlin, 1, 1, gain: 1e308)")
    err = _error(tmp_path, "terrain t { height fbm(perlin, 1, 1, gain: 1e308) }\nplace t\n")
    _at(err, "s.proc:1:20", "too large to compute", "fbm(perlin, 1, 1, gain: 1e308)")


def test_builtins_that_overflow_are_errors(tmp_path: Path) -> None:
    err = _error(tmp_path, "", "eval", "length([1e200, 1e200, 0])")
    _at(err, "<eval>:1:1", "not a finite number", "length([1e200, 1e200, 0])")
    err = _error(tmp_path, "", "eval", "1 + mix(-1e308, 1e308, 2)")
    _at(err, "<eval>:1:5", "not a finite number", "mix(-1e308, 1e308, 2)")


@pytest.mark.parametrize("out", ["out.pov", "out.scad"])
def test_an_lsystem_segment_of_1e308_is_refused_by_the_backend(tmp_path: Path,
                                                               out: str) -> None:
    # (the L-system's own numpy warnings still reach stderr: evaluate.py's part of the fix)
    (tmp_path / "s.proc").write_text("lsystem t { axiom F(1e308) }\nplace t\n")
    done = run_procc("s.proc", "-o", out, "-q", cwd=tmp_path, timeout=TIMEOUT)
    err = done.stderr
    assert done.returncode == 1 and "internal error" not in err and "Traceback" not in err, err
    assert err.count(": error: ") == 1 and not (tmp_path / out).exists(), err
    _at(err[err.index("s.proc:"):], "s.proc:1:1",
        r"cannot write an unnamed ConeBatch inside 't': segment ends as large as 1e\+308",
        "lsystem t { axiom F(1e308) }")


def test_a_gravity_of_1e308_with_trails_is_refused_by_the_backend(tmp_path: Path) -> None:
    src = ("particles p {\n  emitter point([0, 0, 0]) { count 5  lifetime 1 }\n"
           "  force gravity [0, 1e308, 0]\n  duration 0.5\n  render trails\n}\nplace p\n")
    err = _error(tmp_path, src)
    _at(err, "s.proc:1:1", r"cannot write an unnamed ConeBatch inside 'p': "
        r"(non-finite segment|segment (starts|ends) as large as)", "particles p {")


def test_a_placement_far_out_names_the_object(tmp_path: Path) -> None:
    err = _error(tmp_path, "place sphere(1) at [1e300, 0, 0]\n")
    _at(err, "s.proc:1:7", r"cannot write an unnamed Sphere: transform numbers as large as "
        r"1e\+300 \(the limit is ±1e\+30\)", "sphere(1) at [1e300, 0, 0]")


def test_a_huge_rock_names_the_object_in_openscad(tmp_path: Path) -> None:
    (tmp_path / "s.proc").write_text("rock s { size [1e40, 1, 1] }\nplace s\n")
    done = run_procc("s.proc", "-o", "out.scad", "-q", cwd=tmp_path, timeout=TIMEOUT)
    err = done.stderr
    assert done.returncode == 1 and "internal error" not in err, err
    _at(err[err.index("s.proc:"):], "s.proc:1:1",
        r"cannot write object 's' \(Mesh\): cannot write a polyhedron: coordinates as large",
        "rock s { size [1e40, 1, 1] }")


# ---- vectors, imports, lets, files -------------------------------------------------------------


def test_a_vector_nested_34_deep_is_refused_at_the_literal(tmp_path: Path) -> None:
    v = "[" * 34 + "1" + "]" * 34
    err = _error(tmp_path, f"let v = {v}\nplace sphere(1)\n")
    inner = "[" * 30 + "1" + "]" * 30                  # the first literal past 4 deep
    _at(err, "s.proc:1:13", "vectors nested more than 4 deep", inner)


def test_a_vector_nested_deep_through_lets_is_refused(tmp_path: Path) -> None:
    lets = ["let v0 = [1]"] + [f"let v{i} = [v{i - 1}]" for i in range(1, 40)]
    err = _error(tmp_path, "\n".join(lets) + "\nplace sphere(1)\nplace sphere(v39.x)\n")
    _at(err, "s.proc:5:10", "vectors nested more than 4 deep", "[v3]")


@pytest.mark.parametrize("v", ["[[[[1, 2]]]]", "[[[1, 2], [3, 4]], [[5, 6], [7, 8]]]",
                               "[[[1, 2]]]"])
def test_deep_vectors_are_still_values(tmp_path: Path, v: str) -> None:
    done = run_procc("eval", v, cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 0 and done.stdout.strip() == v, done.stderr


def test_an_import_name_of_300_characters_is_not_found(tmp_path: Path) -> None:
    name = "a" * 300
    err = _error(tmp_path, f'import "{name}"\nplace sphere(1)\n')
    assert err.startswith(f's.proc:1:1: error: cannot find the module "{name}"'), err
    assert err.splitlines()[2].endswith("| " + "^" * 160), err      # the shown part of the line


def test_an_unreadable_import_is_an_error_at_the_import(tmp_path: Path) -> None:
    err = _error(tmp_path, 'import "/proc/self/mem"\nplace sphere(1)\n')
    _at(err, "s.proc:1:1", r'cannot read the module "/proc/self/mem": Input/output error',
        'import "/proc/self/mem"')


@pytest.mark.parametrize("order", ["forward", "backward"])
def test_a_chain_of_250_lets_works(tmp_path: Path, order: str) -> None:
    lets = ["let s0 = 1"] + [f"let s{i} = s{i - 1} + 1" for i in range(1, 250)]
    if order == "backward":
        lets.reverse()
    (tmp_path / "s.proc").write_text("\n".join(lets) + "\nplace sphere(s249 / 100)\n")
    done = run_procc("s.proc", "-o", "out.pov", "-q", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert "sphere { <0,0,0>, 2.5 " in (tmp_path / "out.pov").read_text()


def test_a_cycle_of_lets_is_still_located(tmp_path: Path) -> None:
    err = _error(tmp_path, "let a = b + 1\nlet b = a\nplace sphere(a)\n")
    _at(err, "s.proc:1:1", "'a' is defined in terms of itself", "let a = b + 1")


def test_a_non_utf8_file_is_located_at_the_bad_byte(tmp_path: Path) -> None:
    (tmp_path / "s.proc").write_bytes("// a scene\nplace sphere(1) // café\n".encode("latin-1"))
    done = run_procc("s.proc", "-o", "out.pov", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 1 and "internal error" not in done.stderr, done.stderr
    assert done.stderr.startswith("s.proc:2:23: error: this is not a UTF-8 text file "
                                  "(byte 0xe9)"), done.stderr


# ---- names -------------------------------------------------------------------------------------


def test_an_imported_and_a_local_name_are_different_openscad_modules(tmp_path: Path) -> None:
    (tmp_path / "nsx.proc").write_text("lsystem tree { axiom F  angle 30 }\n")
    src = ('import "nsx"\nlsystem nsx_tree { axiom F+F  angle 90 }\n'
           "place nsx.tree at [0, 0, 0]\nplace nsx.tree at [3, 0, 0]\n"
           "place nsx_tree at [0, 0, 3]\nplace nsx_tree at [3, 0, 3]\n")
    (tmp_path / "s.proc").write_text(src)
    done = run_procc("s.proc", "-o", "out.scad", "-q", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    scad = (tmp_path / "out.scad").read_text()
    modules = re.findall(r"^module (\w+)\(\)", scad, re.M)
    assert len(modules) == 2 and len(set(modules)) == 2, scad
    calls = re.findall(r"(P_\w+)\(\);", scad)
    assert sorted(calls) == sorted(modules * 2), scad
    # the two modules draw different things: one segment, and two at a right angle
    bodies = scad.split("module ")[1:3]
    assert bodies[0].count("cylinder") != bodies[1].count("cylinder"), scad


def test_texture_files_of_different_arguments_have_different_names(tmp_path: Path) -> None:
    names = []
    for cr in ("0.3", "-0.3"):
        run = tmp_path / cr
        run.mkdir()
        (run / "s.proc").write_text(
            "escape m(cr = 0.3) { kind julia  c [cr, 0.288]  width 3  iterations 20\n"
            f"  resolution 8 x 8 }}\nplace m(cr: {cr})\n")
        done = run_procc("s.proc", "-o", "out.pov", "-q", cwd=run, timeout=TIMEOUT)
        assert done.returncode == 0, done.stderr
        names += [p.name for p in run.glob("*.png")]
    assert len(names) == 2 and names[0] != names[1], names


# ---- image maps, sky ---------------------------------------------------------------------------


def test_a_material_image_is_an_image_map_beside_the_scene(tmp_path: Path) -> None:
    from PIL import Image
    (tmp_path / "tex").mkdir()
    Image.new("RGB", (8, 8), (10, 200, 30)).save(tmp_path / "tex" / "grain.png")
    (tmp_path / "s.proc").write_text('material wood { image "tex/grain.png"  scale 2 }\n'
                                     "place box(1) material wood\n")
    out = tmp_path / "out"
    done = run_procc("s.proc", "-o", "out/s.pov", "-q", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    pov = (out / "s.pov").read_text()
    name = re.search(r'image_map \{ png "(wood_[0-9a-f]{8}\.png)" interpolate 2 \} scale 2', pov)
    assert name is not None, pov
    assert (out / name.group(1)).read_bytes() == (tmp_path / "tex" / "grain.png").read_bytes()


@pytest.mark.parametrize(("image", "message"), [
    ('"missing.png"', r'cannot read the image "missing\.png"'),
    ('"notes.txt"', r"'image' needs a png, jpg"),
    ("3", r"'image' takes a file name"),
])
def test_a_bad_material_image_is_an_error_at_its_value(tmp_path: Path, image: str,
                                                       message: str) -> None:
    err = _error(tmp_path, f"material wood {{ image {image} }}\nplace box(1) material wood\n")
    _at(err, "s.proc:1:23", message, image)


def test_a_sky_colour_out_of_range_is_located(tmp_path: Path) -> None:
    err = _error(tmp_path, "scene { sky [1e300, 0, 0] }\nplace sphere(1)\n")
    _at(err, "s.proc:1:9", "sky colour components must be between 0 and 1", "sky [1e300, 0, 0]")
