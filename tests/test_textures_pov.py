"""Texture mapping of images independent of the object's transform (`image SRC on xz once`,
`mirror`, `scale`/`rotate`/`translate`), and raw POV-Ray SDL (`render pov`) with its checks,
its refusals without --allow-pov-io, and its warnings in the other backends."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import procc
from procc.compiler import povraw
from procc.errors import EvalError, ProcError, SourceSpan, collect_warnings
from conftest import run_procc

TIMEOUT = 120
needs_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="povray not installed")


def _halves_png(path: Path) -> None:
    """An 8 × 8 image: the left half red, the right half blue."""
    from PIL import Image
    a = np.zeros((8, 8, 3), np.uint8)
    a[:, :4] = (255, 0, 0)
    a[:, 4:] = (0, 0, 255)
    Image.fromarray(a).save(path)


def _pov(tmp_path: Path, text: str, **opts: object) -> str:
    src = tmp_path / "s.proc"
    src.write_text(text)
    return procc.emit(procc.build(str(src), **opts), "pov").decode()


# ---- texture mapping ---------------------------------------------------------------------------


def test_an_image_on_the_floor_once_is_a_layer_over_the_colour(tmp_path: Path) -> None:
    _halves_png(tmp_path / "h.png")
    pov = _pov(tmp_path, 'material f { image "h.png" on xz once  scale [8, 5]  rotate 30 '
                         ' translate [-4, -2.5]  color [0.1, 0.2, 0.3] }\n'
                         'place plane([0, 1, 0], 0) material f\n')
    name = next(w for w in pov.split('"') if w.startswith("f_") and w.endswith(".png"))
    assert ("#declare T_f = texture {\n  pigment { rgbft <0.1, 0.2, 0.3, 0, 0> }\n"
            "  finish { ambient 0 diffuse 0.7 specular 0 roughness 0.05 phong 0 emission 0 }\n}\n"
            "texture {\n  pigment { image_map { png \"" + name + "\" once interpolate 2 } "
            "scale <8,5,1> rotate z*30 translate <-4,-2.5,0> rotate x*90 }\n") in pov


def test_mirror_moves_the_lookups_half_a_pixel_in_and_flips_copies(tmp_path: Path) -> None:
    _halves_png(tmp_path / "h.png")
    pov = _pov(tmp_path, 'material w { image "h.png" on yz mirror  scale 2 }\n'
                         'place plane([1, 0, 0], 0) material w\n')
    assert (" interpolate 2 } translate <-0.0625,-0.0625,0> scale <1.142857143,1.142857143,1> "
            "warp { repeat x flip x } warp { repeat y flip y } scale 2 rotate y*-90 }") in pov


def test_the_default_mapping_is_written_as_before(tmp_path: Path) -> None:
    _halves_png(tmp_path / "h.png")
    pov = _pov(tmp_path, 'material w { image "h.png"  scale 2 }\nplace sphere(1) material w\n')
    assert 'interpolate 2 } scale 2 }\n  finish' in pov and "warp" not in pov and "once" not in pov


def test_an_escape_picture_as_a_material_image(tmp_path: Path) -> None:
    pov = _pov(tmp_path, "escape m { kind mandelbrot  width 3  resolution 40 x 25 }\n"
                         "material f { image m on xz  emission 0.1 }\n"
                         "place plane([0, 1, 0], 0) material f\n")
    block = pov.split("#declare T_f = texture {")[1].split("\n}")[0]
    assert 'image_map { png "m_texture.png" interpolate 2 } rotate x*90' in block
    # the fractal's own diffuse, the material's emission
    assert "diffuse 0.65 " in block and "emission 0.1 " in block


@pytest.mark.parametrize("body, message, column", [
    ('color [1, 0, 0]  rotate 30', "'rotate' moves the material's image: this material has none",
     31),
    ('image "h.png" on y', "'on' takes the plane the image lies in: xy (the default), xz", 31),
    ('image "h.png" twice', "after the image: on xy|xz|yz (the plane it lies in) and tiled", 28),
])
def test_bad_mappings_are_located(tmp_path: Path, body: str, message: str, column: int) -> None:
    _halves_png(tmp_path / "h.png")
    (tmp_path / "s.proc").write_text(f"material m {{ {body} }}\nplace sphere(1) material m\n")
    with pytest.raises(ProcError) as err:
        procc.build(str(tmp_path / "s.proc"))
    assert err.value.message.startswith(message)
    assert (err.value.span.line, err.value.span.column) == (1, column)


@needs_povray
def test_mirror_has_no_seam_where_copies_meet_and_tiled_has_one(tmp_path: Path) -> None:
    """Two copies of the red|blue image side by side: where they meet, tiled copies put blue
    against red (and POV-Ray's interpolation blends them); mirrored copies put blue against
    blue, with no red at all in the columns around the join."""
    _halves_png(tmp_path / "h.png")
    rows = {}
    for mode in ("tiled", "mirror"):
        (tmp_path / f"{mode}.proc").write_text(
            "scene { camera { at [1, 0.5, -5]  look_at [1, 0.5, 0]  orthographic on  angle 30 }\n"
            "        size 200 x 100  antialias 0 }\n"
            f'material m {{ image "h.png" {mode}  ambient 1  diffuse 0 }}\n'
            "place plane([0, 0, -1], 0) material m\n")
        out = tmp_path / f"{mode}.png"
        done = run_procc(f"{mode}.proc", "-o", str(out), "-q", cwd=tmp_path, timeout=TIMEOUT)
        assert done.returncode == 0, done.stderr
        from PIL import Image
        img = np.asarray(Image.open(out).convert("RGB")).astype(int)
        rows[mode] = img[50]
    # the camera spans x from 1 - w/2 to 1 + w/2: the join x = 1 is the middle column
    mid = 100
    near = slice(mid - 6, mid + 6)
    assert rows["mirror"][near, 0].max() <= 8, rows["mirror"][near].tolist()
    assert rows["mirror"][near, 2].min() >= 240
    assert rows["tiled"][near, 0].max() >= 200        # red right after the join
    assert rows["tiled"][mid - 20:mid - 8, 0].max() <= 8  # blue before the blend


# ---- raw SDL: the checker ---------------------------------------------------------------------


def _check(text: str, **kw: object) -> str:
    def locate(offset: int, width: int) -> SourceSpan:
        return SourceSpan("t", 1, offset + 1, 1, offset + 1 + width)
    args = {"allow_io": False, "includes": frozenset(), "inline": True, **kw}
    return povraw.check_sdl(text, locate, **args)  # type: ignore[arg-type]


@pytest.mark.parametrize("text, message, column", [
    ("finish { phong 1 }}", "'}' closes nothing opened in this text", 19),
    ("finish { phong 1", "this '{' is never closed", 8),
    ("pigment { color <1, 0, 0] }", "']' closes nothing opened in this text", 25),
    ('#declare S = "open', "this string is not closed", 14),
    ("/* hide the rest", "this comment is not closed (it would hide the rest of the scene)", 1),
    ("#macro M() sphere { 0, 1 }", "this #macro has no #end", 1),
    ("#end", "this #end closes nothing opened in this text", 1),
    ("#else", "#else outside an #if, #switch or #while of this text", 1),
    ('#fopen F "x.txt" write', "#fopen reads or writes files outside the render", 1),
    ("#  write (F, 1)", "#write reads or writes files outside the render", 1),
    ('#include "/etc/passwd"', '#include "/etc/passwd" reads a file outside the scene\'s '
                               'folder', 10),
    ('#include "../up.inc"', '#include "../up.inc" reads a file outside the scene\'s folder', 10),
    ('#include "strings.inc"', '#include "strings.inc" is not a file this scene includes', 10),
    ("#include Name", "#include needs a literal file name here", 1),
])
def test_the_checker_refuses_with_the_place(text: str, message: str, column: int) -> None:
    with pytest.raises(EvalError) as err:
        _check(text)
    assert err.value.message == "raw SDL: " + message
    assert err.value.span.column == column


def test_the_checker_passes_balanced_text_and_removes_line_comments() -> None:
    text = ('#if (1) finish { phong 1 } // a "quote\n#else normal { bumps 0.2 } #end '
            '/* a /* nested */ } */ #include "colors.inc" #declare S = "}{#end";')
    assert _check(text) == ('#if (1) finish { phong 1 }  \n#else normal { bumps 0.2 } #end   '
                            '#include "colors.inc" #declare S = "}{#end";')
    assert _check('#include "mine.inc"', includes=frozenset({"mine.inc"})) == \
        '#include "mine.inc"'
    # the flag lifts the I/O refusals, never the structural checks
    assert _check('#fopen F "x" write #include "/etc/x.inc"', allow_io=True).startswith("#fopen")
    with pytest.raises(EvalError, match="never closed"):
        _check("#fopen F { ", allow_io=True)


# ---- raw SDL: through the language ------------------------------------------------------------


def test_material_and_scene_raw_sdl_are_written_in_place(tmp_path: Path) -> None:
    (tmp_path / "lumpy.inc").write_text('#include "functions.inc"\n#declare K = 2;\n')
    (tmp_path / "s.proc").write_text(
        'scene { render pov include ["colors.inc", "lumpy.inc"]\n'
        '        render pov "sphere { 0, 1"  "  pigment { color Red } }" }\n'
        'material m { color [1, 0, 0]  ior 1.5  render pov "finish { phong K } // note" }\n'
        "place sphere(1) at [0, 1, 0] material m\n")
    done = run_procc("s.proc", "-o", "out/s.pov", "-q", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    pov = (tmp_path / "out" / "s.pov").read_text()
    head = ('global_settings { assumed_gamma 1.0 max_trace_level 10 }\n#include "colors.inc"\n'
            '#include "lumpy.inc"\n// render pov (raw SDL from the scene)\nsphere { 0, 1\n'
            '  pigment { color Red } }\ncamera {')
    assert head in pov
    assert ("sphere { <0,0,0>, 1 texture { T_m } interior { I_m } finish { phong K } "
            "translate <0,1,0> }") in pov
    # the local file is copied beside the .pov; the standard one is POV-Ray's own
    assert (tmp_path / "out" / "lumpy.inc").read_bytes() == (tmp_path / "lumpy.inc").read_bytes()
    assert not (tmp_path / "out" / "colors.inc").exists()


def test_refused_without_the_flag_with_file_line_column_and_caret(tmp_path: Path) -> None:
    (tmp_path / "s.proc").write_text(
        'material m { render pov "finish { phong 1 } #fopen F \\"x.txt\\" write" }\n'
        "place sphere(1) material m\n")
    done = run_procc("s.proc", "-o", "s.pov", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 1
    assert "s.proc:1:45: error: raw SDL: #fopen reads or writes files outside the render" \
        in done.stderr
    assert "\n       | " + " " * 44 + "^" * 6 + "\n" in done.stderr
    assert "--allow-pov-io" in done.stderr and not (tmp_path / "s.pov").exists()
    done = run_procc("s.proc", "-o", "s.pov", "-q", "--allow-pov-io", cwd=tmp_path,
                     timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert 'finish { phong 1 } #fopen F "x.txt" write }' in (tmp_path / "s.pov").read_text()


def test_an_include_file_is_checked_at_its_own_line(tmp_path: Path) -> None:
    (tmp_path / "bad.inc").write_text("#declare A = 1;\n  #write (F, A)\n")
    (tmp_path / "s.proc").write_text('scene { render pov include "bad.inc" }\n'
                                     "place sphere(1)\n")
    done = run_procc("s.proc", "-o", "s.pov", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 1
    assert "bad.inc:2:3: error: raw SDL: #write reads or writes files outside the render" \
        in done.stderr
    assert not (tmp_path / "s.pov").exists()
    scene = procc.build(str(tmp_path / "s.proc"), allow_pov_io=True)
    assert scene.pov_includes == ("bad.inc",) and scene.assets["bad.inc"].endswith(b"(F, A)\n")


def test_render_is_checked_for_its_words(tmp_path: Path) -> None:
    for body, message in [('render scad "cube(1);"', "render takes the renderer and raw text"),
                          ('render pov include "x.inc"', "render pov include belongs to the "
                                                         "scene block"),
                          ("render pov 3", "render pov takes strings, got a number")]:
        (tmp_path / "s.proc").write_text(f"material m {{ {body} }}\nplace sphere(1) material m\n")
        with pytest.raises(ProcError) as err:
            procc.build(str(tmp_path / "s.proc"))
        assert err.value.message.startswith(message), err.value.message
        assert err.value.span.line == 1


def test_sandbox_refuses_raw_sdl_and_the_flag(tmp_path: Path) -> None:
    (tmp_path / "s.proc").write_text('material m { render pov "finish { phong 1 }" }\n'
                                     "place sphere(1) material m\n")
    with pytest.raises(ProcError) as err:
        procc.build(str(tmp_path / "s.proc"), sandbox=True)
    assert err.value.message == "raw POV-Ray SDL (render pov) is refused under --sandbox"
    assert (err.value.span.line, err.value.span.column) == (1, 14)
    (tmp_path / "plain.proc").write_text("place sphere(1)\n")
    done = run_procc("plain.proc", "-o", "p.pov", "--sandbox", "--allow-pov-io", cwd=tmp_path,
                     timeout=TIMEOUT)
    assert done.returncode == 1 and "--allow-pov-io is refused under --sandbox" in done.stderr


def test_other_backends_warn_that_raw_sdl_is_left_out(tmp_path: Path) -> None:
    (tmp_path / "s.proc").write_text(
        'scene { render pov "#declare K = 1;" }\n'
        'material m { color [1, 0, 0]  render pov "finish { phong 1 }" }\n'
        "place sphere(1) material m\n")
    done = run_procc("s.proc", "-o", "s.scad", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert ("s.proc:1:9: warning: the scene's raw POV-Ray SDL (render pov) is left out of the "
            "OpenSCAD output") in done.stderr
    assert ("s.proc:2:1: warning: material 'm': its raw POV-Ray SDL (render pov) is left out of "
            "the OpenSCAD output") in done.stderr
    assert (tmp_path / "s.scad").is_file()
    done = run_procc("s.proc", "-o", "s.stl", "-Werror", cwd=tmp_path, timeout=TIMEOUT)
    assert done.returncode == 1 and "left out of the STL output" in done.stderr
    assert "2 warnings treated as errors (-Werror)" in done.stderr
    assert not (tmp_path / "s.stl").exists()
    # the API: inside collect_warnings
    scene = procc.build(str(tmp_path / "s.proc"))
    with collect_warnings() as found:
        procc.emit(scene, "scad")
    assert [w.span.line for w in found] == [1, 2]
