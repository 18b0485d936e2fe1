"""procc serve (procc/serve.py): the live preview page, tested in a real headless Chromium
(Debian's chromium and chromium-driver, driven by selenium): the page shows the still, a new
still after an edit, an error with its caret after a bad edit, the stats, the mesh in the
three.js view (loaded from the package, nothing from elsewhere) and, for an animation, a frame
slider; a screenshot of the page is compared with its golden image by the image-diff rule
(tests/imagediff.py).  Without a browser: the port-in-use error, Ctrl-C and the routes."""

from __future__ import annotations

import hashlib
import json
import os
import queue
import re
import socket
import struct
import subprocess
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import pytest
from PIL import Image

from conftest import PYTHON, ROOT, needs_povray
from procs import LineProcess, edit
from imagediff import assert_matches_golden, compare_images

WAIT = 90.0         # seconds a test waits at most (a busy machine is slow, not broken)
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1100,900", "--force-device-scale-factor=1", "--hide-scrollbars",
         "--enable-unsafe-swiftshader")     # WebGL on the CPU (SwiftShader), asked for by name
GOLDEN = ROOT / "tests" / "cases" / "serve"
VENDOR = ROOT / "procc" / "web" / "vendor"


def _selenium() -> bool:
    try:
        import selenium.webdriver  # noqa: F401
    except ImportError:
        return False
    return True


needs_chromium = pytest.mark.skipif(
    not (os.access(CHROMIUM, os.X_OK) and os.access(CHROMEDRIVER, os.X_OK) and _selenium()),
    reason="needs Debian's chromium and chromium-driver and the selenium package")

SCENE = """scene {
  camera { at [0, 2, -6]  look_at [0, 0.5, 0] }
  light { at [5, 8, -5] }
  size 320 x 240
}
material blue { color [0.2, 0.4, 0.9] }
place sphere(1) at [0, 1, 0]
place box([2, 0.2, 2]) at [1.5, 0.1, 0] material blue
"""

ANIMATION = """scene {
  camera { at [0, 2, -6]  look_at [0, 0.5, 0] }
  light { at [5, 8, -5] }
  size 160 x 120
  frames 3
}
place sphere(0.6) at [frame - 1, 0.6, 0]
"""


# ---- the server, in a process of its own ----------------------------------------------------


class Served(LineProcess):
    """``procc serve`` in a process of its own (its private folder under ``tmp``); its
    stderr lines as they come."""

    def __init__(self, cwd: Path, *args: str) -> None:
        self.tmp = cwd / "tmp"
        self.tmp.mkdir(exist_ok=True)
        env = dict(os.environ, PYTHONPATH=str(ROOT), PROCC_PROGRESS="off", TMPDIR=str(self.tmp))
        super().__init__([PYTHON, "-m", "procc", "serve", *args], cwd, env)
        self.url = re.search(r"at (http://\S+/)$",
                             self.expect(r"^procc: serving .* at http://")[-1]).group(1)

    def get(self, route: str) -> bytes:
        with urllib.request.urlopen(self.url + route.lstrip("/"), timeout=WAIT) as r:
            return r.read()

    def state(self) -> dict[str, Any]:
        return json.loads(self.get("/state"))


@pytest.fixture
def served() -> Iterator[list[Served]]:
    made: list[Served] = []
    yield made
    for s in made:
        s.close()


def serve(made: list[Served], cwd: Path, *args: str) -> Served:
    s = Served(cwd, *args)
    made.append(s)
    return s


# ---- the browser ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    driver.set_page_load_timeout(WAIT)
    try:
        yield driver
    finally:
        driver.quit()


def wait_js(driver: Any, script: str, timeout: float = WAIT) -> Any:
    """Poll ``script`` (a JS expression) until it is truthy; its value."""
    end = time.monotonic() + timeout
    while True:
        value = driver.execute_script(f"return ({script});")
        if value:
            return value
        if time.monotonic() > end:
            state = driver.execute_script("return document.body.dataset.status;")
            raise AssertionError(f"{script!r} still false after {timeout} s (status {state})")
        time.sleep(0.1)


STILL_DONE = ("document.body.dataset.status === 'ready' && "
              "document.getElementById('still').complete && "
              "document.getElementById('still').dataset.preview === 'false' && "
              "Number(document.getElementById('still').dataset.loaded || -1)")


