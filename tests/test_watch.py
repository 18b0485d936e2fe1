"""procc watch (procc/watch.py): rebuilds on every change of the scene, its imports and the
files it reads; a preview still first, then the full outputs; errors shown with carets and
the watching goes on; a change stops a render under way; Ctrl-C ends it cleanly."""

from __future__ import annotations

import io
import os
import re
import threading
import time
from pathlib import Path
from typing import Iterator

import pytest
from PIL import Image

from conftest import PYTHON, ROOT, needs_povray
from procs import WAIT, LineProcess, edit
from procc import watch as W
from procc.errors import ProcError
from procc.settings import Options


SCENE = """import "parts"
scene {
  camera { at [0, 2, -6]  look_at [0, 0.5, 0] }
  light { at [5, 8, -5] }
  size 320 x 240
}
place sphere(1) at [0, 1, 0] material parts.paint
"""
PARTS = "material paint { color [0.8, 0.2, 0.2] }\n"

# a still that takes seconds to render at its full size (400 spheres, 1600 x 1200)
HEAVY = """scene {
  camera { at [0, 2, -6]  look_at [0, 0.5, 0] }
  light { at [5, 8, -5] }
  size 1600 x 1200
}
repeat i in 0..399 {
  place sphere(0.3) at [rand(-3, 3), rand(0, 3), rand(-1, 4)]
}
"""


class Watcher(LineProcess):
    """``procc watch`` in a process of its own; its stderr lines, read as they come."""

    def __init__(self, cwd: Path, *args: str) -> None:
        env = dict(os.environ, PYTHONPATH=str(ROOT), PROCC_PROGRESS="off")
        code = "import sys; from procc.watch import main; sys.exit(main())"
        super().__init__([PYTHON, "-c", code, *args], cwd, env)


@pytest.fixture
def watcher() -> Iterator[list[Watcher]]:
    made: list[Watcher] = []
    yield made
    for w in made:
        w.close()


def start(made: list[Watcher], cwd: Path, *args: str) -> Watcher:
    w = Watcher(cwd, *args)
    made.append(w)
    return w


def png_size(path: Path) -> tuple[int, int]:
    with Image.open(path) as im:
        return im.size


def leftovers(folder: Path) -> list[str]:
    """Temporary files and staging folders a run left (none should be)."""
    return sorted(p.name for p in folder.iterdir()
                  if p.name.startswith(".procc-") or ".tmp" in p.name)


def running_in(folder: Path) -> list[str]:
    """Command lines of processes that name ``folder`` (a renderer left running)."""
    out = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if str(folder) in cmd and "povray" in cmd:
            out.append(cmd)
    return out


# ---- the loop, end to end (POV-Ray) ---------------------------------------------------------


@needs_povray
def test_preview_then_full_still_then_rebuilds_on_every_change(tmp_path: Path,
                                                                watcher: list[Watcher]) -> None:
    scene, parts, out = tmp_path / "scene.proc", tmp_path / "parts.proc", tmp_path / "out.png"
    scene.write_text(SCENE)
    parts.write_text(PARTS)
    w = start(watcher, tmp_path, "scene.proc", "-o", "out.png")
    w.expect(r"^procc: watching scene\.proc \(and 1 import\); Ctrl-C to stop$")
    w.expect(r"^preview out\.png in \d+\.\d s$")
    w.expect(r"^wrote out\.png in \d+\.\d s$")
    assert png_size(out) == (320, 240)
    first = out.read_bytes()

    # the scene changes: built and rendered again
    edit(scene, "sphere(1)", "sphere(0.6)")
    w.expect(r"^preview out\.png")
    w.expect(r"^wrote out\.png")
    second = out.read_bytes()
    assert second != first and png_size(out) == (320, 240)

    # an error: shown with its caret, nothing written, the watcher goes on
    edit(scene, "sphere(0.6)", "sphere(0.6")
    lines = w.expect(r"^\s+\|\s+\^+$")
    assert any(re.match(r"^scene\.proc:7:\d+: error: ", ln) for ln in lines), lines
    assert any("place sphere(0.6 at" in ln for ln in lines), lines
    time.sleep(0.5)
    assert w.proc.poll() is None
    assert out.read_bytes() == second

    # the fix is rendered again
    edit(scene, "sphere(0.6", "sphere(0.8)")
    w.expect(r"^wrote out\.png")
    third = out.read_bytes()
    assert third not in (first, second)

    # an imported file changes: rebuilt with the new colour
    edit(parts, "[0.8, 0.2, 0.2]", "[0.2, 0.3, 0.9]")
    w.expect(r"^wrote out\.png")
    fourth = out.read_bytes()
    assert fourth != third
    with Image.open(out) as im:
        r, g, b = im.convert("RGB").getpixel((160, 110))
    assert b > r, (r, g, b)          # the sphere's middle is blue now

    assert w.interrupt() == 0
    w.expect(r"^procc: stopped watching$")
    assert leftovers(tmp_path) == []


