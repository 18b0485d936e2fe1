"""Tests for the render stage (procc.renderers): POV-Ray and OpenSCAD subprocesses."""

from __future__ import annotations

import importlib
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from procc.compiler import ir
from procc.errors import RenderError

# The module, not the function `procc.render` that the package exports under the same name.
render = importlib.import_module("procc.renderers")

needs_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="povray not installed")
needs_openscad = pytest.mark.skipif(shutil.which("openscad") is None
                                    or shutil.which("xvfb-run") is None,
                                    reason="openscad or xvfb-run not installed")

SCENE = """#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { location <0, 2, -6> look_at <0, 0.5, 0> angle 40 right x*64/48 }
light_source { <5, 10, -8> color rgb 1 }
background { rgb <0.5, 0.7, 0.9> }
plane { y, 0 pigment { checker rgb 1 rgb 0.2 } }
sphere { <0, 1, 0>, 1 pigment { rgb <0.9, 0.2, 0.1> } finish { specular 0.5 } }
"""

BROKEN = """#version 3.7;
camera { location <0, 2, -6> look_at 0 }
light_source { <5, 10, -8> color rgb 1 }
sphere { <0, 1, 0>, 1 pigment { rgb <0.9, 0.2, 0.1> }
box { 0, 1 frobnicate }
"""


def _pixels(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=float)


def _leftovers(folder: Path, keep: set[str]) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


@needs_povray
def test_render_tiny_scene(tmp_path: Path) -> None:
    (tmp_path / "s.pov").write_text(SCENE)
    out = tmp_path / "s.png"
    render.render_pov(str(tmp_path / "s.pov"), str(out), size=(64, 48), quiet=True)
    with Image.open(out) as im:
        assert im.size == (64, 48) and im.format == "PNG"
    assert _pixels(out).var() > 0
    assert _leftovers(tmp_path, {"s.pov", "s.png"}) == []


@needs_povray
def test_render_is_bit_identical_across_runs(tmp_path: Path) -> None:
    (tmp_path / "s.pov").write_text(SCENE)
    outs = [tmp_path / "a.png", tmp_path / "b.png"]
    for out in outs:
        render.render_pov(str(tmp_path / "s.pov"), str(out), size=(64, 48), antialias=0.3,
                          threads=2, quiet=True)
    assert outs[0].read_bytes() == outs[1].read_bytes()      # no time stamps in the PNG
    assert b"tIME" not in outs[0].read_bytes() and b"Render Date" not in outs[0].read_bytes()
    assert _pixels(outs[0]).var() > 0


@needs_povray
def test_finishing_early_gives_the_same_still_and_leaves_no_povray(tmp_path: Path) -> None:
    """finish_early stops POV-Ray once its PNG ends with IEND: the still is the one a full run
    writes, byte for byte, and no POV-Ray of this render is left running."""
    (tmp_path / "s.pov").write_text(SCENE)
    full, early = tmp_path / "full.png", tmp_path / "early.png"
    render.render_pov(str(tmp_path / "s.pov"), str(full), size=(64, 48), threads=1, quiet=True)
    render.render_pov(str(tmp_path / "s.pov"), str(early), size=(64, 48), threads=1, quiet=True,
                      finish_early=True)
    assert early.read_bytes() == full.read_bytes()
    assert _leftovers(tmp_path, {"s.pov", "full.png", "early.png"}) == []
    running = [p for p in Path("/proc").iterdir() if p.name.isdigit()
               and str(tmp_path).encode() in _cmdline(p)]
    assert running == []


def _cmdline(proc: Path) -> bytes:
    try:
        return (proc / "cmdline").read_bytes()
    except OSError:
        return b""


def test_png_complete_needs_the_iend_chunk(tmp_path: Path) -> None:
    png = tmp_path / "x.png"
    Image.new("RGB", (4, 4), (10, 20, 30)).save(png)
    data = png.read_bytes()
    assert render._png_complete(str(png))
    png.write_bytes(data[:-1])
    assert not render._png_complete(str(png))
    png.write_bytes(data[:5])
    assert not render._png_complete(str(png))
    assert not render._png_complete(str(tmp_path / "missing.png"))