def still_done_after(driver: Any, version: int) -> int:
    """Wait until the page shows a full still newer than ``version``; its version."""
    return int(wait_js(driver, f"{STILL_DONE} > {version} && "
                               f"Number(document.getElementById('still').dataset.loaded)"))


def element_png(driver: Any, element_id: str, path: Path) -> Path:
    path.write_bytes(driver.find_element("id", element_id).screenshot_as_png)
    return path


def png_file(data: bytes, path: Path) -> Path:
    path.write_bytes(data)
    return path


# ---- in the browser -------------------------------------------------------------------------


@needs_povray
@needs_chromium
def test_the_page_shows_the_still_then_the_new_one_then_an_error(
        tmp_path: Path, served: list[Served], browser: Any, update_golden: bool) -> None:
    scene = tmp_path / "scene.proc"
    scene.write_text(SCENE)
    s = serve(served, tmp_path, "scene.proc", "--port", "0", "-o", "out.png")
    assert s.url.startswith("http://127.0.0.1:") and not s.url.endswith(":8765/")
    browser.get(s.url)
    first = still_done_after(browser, -1)

    # the still on the page is the one rendered (pixel for pixel, by the image-diff rule)
    shown = element_png(browser, "still", tmp_path / "shown1.png")
    served1 = png_file(s.get("/still.png"), tmp_path / "served1.png")
    assert Image.open(served1).size == (320, 240)
    ok, why = compare_images(str(shown), str(served1))
    assert ok, why
    out = png_file((tmp_path / "out.png").read_bytes(), tmp_path / "out1.png")
    assert compare_images(str(out), str(served1))[1] == "identical"     # -o OUT: the same still

    # the stats table: both solids, as procc stats measures them
    rows = browser.execute_script(
        "return [...document.querySelectorAll('#stats tbody tr')].map(r => r.innerText);")
    assert [r.split("\t")[:2] for r in rows] == [["sphere#1", "solid"], ["box#2", "solid"]]
    assert "triangles 12, watertight true, volume 0.8" in rows[1]
    assert browser.find_element("id", "totals").text == \
        "scene: 2 placed, world bbox [[-1, 0, -1], [2.5, 2, 1]]"

    # the 3D view drew the mesh: pixels of the mesh's colour, not only the background
    wait_js(browser, "document.getElementById('view').dataset.loaded")
    view = element_png(browser, "view", tmp_path / "view.png")
    with Image.open(view) as im:
        px = np.asarray(im.convert("RGB"), dtype=np.int16)
    assert px.shape == (360, 480, 3)
    drawn = np.any(np.abs(px - [232, 232, 228]) > 12, axis=2).mean()   # not the background
    assert 0.15 < drawn < 0.95, drawn

    # everything the page loaded came from the server (three.js from the package)
    urls = browser.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name);")
    assert any(u.endswith("/web/vendor/three/three.core.js") for u in urls), urls
    assert all(u.startswith(s.url) for u in urls), urls

    # the page, compared with its golden image (the times of the run blanked)
    browser.execute_script("document.getElementById('times').textContent = '';")
    page = tmp_path / "page.png"
    browser.save_screenshot(str(page))
    assert_matches_golden(str(page), str(GOLDEN / "page.png"), update_golden)

    # an edit: the page shows the new still, unlike the old one
    edit(scene, "sphere(1) at [0, 1, 0]", "sphere(0.7) at [-1, 0.7, 0]")
    second = still_done_after(browser, first)
    shown2 = element_png(browser, "still", tmp_path / "shown2.png")
    served2 = png_file(s.get("/still.png"), tmp_path / "served2.png")
    assert compare_images(str(shown2), str(served2))[0]
    ok, why = compare_images(str(shown2), str(shown))
    assert not ok and "blocks differ" in why, why
    assert "volume 1.4" in browser.find_element("id", "stats").text   # 4/3 pi 0.7^3 = 1.437

    # a bad edit: the error with its caret, as procc prints it; the last still stays
    edit(scene, "sphere(0.7)", "sphere(r)")
    wait_js(browser, "document.body.dataset.status === 'error'")
    text = wait_js(browser, "document.querySelector('#problems pre.problem.error')"
                            " && document.querySelector('#problems').innerText")
    assert re.search(r"^scene\.proc:7:14: error: .*'r'", text, re.M), text
    assert "     7 | place sphere(r) at [-1, 0.7, 0]" in text
    assert text.endswith("\n       | " + " " * 13 + "^"), text           # under the 'r'
    assert browser.execute_script(
        "return document.getElementById('still').classList.contains('stale');")
    assert int(browser.execute_script(
        "return document.getElementById('still').dataset.loaded;")) == second
    s.expect(r"^\s+\|\s+\^")                                   # and on the terminal too

    # fixed again: the error goes
    edit(scene, "sphere(r)", "sphere(0.5)")
    still_done_after(browser, second)
    assert browser.find_element("id", "problems-panel").is_displayed() is False
    assert s.interrupt() == 0
    assert list(s.tmp.iterdir()) == []                         # the private folder is gone


