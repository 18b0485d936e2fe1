"""``procc serve``: a live preview page of a scene, on 127.0.0.1 only.

``procc serve FILE [--port N] [-o OUT …]`` watches the scene as ``procc watch`` does (the same
loop: :func:`procc.watch.watch` with :class:`Hooks` of this module) and serves one page that
shows, updated over Server-Sent Events on every save:

* the latest still: the fast preview first, then the full still (POV-Ray, or OpenSCAD with
  ``--renderer openscad``), rendered into a private folder beside any ``-o`` outputs;
* the errors and warnings, with their carets, as ``procc`` prints them (the last still stays
  on the page, marked out of date, while the scene has an error);
* ``procc stats`` as a table (the generators' counts first, the solids' measures when the
  outputs are written);
* the scene's meshes in a three.js viewer (the ``.glb`` that ``-o scene.glb`` writes; drag to
  orbit, scroll to zoom).  three.js is vendored in ``procc/web/vendor`` (scripts/vendor-web):
  the page loads nothing from elsewhere;
* for an animation (``frames N``), a frame slider: the frame it shows is built and rendered.

The server is the standard library's (``http.server``, a thread per request); the watching,
building and rendering run in the calling thread, which Ctrl-C stops cleanly (the outputs are
all or nothing; the private folder is removed).  Routes: ``/`` (the page), ``/web/…`` (its
script, style and three.js), ``/state`` (the page's state as JSON), ``/events`` (the same,
as an event stream), ``/still.png``, ``/scene.glb``, and ``POST /frame`` (body: a frame number).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import http.server
import json
import mimetypes
import os
import shutil
import sys
import tempfile
import threading
import time
from typing import Any, Callable, TextIO
from urllib.parse import urlsplit

from procc import api
from procc.errors import ProcError
from procc.settings import Options
from procc.watch import Hooks, check_outputs, watch

HOST = "127.0.0.1"
DEFAULT_PORT = 8765
WEB = os.path.join(os.path.dirname(os.path.abspath(__file__)), "web")
MAX_GLB_BYTES = 64 << 20    # a larger mesh is not sent to the 3D view (the page says so)
KEEPALIVE_S = 15.0          # an event stream sends a comment this often when nothing happens
MAX_BODY = 64               # bytes: the largest request body (a frame number)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options ``procc serve`` has besides those of ``procc FILE -o OUT``."""
    p.add_argument("--port", type=_port, default=DEFAULT_PORT, metavar="N",
                   help=f"the port on {HOST} (default {DEFAULT_PORT}; 0: a free one)")
    p.add_argument("--no-preview", dest="preview", action="store_false",
                   help="no fast preview still before the full one")


def _port(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= n <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 0 to 65535, got {n}")
    return n


def serve_args(args: argparse.Namespace, opts: Options) -> int:
    """``procc serve FILE …``: :func:`serve` with the command line's arguments."""
    return serve(args.file, list(args.outputs or []), opts, port=args.port,
                 renderer=args.renderer, scad_mode=args.scad_mode,
                 preview=getattr(args, "preview", True), quiet=args.quiet,
                 werror=args.werror, debug=args.debug)


def serve(path: str, outputs: list[str], options: Options | None = None, *,
          port: int = DEFAULT_PORT, renderer: str = "povray", scad_mode: str = "auto",
          preview: bool = True, quiet: bool = False, werror: bool = False,
          debug: bool = False, stop: threading.Event | None = None,
          stream: TextIO | None = None, ready: Callable[[str], None] | None = None) -> int:
    """Serve the live page of ``path`` on ``127.0.0.1:port`` until Ctrl-C, SIGTERM or
    ``stop``; returns 0.  ``outputs`` are written on every build as ``procc watch`` writes
    them; the other arguments are :func:`procc.watch.watch`'s.  ``ready(url)`` is called once
    the server listens.  Raises ProcError when the port cannot be listened on (or for the
    reasons :func:`procc.watch.watch` gives)."""
    options = options or Options()
    check_outputs(outputs, "procc serve")
    if not os.path.isfile(path):
        raise ProcError(f"no such file: {path}")
    out = stream or sys.stderr
    folder = tempfile.mkdtemp(prefix=".procc-serve-")
    try:
        page = Page(path, os.path.join(folder, "still.png"), options.frame)
        try:
            server = _Server((HOST, port), _Handler)
        except OSError as err:
            raise ProcError(f"cannot listen on {HOST}:{port}: {err.strerror or err}") from None
        server.page = page
        url = f"http://{HOST}:{server.server_address[1]}/"
        thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.2},
                                  name="procc-serve", daemon=True)
        thread.start()
        try:
            print(f"procc: serving {path} at {url}", file=out, flush=True)
            if ready is not None:
                ready(url)
            return watch(path, outputs, options, renderer=renderer,
                         scad_mode=scad_mode, preview=preview, quiet=quiet, werror=werror,
                         debug=debug, stop=stop, stream=stream, hooks=page)
        except KeyboardInterrupt:        # before the watching began
            return 0
        finally:
            page.close()
            server.shutdown()
            server.server_close()
            thread.join(timeout=2.0)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