@needs_povray
def test_the_preview_is_a_small_fast_still(tmp_path: Path, watcher: list[Watcher]) -> None:
    """The preview is written before the full outputs: here the full outputs fail (a plane
    cannot be meshed into the .stl), so what stays is the preview: a quarter of 640 x 480."""
    (tmp_path / "scene.proc").write_text(
        SCENE.replace("320 x 240", "640 x 480").replace('import "parts"\n', "")
        .replace(" material parts.paint", "") + "place plane([0, 1, 0])\n")
    w = start(watcher, tmp_path, "scene.proc", "-o", "out.png", "-o", "out.stl",
              "--once-after", "0")
    w.expect(r"^preview out\.png in")
    w.expect(r"error: an infinite plane cannot be meshed")
    assert w.proc.wait(timeout=WAIT) == 1       # --once-after 0: the build failed
    assert png_size(tmp_path / "out.png") == (160, 120)
    assert not (tmp_path / "out.stl").exists()
    assert leftovers(tmp_path) == []


@needs_povray
def test_a_change_stops_the_full_render_and_starts_again(tmp_path: Path,
                                                         watcher: list[Watcher]) -> None:
    scene, out = tmp_path / "scene.proc", tmp_path / "out.png"
    scene.write_text(HEAVY)
    w = start(watcher, tmp_path, "scene.proc", "-o", "out.png", "-o", "out.pov")
    w.expect(r"^preview out\.png in")
    assert png_size(out) == (400, 300)            # the full still takes seconds: under way
    edit(scene, "size 1600 x 1200", "size 640 x 480")
    lines = w.expect(r"^wrote out\.png, out\.pov in")
    assert [ln for ln in lines if ln.startswith("wrote")] == lines[-1:]   # the first never
    assert any(ln.startswith("preview out.png") for ln in lines), lines
    assert png_size(out) == (640, 480) and (tmp_path / "out.pov").is_file()
    assert w.interrupt() == 0
    assert leftovers(tmp_path) == []


@needs_povray
def test_ctrl_c_during_a_render_exits_0_and_leaves_no_partial_still(
        tmp_path: Path, watcher: list[Watcher]) -> None:
    (tmp_path / "scene.proc").write_text(HEAVY)
    w = start(watcher, tmp_path, "scene.proc", "-o", "out.png")
    w.expect(r"^preview out\.png in")
    time.sleep(0.5)                                # the full render is under way
    assert running_in(tmp_path), "the full render should be running"
    assert w.interrupt() == 0
    w.expect(r"^procc: stopped watching$")
    assert png_size(tmp_path / "out.png") == (400, 300)     # the preview, never a partial
    assert leftovers(tmp_path) == []
    assert running_in(tmp_path) == []                        # POV-Ray was stopped


# ---- in process (no renderer): imports that change, the build cache, stopping ---------------


class Lines(io.TextIOBase):
    """A stream that other threads can wait on for a line."""

    def __init__(self) -> None:
        self.text = ""
        self.cond = threading.Condition()

    def write(self, s: str) -> int:
        with self.cond:
            self.text += s
            self.cond.notify_all()
        return len(s)

    def wait_count(self, pattern: str, n: int, timeout: float = WAIT) -> str:
        """Wait until ``pattern`` matched ``n`` lines; the text so far."""
        with self.cond:
            ok = self.cond.wait_for(
                lambda: len(re.findall(pattern, self.text, re.M)) >= n, timeout)
            assert ok, f"{pattern!r} not seen {n} times; output:\n{self.text}"
            return self.text


def run_in_thread(path: Path, outputs: list[str], **kw: object
                  ) -> tuple[threading.Thread, threading.Event, Lines, list[int]]:
    stop, stream, rc = threading.Event(), Lines(), []
    t = threading.Thread(target=lambda: rc.append(W.watch(
        str(path), outputs, Options(), stop=stop, stream=stream, **kw)), daemon=True)
    t.start()
    return t, stop, stream, rc