@needs_povray
def test_progress_reaches_every_pixel(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[float, float]] = []

    class Recorder:
        def __init__(self, label: str, total: float) -> None:
            assert label == "render"
            self.total = total

        def __enter__(self) -> "Recorder":
            return self

        def __exit__(self, *exc: object) -> None:
            pass

        def update(self, done: float) -> None:
            seen.append((done, self.total))

    monkeypatch.setattr(render, "Progress", Recorder)
    (tmp_path / "s.pov").write_text(SCENE)
    render.render_pov(str(tmp_path / "s.pov"), str(tmp_path / "s.png"), size=(64, 48))
    assert seen and seen[-1] == (64 * 48, 64 * 48)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


@needs_povray
def test_parse_error_names_the_line_and_keeps_the_old_image(tmp_path: Path) -> None:
    (tmp_path / "bad.pov").write_text(BROKEN)
    out = tmp_path / "bad.png"
    out.write_bytes(b"sentinel: an older, good image")
    with pytest.raises(RenderError) as err:
        render.render_pov(str(tmp_path / "bad.pov"), str(out), size=(32, 24), quiet=True)
    msg = err.value.message
    assert "line 5" in msg
    assert "No matching } in 'sphere', box found instead" in msg
    assert "box { 0, 1 frobnicate }" in msg                 # the offending line is shown
    assert err.value.span is not None and err.value.span.line == 5
    assert out.read_bytes() == b"sentinel: an older, good image"
    assert _leftovers(tmp_path, {"bad.pov", "bad.png"}) == []


@needs_povray
def test_undeclared_identifier_message_is_unwrapped(tmp_path: Path) -> None:
    (tmp_path / "u.pov").write_text("#version 3.7;\ncamera { location <0,2,-6> look_at 0 }\n"
                                    "object { D_missing_object_with_a_long_name }\n")
    with pytest.raises(RenderError, match=r"line 3 of u.pov: Expected 'object', undeclared "
                                          r"identifier 'D_missing_object_with_a_long_name' found"):
        render.render_pov(str(tmp_path / "u.pov"), str(tmp_path / "u.png"), size=(8, 8),
                          quiet=True)