class Page(Hooks):
    """What the page shows, kept up to date by the watch (its :class:`Hooks`) and read by the
    server's threads: one JSON-ready state with a version that every change raises."""

    def __init__(self, path: str, still: str, frame: int) -> None:
        self.path = path
        self.still = still                        # where the watch writes the page's still
        self.outputs = (still,)
        self.frame = frame
        self.cond = threading.Condition()
        self.closed = False
        self.glb: bytes | None = None
        self.rebuild: Callable[[], None] | None = None
        self.size: tuple[int, int] | None = None
        self.t0 = time.monotonic()
        self.state: dict[str, Any] = {
            "file": os.path.basename(path), "version": 0, "status": "building",
            "still": None, "size": None, "problems": [], "stats": None, "mesh": None,
            "frames": 1, "frame": frame, "fps": None, "times": {}, "camera": None,
        }

    # -- read by the server --
    def snapshot(self) -> tuple[int, str]:
        with self.cond:
            return self.state["version"], json.dumps(self.state)

    def wait(self, version: int, timeout: float) -> bool:
        """Wait until the state is newer than ``version``; False on timeout or close."""
        with self.cond:
            self.cond.wait_for(lambda: self.closed or self.state["version"] > version,
                               timeout)
            return not self.closed and self.state["version"] > version

    def show_frame(self, k: int) -> None:
        """(A server thread.)  Build and show frame ``k`` of the animation."""
        with self.cond:
            if not 0 <= k < self.state["frames"]:
                raise ValueError(f"frames are 0 to {self.state['frames'] - 1}")
            self.frame = k
        if self.rebuild is not None:
            self.rebuild()

    def close(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()

    def _update(self, **changes: Any) -> None:
        with self.cond:
            self.state.update(changes)
            self.state["version"] += 1
            self.cond.notify_all()

    # -- told by the watch (its thread) --
    def started(self, rebuild: Callable[[], None]) -> None:
        self.rebuild = rebuild

    def options(self, options: Options) -> Options:
        self.size = options.size                  # the full still's, over the scene's
        return dataclasses.replace(options, frame=self.frame)

    def building(self) -> None:
        self.t0 = time.monotonic()
        self._update(status="building", problems=[], frame=self.frame, times={})

    def problem(self, text: str, error: bool) -> None:
        with self.cond:
            problems = [*self.state["problems"], {"text": text, "error": error}]
        self._update(problems=problems, **({"status": "error"} if error else {}))

    def built(self, scene: Any) -> None:
        from procc.stats import scene_stats
        self._update(status="rendering", stats=scene_stats(scene, solids=False),
                     frames=scene.frames, fps=scene.fps,
                     size=list(self.size or scene.size), camera=_camera(scene),
                     times=self._time("built"))

    def wrote(self, outputs: list[str], preview: bool) -> None:
        with self.cond:
            v = self.state["version"] + 1
        still = {"url": f"/still.png?v={v}", "preview": preview, "frame": self.frame}
        self._update(still=still, status="rendering" if preview else "meshing",
                     times=self._time("preview" if preview else "still"))

    def finish(self, scene: Any) -> None:
        from procc.stats import scene_stats
        self._update(stats=scene_stats(scene))
        try:
            glb = api.emit(scene, "glb")
        except ProcError as err:
            glb, why = None, err.message
        else:
            why = (f"the mesh is {len(glb) >> 20} MiB, more than the 3D view takes"
                   if len(glb) > MAX_GLB_BYTES else None)
        with self.cond:
            self.glb = glb if why is None else None
            v = self.state["version"] + 1
        mesh = {"url": f"/scene.glb?v={v}", "bytes": len(glb)} if why is None and glb \
            else {"error": why}
        self._update(mesh=mesh, status="ready", times=self._time("mesh"))

    def _time(self, what: str) -> dict[str, float]:
        with self.cond:
            return {**self.state["times"], what: round(time.monotonic() - self.t0, 2)}


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_port = False        # another server on the same port is an error, not a twin
    page: Page


class _Handler(http.server.BaseHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:   # quiet: the watch speaks
        pass

    def _local(self) -> bool:
        """Whether the request names this server by a loopback name (a page elsewhere that
        rebinds its own host name to 127.0.0.1 is refused: 403)."""
        port = self.server.server_address[1]
        if self.headers.get("Host", "") in (f"{HOST}:{port}", f"localhost:{port}"):
            return True
        self._send(403, b"this server answers requests for 127.0.0.1 only\n", "text/plain")
        return False

    def do_GET(self) -> None:
        if not self._local():
            return
        route = urlsplit(self.path).path
        page = self.server.page
        if route in ("/", "/index.html"):
            self._file(os.path.join(WEB, "index.html"))
        elif route.startswith("/web/"):
            self._file(_inside(WEB, route[len("/web/"):]))
        elif route == "/state":
            self._send(200, page.snapshot()[1].encode(), "application/json")
        elif route == "/still.png":
            self._file(page.still if page.state["still"] else None)
        elif route == "/scene.glb":
            glb = page.glb
            if glb is None:
                self._send(404, b"no mesh\n", "text/plain")
            else:
                self._send(200, glb, "model/gltf-binary")
        elif route == "/events":
            self._events(page)
        else:
            self._send(404, b"not found\n", "text/plain")

    def do_POST(self) -> None:
        if not self._local():
            return
        if urlsplit(self.path).path != "/frame":
            self._send(404, b"not found\n", "text/plain")
            return
        length = int(self.headers.get("Content-Length") or 0)
        if not 0 < length <= MAX_BODY:
            self._send(400, b"send a frame number\n", "text/plain")
            return
        try:
            self.server.page.show_frame(int(self.rfile.read(length)))
        except ValueError as err:
            self._send(400, f"{err}\n".encode(), "text/plain")
            return
        self._send(204, b"", "text/plain")

    def _send(self, code: int, body: bytes, kind: str) -> None:
        self.send_response(code)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        if body and self.command != "HEAD":
            self.wfile.write(body)

    def _file(self, path: str | None) -> None:
        try:
            with open(path or "", "rb") as f:     # the watch replaces a still whole (rename)
                body = f.read()
        except OSError:
            self._send(404, b"not found\n", "text/plain")
            return
        kind = mimetypes.guess_type(path or "")[0] or "application/octet-stream"
        if path and path.endswith(".js"):
            kind = "text/javascript"
        self._send(200, body, kind)

    def _events(self, page: Page) -> None:
        """The state now and after every change, as Server-Sent Events, until the client or
        the server goes."""
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        version = -1
        with contextlib.suppress(OSError):
            while not page.closed:
                now, text = page.snapshot()
                if now > version:
                    version = now
                    self.wfile.write(f"event: state\ndata: {text}\n\n".encode())
                else:
                    self.wfile.write(b": still here\n\n")
                self.wfile.flush()
                page.wait(version, KEEPALIVE_S)


def _camera(scene: Any) -> dict[str, Any]:
    """The still's camera in the glTF's axes, where the 3D view starts (and resets to)."""
    import numpy as np
    from procc.backends.mesh import _GLTF as axes          # the .glb's (x, y, z) mapping
    cam = scene.camera
    return {"at": (axes @ np.asarray(cam.location, float)).tolist(),
            "look_at": (axes @ np.asarray(cam.look_at, float)).tolist(),
            "angle": float(cam.angle), "orthographic": bool(cam.orthographic)}


def _inside(root: str, rel: str) -> str | None:
    """``root/rel`` if it stays inside ``root`` (no ``..`` out of it), else None."""
    path = os.path.realpath(os.path.join(root, rel))
    return path if path.startswith(os.path.realpath(root) + os.sep) else None