def test_a_new_import_is_watched_from_the_next_build_on(tmp_path: Path) -> None:
    scene = tmp_path / "scene.proc"
    scene.write_text(SCENE.replace('import "parts"\n', "").replace(" material parts.paint", ""))
    (tmp_path / "lib").mkdir()
    extra = tmp_path / "lib" / "shapes.proc"
    extra.write_text("param r = 0.5\n")
    pov = tmp_path / "out.pov"
    t, stop, stream, rc = run_in_thread(scene, [str(pov)])
    try:
        stream.wait_count(r"^wrote .*out\.pov", 1)
        assert "(and" not in stream.text                 # nothing imported yet
        edit(scene, "sphere(1)", "sphere(shapes.r)")
        edit(scene, "scene {", 'import "lib/shapes"\nscene {')
        stream.wait_count(r"^procc: watching .*scene\.proc \(and 1 import\)$", 1)
        stream.wait_count(r"^wrote .*out\.pov", 2)
        assert re.search(r"^sphere \{ <0,0,0>, 0\.5 ", pov.read_text(), re.M)
        edit(extra, "r = 0.5", "r = 0.75")           # in a folder watched from now on
        stream.wait_count(r"^wrote .*out\.pov", 3)
        assert re.search(r"^sphere \{ <0,0,0>, 0\.75 ", pov.read_text(), re.M)
    finally:
        stop.set()
        t.join(WAIT)
    assert rc == [0] and not t.is_alive()
    assert stream.text.rstrip().endswith("procc: stopped watching")


def test_an_edited_declaration_is_built_again(tmp_path: Path) -> None:
    """The builds of declarations are not kept from a text that has changed since (the
    evaluator's session cache checks the declaration's content: tests/test_session_reuse.py)."""
    scene = tmp_path / "scene.proc"
    scene.write_text("""scene { camera { at [0, 2, -6] look_at [0, 1, 0] } light { at [5, 8, -5] } }
lsystem plant {
  axiom F
  iterations 2  angle 25
  rules {
    F -> F[+F]F[-F]F
  }
}
place plant
""")
    pov = tmp_path / "out.pov"
    t, stop, stream, rc = run_in_thread(scene, [str(pov)])
    try:
        stream.wait_count(r"^wrote ", 1)
        before = pov.read_text()
        edit(scene, "angle 25", "angle 40")
        stream.wait_count(r"^wrote ", 2)
        after = pov.read_text()
    finally:
        stop.set()
        t.join(WAIT)
    assert rc == [0]
    assert before != after


def test_an_error_is_shown_and_the_watcher_goes_on(tmp_path: Path) -> None:
    scene = tmp_path / "scene.proc"
    scene.write_text("param n = 2\nplace sphere(n)\n")
    pov = tmp_path / "out.pov"
    t, stop, stream, rc = run_in_thread(scene, [str(pov)])
    try:
        stream.wait_count(r"^wrote ", 1)
        edit(scene, "sphere(n)", "sphere(m)")
        text = stream.wait_count(r"^\s+\|\s+\^", 1)
        assert re.search(r"scene\.proc:2:14: error: .*'m'", text), text
        assert "     2 | place sphere(m)" in text
        edit(scene, "sphere(m)", "sphere(n * 2)")
        stream.wait_count(r"^wrote ", 2)
    finally:
        stop.set()
        t.join(WAIT)
    assert rc == [0]
    assert re.search(r"^sphere \{ <0,0,0>, 4 ", pov.read_text(), re.M)


def test_once_after_stops_after_that_many_rebuilds(tmp_path: Path) -> None:
    scene = tmp_path / "scene.proc"
    scene.write_text("place sphere(1)\n")
    stream = Lines()
    assert W.watch(str(scene), [str(tmp_path / "a.pov")], once_after=0, stream=stream) == 0
    assert (tmp_path / "a.pov").is_file()
    scene.write_text("place sphere(\n")
    assert W.watch(str(scene), [str(tmp_path / "b.pov")], once_after=0, stream=stream) == 1
    assert not (tmp_path / "b.pov").exists()
    assert re.search(r"scene\.proc:\d+:\d+: error: ", stream.text)


def test_outputs_a_watch_cannot_make_are_refused_before_watching(tmp_path: Path) -> None:
    scene = tmp_path / "scene.proc"
    scene.write_text("place sphere(1)\n")
    with pytest.raises(ProcError, match="writes stills and files, not 'f%04d.png'"):
        W.watch(str(scene), ["f%04d.png"])
    with pytest.raises(ProcError, match="not 'a.gif'"):
        W.watch(str(scene), ["a.gif"])
    with pytest.raises(ProcError, match="cannot tell the output format of 'a.xyz'"):
        W.watch(str(scene), ["a.xyz"])
    with pytest.raises(ProcError, match="no such file: .*missing.proc"):
        W.watch(str(tmp_path / "missing.proc"), ["a.pov"])


@pytest.mark.parametrize("full, preview", [
    ((640, 480), (160, 120)),
    ((1600, 1200), (400, 300)),
    ((320, 240), (160, 120)),       # never narrower than 160 pixels
    ((400, 100), (160, 40)),
    ((160, 120), None),             # as large as the still: no preview
    ((100, 80), None),
])
def test_preview_size(full: tuple[int, int], preview: tuple[int, int] | None) -> None:
    assert W.preview_size(full) == preview