def test_missing_povray_gives_the_install_hint(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    assert render.find_povray() is None
    (tmp_path / "s.pov").write_text(SCENE)
    with pytest.raises(RenderError, match="povray is not installed") as err:
        render.render_pov(str(tmp_path / "s.pov"), str(tmp_path / "s.png"), quiet=True)
    assert err.value.hint is not None
    assert "apt-get install -y povray povray-includes" in err.value.hint
    assert not (tmp_path / "s.png").exists()


def test_missing_openscad_gives_the_install_hint(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    (tmp_path / "m.scad").write_text("cube(1);\n")
    with pytest.raises(RenderError, match="openscad is not installed") as err:
        render.render_scad(str(tmp_path / "m.scad"), str(tmp_path / "m.png"))
    assert err.value.hint is not None and "apt-get install -y openscad" in err.value.hint


@needs_povray
def test_timeout_kills_povray_and_keeps_nothing(tmp_path: Path) -> None:
    (tmp_path / "s.pov").write_text(SCENE.replace("finish { specular 0.5 }",
                                                  "finish { specular 0.5 reflection 0.9 }"))
    with pytest.raises(RenderError, match="did not finish within"):
        render.render_pov(str(tmp_path / "s.pov"), str(tmp_path / "s.png"), size=(4000, 3000),
                          quality=11, antialias=0.01, threads=1, quiet=True, timeout=0.3)
    assert _leftovers(tmp_path, {"s.pov"}) == []


@needs_povray
def test_keyboard_interrupt_kills_povray_and_deletes_the_temp(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    class Interrupting:
        def __init__(self, label: str, total: float) -> None:
            self.total = total

        def __enter__(self) -> "Interrupting":
            return self

        def __exit__(self, *exc: object) -> None:
            pass

        def update(self, done: float) -> None:
            raise KeyboardInterrupt

    monkeypatch.setattr(render, "Progress", Interrupting)
    (tmp_path / "s.pov").write_text(SCENE)
    with pytest.raises(KeyboardInterrupt):
        render.render_pov(str(tmp_path / "s.pov"), str(tmp_path / "s.png"), size=(640, 480))
    assert _leftovers(tmp_path, {"s.pov"}) == []


def test_bad_arguments_are_render_errors(tmp_path: Path) -> None:
    if render.find_povray() is None:
        pytest.skip("povray not installed")
    (tmp_path / "s.pov").write_text(SCENE)
    with pytest.raises(RenderError, match="size"):
        render.render_pov(str(tmp_path / "s.pov"), str(tmp_path / "s.png"), size=(0, 10))
    with pytest.raises(RenderError, match="quality"):
        render.render_pov(str(tmp_path / "s.pov"), str(tmp_path / "s.png"), quality=12)
    with pytest.raises(RenderError, match="no such file"):
        render.render_pov(str(tmp_path / "none.pov"), str(tmp_path / "s.png"))


def test_pov_error_translation_of_both_formats(tmp_path: Path) -> None:
    pov = tmp_path / "t.pov"
    pov.write_text("a\nb\nsphere { frob }\n")
    out37 = ("==== [Parsing...] ====\nFile 't.pov' line 3: Parse Error: Expected 'numeric"
             "\n expression', frob found instead\nFatal error in parser: Cannot parse input.\n")
    err = render.pov_error(out37, str(pov), 1)
    assert "line 3 of t.pov: Expected 'numeric expression', frob found instead" in err.message
    assert "     3 | sphere { frob }" in err.message
    out36 = ("File: t.pov  Line: 3\nFile Context (5 lines):\nsphere {\n"
             "Parse Error: Expected 'numeric expression', frob found instead\n")
    assert "line 3 of t.pov" in render.pov_error(out36, str(pov), 1).message
    assert "signal 9" in render.pov_error("", str(pov), -9).message


def test_scad_camera_maps_axes_and_matches_the_framing() -> None:
    cam = ir.Camera(location=(0.0, 2.0, -10.0), look_at=(1.0, 3.0, 2.0), angle=40.0)
    args = render.scad_camera_args(cam, (640, 480))
    assert args[1] == "--projection=p"
    nums = [float(x) for x in re.fullmatch(r"--camera=(.*)", args[0]).group(1).split(",")]
    center = np.array([1.0, 2.0, 3.0])              # (x, y, z) -> (x, z, y)
    eye_dir = np.array([0.0, -10.0, 2.0]) - center
    # vertical half-extent per unit distance: tan(20°)/(4/3) in POV-Ray, tan(11.25°) in OpenSCAD
    k = math.tan(math.radians(20.0)) / (640 / 480) / math.tan(math.radians(11.25))
    np.testing.assert_allclose(nums[3:], center)
    np.testing.assert_allclose(nums[:3], center + k * eye_dir, rtol=1e-9)
    ortho = ir.Camera(orthographic=True)
    assert render.scad_camera_args(ortho, (100, 100))[1] == "--projection=o"
    assert render.scad_camera_args(None, (100, 100)) == ["--viewall", "--autocenter"]


@needs_openscad
def test_render_scad_writes_a_png(tmp_path: Path) -> None:
    (tmp_path / "m.scad").write_text("cube([2, 1, 1], center = true);\n"
                                     "translate([0, 0, 1]) color([0.9, 0.2, 0.1]) sphere(0.6);\n")
    out = tmp_path / "m.png"
    render.render_scad(str(tmp_path / "m.scad"), str(out), size=(64, 48),
                       camera=ir.Camera(location=(3.0, 4.0, -6.0), look_at=(0.0, 0.5, 0.0)))
    with Image.open(out) as im:
        assert im.size == (64, 48)
    assert _pixels(out).var() > 0
    render.render_scad(str(tmp_path / "m.scad"), str(tmp_path / "all.png"), size=(32, 24))
    assert _pixels(tmp_path / "all.png").var() > 0
    assert _leftovers(tmp_path, {"m.scad", "m.png", "all.png"}) == []


@needs_openscad
def test_scad_errors_and_warnings_are_fatal(tmp_path: Path) -> None:
    (tmp_path / "bad.scad").write_text("cube(1)\nfoo(;\n")
    out = tmp_path / "bad.png"
    out.write_bytes(b"sentinel")
    with pytest.raises(RenderError, match=r"line 2 of bad.scad: Parser error") as err:
        render.render_scad(str(tmp_path / "bad.scad"), str(out), size=(32, 24))
    assert "foo(;" in err.value.message
    assert out.read_bytes() == b"sentinel"
    (tmp_path / "warn.scad").write_text("cube(1);\nx = undefined_thing + 1;\necho(x);\n")
    with pytest.raises(RenderError, match="Ignoring unknown variable 'undefined_thing'"):
        render.render_scad(str(tmp_path / "warn.scad"), str(tmp_path / "w.png"), size=(32, 24))
    assert _leftovers(tmp_path, {"bad.scad", "bad.png", "warn.scad"}) == []