@needs_povray
@needs_chromium
def test_an_animation_has_a_frame_slider(tmp_path: Path, served: list[Served],
                                         browser: Any) -> None:
    (tmp_path / "anim.proc").write_text(ANIMATION)
    s = serve(served, tmp_path, "anim.proc", "--port", "0")
    browser.get(s.url)
    first = still_done_after(browser, -1)
    assert browser.find_element("id", "frames").is_displayed()
    assert browser.execute_script("return document.getElementById('frame').max;") == "2"
    frame0 = element_png(browser, "still", tmp_path / "f0.png")
    x0 = s.state()["stats"]["bbox"][0][0]
    browser.execute_script("""const k = document.getElementById('frame');
        k.value = '2'; k.dispatchEvent(new Event('input'));""")
    still_done_after(browser, first)
    state = s.state()
    assert state["frame"] == 2 and state["still"]["frame"] == 2
    assert state["stats"]["bbox"][0][0] == pytest.approx(x0 + 2)    # the sphere moved 2
    assert "frame 2" in browser.find_element("id", "still-note").text
    frame2 = element_png(browser, "still", tmp_path / "f2.png")
    assert not compare_images(str(frame2), str(frame0))[0]


# ---- without a browser ----------------------------------------------------------------------


def test_a_port_in_use_is_a_clean_error(tmp_path: Path) -> None:
    (tmp_path / "scene.proc").write_text("place sphere(1)\n")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        env = dict(os.environ, PYTHONPATH=str(ROOT), PROCC_PROGRESS="off")
        r = subprocess.run([PYTHON, "-m", "procc", "serve", "scene.proc", "--port", str(port)],
                           cwd=tmp_path, env=env, capture_output=True, text=True, timeout=WAIT)
    assert r.returncode == 1
    assert r.stderr.strip() == (f"procc: error: cannot listen on 127.0.0.1:{port}: "
                                f"Address already in use")


def test_ctrl_c_exits_0_and_leaves_nothing_half_written(tmp_path: Path,
                                                         served: list[Served]) -> None:
    (tmp_path / "scene.proc").write_text("place sphere(1)\n")
    s = serve(served, tmp_path, "scene.proc", "--port", "0", "-o", "out.pov", "-o", "out.glb")
    s.expect(r"^wrote out\.pov, out\.glb in ")
    assert s.interrupt() == 0
    s.expect(r"^procc: stopped watching$")
    assert sorted(p.name for p in tmp_path.iterdir()) == \
        ["out.glb", "out.pov", "scene.proc", "tmp"]
    assert list(s.tmp.iterdir()) == []


def test_outputs_serve_cannot_make_are_refused_before_listening(tmp_path: Path) -> None:
    (tmp_path / "scene.proc").write_text("place sphere(1)\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT), PROCC_PROGRESS="off")
    r = subprocess.run([PYTHON, "-m", "procc", "serve", "scene.proc", "--port", "0",
                        "-o", "a.gif"], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=WAIT)
    assert r.returncode == 1
    assert r.stderr.splitlines()[0] == "procc: error: procc serve writes stills and files, " \
                                       "not 'a.gif'"
    assert "serving" not in r.stderr


def test_the_routes(tmp_path: Path, served: list[Served]) -> None:
    """The state, the mesh (the .glb that -o writes) and the page's files; nothing else."""
    (tmp_path / "scene.proc").write_text("place sphere(1)\nplace box(1) at [3, 0, 0]\n")
    s = serve(served, tmp_path, "scene.proc", "--port", "0", "-o", "out.glb")
    s.expect(r"^wrote out\.glb in ")
    deadline = time.monotonic() + WAIT
    while s.state()["status"] != "ready" and time.monotonic() < deadline:
        time.sleep(0.1)
    state = s.state()
    assert state["status"] == "ready" and state["problems"] == []
    assert [o["name"] for o in state["stats"]["solids"]] == ["sphere#1", "box#2"]
    glb = s.get(state["mesh"]["url"])
    assert glb == (tmp_path / "out.glb").read_bytes()
    assert glb[:4] == b"glTF" and struct.unpack("<I", glb[8:12])[0] == len(glb)
    assert state["camera"]["at"][2] == 10.0       # the default camera's z, flipped as the .glb is
    page = s.get("/").decode()
    assert '<script type="importmap">' in page and "http" not in page.split("<body")[0]
    assert s.get("/web/vendor/three/LICENSE").startswith(b"The MIT License")
    for route in ("/web/../serve.py", "/web/%2e%2e/serve.py", "/nothing", "/web/vendor"):
        with pytest.raises(urllib.error.HTTPError) as err:
            s.get(route)
        assert err.value.code == 404, route
    port = s.url.rsplit(":", 1)[1].rstrip("/")
    for host in ("attacker.example", f"attacker.example:{port}"):    # DNS rebinding
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(urllib.request.Request(s.url + "state",
                                                          headers={"Host": host}), timeout=WAIT)
        assert err.value.code == 403, host
    with urllib.request.urlopen(urllib.request.Request(
            s.url + "state", headers={"Host": f"localhost:{port}"}), timeout=WAIT) as r:
        assert json.loads(r.read())["file"] == "scene.proc"
    req = urllib.request.Request(s.url + "frame", data=b"3", method="POST")
    with pytest.raises(urllib.error.HTTPError) as err:      # a still has frame 0 only
        urllib.request.urlopen(req, timeout=WAIT)
    assert err.value.code == 400 and b"frames are 0 to 0" in err.value.read()
    assert s.interrupt() == 0


def test_the_event_stream_sends_the_state_then_each_change(tmp_path: Path,
                                                           served: list[Served]) -> None:
    scene = tmp_path / "scene.proc"
    scene.write_text("param n = 2\nplace sphere(n)\n")
    s = serve(served, tmp_path, "scene.proc", "--port", "0", "-o", "out.pov")
    s.expect(r"^wrote out\.pov in ")
    events: queue.Queue[dict[str, Any]] = queue.Queue()

    def read() -> None:
        with urllib.request.urlopen(s.url + "events", timeout=WAIT) as r:
            for line in r:
                if line.startswith(b"data: "):
                    events.put(json.loads(line[6:]))

    threading.Thread(target=read, daemon=True).start()
    now = events.get(timeout=WAIT)                 # the state now, then each change
    while now["status"] != "ready":
        later = events.get(timeout=WAIT)
        assert later["version"] > now["version"]
        now = later
    edit(scene, "sphere(n)", "sphere(m)")
    seen = [events.get(timeout=WAIT)]
    while seen[-1]["status"] != "error":
        seen.append(events.get(timeout=WAIT))
    assert seen[0]["status"] == "building" and seen[0]["version"] > now["version"]
    assert "scene.proc:2:14: error: " in seen[-1]["problems"][0]["text"]
    assert s.interrupt() == 0


def test_three_js_is_vendored_with_its_licence_and_versions() -> None:
    record = json.loads((VENDOR / "versions.json").read_text())
    assert re.fullmatch(r"\d+\.\d+\.\d+", record["three"]["version"])
    assert record["three"]["license"] == "MIT"
    assert f'THREE_VERSION={record["three"]["version"]}' in \
        (ROOT / "scripts" / "vendor-web").read_text()
    for rel, digest in record["sha256"].items():
        assert hashlib.sha256((VENDOR / rel).read_bytes()).hexdigest() == digest, rel
    assert "three/LICENSE" in record["sha256"]
    files = {str(p.relative_to(VENDOR)) for p in VENDOR.rglob("*") if p.is_file()}
    assert files == set(record["sha256"]) | {"versions.json"}
